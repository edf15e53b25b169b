#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/IO/polygon_mesh_io.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/mesh_segmentation.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/cgal_surface_mesh.h"
#include "detail/sdf_graph_cut.h"
#include "detail/segmentation_parts.h"
#include "mesh_intake.h"
#include "mesh_io.h"
#include "sdf_segmentation.h"
#include "test_meshes.h"

namespace lt = light_transfer;

namespace {

using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Face = SurfaceMesh::Face_index;
namespace PMP = CGAL::Polygon_mesh_processing;

const std::string kData = LIGHT_TRANSFER_SHARED_DATA;

lt::TriangleMesh load_path(const std::string& path) {
  const lt::MeshFile file = lt::read_mesh_file(path);
  const lt::IntakeResult intake = lt::intake_mesh(file.mesh.V, file.mesh.F);
  return intake.mesh;
}

lt::TriangleMesh load(const std::string& relative) { return load_path(kData + "/" + relative); }

struct Direct {
  std::vector<int> parts;   // connected components of one CGAL segment id, per face
  std::vector<double> sdf;  // CGAL's post-processed values scaled back to world units
};

/// CGAL called directly as its manual shows: read the mesh, sdf_values (with post-processing),
/// segmentation_from_sdf_values; parts are the edge-connected components of one segment id.
Direct direct_cgal(const std::string& relative, const lt::SegmentationParameters& params) {
  SurfaceMesh mesh;
  EXPECT_TRUE(PMP::IO::read_polygon_mesh(kData + "/" + relative, mesh));
  auto sdf = mesh.add_property_map<Face, double>("f:sdf", 0.0).first;
  const auto [lo, hi] =
      CGAL::sdf_values(mesh, sdf, params.cone_angle, static_cast<std::size_t>(params.rays), true);
  auto segment = mesh.add_property_map<Face, std::size_t>("f:segment", 0).first;
  CGAL::segmentation_from_sdf_values(mesh, sdf, segment, static_cast<std::size_t>(params.clusters),
                                     params.smoothing);
  auto boundary = mesh.add_property_map<SurfaceMesh::Edge_index, bool>("e:boundary", false).first;
  for (auto e : mesh.edges()) {
    const auto h = mesh.halfedge(e);
    if (mesh.is_border(e)) continue;
    boundary[e] = segment[mesh.face(h)] != segment[mesh.face(mesh.opposite(h))];
  }
  auto component = mesh.add_property_map<Face, std::size_t>("f:component", 0).first;
  PMP::connected_components(mesh, component, CGAL::parameters::edge_is_constrained_map(boundary));
  Direct direct;
  for (Face f : mesh.faces()) {
    direct.parts.push_back(static_cast<int>(component[f]));
    direct.sdf.push_back(lo + sdf[f] * (hi - lo));
  }
  return direct;
}

/// CGAL's own pipeline on the intake mesh from CGAL's raw values (cgal_sdf_values):
/// sdf_values_postprocessing, segmentation_from_sdf_values; returns the segment id per face.
std::vector<int> cgal_segments(const lt::TriangleMesh& m, const lt::VectorXd& raw,
                               const lt::SegmentationParameters& p) {
  auto mesh = lt::detail::to_surface_mesh(m.V, m.F, "test");
  using F = lt::detail::CgalSurfaceMesh::Face_index;
  auto sdf = mesh.add_property_map<F, double>("f:sdf", 0.0).first;
  for (F f : mesh.faces()) sdf[f] = raw(static_cast<Eigen::Index>(f.idx()));
  CGAL::sdf_values_postprocessing(mesh, sdf);
  auto segment = mesh.add_property_map<F, std::size_t>("f:segment", 0).first;
  CGAL::segmentation_from_sdf_values(mesh, sdf, segment, static_cast<std::size_t>(p.clusters),
                                     p.smoothing);
  std::vector<int> out(mesh.number_of_faces());
  for (F f : mesh.faces()) out[f.idx()] = static_cast<int>(segment[f]);
  return out;
}

/// Rand Index of two labelings of the same faces: the share of face pairs on which they agree
/// (both together or both apart).
double rand_index(const std::vector<int>& a, const std::vector<int>& b) {
  std::map<int, double> na, nb;
  std::map<std::pair<int, int>, double> nab;
  for (std::size_t f = 0; f < a.size(); ++f) {
    na[a[f]] += 1;
    nb[b[f]] += 1;
    nab[{a[f], b[f]}] += 1;
  }
  auto pairs = [](double k) { return 0.5 * k * (k - 1); };
  double sa = 0, sb = 0, sab = 0;
  for (const auto& [k, v] : na) sa += pairs(v);
  for (const auto& [k, v] : nb) sb += pairs(v);
  for (const auto& [k, v] : nab) sab += pairs(v);
  const double all = pairs(static_cast<double>(a.size()));
  return 1.0 - (sa + sb - 2.0 * sab) / all;
}

double correlation(const lt::VectorXd& a, const lt::VectorXd& b) {
  const Eigen::ArrayXd x = a.array() - a.mean(), y = b.array() - b.mean();
  return (x * y).sum() / std::sqrt((x * x).sum() * (y * y).sum());
}

/// True when the two labelings define the same partition (a bijection between labels).
bool same_partition(const lt::VectorXi& a, const std::vector<int>& b) {
  if (static_cast<std::size_t>(a.size()) != b.size()) return false;
  std::map<int, int> ab, ba;
  for (std::size_t f = 0; f < b.size(); ++f) {
    const auto [i, new_a] = ab.emplace(a(static_cast<Eigen::Index>(f)), b[f]);
    const auto [j, new_b] = ba.emplace(b[f], a(static_cast<Eigen::Index>(f)));
    if (i->second != b[f] || j->second != a(static_cast<Eigen::Index>(f))) return false;
  }
  return true;
}

void expect_labels_well_formed(const lt::Segmentation& s, Eigen::Index faces) {
  ASSERT_EQ(s.labels.size(), faces);
  ASSERT_EQ(s.sdf.size(), faces);
  EXPECT_TRUE(s.sdf.allFinite());
  EXPECT_GE(s.sdf.minCoeff(), 0.0);
  int next = 0;  // labels appear in order of first face: 0, 1, 2, ...
  for (Eigen::Index f = 0; f < faces; ++f) {
    ASSERT_GE(s.labels(f), 0);
    ASSERT_LE(s.labels(f), next);
    if (s.labels(f) == next) ++next;
  }
  EXPECT_EQ(next, s.part_count);
}

}  // namespace

TEST(SdfSegmentation, CactusEqualsADirectCgalCall) {
  for (double smoothing : {0.26, 0.1}) {
    lt::SegmentationParameters params;
    params.smoothing = smoothing;
    params.min_part_area = 0.0;
    params.merge_contrast = 0.0;  // CGAL's segments as they are
    const lt::TriangleMesh mesh = load("cgal/cactus.off");
    const lt::Segmentation ours = lt::segment_sdf(mesh, params);
    const Direct direct = direct_cgal("cgal/cactus.off", params);
    expect_labels_well_formed(ours, mesh.F.rows());
    EXPECT_TRUE(same_partition(ours.labels, direct.parts)) << "smoothing " << smoothing;
    EXPECT_EQ(ours.part_count,
              static_cast<int>(std::set<int>(direct.parts.begin(), direct.parts.end()).size()));
    for (std::size_t f = 0; f < direct.sdf.size(); ++f) {
      ASSERT_NEAR(ours.sdf(static_cast<Eigen::Index>(f)), direct.sdf[f], 1e-9);
    }
  }
  // CGAL's own test asserts 3 segments on the cactus with its defaults (k = 5, lambda = 0.26).
  lt::SegmentationParameters cgal_defaults;
  cgal_defaults.smoothing = 0.26;
  cgal_defaults.min_part_area = 0.0;
  cgal_defaults.merge_contrast = 0.0;  // CGAL's segments as they are
  EXPECT_EQ(lt::segment_sdf(load("cgal/cactus.off"), cgal_defaults).part_count, 3);
}

TEST(SdfSegmentation, SdfIsInWorldUnits) {
  lt::TriangleMesh mesh = load("cgal/cactus.off");
  const lt::VectorXd sdf = lt::shape_diameter(mesh);
  mesh.V *= 3.0;
  const lt::VectorXd scaled = lt::shape_diameter(mesh);
  EXPECT_NEAR((scaled - 3.0 * sdf).cwiseAbs().maxCoeff(), 0.0, 1e-9 * scaled.maxCoeff());
  // A diameter is at most the bounding-box diagonal and positive on a closed mesh.
  const double diagonal = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
  EXPECT_GT(scaled.minCoeff(), 0.0);
  EXPECT_LT(scaled.maxCoeff(), diagonal);
  // segment_from_sdf on those values gives the same parts as segment_sdf.
  const lt::Segmentation a = lt::segment_sdf(mesh);
  const lt::Segmentation b = lt::segment_from_sdf(mesh, scaled);
  EXPECT_TRUE(same_partition(a.labels,
                             std::vector<int>(b.labels.data(), b.labels.data() + b.labels.size())));
}

TEST(SdfSegmentation, RaysAtAstronomicalAndTinyScalesScaleExactly) {
  // Embree aborts the process on ray origins beyond 1.8e18 (a fuzz finding: the corpus file
  // segmentation/crash-embree-ray-origin-beyond-flt-large); the scene is handed to it scaled by a
  // power of two, so values at 2^70 and 2^-70 are the unit mesh's scaled exactly, and a scale
  // that is no power of two (1e30) agrees to float precision.
  const lt::TriangleMesh mesh = load("cgal/cactus.off");
  const lt::VectorXd unit = lt::sdf_ray_values(mesh.V, mesh.F);
  for (const int exponent : {70, -70}) {
    const lt::MatrixX3d V = mesh.V * std::ldexp(1.0, exponent);
    const lt::VectorXd scaled = lt::sdf_ray_values(V, mesh.F);
    EXPECT_EQ(scaled, unit * std::ldexp(1.0, exponent)) << exponent;
  }
  const lt::VectorXd huge = lt::sdf_ray_values(mesh.V * 1e30, mesh.F);
  ASSERT_TRUE(huge.allFinite());
  EXPECT_LT((huge / 1e30 - unit).cwiseAbs().maxCoeff(), 1e-3 * unit.maxCoeff());
}

TEST(SdfSegmentation, SmallPartsMergeIntoNeighbours) {
  const lt::TriangleMesh mesh = load("cgal/cactus.off");
  lt::SegmentationParameters params;
  params.smoothing = 0.05;  // over-segments: many small parts
  params.min_part_area = 0.0;
  params.merge_contrast = 0.0;  // CGAL's segments as they are
  const lt::Segmentation fine = lt::segment_sdf(mesh, params);
  params.min_part_area = 0.05;
  const lt::Segmentation merged = lt::segment_sdf(mesh, params);
  expect_labels_well_formed(merged, mesh.F.rows());
  ASSERT_GT(fine.part_count, merged.part_count);
  std::vector<double> area(static_cast<std::size_t>(merged.part_count), 0.0);
  double total = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.V.row(mesh.F(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.V.row(mesh.F(f, 2)).transpose();
    const double face = 0.5 * (b - a).cross(c - a).norm();
    area[static_cast<std::size_t>(merged.labels(f))] += face;
    total += face;
  }
  for (double part : area) EXPECT_GE(part, 0.05 * total);  // the cactus is one component
  // Merging only joins parts: each fine part lies inside one merged part.
  std::map<int, int> inside;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const auto [it, inserted] = inside.emplace(fine.labels(f), merged.labels(f));
    EXPECT_EQ(it->second, merged.labels(f));
  }
}

// A strip of four unit quads, extruded along y from the x-z profile (0,0) (1,0) (2,0) (3,1)
// (4,0), normals up: quads 0-1 meet flat, 1-2 in a 45-degree valley (concave), 2-3 on a
// 90-degree ridge (convex).  Each quad is given as its own part.
namespace {

struct Strip {
  Eigen::MatrixX3d V;
  Eigen::MatrixX3i F;
};

Strip folded_strip() {
  const double profile[5][2] = {{0, 0}, {1, 0}, {2, 0}, {3, 1}, {4, 0}};
  Strip strip;
  strip.V.resize(10, 3);
  for (int i = 0; i < 5; ++i) {
    strip.V.row(2 * i) << profile[i][0], 0.0, profile[i][1];
    strip.V.row(2 * i + 1) << profile[i][0], 1.0, profile[i][1];
  }
  strip.F.resize(8, 3);
  for (int q = 0; q < 4; ++q) {
    const int a = 2 * q, d = 2 * q + 1, b = 2 * q + 2, c = 2 * q + 3;
    strip.F.row(2 * q) << a, b, c;
    strip.F.row(2 * q + 1) << a, c, d;
  }
  return strip;
}

lt::VectorXi quad_labels(std::initializer_list<int> per_quad) {
  lt::VectorXi labels(2 * static_cast<Eigen::Index>(per_quad.size()));
  Eigen::Index f = 0;
  for (int label : per_quad) {
    labels(f) = label;
    labels(f + 1) = label;
    f += 2;
  }
  return labels;
}

}  // namespace

TEST(SdfSegmentation, SimilarPartsMergeAcrossFlatAndConvexBoundariesNotConcaveOnes) {
  const Strip strip = folded_strip();
  const lt::SegmentationParameters defaults;
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(8);
  lt::VectorXi labels = quad_labels({0, 1, 2, 3});
  int parts = 4;
  lt::detail::merge_similar_parts(strip.V, strip.F, one, defaults.merge_contrast,
                                  defaults.concavity_weight, labels, parts);
  // Flat 0-1 and convex 2-3 merge; the valley between 1 and 2 stays a cut.
  EXPECT_EQ(parts, 2);
  EXPECT_EQ(labels, quad_labels({0, 0, 1, 1}));

  // A boundary with a concave and a convex edge: the convex edge does not cancel the crease.
  labels = quad_labels({0, 0, 1, 0});
  parts = 2;
  lt::detail::merge_similar_parts(strip.V, strip.F, one, defaults.merge_contrast,
                                  defaults.concavity_weight, labels, parts);
  EXPECT_EQ(parts, 2);
  // Without the concavity term the same two parts merge.
  lt::detail::merge_similar_parts(strip.V, strip.F, one, defaults.merge_contrast, 0.0, labels,
                                  parts);
  EXPECT_EQ(parts, 1);

  // Across a flat boundary, parts of different thickness stay apart: log(e^1 / 1) = 1 > 0.5.
  Eigen::VectorXd thick = one;
  thick.head(2).setConstant(std::exp(1.0));
  labels = quad_labels({0, 1, 2, 3});
  parts = 4;
  lt::detail::merge_similar_parts(strip.V, strip.F, thick, defaults.merge_contrast,
                                  defaults.concavity_weight, labels, parts);
  EXPECT_EQ(labels, quad_labels({0, 1, 2, 2}));
}

// Found by tests/fuzz/fuzz_segmentation (corpus/segmentation/crash-few-distinct-sdf-values): with
// fewer distinct SDF values than clusters CGAL's k-means++ seeding never returned.
TEST(SdfSegmentation, FewerDistinctSdfValuesThanClustersDoesNotHang) {
  const lt::TriangleMesh cube = lt::test::box({0, 0, 0}, {1, 1, 1});
  lt::VectorXd sdf(12);
  sdf << 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2;  // two values: the bottom half and the top half
  lt::SegmentationParameters params;
  params.clusters = 5;
  params.smoothing = 0.0;  // the graph cut keeps the clusters as they are
  params.min_part_area = 0.0;
  params.merge_contrast = 0.0;  // CGAL's segments as they are
  const lt::Segmentation s = lt::segment_from_sdf(cube, sdf, params);
  expect_labels_well_formed(s, 12);
  EXPECT_GE(s.part_count, 2);
  // Two clusters at most, each part a set of faces with one SDF value.
  std::map<int, double> value;
  for (int f = 0; f < 12; ++f) {
    const auto [it, inserted] = value.emplace(s.labels(f), sdf(f));
    EXPECT_EQ(it->second, sdf(f)) << f;
  }
}

// Found by tests/fuzz/fuzz_segmentation (known/segmentation/graphcut-no-interior-edges): with no
// two faces sharing an edge CGAL's graph cut bound a reference to edge_weights[0] of an empty
// vector (UBSan stops the sanitized run).  Each face is then its own part.
TEST(SdfSegmentation, ValuesTheLogNormalisationJoinsDoNotHang) {
  // tests/fuzz/corpus/segmentation/crash-log-joins-distinct-values (found by the fuzzer, over
  // 10 s, in fact for ever): two SDF values one ulp apart are distinct, but after CGAL's
  // normalisation and its log(5 v + 1) they are one double, so four distinct values gave four
  // clusters for three points and CGAL's k-means++ never returned.
  const lt::TriangleMesh cube = lt::test::box({0, 0, 0}, {1, 1, 1});
  const double a = 1.1667602128659294e-17;
  const double b = std::nextafter(a, 1.0);
  lt::VectorXd sdf(12);
  sdf << a, 0.0073492475451599013, b, a, 0.00063772602786919623, a, a, b, a, a, b, a;
  lt::SegmentationParameters params;
  params.clusters = 5;
  params.smoothing = 0.0;  // the clusters as they are
  params.min_part_area = 0.0;
  params.merge_contrast = 0.0;  // CGAL's segments as they are
  const lt::Segmentation s = lt::segment_from_sdf(cube, sdf, params);
  expect_labels_well_formed(s, 12);
  // Three separable values: a and b together, the two thick faces apart from them.
  EXPECT_EQ(s.labels(0), s.labels(2));
  EXPECT_NE(s.labels(0), s.labels(1));
}

TEST(SdfSegmentation, FacesSharingNoEdgeAreEachAPart) {
  lt::TriangleMesh soup;
  soup.V.resize(6, 3);
  soup.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 3, 0, 0, 4, 0, 0, 3, 2, 0;
  soup.F.resize(2, 3);
  soup.F << 0, 1, 2, 3, 4, 5;
  lt::VectorXd sdf(2);
  sdf << 1.0, 2.0;
  lt::SegmentationParameters params;
  params.min_part_area = 0.0;
  params.merge_contrast = 0.0;  // CGAL's segments as they are
  const lt::Segmentation s = lt::segment_from_sdf(soup, sdf, params);
  expect_labels_well_formed(s, 2);
  EXPECT_EQ(s.part_count, 2);
  EXPECT_NE(s.labels(0), s.labels(1));
}

TEST(SdfSegmentation, OpenMeshesAndDeterminism) {
  const lt::TriangleMesh mesh = load("kenney_graveyard_kit/obj/lanternSingle.obj");
  const lt::Segmentation a = lt::segment_sdf(mesh);
  const lt::Segmentation b = lt::segment_sdf(mesh);
  expect_labels_well_formed(a, mesh.F.rows());
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.sdf, b.sdf);
  // A lone triangle: no ray hits anything, one part, SDF 0.
  lt::TriangleMesh triangle;
  triangle.V.resize(3, 3);
  triangle.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  triangle.F.resize(1, 3);
  triangle.F << 0, 1, 2;
  const lt::Segmentation one = lt::segment_sdf(triangle);
  EXPECT_EQ(one.part_count, 1);
  EXPECT_EQ(one.sdf(0), 0.0);
}

TEST(SdfSegmentation, RejectsBadParametersAndCancels) {
  const lt::TriangleMesh mesh = load("cgal/cactus.off");
  lt::SegmentationParameters p;
  p.clusters = 0;
  EXPECT_THROW(lt::segment_sdf(mesh, p), std::invalid_argument);
  p = {};
  p.smoothing = -1;
  EXPECT_THROW(lt::segment_sdf(mesh, p), std::invalid_argument);
  p = {};
  p.cone_angle = 4.0;
  EXPECT_THROW(lt::segment_sdf(mesh, p), std::invalid_argument);
  p = {};
  p.rays = 0;
  EXPECT_THROW(lt::segment_sdf(mesh, p), std::invalid_argument);
  p = {};
  p.min_part_area = 0.7;
  EXPECT_THROW(lt::segment_sdf(mesh, p), std::invalid_argument);
  EXPECT_THROW(lt::segment_from_sdf(mesh, lt::VectorXd::Ones(3)), std::invalid_argument);
  EXPECT_THROW(lt::cgal_sdf_values(lt::MatrixX3d(0, 3), lt::MatrixX3i(0, 3)),
               std::invalid_argument);
  int calls = 0;
  const lt::ProgressCallback stop = [&calls](double, const std::string&) { return ++calls < 2; };
  EXPECT_THROW(lt::segment_sdf(mesh, {}, stop), lt::Cancelled);
  EXPECT_EQ(calls, 2);
}

TEST(SdfSegmentation, PlainCgalSdfMatchesOurRawStage) {
  const lt::TriangleMesh mesh = load("cgal/cactus.off");
  const lt::VectorXd raw = lt::cgal_sdf_values(mesh.V, mesh.F);
  ASSERT_EQ(raw.size(), mesh.F.rows());
  const lt::VectorXd smoothed = lt::shape_diameter(mesh);
  // Post-processing smooths but keeps the scale: medians within 20 %.
  std::vector<double> r(raw.data(), raw.data() + raw.size());
  std::vector<double> s(smoothed.data(), smoothed.data() + smoothed.size());
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
  EXPECT_NEAR(s[s.size() / 2], r[r.size() / 2], 0.2 * r[r.size() / 2]);
}

TEST(SdfSegmentation, CancellablePiecesEqualCgalsPostprocessingAndGraphCut) {
  // detail::postprocess_sdf and detail::sdf_cluster_ids run CGAL's sdf_values_postprocessing
  // and segmentation_from_sdf_values in cancellable pieces: the same values and cluster ids,
  // to the last bit, from the same raw values.
  for (const char* name : {"cgal/man.off", "cgal/hand.off"}) {
    const lt::TriangleMesh m = load(name);
    const lt::VectorXd raw = lt::sdf_ray_values(m.V, m.F);
    auto mesh = lt::detail::to_surface_mesh(m.V, m.F, "test");
    using F = lt::detail::CgalSurfaceMesh::Face_index;
    auto sdf = mesh.add_property_map<F, double>("f:sdf", 0.0).first;
    for (F f : mesh.faces()) sdf[f] = raw(static_cast<Eigen::Index>(f.idx()));
    const auto cgal_range = CGAL::sdf_values_postprocessing(mesh, sdf);
    std::vector<double> ours(raw.data(), raw.data() + raw.size());
    const lt::ProgressCallback go_on = [](double, const std::string&) { return true; };
    lt::detail::CancelFlag cancel(go_on, "test");
    const auto our_range = lt::detail::postprocess_sdf(mesh, ours, cancel);
    EXPECT_EQ(our_range, cgal_range) << name;
    int differ = 0;
    for (F f : mesh.faces()) differ += ours[f.idx()] != sdf[f];
    EXPECT_EQ(differ, 0) << name;
    for (const auto& [k, lambda] : std::vector<std::pair<int, double>>{{5, 0.08}, {3, 0.26}}) {
      auto ids = mesh.add_property_map<F, std::size_t>("f:ids", 0).first;
      CGAL::segmentation_from_sdf_values(mesh, sdf, ids, static_cast<std::size_t>(k), lambda, true);
      const std::vector<std::size_t> our_ids =
          lt::detail::sdf_cluster_ids(mesh, ours, static_cast<std::size_t>(k), lambda, cancel);
      differ = 0;
      std::set<std::size_t> used;
      for (F f : mesh.faces()) {
        differ += our_ids[f.idx()] != ids[f];
        used.insert(ids[f]);
      }
      EXPECT_EQ(differ, 0) << name << " k " << k;
      if (lambda < 0.1) EXPECT_GE(used.size(), 2u) << name;  // a real cut, not one cluster
      mesh.remove_property_map(ids);
    }
  }
  // A stop during the graph cut is obeyed there: Cancelled before the function returns.
  const lt::TriangleMesh m = load("cgal/hand.off");
  auto mesh = lt::detail::to_surface_mesh(m.V, m.F, "test");
  const lt::VectorXd world = lt::shape_diameter(m);
  std::vector<double> normalized(static_cast<std::size_t>(world.size()));
  for (Eigen::Index f = 0; f < world.size(); ++f)
    normalized[f] = (world(f) - world.minCoeff()) / (world.maxCoeff() - world.minCoeff());
  double last = 0.0;
  const lt::ProgressCallback stop_in_cut = [&last](double f, const std::string&) {
    last = f;
    return f < 0.5;  // sdf_cluster_ids reports 0.3 once the edge costs are done
  };
  lt::detail::CancelFlag cut_cancel(stop_in_cut, "test");
  EXPECT_THROW(lt::detail::sdf_cluster_ids(mesh, normalized, 5, 0.08, cut_cancel), lt::Cancelled);
  EXPECT_GE(last, 0.5);
  EXPECT_LT(last, 1.0);
}

TEST(SdfSegmentation, RaysAgreeWithCgalOnRealMeshes) {
  // Our Embree rays against CGAL's own pipeline on the same intake mesh: raw values, then the
  // segments (before connected parts and merging) at the stage's default parameters.
  const std::string research = lt::test::research_data_dir();
  std::vector<std::string> names = {kData + "/cgal/man.off", kData + "/cgal/hand.off"};
  if (research.empty())
    std::cout << "LEFT OUT: Princeton meshes 1, 101, 200 (set LIGHT_TRANSFER_DATA to the data "
                 "folder that holds princeton_segbench)\n";
  else
    for (const char* id : {"1", "101", "200"})
      names.push_back(research + "/princeton_segbench/off/" + id + ".off");
  for (const std::string& name : names) {
    const lt::TriangleMesh mesh = load_path(name);
    const lt::VectorXd ours = lt::sdf_ray_values(mesh.V, mesh.F);
    const lt::VectorXd cgal = lt::cgal_sdf_values(mesh.V, mesh.F);
    ASSERT_EQ(ours.size(), cgal.size());
    int none_differs = 0;
    for (Eigen::Index f = 0; f < ours.size(); ++f) none_differs += (ours(f) < 0) != (cgal(f) < 0);
    EXPECT_LE(none_differs, ours.size() / 1000) << name;
    EXPECT_GT(correlation(ours, cgal), 0.999) << name;

    lt::SegmentationParameters params;
    params.min_part_area = 0.0;
    params.merge_contrast = 0.0;  // CGAL's segments as they are
    const lt::Segmentation segmentation = lt::segment_sdf(mesh, params);
    // Parts are connected components of CGAL's segments: compare with CGAL's components too.
    const std::vector<int> cgal_ids = cgal_segments(mesh, cgal, params);
    int parts = 0;
    const lt::VectorXi cgal_parts = lt::detail::connected_parts(mesh.F, cgal_ids, parts);
    const std::vector<int> a(segmentation.labels.data(),
                             segmentation.labels.data() + segmentation.labels.size());
    const std::vector<int> b(cgal_parts.data(), cgal_parts.data() + cgal_parts.size());
    EXPECT_GE(rand_index(a, b), 0.95) << name;
    EXPECT_GT(correlation(segmentation.sdf, lt::shape_diameter(mesh)), 0.9999) << name;
  }
}

TEST(SdfSegmentation, RaysDoNotDependOnTheThreadCount) {
  const lt::TriangleMesh mesh = load("cgal/hand.off");
  const lt::VectorXd many = lt::sdf_ray_values(mesh.V, mesh.F);
  lt::VectorXd one;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = lt::sdf_ray_values(mesh.V, mesh.F);
  }
  EXPECT_EQ(one, many);
}

TEST(SdfSegmentation, RaysReportProgressBetweenChunks) {
  const lt::TriangleMesh mesh = load("cgal/man.off");  // 35k faces: five chunks of 8k
  std::vector<double> fractions;
  const lt::ProgressCallback record = [&fractions](double f, const std::string& stage) {
    EXPECT_EQ(stage, "segmentation");
    fractions.push_back(f);
    return true;
  };
  lt::sdf_ray_values(mesh.V, mesh.F, lt::SegmentationParameters{}.cone_angle,
                     lt::SegmentationParameters{}.rays, record);
  ASSERT_GE(fractions.size(), 5u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_EQ(fractions.back(), 1.0);
  // Cancelling in the middle stops the cast.
  int calls = 0;
  const lt::ProgressCallback stop = [&calls](double, const std::string&) { return ++calls < 3; };
  EXPECT_THROW(lt::sdf_ray_values(mesh.V, mesh.F, lt::SegmentationParameters{}.cone_angle,
                                  lt::SegmentationParameters{}.rays, stop),
               lt::Cancelled);
  EXPECT_EQ(calls, 3);
}

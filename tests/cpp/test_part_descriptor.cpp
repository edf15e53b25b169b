#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "mesh_intake.h"
#include "mesh_io.h"
#include "part_descriptor.h"

using namespace light_transfer;

namespace {

TriangleMesh load(const std::string& rel) {
  const MeshFile f = read_mesh_file(std::string(LIGHT_TRANSFER_SHARED_DATA) + "/" + rel);
  return intake_mesh(f.mesh.V, f.mesh.F).mesh;
}

TriangleMesh box(double x, double y, double z) {
  TriangleMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << (i & 1 ? x : 0), (i & 2 ? y : 0), (i & 4 ? z : 0);
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
      1, 3, 5, 3, 7, 5;
  return m;
}

/// A closed cylinder of radius r and height h around z, n segments.
TriangleMesh cylinder(double r, double h, int n) {
  TriangleMesh m;
  m.V.resize(2 * n + 2, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    m.V.row(i) << r * std::cos(a), r * std::sin(a), 0.0;
    m.V.row(n + i) << r * std::cos(a), r * std::sin(a), h;
  }
  m.V.row(2 * n) << 0, 0, 0;
  m.V.row(2 * n + 1) << 0, 0, h;
  m.F.resize(4 * n, 3);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.F.row(4 * i) << i, j, n + i;
    m.F.row(4 * i + 1) << j, n + j, n + i;
    m.F.row(4 * i + 2) << 2 * n, j, i;
    m.F.row(4 * i + 3) << 2 * n + 1, n + i, n + j;
  }
  return m;
}

/// Each triangle split into four by its edge midpoints (same surface, other triangulation).
TriangleMesh subdivide(const TriangleMesh& m) {
  TriangleMesh out;
  out.V.resize(m.V.rows() + 3 * m.F.rows(), 3);
  out.V.topRows(m.V.rows()) = m.V;
  out.F.resize(4 * m.F.rows(), 3);
  int nv = static_cast<int>(m.V.rows());
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2);
    const int ab = nv++, bc = nv++, ca = nv++;
    out.V.row(ab) = 0.5 * (m.V.row(a) + m.V.row(b));
    out.V.row(bc) = 0.5 * (m.V.row(b) + m.V.row(c));
    out.V.row(ca) = 0.5 * (m.V.row(c) + m.V.row(a));
    out.F.row(4 * f) << a, ab, ca;
    out.F.row(4 * f + 1) << ab, b, bc;
    out.F.row(4 * f + 2) << ca, bc, c;
    out.F.row(4 * f + 3) << ab, bc, ca;
  }
  return out;
}

TriangleMesh moved(const TriangleMesh& m, double angle, const Vector3d& axis, double scale,
                   const Vector3d& shift) {
  const Matrix3d R = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  TriangleMesh out = m;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    out.V.row(i) = (scale * (R * m.V.row(i).transpose()) + shift).transpose();
  return out;
}

const std::vector<std::string> kShapes = {"cgal/elephant.off",
                                          "cgal/cow.off",
                                          "cgal/cactus.off",
                                          "cgal/hand.off",
                                          "cgal/camel.off",
                                          "cgal/u_arch.off",
                                          "cgal/building.off",
                                          "cgal/homer.off",
                                          "kenney_graveyard_kit/obj/lanternSingle.obj",
                                          "kenney_graveyard_kit/obj/cross.obj",
                                          "kenney_graveyard_kit/obj/fence.obj",
                                          "kenney_graveyard_kit/obj/pillarObelisk.obj",
                                          "kenney_castle_kit/obj/towerSquare.obj",
                                          "kenney_castle_kit/obj/wall.obj",
                                          "kenney_castle_kit/obj/bridge.obj",
                                          "kenney_city_builder/obj/building-small-a.obj"};

}  // namespace

TEST(PartDescriptor, DeterministicForASeedAndNormalised) {
  const TriangleMesh m = box(1, 2, 3);
  const PartDescriptor a = describe_part(m, {}), b = describe_part(m, {});
  EXPECT_EQ(a.d2, b.d2);
  EXPECT_NEAR(a.d2.sum(), 1.0, 1e-12);
  EXPECT_NEAR(a.area, 2 * (2 + 3 + 6), 1e-12);
  EXPECT_EQ(descriptor_distance(a, b), 0.0);
  DescriptorParameters other;
  other.seed = 7;
  EXPECT_NE(describe_part(m, {}, other).d2, a.d2);
  // Surface variance of an x*y*z box along x: the two x faces at +-x/2, the other four uniform.
  auto var = [](double x, double y, double z) {
    return (2 * y * z * x * x / 4 + 2 * (x * y + x * z) * x * x / 12) /
           (2 * (x * y + y * z + x * z));
  };
  EXPECT_NEAR(a.pca[0], std::sqrt(var(2, 1, 3) / var(3, 1, 2)), 1e-9);
  EXPECT_NEAR(a.pca[1], std::sqrt(var(1, 2, 3) / var(3, 1, 2)), 1e-9);
}

TEST(PartDescriptor, SdfHistogramIsAreaWeighted) {
  const TriangleMesh m = box(1, 1, 1);
  VectorXd sdf = VectorXd::Constant(12, 0.0);
  sdf.head(6).setConstant(100.0);  // half of the area in the last bin, half in the first
  const PartDescriptor d = describe_part(m, sdf);
  ASSERT_EQ(d.sdf.size(), 16);
  EXPECT_NEAR(d.sdf[0], 0.5, 1e-12);
  EXPECT_NEAR(d.sdf[15], 0.5, 1e-12);
}

TEST(PartDescriptor, RejectsBadInput) {
  EXPECT_THROW(describe_part(TriangleMesh{}, {}), std::invalid_argument);
  TriangleMesh flat = box(1, 1, 1);
  flat.V.setZero();
  EXPECT_THROW(describe_part(flat, {}), std::invalid_argument);
  TriangleMesh nan = box(1, 1, 1);
  nan.V(0, 0) = std::nan("");
  EXPECT_THROW(describe_part(nan, {}), std::invalid_argument);
  EXPECT_THROW(describe_part(box(1, 1, 1), VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(match_parts({}, {}, 1.0), std::invalid_argument);
  EXPECT_THROW(match_parts({describe_part(box(1, 1, 1), {})}, {}, -1.0), std::invalid_argument);
}

TEST(PartDescriptor, PrimitivesAreFarApartAndMatchThemselves) {
  // A cube, a pole and a plate: each at least ten times farther from the others than from its
  // own moved, re-triangulated copy.
  const std::vector<TriangleMesh> shapes = {box(1, 1, 1), cylinder(0.1, 3, 24), box(4, 4, 0.1)};
  std::vector<PartDescriptor> ex, tg;
  for (const auto& s : shapes) ex.push_back(describe_part(s, {}));
  DescriptorParameters p;
  p.seed = 3;
  for (std::size_t i = 0; i < shapes.size(); ++i)
    tg.push_back(describe_part(
        subdivide(moved(shapes[i], 0.3 + i, Vector3d(1, 2, 3), 2.5, Vector3d(4, -1, 9))), {}, p));
  VectorXd dist;
  const VectorXi match = match_parts(ex, tg, kDefaultMaxMatchDistance, &dist);
  for (int i = 0; i < static_cast<int>(shapes.size()); ++i) {
    EXPECT_EQ(match[i], i);
    EXPECT_LT(dist[i], 0.08);
  }
  for (std::size_t i = 0; i < ex.size(); ++i)
    for (std::size_t j = i + 1; j < ex.size(); ++j)
      EXPECT_GT(descriptor_distance(ex[i], ex[j]), 10 * 0.08) << i << " " << j;
}

// The measurement behind kDefaultMaxMatchDistance: copies of real parts (rotated, scaled,
// translated, re-triangulated, sampled with another seed) against the other real parts.
TEST(PartDescriptor, RealPartsMatchTheirMovedCopiesOverOtherParts) {
  std::vector<PartDescriptor> originals, copies;
  DescriptorParameters p;
  p.seed = 11;
  for (std::size_t i = 0; i < kShapes.size(); ++i) {
    const TriangleMesh m = load(kShapes[i]);
    originals.push_back(describe_part(m, {}));
    copies.push_back(describe_part(
        subdivide(moved(m, 1.0 + 0.7 * i, Vector3d(0.3, -1, 0.5), 0.37 + i, Vector3d(i, 5, -2))),
        {}, p));
  }
  VectorXd dist;
  const VectorXi match = match_parts(originals, copies, kDefaultMaxMatchDistance, &dist);
  double worst_copy = 0.0, nearest_other = 1e9;
  std::vector<double> others;
  for (std::size_t i = 0; i < kShapes.size(); ++i) {
    EXPECT_EQ(match[static_cast<int>(i)], static_cast<int>(i)) << kShapes[i];
    worst_copy = std::max(worst_copy, dist[static_cast<int>(i)]);
    for (std::size_t j = 0; j < kShapes.size(); ++j) {
      if (i == j) continue;
      const double d = descriptor_distance(originals[j], copies[i]);
      others.push_back(d);
      if (d < nearest_other) nearest_other = d;
      if (d < 0.2)
        std::printf("close pair: %s %s %.3f\n", kShapes[i].c_str(), kShapes[j].c_str(), d);
    }
  }
  std::sort(others.begin(), others.end());
  const auto beyond = std::count_if(others.begin(), others.end(),
                                    [](double d) { return d > kDefaultMaxMatchDistance; });
  std::printf(
      "copies: worst %.3f; others: min %.3f, 10%% %.3f, median %.3f, 90%% %.3f, "
      "share beyond the default %.2f\n",
      worst_copy, nearest_other, others[others.size() / 10], others[others.size() / 2],
      others[others.size() * 9 / 10], double(beyond) / others.size());
  EXPECT_GT(beyond, 0);
  EXPECT_LT(worst_copy, 0.08);
}

// How far a part moves when stretched along one axis (the targets of other spans and heights
// that must still match): printed beside the distances between different parts.
TEST(PartDescriptor, StretchedCopiesStayWithinTheDefaultDistance) {
  double worst = 0.0;
  for (const auto& name : kShapes) {
    const TriangleMesh m = load(name);
    const PartDescriptor d = describe_part(m, {});
    for (int axis = 0; axis < 3; ++axis) {
      TriangleMesh s = m;
      s.V.col(axis) *= 2.0;
      const double dist = descriptor_distance(d, describe_part(s, {}));
      worst = std::max(worst, dist);
      std::printf("stretch 2x %s axis %d: %.3f\n", name.c_str(), axis, dist);
    }
  }
  std::printf("stretch 2x: worst %.3f\n", worst);
  EXPECT_LT(worst, kDefaultMaxMatchDistance);
}

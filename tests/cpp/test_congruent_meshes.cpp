#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "congruent_meshes.h"
#include "mesh_intake.h"
#include "mesh_io.h"
#include "test_meshes.h"

namespace lt = light_transfer;

namespace {

const std::string kData = LIGHT_TRANSFER_SHARED_DATA;

lt::TriangleMesh load(const std::string& relative) {
  const lt::MeshFile file = lt::read_mesh_file(kData + "/" + relative);
  return lt::intake_mesh(file.mesh.V, file.mesh.F).mesh;
}

/// x -> s R x + t applied to every vertex, faces kept.
lt::TriangleMesh moved(const lt::TriangleMesh& m, const Eigen::Matrix3d& R, double s,
                       const Eigen::Vector3d& t) {
  lt::TriangleMesh out = m;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    out.V.row(v) = (s * (R * m.V.row(v).transpose()) + t).transpose();
  }
  return out;
}

Eigen::Matrix3d rotation(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

/// Largest |transform(rep_i) - mesh_i|.
double deviation(const lt::TriangleMesh& rep, const lt::TriangleMesh& mesh,
                 const lt::SimilarityTransform& t) {
  double worst = 0.0;
  for (Eigen::Index v = 0; v < rep.V.rows(); ++v) {
    worst = std::max(worst, (t.apply(rep.V.row(v).transpose()) - mesh.V.row(v).transpose()).norm());
  }
  return worst;
}

}  // namespace

TEST(CongruentMeshes, FindsMovedRotatedAndScaledCopies) {
  const lt::TriangleMesh a = load("cgal/cactus.off");
  const lt::TriangleMesh b = load("kenney_graveyard_kit/obj/lanternSingle.obj");
  const std::vector<lt::TriangleMesh> meshes = {
      a,
      b,
      moved(a, rotation(0.7, {1, 2, 3}), 2.5, {100, -40, 7}),
      moved(b, rotation(2.0, {0, 0, 1}), 1.0, {3, 0, 0}),
      moved(a, Eigen::Matrix3d::Identity(), 0.01, {0, 0, 0}),
  };
  const std::vector<lt::Congruence> found = lt::find_congruent_meshes(meshes);
  ASSERT_EQ(found.size(), meshes.size());
  EXPECT_EQ(lt::count_representatives(found), 2);
  const std::vector<int> expected = {0, 1, 0, 1, 0};
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    EXPECT_EQ(found[i].representative, expected[i]) << i;
    EXPECT_FALSE(found[i].mirrored);
    const lt::TriangleMesh& rep = meshes[static_cast<std::size_t>(found[i].representative)];
    const double size =
        (meshes[i].V.colwise().maxCoeff() - meshes[i].V.colwise().minCoeff()).norm();
    EXPECT_LE(deviation(rep, meshes[i], found[i].transform), 1e-9 * size) << i;
    EXPECT_LE(found[i].error, 1e-9 * size);
    EXPECT_NEAR(found[i].transform.rotation.determinant(), 1.0, 1e-12);
  }
  EXPECT_NEAR(found[2].transform.scale, 2.5, 1e-9);
  EXPECT_NEAR(found[4].transform.scale, 0.01, 1e-12);
  EXPECT_TRUE(found[2].transform.rotation.isApprox(rotation(0.7, {1, 2, 3}), 1e-9));
  EXPECT_TRUE(found[2].transform.translation.isApprox(Eigen::Vector3d(100, -40, 7), 1e-9));
  // The pointer overload gives the same.
  std::vector<const lt::TriangleMesh*> pointers;
  for (const auto& m : meshes) pointers.push_back(&m);
  EXPECT_EQ(lt::find_congruent_meshes(pointers)[3].representative, 1);
}

TEST(CongruentMeshes, IntakeOfAMovedSoupFindsTheCopy) {
  // The common case: the same polygon soup placed twice (a linked duplicate), each through intake.
  const lt::MeshFile file = lt::read_mesh_file(kData + "/cgal/hand.off");
  const lt::TriangleMesh soup = file.mesh;
  const lt::TriangleMesh copy = moved(soup, rotation(-1.2, {0.3, 1, 0}), 3.0, {5, 5, 5});
  const std::vector<lt::TriangleMesh> meshes = {lt::intake_mesh(soup.V, soup.F).mesh,
                                                lt::intake_mesh(copy.V, copy.F).mesh};
  const auto found = lt::find_congruent_meshes(meshes);
  EXPECT_EQ(found[1].representative, 0);
  EXPECT_NEAR(found[1].transform.scale, 3.0, 1e-9);
}

TEST(CongruentMeshes, NonUniformScaleAndEditsAreNotMerged) {
  const lt::TriangleMesh a = load("cgal/cactus.off");
  lt::TriangleMesh stretched = a;
  stretched.V.col(2) *= 1.05;  // 5 % taller: not a similarity
  lt::TriangleMesh edited = moved(a, rotation(0.3, {0, 1, 0}), 1.0, {1, 2, 3});
  const double size = (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).norm();
  edited.V.row(17) += Eigen::RowVector3d(0.01 * size, 0, 0);  // one vertex moved by 1 %
  lt::TriangleMesh refaced = a;  // same positions, one face's vertices changed
  refaced.F.row(0) = a.F.row(1);
  lt::TriangleMesh tiny_noise = moved(a, rotation(0.3, {0, 1, 0}), 1.0, {1, 2, 3});
  tiny_noise.V.row(17) += Eigen::RowVector3d(1e-6 * size, 0, 0);  // float-level noise: merged
  const auto found = lt::find_congruent_meshes({a, stretched, edited, refaced, tiny_noise});
  EXPECT_EQ(found[1].representative, 1);
  EXPECT_EQ(found[2].representative, 2);
  EXPECT_EQ(found[3].representative, 3);
  EXPECT_EQ(found[4].representative, 0);
  EXPECT_GT(found[4].error, 0.0);
  // A tighter tolerance separates the noisy copy too.
  lt::CongruenceParameters strict;
  strict.tolerance = 1e-8;
  EXPECT_EQ(lt::find_congruent_meshes({a, tiny_noise}, strict)[1].representative, 1);
}

TEST(CongruentMeshes, MirroredCopiesAreFoundAsReflections) {
  const lt::TriangleMesh a = load("cgal/cactus.off");
  Eigen::Matrix3d mirror = rotation(0.4, {1, 1, 0});
  mirror.col(0) *= -1.0;  // det -1
  lt::TriangleMesh flipped = moved(a, mirror, 1.5, {0, 10, 0});
  // Intake of a mirrored closed mesh reverses every face (outward normals): winding differs.
  const lt::TriangleMesh mirrored = lt::intake_mesh(flipped.V, flipped.F).mesh;
  ASSERT_EQ(mirrored.V.rows(), a.V.rows());
  ASSERT_NE(mirrored.F, a.F);
  const auto found = lt::find_congruent_meshes({a, mirrored});
  EXPECT_EQ(found[1].representative, 0);
  EXPECT_TRUE(found[1].mirrored);
  EXPECT_NEAR(found[1].transform.rotation.determinant(), -1.0, 1e-12);
  EXPECT_TRUE(found[1].transform.rotation.isApprox(mirror, 1e-9));
  EXPECT_NEAR(found[1].transform.scale, 1.5, 1e-9);
  EXPECT_LE(deviation(a, mirrored, found[1].transform), 1e-9);
  // Without reflections the mirrored copy is its own representative.
  lt::CongruenceParameters proper;
  proper.allow_reflection = false;
  EXPECT_EQ(lt::find_congruent_meshes({a, mirrored}, proper)[1].representative, 1);
}

TEST(CongruentMeshes, RejectsBadInputAndCancels) {
  const lt::TriangleMesh a = load("cgal/cactus.off");
  lt::CongruenceParameters bad;
  bad.tolerance = -1;
  EXPECT_THROW(lt::find_congruent_meshes({a}, bad), std::invalid_argument);
  lt::TriangleMesh broken = a;
  broken.F(0, 0) = static_cast<int>(a.V.rows());
  EXPECT_THROW(lt::find_congruent_meshes({a, broken}), std::invalid_argument);
  broken = a;
  broken.V(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(lt::find_congruent_meshes({broken}), std::invalid_argument);
  EXPECT_THROW(lt::find_congruent_meshes({lt::TriangleMesh{}}), std::invalid_argument);
  EXPECT_TRUE(lt::find_congruent_meshes(std::vector<lt::TriangleMesh>{}).empty());
  const lt::ProgressCallback stop = [](double, const std::string&) { return false; };
  EXPECT_THROW(lt::find_congruent_meshes({a}, {}, stop), lt::Cancelled);
}

namespace {

/// Every triangle split into three at its centroid, and the vertex order reversed.
lt::TriangleMesh retriangulated(const lt::TriangleMesh& m) {
  lt::TriangleMesh out;
  const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
  out.V.resize(nv + nf, 3);
  for (Eigen::Index v = 0; v < nv; ++v) out.V.row(nv - 1 - v) = m.V.row(v);
  out.F.resize(3 * nf, 3);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int a = static_cast<int>(nv - 1 - m.F(f, 0)), b = static_cast<int>(nv - 1 - m.F(f, 1)),
              c = static_cast<int>(nv - 1 - m.F(f, 2)), k = static_cast<int>(nv + f);
    out.V.row(k) = (out.V.row(a) + out.V.row(b) + out.V.row(c)) / 3.0;
    out.F.row(3 * f) << a, b, k;
    out.F.row(3 * f + 1) << b, c, k;
    out.F.row(3 * f + 2) << c, a, k;
  }
  return out;
}

/// Every triangle split into three at its centroid, the centroids appended after the vertices.
lt::TriangleMesh split_at_centroids(const lt::TriangleMesh& m) {
  lt::TriangleMesh out;
  const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
  out.V.resize(nv + nf, 3);
  out.V.topRows(nv) = m.V;
  out.F.resize(3 * nf, 3);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int a = m.F(f, 0), b = m.F(f, 1), c = m.F(f, 2), k = static_cast<int>(nv + f);
    out.V.row(k) = (m.V.row(a) + m.V.row(b) + m.V.row(c)) / 3.0;
    out.F.row(3 * f) << a, b, k;
    out.F.row(3 * f + 1) << b, c, k;
    out.F.row(3 * f + 2) << c, a, k;
  }
  return out;
}

/// Largest |t(p) - want(p)| over the vertices of m.
double map_error(const lt::TriangleMesh& m, const lt::SimilarityTransform& t,
                 const Eigen::Matrix3d& R, double s, const Eigen::Vector3d& shift) {
  double worst = 0.0;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    const Eigen::Vector3d p = m.V.row(v).transpose();
    worst = std::max(worst, (t.apply(p) - (s * (R * p) + shift)).norm());
  }
  return worst;
}

}  // namespace

TEST(SurfaceCongruence, FindsRetriangulatedScaledAndMirroredCopiesOfRealMeshes) {
  for (const char* name : {"cgal/cactus.off", "kenney_graveyard_kit/obj/fenceIron.obj",
                           "kenney_city_builder/obj/building-small-a.obj"}) {
    const lt::TriangleMesh a = load(name);
    const double size = (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).norm();
    const Eigen::Matrix3d mirror = Eigen::Vector3d(1, -1, 1).asDiagonal();
    const Eigen::Vector3d shift(30, -4, 2);
    struct Case {
      Eigen::Matrix3d R;
      double s;
    };
    for (const Case& c :
         {Case{rotation(0.7, {0.2, 1, 0.4}), 1.0}, Case{rotation(2.5, {1, 0, 0}), 2.5},
          Case{rotation(0.3, {0, 0, 1}) * mirror, 0.4}}) {
      const lt::TriangleMesh b = moved(retriangulated(a), c.R, c.s, shift);
      const auto found = lt::surface_congruence(a, b);
      ASSERT_TRUE(found) << name << " scale " << c.s;
      EXPECT_NEAR(found->transform.scale, c.s, 1e-9 * c.s) << name;
      EXPECT_LT(found->error, 1e-6 * size * c.s) << name;
      // The fence is symmetric (a mirror image of it is a turned copy): any similarity that
      // brings it onto its copy is right.  The cactus and the house have only the one.
      if (std::string(name).find("fence") != std::string::npos) continue;
      EXPECT_EQ(found->mirrored, c.R.determinant() < 0) << name;
      EXPECT_LT(map_error(a, found->transform, c.R, c.s, shift), 1e-6 * size * c.s) << name;
    }
  }
}

TEST(SurfaceCongruence, RejectsStretchedAndEditedSurfaces) {
  const lt::TriangleMesh a = load("kenney_graveyard_kit/obj/fenceIron.obj");
  lt::TriangleMesh stretched = a;
  stretched.V.col(0) *= 1.02;
  EXPECT_FALSE(lt::surface_congruence(a, stretched));
  // One vertex pulled 1 % of the diagonal off the surface.
  lt::TriangleMesh edited = a;
  const double size = (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).norm();
  edited.V(0, 2) += 0.01 * size;
  EXPECT_FALSE(lt::surface_congruence(a, edited));
  // A different mesh of about the same proportions.
  EXPECT_FALSE(lt::surface_congruence(a, load("kenney_graveyard_kit/obj/fenceIronGate.obj")));
  lt::SurfaceCongruenceParameters p;
  p.allow_reflection = false;
  const lt::TriangleMesh cactus = load("cgal/cactus.off");
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  EXPECT_FALSE(lt::surface_congruence(cactus, moved(cactus, mirror, 1.0, {0, 0, 0}), p));
  EXPECT_TRUE(lt::surface_congruence(cactus, moved(cactus, mirror, 1.0, {0, 0, 0})));
  p.tolerance = 0.0;
  EXPECT_THROW(lt::surface_congruence(a, a, p), std::invalid_argument);
}

TEST(SurfaceCongruence, TurnsATiedPlaneToTheRightAngle) {
  // A square tower with a door on one side: two equal principal moments, so the turn about the
  // vertical axis comes from the search, not from the axes.
  lt::TriangleMesh tower = lt::test::box({0, 0, 0}, {4, 4, 12});
  tower = lt::test::join(tower, lt::test::box({1.5, -0.3, 0}, {2.5, 0, 2}));
  for (double angle : {0.4, 1.9, 3.0}) {
    const Eigen::Matrix3d R = rotation(angle, {0, 0, 1}) * rotation(0.3, {1, 0, 0});
    const auto found = lt::surface_congruence(tower, moved(tower, R, 1.3, {5, 6, 7}));
    ASSERT_TRUE(found) << angle;
    EXPECT_LT(map_error(tower, found->transform, R, 1.3, {5, 6, 7}), 1e-6) << angle;
  }
}

TEST(SurfaceCongruence, FourFoldSymmetricCastleTowerCopiesMapTheRightFace) {
  // The Kenney square castle tower is a symmetric square but for small details: a turned,
  // mirrored or re-triangulated copy must be mapped by its own similarity (vertex order kept),
  // not by one of the turns that fit its square as well (before: only the best 4 candidate
  // turns were refined, and a copy turned 90 degrees and moved got the lights of another face).
  // (Measured on towerSquare, -Mid, -Base and -Top: all right; two kept here for time.)
  for (const char* name :
       {"kenney_castle_kit/obj/towerSquare.obj", "kenney_castle_kit/obj/towerSquareMid.obj"}) {
    const lt::TriangleMesh a = load(name);
    const double size = (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).norm();
    const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
    const Eigen::Vector3d shift(5, 0, 2);
    for (const Eigen::Matrix3d& R : {rotation(0.5 * M_PI, {0, 1, 0}), rotation(M_PI, {0, 1, 0}),
                                     Eigen::Matrix3d(rotation(0.5 * M_PI, {0, 1, 0}) * mirror)}) {
      for (int remesh : {0, 1, 2}) {
        // 1: every face split at its centroid, the centroids appended (the vertex order kept, as
        // a subdivision keeps it); 2: the same with the vertex order reversed, where nothing
        // tells the tower's symmetric turns apart: any of them that fits is right.
        const lt::TriangleMesh b =
            moved(remesh == 0 ? a : (remesh == 1 ? split_at_centroids(a) : retriangulated(a)), R,
                  1.0, shift);
        const auto found = lt::surface_congruence(a, b);
        ASSERT_TRUE(found) << name;
        // The closest-point polish from a turn 2.5 degrees off stops about 1e-6 of the
        // diagonal short (a light moves by that much: far under a quarter of any spacing).
        EXPECT_LT(found->error, 1e-5 * size) << name;
        if (remesh < 2)
          EXPECT_LT(map_error(a, found->transform, R, 1.0, shift), 1e-5 * size)
              << name << " remesh " << remesh << "\n"
              << R;
      }
    }
  }
}

namespace {

/// Vertices at one position merged (the copies of a joined mesh welded where they touch).
lt::TriangleMesh welded(const lt::TriangleMesh& m) { return lt::intake_mesh(m.V, m.F).mesh; }

}  // namespace

TEST(ContainedCopies, FindsEachCopyOfTheExampleJoinedInOneMesh) {
  // Two and three Kenney lamp posts in one mesh, apart and touching (welded), one 1.5x and
  // turned, and a post with a slab attached under it: every copy is found with its own map.
  const lt::TriangleMesh post = load("kenney_graveyard_kit/obj/lanternSingle.obj");
  const double w = post.V.col(0).maxCoeff() - post.V.col(0).minCoeff();
  const Eigen::Matrix3d turn = rotation(0.9, {0, 1, 0});
  struct Case {
    std::vector<std::pair<double, Eigen::Vector3d>> copies;  // (scale, shift)
    bool weld;
  };
  const std::vector<Case> cases = {
      {{{1.0, {0, 0, 0}}, {1.0, {2 * w, 0, 0}}}, false},
      {{{1.0, {0, 0, 0}}, {1.0, {2 * w, 0, 0}}, {1.0, {4 * w, 0, 0}}}, false},
      {{{1.0, {0, 0, 0}}, {1.0, {w, 0, 0}}}, true},
      {{{1.0, {0, 0, 0}}, {1.5, {3 * w, 0, 0}}}, false},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    lt::TriangleMesh joined;
    std::vector<lt::SimilarityTransform> want;
    for (const auto& [s, shift] : cases[c].copies) {
      const Eigen::Matrix3d r = s == 1.0 ? Eigen::Matrix3d::Identity() : turn;
      const lt::TriangleMesh copy = moved(post, r, s, shift);
      joined = joined.V.rows() == 0 ? copy : lt::test::join(joined, copy);
      lt::SimilarityTransform t;
      t.rotation = r;
      t.scale = s;
      t.translation = shift;
      want.push_back(t);
    }
    if (cases[c].weld) joined = welded(joined);
    const std::vector<lt::ContainedCopy> found = lt::find_contained_copies(post, joined);
    ASSERT_EQ(found.size(), want.size()) << "case " << c;
    std::size_t faces = 0;
    for (std::size_t k = 0; k < found.size(); ++k) {
      faces += found[k].faces.size();
      EXPECT_NEAR(found[k].transform.scale, want[k].scale, 1e-9) << c;
      EXPECT_LT(deviation(post, moved(post, want[k].rotation, want[k].scale, want[k].translation),
                          found[k].transform),
                1e-6)
          << "case " << c << " copy " << k;
    }
    EXPECT_EQ(faces, static_cast<std::size_t>(joined.F.rows())) << c;
  }
  // A slab under the post: the post is found, the slab's faces are on no copy.
  const lt::TriangleMesh slab = lt::test::box({-1, -0.2, -1}, {1, post.V.col(1).minCoeff(), 1});
  const lt::TriangleMesh based = lt::test::join(post, slab);
  const std::vector<lt::ContainedCopy> one = lt::find_contained_copies(post, based);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].faces.size(), static_cast<std::size_t>(post.F.rows()));
  EXPECT_LT(deviation(post, post, one[0].transform), 1e-9);
  // Not a copy: the post stretched by 3 % along x holds none.
  lt::TriangleMesh stretched = post;
  stretched.V.col(0) *= 1.03;
  EXPECT_TRUE(lt::find_contained_copies(post, stretched).empty());
}

namespace {

/// x -> L x + t applied to every vertex (faces turned round where det L < 0).
lt::TriangleMesh mapped(const lt::TriangleMesh& m, const Eigen::Matrix3d& L,
                        const Eigen::Vector3d& t) {
  lt::TriangleMesh out = m;
  for (Eigen::Index v = 0; v < m.V.rows(); ++v)
    out.V.row(v) = (L * m.V.row(v).transpose() + t).transpose();
  if (L.determinant() < 0) out.F.col(1).swap(out.F.col(2));
  return out;
}

}  // namespace

TEST(StretchedCongruence, FindsStretchedTurnedMirroredAndRetriangulatedCopiesOfRealMeshes) {
  const Eigen::Vector3d shift(30, -4, 2);
  // An oblique stretch (not along the part's principal axes) comes from the whitened starts.
  const Eigen::Matrix3d oblique = rotation(0.6, {1, 1, 0});
  struct Case {
    const char* name;
    Eigen::Matrix3d L;
    bool remesh;
  };
  const Eigen::Matrix3d x13 = Eigen::Vector3d(1.3, 1, 1).asDiagonal();
  const Eigen::Matrix3d y16 = Eigen::Vector3d(1, 1.6, 1).asDiagonal();
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  for (const Case& c : {
           Case{"cgal/cactus.off",
                oblique * Eigen::Vector3d(1.5, 1, 0.9).asDiagonal() * oblique.transpose(), false},
           Case{"kenney_graveyard_kit/obj/lanternSingle.obj", rotation(2.0, {0, 1, 0}) * y16, true},
           Case{"kenney_graveyard_kit/obj/fenceIron.obj", mirror * x13, false},
       }) {
    const lt::TriangleMesh a = load(c.name);
    const double size = (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).norm();
    const lt::TriangleMesh b = mapped(c.remesh ? retriangulated(a) : a, c.L, shift);
    ASSERT_FALSE(lt::surface_congruence(a, b)) << c.name;
    const auto found = lt::stretched_congruence(a, b);
    ASSERT_TRUE(found) << c.name;
    const Eigen::Vector3d want = Eigen::JacobiSVD<Eigen::Matrix3d>(c.L).singularValues();
    EXPECT_NEAR(found->stretch[0] / found->stretch[2], want[0] / want[2], 1e-3) << c.name;
    EXPECT_EQ(found->mirrored, c.L.determinant() < 0) << c.name;
    // Every vertex where the map puts it (the fence is mirror-symmetric: any map onto it will
    // do, so its vertices are checked against the surface only, by the fit's own error).
    EXPECT_LT(found->error, 1e-4 * size) << c.name;
    if (std::string(c.name).find("fence") != std::string::npos) continue;
    double worst = 0.0;
    for (Eigen::Index v = 0; v < a.V.rows(); ++v) {
      const Eigen::Vector3d p = a.V.row(v).transpose();
      worst = std::max(worst, (found->transform.apply(p) - (c.L * p + shift)).norm());
    }
    EXPECT_LT(worst, 1e-4 * size) << c.name;
  }
}

TEST(StretchedCongruence, RejectsOtherShapesAndStretchesBeyondTheLimit) {
  const lt::TriangleMesh fence = load("kenney_graveyard_kit/obj/fenceIron.obj");
  EXPECT_FALSE(lt::stretched_congruence(fence, load("kenney_graveyard_kit/obj/fenceIronGate.obj")));
  const lt::TriangleMesh lantern = load("kenney_graveyard_kit/obj/lanternSingle.obj");
  EXPECT_FALSE(
      lt::stretched_congruence(lantern, load("kenney_graveyard_kit/obj/lanternDouble.obj")));
  const Eigen::Matrix3d tall = Eigen::Vector3d(1, 2.6, 1).asDiagonal();
  EXPECT_FALSE(lt::stretched_congruence(lantern, mapped(lantern, tall, {0, 0, 0})));
  lt::StretchedCongruenceParameters p;
  p.max_stretch = 3.0;
  EXPECT_TRUE(lt::stretched_congruence(lantern, mapped(lantern, tall, {0, 0, 0}), p));
  p.max_stretch = 0.5;
  EXPECT_THROW(lt::stretched_congruence(lantern, lantern, p), std::invalid_argument);
  p = {};
  p.tolerance = 0.0;
  EXPECT_THROW(lt::stretched_congruence(lantern, lantern, p), std::invalid_argument);
}

TEST(CongruenceSurface, SharedSurfacesGiveEachTargetTheResultOfItsMeshes) {
  // One example surface for many targets (place_on_target, find_contained_copies): its tree,
  // moments, samples and anchor are computed by the first test that needs them, and every test
  // on every target must still give bit for bit what it gives on the meshes themselves.
  const lt::TriangleMesh a = load("kenney_city_builder/obj/building-small-a.obj");
  const double size = (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).norm();
  lt::TriangleMesh damaged = moved(a, rotation(0.4, {0, 0, 1}), 1.5, {3, 1, 0});
  damaged.F.conservativeResize(damaged.F.rows() - damaged.F.rows() / 40, 3);
  lt::TriangleMesh jittered = moved(a, rotation(-1.1, {0, 0, 1}), 0.8, {-2, 5, 0});
  for (Eigen::Index v = 0; v < jittered.V.rows(); v += 3) jittered.V(v, 2) += 1e-4 * size;
  lt::TriangleMesh joined = moved(a, rotation(0.9, {0, 0, 1}), 1.0, {0, 0, 0});
  {
    const lt::TriangleMesh second = moved(a, Eigen::Matrix3d::Identity(), 2.0, {4 * size, 0, 0});
    const Eigen::Index nv = joined.V.rows(), nf = joined.F.rows();
    joined.V.conservativeResize(nv + second.V.rows(), 3);
    joined.V.bottomRows(second.V.rows()) = second.V;
    joined.F.conservativeResize(nf + second.F.rows(), 3);
    joined.F.bottomRows(second.F.rows()) = second.F.array() + static_cast<int>(nv);
  }
  const std::vector<lt::TriangleMesh> targets = {
      moved(retriangulated(a), rotation(2.0, {0.3, 1, 0.2}), 1.2, {10, 0, 0}),
      damaged,
      jittered,
      mapped(a, Eigen::Vector3d(1.3, 1, 1).asDiagonal(), {0, 7, 0}),
      load("kenney_city_builder/obj/building-small-b.obj"),
      joined};
  const auto same = [](const auto& x, const auto& y) {
    if (x.has_value() != y.has_value()) return false;
    if (!x) return true;
    return x->transform.rotation == y->transform.rotation &&
           x->transform.scale == y->transform.scale &&
           x->transform.translation == y->transform.translation && x->error == y->error &&
           x->mirrored == y->mirrored;
  };
  const lt::CongruenceSurface example(a);
  int exact_found = 0, near_found = 0, stretched_found = 0, copies_found = 0;
  for (int pass = 0; pass < 2; ++pass)  // the second pass with everything of `example` cached
    for (const lt::TriangleMesh& t : targets) {
      const lt::CongruenceSurface target(t);
      const auto exact = lt::surface_congruence(example, target);
      EXPECT_TRUE(same(exact, lt::surface_congruence(a, t)));
      const auto near = lt::near_congruence(example, target);
      EXPECT_TRUE(same(near, lt::near_congruence(a, t)));
      const auto stretched = lt::stretched_by_vertex_order(example, target);
      const auto alone = lt::stretched_by_vertex_order(a, t);
      ASSERT_EQ(stretched.has_value(), alone.has_value());
      if (stretched) {
        EXPECT_EQ(stretched->transform.linear, alone->transform.linear);
        EXPECT_EQ(stretched->transform.translation, alone->transform.translation);
        EXPECT_EQ(stretched->error, alone->error);
      }
      const auto copies = lt::find_contained_copies(example, t);
      const auto copies_alone = lt::find_contained_copies(a, t);
      ASSERT_EQ(copies.size(), copies_alone.size());
      for (std::size_t k = 0; k < copies.size(); ++k) {
        EXPECT_EQ(copies[k].faces, copies_alone[k].faces);
        EXPECT_EQ(copies[k].transform.rotation, copies_alone[k].transform.rotation);
        EXPECT_EQ(copies[k].transform.translation, copies_alone[k].transform.translation);
      }
      exact_found += exact ? 1 : 0;
      near_found += near ? 1 : 0;
      stretched_found += stretched ? 1 : 0;
      copies_found += static_cast<int>(copies.size());
    }
  // Each kind of result is there to compare (counted on both passes): the moved copy, the near
  // copies (faces gone, jittered), the stretch, the copies (one per copy target, two joined).
  EXPECT_GE(exact_found, 2 * 1);
  EXPECT_GE(near_found, 2 * 2);
  EXPECT_GE(stretched_found, 2 * 1);
  EXPECT_GE(copies_found, 2 * 3);
}

namespace {

/// The faces of m whose unit normal has a y component above `min_y` (min_y -0.9: open
/// underneath, the faces looking down removed), or those with every vertex below `below_y`.
lt::TriangleMesh kept_faces(const lt::TriangleMesh& m, double min_y, double below_y) {
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)).transpose(), b = m.V.row(m.F(f, 1)).transpose(),
                          c = m.V.row(m.F(f, 2)).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    if (n.y() > min_y && std::max({a.y(), b.y(), c.y()}) < below_y) keep.push_back(int(f));
  }
  lt::TriangleMesh out;
  out.V = m.V;
  out.F.resize(Eigen::Index(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) out.F.row(Eigen::Index(i)) = m.F.row(keep[i]);
  return out;
}

/// n lights on a cable between the two top ends of the mesh's longest horizontal side (y up),
/// sagging by 8 % of its length (the hidden sweep's `cable`).
lt::MatrixX3d cable(const lt::TriangleMesh& m, int n = 10) {
  const Eigen::Vector3d lo = m.V.colwise().minCoeff().transpose(),
                        hi = m.V.colwise().maxCoeff().transpose();
  const int axis = hi.x() - lo.x() >= hi.z() - lo.z() ? 0 : 2;
  const double length = hi[axis] - lo[axis];
  lt::MatrixX3d p(n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = double(i) / (n - 1);
    p(i, axis) = lo[axis] + t * length;
    p(i, 2 - axis) = 0.5 * (lo[2 - axis] + hi[2 - axis]);
    p(i, 1) = hi.y() + 0.02 * length - 0.32 * length * t * (1 - t);
  }
  return p;
}

}  // namespace

TEST(NearCongruence, APartialCopyKeepingEveryLitPlaceIsACopy) {
  // The Princeton model 142 open underneath: the faces looking down were 37 % of its area, so
  // under overlap_share of it lies on the copy, and its triangles are all under 1e-3 of the area
  // (the anchors are its largest).  With the places of a cable of lights hung over it (several
  // nearer the removed undersides than the top) it is a copy, mapped exactly.
  const std::string research = lt::test::research_data_dir();
  if (research.empty()) GTEST_SKIP() << "research data not found (LIGHT_TRANSFER_DATA)";
  const lt::MeshFile file = lt::read_mesh_file(research + "/princeton_segbench/off/142.off");
  const lt::TriangleMesh a = lt::intake_mesh(file.mesh.V, file.mesh.F).mesh;
  const double size = (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).norm();
  const Eigen::Matrix3d R = rotation(0.7, {0.2, 1, 0.4});
  const Eigen::Vector3d shift(30, -4, 2);
  const lt::TriangleMesh open = lt::intake_mesh(moved(kept_faces(a, -0.9, 1e300), R, 1.0, shift).V,
                                                kept_faces(a, -0.9, 1e300).F)
                                    .mesh;
  EXPECT_FALSE(lt::near_congruence(a, open));  // no lit places: no partial copies
  lt::NearCongruenceParameters p;
  p.lit_places = cable(a);
  const auto found = lt::near_congruence(a, open, p);
  ASSERT_TRUE(found);
  EXPECT_FALSE(found->mirrored);
  EXPECT_LT(map_error(a, found->transform, R, 1.0, shift), 1e-4 * size);
  p.partial_share = 0.2;
  EXPECT_THROW(lt::near_congruence(a, open, p), std::invalid_argument);
}

TEST(NearCongruence, APieceOfTheExampleWithoutTheLitPlacesIsNoCopy) {
  // CGAL's elephant cut at 45 % of its height: the legs and belly lie on the elephant and hold
  // 59 % of its area (under overlap_share).  Lights at its feet keep their surface there (a copy:
  // what is lit is all there); one on its back loses it (no copy).
  const lt::TriangleMesh a = load("cgal/elephant.off");
  const Eigen::Vector3d lo = a.V.colwise().minCoeff().transpose(),
                        hi = a.V.colwise().maxCoeff().transpose();
  const lt::TriangleMesh cut = kept_faces(a, -2.0, lo.y() + 0.45 * (hi.y() - lo.y()));
  std::vector<Eigen::Index> low, high;
  for (Eigen::Index v = 0; v < a.V.rows(); ++v) {
    const double y = (a.V(v, 1) - lo.y()) / (hi.y() - lo.y());
    if (y < 0.1 && low.size() < 4 &&
        (low.empty() || (a.V.row(v) - a.V.row(low.back())).norm() > 0.2 * (hi - lo).norm()))
      low.push_back(v);
    if (y > 0.95 && high.empty()) high.push_back(v);
  }
  ASSERT_EQ(low.size(), 4u);
  ASSERT_EQ(high.size(), 1u);
  lt::NearCongruenceParameters p;
  p.lit_places.resize(4, 3);
  for (int i = 0; i < 4; ++i) p.lit_places.row(i) = a.V.row(low[std::size_t(i)]);
  EXPECT_FALSE(lt::near_congruence(a, cut));
  const auto found = lt::near_congruence(a, cut, p);
  ASSERT_TRUE(found);
  EXPECT_LT(map_error(a, found->transform, Eigen::Matrix3d::Identity(), 1.0, {0, 0, 0}),
            1e-6 * (hi - lo).norm());
  p.lit_places.row(3) = a.V.row(high[0]);
  EXPECT_FALSE(lt::near_congruence(a, cut, p));
}

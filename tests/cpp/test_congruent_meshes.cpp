#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "congruent_meshes.h"
#include "mesh_intake.h"
#include "mesh_io.h"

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

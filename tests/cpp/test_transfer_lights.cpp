#include <gtest/gtest.h>

#include <atomic>

#include "transfer_lights.h"

using namespace light_transfer;

namespace {

TriangleMesh box(const Vector3d& lo, const Vector3d& hi) {
  TriangleMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << (i & 1 ? hi : lo)[0], (i & 2 ? hi : lo)[1], (i & 4 ? hi : lo)[2];
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
      1, 3, 5, 3, 7, 5;
  return m;
}

Lights lights_of(const MatrixX3d& p) {
  Lights l;
  l.positions = p;
  l.colors = MatrixX3d::Ones(p.rows(), 3);
  l.energies = VectorXd::Constant(p.rows(), 10.0);
  l.radii = VectorXd::Constant(p.rows(), 0.1);
  return l;
}

const TriangleMesh kPole = box({-0.1, -0.1, 0.0}, {0.1, 0.1, 4.0});
const TriangleMesh kHead = box({-0.4, -0.4, 4.1}, {0.4, 0.4, 4.7});

Lights head_lights() {
  MatrixX3d p(5, 3);
  p << 0.45, 0, 4.4, -0.45, 0, 4.4, 0, 0.45, 4.4, 0, -0.45, 4.4, 0, 0, 4.55;
  return lights_of(p);
}

}  // namespace

TEST(TransferLights, LitHeadUnlitPole) {
  TransferParameters p;
  p.segment_targets = false;
  const TriangleMesh big_head = box({1.55, 2.55, 6.6}, {2.75, 3.75, 7.5});
  const TriangleMesh tall_pole = box({2.0, 3.0, 0.0}, {2.3, 3.3, 6.5});
  const TransferResult r = transfer_lights({kPole, kHead}, head_lights(), {tall_pole, big_head}, p);
  ASSERT_GE(r.lights.size(), 5);
  for (int i = 0; i < r.lights.size(); ++i) {
    EXPECT_EQ(r.target[i], 1);
    EXPECT_EQ(r.example_part[i], 1);
    EXPECT_EQ(r.method[i], "mst");
  }
  ASSERT_EQ(r.report.target_parts.size(), 2u);
  EXPECT_EQ(r.report.target_parts[0].example_part, 0);
  EXPECT_FALSE(r.report.target_parts[0].skipped.empty());
  EXPECT_TRUE(r.report.target_parts[1].skipped.empty());
}

TEST(TransferLights, ValidatesParametersByName) {
  TransferParameters p;
  p.resolution = 2;
  try {
    transfer_lights({kHead}, head_lights(), {kHead}, p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("resolution"), std::string::npos) << e.what();
  }
  EXPECT_THROW(transfer_lights({kHead}, lights_of(MatrixX3d(0, 3)), {kHead}),
               std::invalid_argument);
  EXPECT_THROW(transfer_lights({}, head_lights(), {kHead}), std::invalid_argument);
}

TEST(TransferLights, CancelStopsTheRun) {
  std::atomic<int> calls{0};
  const ProgressCallback stop = [&](double, const std::string&) { return ++calls < 2; };
  EXPECT_THROW(transfer_lights({kHead}, head_lights(), {kHead, kHead}, {}, stop), Cancelled);
  EXPECT_EQ(calls.load(), 2);
}

TEST(TransferLights, OutputDoesNotDependOnThreads) {
  TransferParameters one, two;
  one.threads = 1;
  two.threads = 2;
  const std::vector<TriangleMesh> targets = {kHead, box({0, 0, 0}, {1.2, 0.9, 0.7}),
                                             box({5, 5, 5}, {5.6, 6.4, 5.5})};
  const TransferResult a = transfer_lights({kPole, kHead}, head_lights(), targets, one);
  const TransferResult b = transfer_lights({kPole, kHead}, head_lights(), targets, two);
  EXPECT_EQ(a.lights.positions, b.lights.positions);
  EXPECT_EQ(a.target, b.target);
  EXPECT_EQ(a.method, b.method);
}

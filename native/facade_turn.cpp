#include "facade_turn.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>
#include <vector>

namespace light_transfer {

namespace {

constexpr double kQuarter = 1.5707963267948966;  // pi / 2: a square building's facings repeat

/// phi folded into [-pi/4, pi/4]: the turn of a facing from the nearest axis.
double folded(double phi) { return phi - kQuarter * std::round(phi / kQuarter); }

/// The most wall area whose folded azimuths lie within `reach` of each other, and its
/// area-weighted mean azimuth (folded).  `walls` is sorted by azimuth.
std::pair<double, double> best_facing(const std::vector<std::pair<double, double>>& walls,
                                      double reach) {
  const std::size_t n = walls.size();
  // Once round the quarter turn: azimuth k + n is azimuth k a quarter turn on.
  const auto azimuth = [&](std::size_t k) {
    return k < n ? walls[k].first : walls[k - n].first + kQuarter;
  };
  const auto weight = [&](std::size_t k) { return walls[k < n ? k : k - n].second; };
  double best_area = 0.0, best_angle = 0.0, sum = 0.0, moment = 0.0;
  std::size_t end = 0;
  for (std::size_t begin = 0; begin < n; ++begin) {
    while (end < begin + n && azimuth(end) - azimuth(begin) <= reach) {
      sum += weight(end);
      moment += weight(end) * (azimuth(end) - azimuth(0));
      ++end;
    }
    if (sum > best_area) {
      best_area = sum;
      best_angle = folded(azimuth(0) + moment / sum);
    }
    sum -= weight(begin);
    moment -= weight(begin) * (azimuth(begin) - azimuth(0));
  }
  return {best_area, best_angle};
}

}  // namespace

Matrix3d facade_turn(const TriangleMesh& mesh) {
  constexpr double kVertical = 0.1;   // |n_z| below this: a wall face
  constexpr double kAgreement = 0.3;  // least share of the wall area facing the chosen way
  constexpr double kSame = 1e-6;      // radians: one facing (a wall's faces, moved rigidly)
  constexpr double kNear = 0.0175;    // radians (1 degree): a facing of a noisy wall
  constexpr double kSquare = 1e-9;    // radians: already square to the axes
  std::vector<std::pair<double, double>> walls;  // (folded azimuth, area)
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                   d = mesh.V.row(mesh.F(f, 2));
    const Vector3d n = (b - a).cross(d - a);  // twice the area, along the normal
    const double twice = n.norm();
    if (!(twice > 0.0) || !std::isfinite(twice) || std::abs(n.z()) >= kVertical * twice) continue;
    walls.emplace_back(folded(std::atan2(n.y(), n.x())), twice);
    area += twice;
  }
  if (!(area > 0.0)) return Matrix3d::Identity();
  // Square enough already: a facing on the axes holds its share (a hexagon or an octagon
  // standing on the axes keeps its world facings, which the facade rule compares).
  double square = 0.0;
  for (const auto& [azimuth, a] : walls)
    if (std::abs(azimuth) <= kNear) square += a;
  if (square >= kAgreement * area) return Matrix3d::Identity();
  std::sort(walls.begin(), walls.end());
  // The facing of the most wall area: first among faces that face exactly alike (a modelled
  // or generated building's walls), else among faces within a degree (a scanned one).
  auto [share, angle] = best_facing(walls, kSame);
  if (share < kAgreement * area) std::tie(share, angle) = best_facing(walls, kNear);
  if (share < kAgreement * area || std::abs(angle) < kSquare) return Matrix3d::Identity();
  // Half way between two quarter turns, one way for every mesh (their noise would pick either,
  // and the example and a target turned opposite ways would compare facings a quarter turn off).
  if (angle < -0.5 * kQuarter + kSame) angle += kQuarter;
  return Eigen::AngleAxisd(-angle, Vector3d::UnitZ()).toRotationMatrix();
}

TriangleMesh squared(const TriangleMesh& mesh) { return turned(mesh, facade_turn(mesh)); }

TriangleMesh turned(const TriangleMesh& mesh, const Matrix3d& turn) {
  return {mesh.V * turn.transpose(), mesh.F};
}

PartFrame turned(const PartFrame& frame, const Matrix3d& turn) {
  PartFrame out = frame;
  out.centroid = turn * frame.centroid;
  out.axes = turn * frame.axes;
  return out;
}

}  // namespace light_transfer

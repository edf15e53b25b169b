#include "facade_lattice.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_set>

#include "detail/synth_voxel_lookup.h"

namespace light_transfer {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSameFacing = 0.9;  // cos 25 degrees
/// A region's columns may be spread or packed up to this factor of the learned spacing to keep
/// the density (lattice_line).
constexpr double kSpacingStretch = 1.2;
/// ... when the real count passes the whole count that fits by this much (a half would make a
/// count halfway between two a toss-up: it keeps the spacing).
constexpr double kRoundUp = 0.55;
/// A laid light needs its region's surface this many voxels around it in the region's plane
/// (surrounded).
constexpr double kEdgeReach = 1.0;

/// A region's box in its (s, t) coordinates.
struct RegionFrame {
  Vector3d origin, s, t, n;
  double s0 = 0, s1 = 0, t0 = 0, t1 = 0;
};

/// The s direction of the largest major wall (up x normal), the s of flat roofs.
Vector3d reference_s(const FacadeRegions& regions, const Vector3d& up) {
  std::size_t best = 0;
  Vector3d s = up.unitOrthogonal();
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    if (reg.kind != FacadeKind::Wall || reg.voxels.size() <= best) continue;
    const Vector3d c = up.cross(reg.normal);
    if (c.norm() < 1e-6) continue;
    best = reg.voxels.size();
    s = c.normalized();
  }
  return s;
}

/// The region's frame and box.  The box spans the closest points of the region's voxels and of
/// their 26-neighbours whose closest points lie in the region's plane (within 1 % of h): a voxel
/// by an edge may belong to the other face (ties go to the lower face index), but its closest
/// point on the edge is in both planes, so the box reaches the edges wherever the voxels sit.
RegionFrame region_frame(const VoxelShell& shell, const detail::SynthVoxelLookup& lookup,
                         const FacadeRegion& reg, const Vector3d& up, const Vector3d& ref_s) {
  RegionFrame f;
  f.n = reg.normal;
  f.origin = reg.centroid;
  const Vector3d tu = up - up.dot(f.n) * f.n;
  if (reg.kind == FacadeKind::Wall || tu.norm() > 0.1) {
    f.t = tu.normalized();
    f.s = f.t.cross(f.n).normalized();  // = up x n for a vertical wall
  } else {
    Vector3d s = ref_s - ref_s.dot(f.n) * f.n;
    if (s.norm() < 1e-6) s = f.n.unitOrthogonal();
    f.s = s.normalized();
    f.t = f.n.cross(f.s).normalized();
  }
  f.s0 = f.t0 = std::numeric_limits<double>::infinity();
  f.s1 = f.t1 = -std::numeric_limits<double>::infinity();
  const double h = shell.voxel_size;
  auto extend = [&](int v) {
    const Vector3d d = shell.closest_point.row(v).transpose() - f.origin;
    f.s0 = std::min(f.s0, d.dot(f.s));
    f.s1 = std::max(f.s1, d.dot(f.s));
    f.t0 = std::min(f.t0, d.dot(f.t));
    f.t1 = std::max(f.t1, d.dot(f.t));
  };
  auto extend_projected = [&](const Vector3d& d) {
    f.s0 = std::min(f.s0, d.dot(f.s));
    f.s1 = std::max(f.s1, d.dot(f.s));
    f.t0 = std::min(f.t0, d.dot(f.t));
    f.t1 = std::max(f.t1, d.dot(f.t));
  };
  const std::unordered_set<int> reg_set(reg.voxels.begin(), reg.voxels.end());
  for (int v : reg.voxels) {
    extend(v);
    for (int w : lookup.within(shell.centers.row(v).transpose(), 1.75 * h)) {
      const Vector3d d = shell.closest_point.row(w).transpose() - f.origin;
      if (std::abs(d.dot(f.n)) <= 0.01 * h) {
        extend(w);
      } else if (std::abs(d.dot(f.n)) <= 0.5 * h && reg_set.count(w) == 0 &&
                 shell.normal.row(w).dot(f.n) < kSameFacing) {
        // A neighbour on the next face within h / 2 of the plane (its closest point by the
        // edge): projected, it reaches the edge, which no voxel's closest point need touch (a
        // box edge between voxel centres) -- so both sides of a box get the same box.
        extend_projected(d - d.dot(f.n) * f.n);
      }
    }
  }
  return f;
}

int key_of(const FacadeRegion& reg, const Vector3d& normal, const FacadeLightModel& m) {
  if (reg.kind == FacadeKind::Roof) return kRoofKey;
  if (reg.kind == FacadeKind::Underside) return kUndersideKey;
  const Vector3d y = m.up.cross(m.azimuth_x);
  const double az = std::atan2(normal.dot(y), normal.dot(m.azimuth_x));
  double rel = (az - m.sector_azimuth) / (0.5 * kPi);
  int sector = static_cast<int>(std::lround(rel)) % 4;
  if (sector < 0) sector += 4;
  return kWallSector0 + sector;
}

/// Cluster centres of sorted values (a gap over `gap` starts a new cluster).
std::vector<double> clusters(std::vector<double> x, double gap) {
  std::sort(x.begin(), x.end());
  std::vector<double> out;
  double sum = 0;
  int n = 0;
  for (std::size_t q = 0; q < x.size(); ++q) {
    if (n > 0 && x[q] - x[q - 1] > gap) {
      out.push_back(sum / n);
      sum = 0;
      n = 0;
    }
    sum += x[q];
    ++n;
  }
  if (n > 0) out.push_back(sum / n);
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// The lattice spacing of cluster centres: the smallest gap's cluster (gaps within 35 % of it,
/// averaged), 0 for one centre; `regular` is cleared when a gap is not within 35 % of the spacing
/// of a whole multiple of it (a missing window, e.g. a door, leaves a double gap); `slots` is the
/// number of lattice positions from the first centre to the last.
double spacing_of(const std::vector<double>& c, bool& regular, int& slots) {
  slots = static_cast<int>(c.size());
  if (c.size() < 2) return 0.0;
  std::vector<double> gaps;
  for (std::size_t q = 1; q < c.size(); ++q) gaps.push_back(c[q] - c[q - 1]);
  const double smallest = *std::min_element(gaps.begin(), gaps.end());
  double sum = 0;
  int n = 0;
  for (double g : gaps)
    if (g <= 1.35 * smallest) {
      sum += g;
      ++n;
    }
  const double m = sum / n;
  for (double g : gaps) {
    const double k = std::max(1.0, std::round(g / m));
    if (std::abs(g - k * m) > 0.35 * m) regular = false;
  }
  slots = static_cast<int>(std::lround((c.back() - c.front()) / m)) + 1;
  return m;
}

/// Positions of a lattice along one box side: points between the margins, `spacing` apart.
/// Centred lines (columns) take n = the count that fits at the spacing (1 slack), or n + 1 when
/// the real count room / spacing + 1 passes n by kRoundUp or more, spread evenly over the room but
/// packed no closer than spacing / kSpacingStretch (the margins give way); so a narrow wall does
/// not lose a column's density to rounding down.  Rows
/// (uncentred: floors) keep the spacing from the bottom margin up.
std::vector<double> lattice_line(double lo, double hi, double spacing, double m0, double m1,
                                 bool centre, double slack) {
  const double room = (hi - lo) - m0 - m1;
  std::vector<double> out;
  if (room < -slack) return out;
  if (spacing <= 0) {
    out.push_back(lo + m0 + (centre ? 0.5 * std::max(room, 0.0) : 0.0));
    return out;
  }
  const double fit = std::max(room, 0.0);
  const int n = static_cast<int>(std::floor((fit + slack) / spacing)) + 1;
  if (!centre) {
    for (int q = 0; q < n; ++q) out.push_back(lo + m0 + q * spacing);
    return out;
  }
  int count = n;
  double step = spacing;
  if (fit / spacing + 1.0 - n >= kRoundUp) {
    count = n + 1;
    step = std::max(fit / n, spacing / kSpacingStretch);
  }
  const double start = lo + m0 + 0.5 * (fit - (count - 1) * step);
  for (int q = 0; q < count; ++q) out.push_back(start + q * step);
  return out;
}

/// True when the region's surface goes on around p: `reach` (world units) from p in each of 8
/// directions of the region's plane (+-s, +-t and the diagonals), some shell voxel facing like the
/// region has its closest point within 0.8 h of that point of the region's plane.  A point in a
/// hole of its part's wall (a window opening whose frame is another part, with a ledge on top) or
/// past the wall's edge is not: a light there would stand off whatever fills the hole.
bool surrounded(const VoxelShell& shell, const detail::SynthVoxelLookup& lookup,
                const RegionFrame& f, const Vector3d& p, double reach) {
  const double h = shell.voxel_size;
  constexpr double kD = 0.70710678118654752;
  constexpr double kDirs[8][2] = {{1, 0},   {-1, 0},   {0, 1},    {0, -1},
                                  {kD, kD}, {kD, -kD}, {-kD, kD}, {-kD, -kD}};
  for (const auto& d : kDirs) {
    const Vector3d q = p + reach * (d[0] * f.s + d[1] * f.t);
    bool found = false;
    for (int v : lookup.within(q, 1.75 * h)) {
      if (shell.normal.row(v).dot(f.n) < kSameFacing) continue;
      if ((shell.closest_point.row(v).transpose() - q).norm() <= 0.8 * h) {
        found = true;
        break;
      }
    }
    if (!found) return false;
  }
  return true;
}

}  // namespace

FacadeLightModel learn_facade_lights(const VoxelShell& shell, const FacadeRegions& regions,
                                     const MatrixX3d& lights, const Vector3d& up_in) {
  if (regions.voxel_region.size() != shell.centers.rows())
    throw std::invalid_argument("facade lattice: the regions do not belong to this shell");
  FacadeLightModel m;
  m.up = up_in.normalized();
  m.azimuth_x = m.up.unitOrthogonal();
  const double h = shell.voxel_size;
  // Sector 0: the largest major wall's facing.
  {
    std::size_t best = 0;
    for (int r : regions.major) {
      const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
      if (reg.kind != FacadeKind::Wall || reg.voxels.size() <= best) continue;
      best = reg.voxels.size();
      const Vector3d y = m.up.cross(m.azimuth_x);
      m.sector_azimuth = std::atan2(reg.normal.dot(y), reg.normal.dot(m.azimuth_x));
    }
  }
  const Vector3d ref_s = reference_s(regions, m.up);
  const detail::SynthVoxelLookup lookup(shell);
  std::vector<RegionFrame> frames(regions.regions.size());
  std::vector<int> keys(regions.regions.size(), -1);
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    frames[static_cast<std::size_t>(r)] = region_frame(shell, lookup, reg, m.up, ref_s);
    keys[static_cast<std::size_t>(r)] = key_of(reg, reg.normal, m);
    FacadeLattice& L = m.lattice[static_cast<std::size_t>(keys[static_cast<std::size_t>(r)])];
    L.present = true;
    L.area += static_cast<double>(reg.voxels.size()) * h * h / 1.7;
  }

  // Lights to regions.
  std::vector<std::vector<int>> on(regions.regions.size());
  for (int l = 0; l < lights.rows(); ++l) {
    const Vector3d p = lights.row(l).transpose();
    const int v = lookup.nearest(p);
    const Vector3d nv = shell.normal.row(v).transpose();
    int pick = -1;
    double pick_d = 3.0 * h;
    for (int r : regions.major) {
      const RegionFrame& f = frames[static_cast<std::size_t>(r)];
      if (f.n.dot(nv) < kSameFacing) continue;
      const Vector3d d = p - f.origin;
      const double dist = std::abs(d.dot(f.n));
      const double s = d.dot(f.s), t = d.dot(f.t);
      if (s < f.s0 - h || s > f.s1 + h || t < f.t0 - h || t > f.t1 + h) continue;
      if (dist < pick_d) {
        pick_d = dist;
        pick = r;
      }
    }
    if (pick < 0) continue;
    on[static_cast<std::size_t>(pick)].push_back(l);
  }

  // Lattices per region, then per kind.
  struct PerKind {
    std::vector<double> ss, st, s0, s1, t0, t1, fill;
  };
  std::array<PerKind, kFacadeKeys> per;
  std::array<int, kFacadeKeys> best_lights{};
  for (int r : regions.major) {
    const auto ur = static_cast<std::size_t>(r);
    if (on[ur].empty()) continue;
    const RegionFrame& f = frames[ur];
    const int key = keys[ur];
    std::vector<double> s, t;
    for (int l : on[ur]) {
      const Vector3d d = lights.row(l).transpose() - f.origin;
      s.push_back(d.dot(f.s));
      t.push_back(d.dot(f.t));
      FacadeLightModel::Source src;
      src.light = l;
      src.key = key;
      src.rel = Eigen::Vector2d((s.back() - f.s0) / std::max(f.s1 - f.s0, h),
                                (t.back() - f.t0) / std::max(f.t1 - f.t0, h));
      src.normal = f.n;
      m.sources.push_back(src);
    }
    const std::vector<double> cs = clusters(s, 0.75 * h), ct = clusters(t, 0.75 * h);
    bool regular = true;
    PerKind& k = per[static_cast<std::size_t>(key)];
    int slots_s = 1, slots_t = 1;
    const double sps = spacing_of(cs, regular, slots_s), spt = spacing_of(ct, regular, slots_t);
    if (!regular) m.lattice_like = false;
    if (sps > 0) k.ss.push_back(sps);
    if (spt > 0) k.st.push_back(spt);
    k.s0.push_back(cs.front() - f.s0);
    k.s1.push_back(f.s1 - cs.back());
    k.t0.push_back(ct.front() - f.t0);
    k.t1.push_back(f.t1 - ct.back());
    k.fill.push_back(static_cast<double>(on[ur].size()) / static_cast<double>(slots_s * slots_t));
    FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
    const double box = std::max(f.s1 - f.s0, h) * std::max(f.t1 - f.t0, h);
    L.min_lit_area =
        best_lights[static_cast<std::size_t>(key)] == 0 ? box : std::min(L.min_lit_area, box);
    if (static_cast<int>(on[ur].size()) > best_lights[static_cast<std::size_t>(key)]) {
      best_lights[static_cast<std::size_t>(key)] = static_cast<int>(on[ur].size());
      L.slots_s = slots_s;
      L.slots_t = slots_t;
      L.mask.assign(static_cast<std::size_t>(slots_s * slots_t), 0);
      for (std::size_t q = 0; q < s.size(); ++q) {
        const int a = sps > 0 ? static_cast<int>(std::lround((s[q] - cs.front()) / sps)) : 0;
        const int b = spt > 0 ? static_cast<int>(std::lround((t[q] - ct.front()) / spt)) : 0;
        if (a >= 0 && a < slots_s && b >= 0 && b < slots_t)
          L.mask[static_cast<std::size_t>(a + slots_s * b)] = 1;
      }
    }
    m.lattice[static_cast<std::size_t>(key)].lights += static_cast<int>(on[ur].size());
  }
  for (int key = 0; key < kFacadeKeys; ++key) {
    FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
    const PerKind& k = per[static_cast<std::size_t>(key)];
    L.lit = L.lights > 0;
    if (!L.lit) continue;
    L.spacing_s = median(k.ss);
    L.spacing_t = median(k.st);
    L.margin_s0 = median(k.s0);
    L.margin_s1 = median(k.s1);
    L.margin_t0 = median(k.t0);
    L.margin_t1 = median(k.t1);
    L.fill = median(k.fill);
    if (L.fill < 0.3) m.lattice_like = false;
  }
  return m;
}

Placements lay_facade_lights(const FacadeLightModel& m, const VoxelShell& shell,
                             const FacadeRegions& regions, const Matrix3d& to_example) {
  if (regions.voxel_region.size() != shell.centers.rows())
    throw std::invalid_argument("facade lattice: the regions do not belong to this shell");
  const double h = shell.voxel_size;
  const Vector3d up = (to_example.transpose() * m.up).normalized();
  const Vector3d ref_s = reference_s(regions, up);
  // Pooled wall lattice, for sectors the example has no wall in.
  int pooled = -1;
  for (int key = kWallSector0; key < kWallSector0 + 4; ++key)
    if (m.lattice[static_cast<std::size_t>(key)].lit &&
        (pooled < 0 || m.lattice[static_cast<std::size_t>(key)].lights >
                           m.lattice[static_cast<std::size_t>(pooled)].lights))
      pooled = key;
  const detail::SynthVoxelLookup lookup(shell);
  std::vector<char> used(static_cast<std::size_t>(shell.centers.rows()), 0);
  std::vector<int> voxels, sources;
  std::vector<Vector3d> points;
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    const Vector3d n_ex = to_example * reg.normal;
    int key = key_of(reg, n_ex, m);
    if (key < kRoofKey && !m.lattice[static_cast<std::size_t>(key)].present) key = pooled;
    if (key < 0) continue;
    const FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
    if (!L.lit) continue;
    const RegionFrame f = region_frame(shell, lookup, reg, up, ref_s);
    if (std::max(f.s1 - f.s0, h) * std::max(f.t1 - f.t0, h) < 0.25 * L.min_lit_area) continue;
    const bool wall = key < kRoofKey;
    // The surface a light needs around it: kEdgeReach x h, but no more than half the example's
    // smallest margin (a coarse grid's corner windows lie about a voxel from the edges).
    const double reach = std::clamp(
        0.5 * std::min({L.margin_s0, L.margin_s1, L.margin_t0, L.margin_t1}), 0.0, kEdgeReach * h);
    const std::vector<double> cols =
        lattice_line(f.s0, f.s1, L.spacing_s, L.margin_s0, L.margin_s1, true, 1.0 * h);
    const std::vector<double> rows =
        lattice_line(f.t0, f.t1, L.spacing_t, L.margin_t0, L.margin_t1, !wall, 1.0 * h);
    const int offset = (static_cast<int>(cols.size()) - L.slots_s) / 2;
    for (std::size_t j = 0; j < rows.size(); ++j)
      for (std::size_t i = 0; i < cols.size(); ++i) {
        const int ie = ((static_cast<int>(i) - offset) % L.slots_s + L.slots_s) % L.slots_s;
        const int jj = static_cast<int>(j);
        const int je = jj < L.slots_t ? jj : (L.slots_t > 1 ? 1 + (jj - 1) % (L.slots_t - 1) : 0);
        if (!L.mask[static_cast<std::size_t>(ie + L.slots_s * je)]) continue;
        const double s = cols[i], t = rows[j];
        const Vector3d p = f.origin + s * f.s + t * f.t;
        int best = -1;
        double best_cost = std::numeric_limits<double>::infinity();
        Vector3d best_at = p;
        bool ledge = false;  // a wall point within h of a horizontal surface (under a ledge)
        for (int v : lookup.within(p, 2.0 * h)) {
          const Vector3d nv = shell.normal.row(v).transpose();
          if (wall && std::abs(nv.dot(up)) >= 0.5 &&
              (p - shell.closest_point.row(v).transpose()).norm() < h)
            ledge = true;
          if (nv.dot(f.n) < kSameFacing) continue;
          const Vector3d d = p - shell.closest_point.row(v).transpose();
          const Vector3d tangential = d - d.dot(nv) * nv;
          if (tangential.norm() > h) continue;
          const double cost = tangential.squaredNorm() / (h * h) +
                              (regions.voxel_region[v] == r ? 0.0 : 0.5) +
                              0.01 * std::pow(d.dot(nv) / h, 2);
          if (cost < best_cost) {
            best_cost = cost;
            best = v;
            best_at = shell.closest_point.row(v).transpose() + tangential;
          }
        }
        if (ledge || best < 0 || used[static_cast<std::size_t>(best)]) continue;
        if (!surrounded(shell, lookup, f, best_at, reach)) continue;
        used[static_cast<std::size_t>(best)] = 1;
        // The example light of this kind nearest in relative box position.
        const Eigen::Vector2d rel((s - f.s0) / std::max(f.s1 - f.s0, h),
                                  (t - f.t0) / std::max(f.t1 - f.t0, h));
        int source = -1;
        double source_cost = std::numeric_limits<double>::infinity();
        for (const FacadeLightModel::Source& src : m.sources) {
          const bool same = src.key == key || (wall && src.key < kRoofKey);
          if (!same) continue;
          const double c = (src.rel - rel).squaredNorm() + 4.0 * (1.0 - src.normal.dot(n_ex)) +
                           (src.key == key ? 0.0 : 10.0);
          if (c < source_cost) {
            source_cost = c;
            source = src.light;
          }
        }
        if (source < 0) continue;
        voxels.push_back(best);
        sources.push_back(source);
        points.push_back(best_at);
      }
  }
  return copied_placements(voxels, points, sources);
}

}  // namespace light_transfer

#include "facade_lattice.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_set>

#include "detail/synth_voxel_lookup.h"
#include "voxel_shell.h"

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
/// A window's height over the row spacing (floor height), for the wall's run a row is laid on:
/// a prior (bench_buildings.py's rules: 0.8 m windows on 3 m and 4 m floors, 0.27 and 0.2).
constexpr double kWindowHeight = 0.26;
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
    const Vector3d dv = shell.closest_point.row(v).transpose() - f.origin;
    const Vector3d dv_in = dv - dv.dot(f.n) * f.n;
    for (int w : lookup.within(shell.centers.row(v).transpose(), 1.75 * h)) {
      const Vector3d d = shell.closest_point.row(w).transpose() - f.origin;
      const Vector3d nw = shell.normal.row(w).transpose();
      if (std::abs(d.dot(f.n)) > 0.5 * h) continue;
      if (std::abs(d.dot(f.n)) <= 0.01 * h && nw.dot(f.n) >= kSameFacing) {
        extend(w);  // the region's own plane (a piece of it across a T-junction)
        continue;
      }
      if (reg_set.count(w) != 0 || nw.dot(f.n) >= kSameFacing) continue;
      // A neighbour on the next face with its closest point by the edge (within h / 2 of the
      // plane): it reaches the edge, which no voxel's closest point need touch (a box edge
      // between voxel centres), so both sides of a box get the same box.  It extends the box
      // only across that edge (along the next face's normal in the plane: outwards at a convex
      // edge, inwards at a concave one), from the region voxel's own closest point: a next face
      // that runs on past the region's ends (the plinth's roof below a setback's wall, a U's floor
      // behind its inner wall) does not stretch the box along the edge past the region's concave
      // corners.
      Vector3d u = nw - nw.dot(f.n) * f.n;
      if (u.norm() < 1e-6) continue;
      u.normalize();
      const Vector3d d_in = d - d.dot(f.n) * f.n;
      Vector3d across = dv_in + (d_in - dv_in).dot(u) * u;
      // A wall's height reaches as far as the next face's closest points do (a corner's other
      // wall beside a cornice): only its horizontal extent is held to the region's own.
      if (reg.kind == FacadeKind::Wall) across += (d_in - across).dot(f.t) * f.t;
      extend_projected(across);
    }
  }
  return f;
}

/// The middle of the shell's extent along d (its closest points), relative to origin.
double middle_along(const VoxelShell& shell, const Vector3d& d, const Vector3d& origin) {
  const Eigen::VectorXd x = shell.closest_point * d;
  return 0.5 * (x.minCoeff() + x.maxCoeff()) - origin.dot(d);
}

/// Whether positions (relative to a building's middle) lie on one lattice of `spacing` (within a
/// tenth of it), and its phase: their mean offset from the lattice of the first, in
/// [-spacing / 2, spacing / 2) (the first position itself for one column, when all agree within
/// a tenth of tolerance).
bool lattice_phase(const std::vector<double>& x, double spacing, double tolerance, double& phase) {
  if (x.empty()) return false;
  double sum = 0;
  for (double v : x) {
    const double d = v - x.front();
    const double r = spacing > 0 ? d - spacing * std::round(d / spacing) : d;
    if (std::abs(r) > (spacing > 0 ? 0.1 * spacing : tolerance)) return false;
    sum += r;
  }
  phase = x.front() + sum / static_cast<double>(x.size());
  if (spacing > 0) phase -= spacing * std::floor(phase / spacing + 0.5);
  return true;
}

/// A wall normal's azimuth from sector 0's centre, in quarter turns.
double sector_position(const Vector3d& normal, const FacadeLightModel& m) {
  const Vector3d y = m.up.cross(m.azimuth_x);
  const double az = std::atan2(normal.dot(y), normal.dot(m.azimuth_x));
  return (az - m.sector_azimuth) / (0.5 * kPi);
}

/// A target's s of flat roofs: the s (up x normal) of the major wall facing most nearly like the
/// example's walls (its normal, through to_example, nearest a sector centre), among the walls of
/// at least half the largest one's voxels (ties to the larger): an octagon's roof lattice runs
/// along the facets facing the example's walls, not along its 45-degree facets, while a box
/// turned about up keeps its largest wall's s.
Vector3d target_reference_s(const FacadeRegions& regions, const Vector3d& up,
                            const FacadeLightModel& m, const Matrix3d& to_example) {
  std::size_t largest = 0;
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    if (reg.kind == FacadeKind::Wall) largest = std::max(largest, reg.voxels.size());
  }
  Vector3d s = reference_s(regions, up);
  double best_off = std::numeric_limits<double>::infinity();
  std::size_t best_size = 0;
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    if (reg.kind != FacadeKind::Wall || 2 * reg.voxels.size() < largest) continue;
    const Vector3d c = up.cross(reg.normal);
    if (c.norm() < 1e-6) continue;
    const double rel = sector_position(to_example * reg.normal, m);
    const double off = std::abs(rel - std::round(rel));
    if (off < best_off - 0.01 || (off < best_off + 0.01 && reg.voxels.size() > best_size)) {
      best_off = std::min(best_off, off);
      best_size = reg.voxels.size();
      s = c.normalized();
    }
  }
  return s;
}

int key_of(const FacadeRegion& reg, const Vector3d& normal, const FacadeLightModel& m) {
  if (reg.kind == FacadeKind::Roof)
    return normal.dot(m.up) >= kFlatRoofCosine ? kRoofKey : kPitchedRoofKey;
  if (reg.kind == FacadeKind::Underside) return kUndersideKey;
  const double rel = sector_position(normal, m);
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
                                 bool centre, double slack, bool round_up = true) {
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
  if (round_up && fit / spacing + 1.0 - n >= kRoundUp) {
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

/// The range a least margin of columns centred on walls at `spacing`, as many as fit, can take:
/// each wall's margin then lies between the least margin and it plus half a spacing, so the
/// example's walls allow a least margin in (largest - s / 2, smallest] (0.45 s below the largest
/// at least).  std::nullopt where the margins are fixed insets instead: walls of different widths
/// (by over h) whose margins agree within a tenth of the spacing.  One width only (one lit facing,
/// a square tower) is read as a least margin too.
struct MarginRange {
  double lo = 0, hi = 0, spacing = 0;
};
std::optional<MarginRange> least_margin_range(const std::vector<double>& margins,
                                              const std::vector<double>& widths, double spacing,
                                              double h) {
  if (margins.empty() || !(spacing > 0)) return std::nullopt;
  const auto [lo, hi] = std::minmax_element(margins.begin(), margins.end());
  const auto [wlo, whi] = std::minmax_element(widths.begin(), widths.end());
  if (*whi - *wlo > h && *hi - *lo <= 0.1 * spacing) return std::nullopt;
  return MarginRange{std::min(*hi - 0.45 * spacing, *lo), *lo, spacing};
}

/// The least margin taken in a range: kLeastMarginPrior x the spacing, clamped into it.  (A
/// prior, and no prior relative to the spacing or to the range serves every example: in
/// bench_buildings.py, whose rule insets windows 0.4 m, the 1.5 m windows need 0.22-0.33 x the
/// spacing and the 2.5 m ones 0.10-0.17; the range's midpoint lost the lit-roof example's gable
/// ends, and 0.2 or 0.25 made 26 or 14 cases worse.)
constexpr double kLeastMarginPrior = 0.3;
double least_margin_in(const MarginRange& r, double spacing) {
  return std::clamp(kLeastMarginPrior * spacing, r.lo, r.hi);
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
      // In front of the region's plane, or facing like the nearest voxel and at most h / 2
      // behind it (a corner light 0.2 m from the edge is behind the next wall's plane).
      const Vector3d d = p - f.origin;
      const double signed_dist = d.dot(f.n);
      if (signed_dist < 0.0 && (f.n.dot(nv) < kSameFacing || signed_dist < -0.5 * h)) continue;
      const double dist = std::abs(signed_dist);
      const double s = d.dot(f.s), t = d.dot(f.t);
      if (s < f.s0 - h || s > f.s1 + h || t < f.t0 - h || t > f.t1 + h) continue;
      if (dist < pick_d) {
        pick_d = dist;
        pick = r;
      }
    }
    if (pick < 0) continue;
    on[static_cast<std::size_t>(pick)].push_back(l);
    const RegionFrame& f = frames[static_cast<std::size_t>(pick)];
    if (keys[static_cast<std::size_t>(pick)] < kRoofKey) {
      const Vector3d on_plane = p - (p - f.origin).dot(f.n) * f.n;
      for (int w : lookup.within(on_plane, 2.0 * h)) {
        const double c = shell.normal.row(w).dot(m.up);
        const double to_w = (on_plane - shell.closest_point.row(w).transpose()).norm();
        if (std::abs(c) >= 0.5) m.ledge_clearance = std::min(m.ledge_clearance, to_w);
        if (c <= -0.5) m.underside_clearance = std::min(m.underside_clearance, to_w);
      }
    }
  }

  // Lattices per region, then per kind.  A wall's rows are split into a ground row (on a region
  // at the building's base, lit unlike the row above it or off the rows' regular gap), a top row
  // (lit unlike the row below, off the regular gap, or hugging the top edge) and the regular rows
  // between; each keeps its own column lattice.
  double base = std::numeric_limits<double>::infinity();
  for (int v = 0; v < shell.centers.rows(); ++v)
    base = std::min(base, shell.closest_point.row(v).dot(m.up));
  struct RowObs {
    std::vector<double> offset, gap, ss, s0, s1, width;
    int edge_votes = 0, votes = 0, best = 0;
  };
  struct PerKind {
    std::vector<double> ss, st, s0, s1, t0, t1, fill;
    // Regular rows' column (off walls also row) centres from the building's middle, and each
    // region's least margin of them.
    std::vector<double> cols, rows, col_margin, row_margin;
    int edge_votes = 0, votes = 0, main_regions = 0;
    RowObs ground, top;
  };
  std::array<PerKind, kFacadeKeys> per;
  std::array<int, kFacadeKeys> best_lights{};
  std::vector<double> wall_margins;  // every lit wall's first / last column margins (pooled)
  std::vector<double> wall_spacings, wall_widths;
  for (int r : regions.major) {
    const auto ur = static_cast<std::size_t>(r);
    if (on[ur].empty()) continue;
    const RegionFrame& f = frames[ur];
    const int key = keys[ur];
    const bool wall = key < kRoofKey;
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
    const std::vector<double> ct = clusters(t, 0.75 * h);
    const int nrows = static_cast<int>(ct.size());
    std::vector<int> row_of(s.size(), 0);
    std::vector<std::vector<double>> row_s(ct.size());
    for (std::size_t q = 0; q < t.size(); ++q) {
      int j = 0;
      for (int c = 1; c < nrows; ++c)
        if (std::abs(t[q] - ct[static_cast<std::size_t>(c)]) <
            std::abs(t[q] - ct[static_cast<std::size_t>(j)]))
          j = c;
      row_of[q] = j;
      row_s[static_cast<std::size_t>(j)].push_back(s[q]);
    }
    const double k_up = std::max(f.t.dot(m.up), 1e-6);  // world height per unit of t
    const double height0 = f.origin.dot(m.up);
    int ground = -1, top = -1;
    if (wall) {
      auto signature = [&](int j) {
        const std::vector<double> c = clusters(row_s[static_cast<std::size_t>(j)], 0.75 * h);
        bool reg = true;
        int slots = 1;
        return std::make_pair(static_cast<int>(c.size()), spacing_of(c, reg, slots));
      };
      auto differs = [&](int a, int b) {
        const auto [na, sa] = signature(a);
        const auto [nb, sb] = signature(b);
        if (std::abs(na - nb) >= 2 || ((sa > 0) != (sb > 0))) return true;
        return sa > 0 && sb > 0 && std::abs(sa - sb) > 0.2 * std::max(sa, sb);
      };
      auto gap = [&](int j) {
        return ct[static_cast<std::size_t>(j + 1)] - ct[static_cast<std::size_t>(j)];
      };
      const bool at_ground = height0 + f.t0 * k_up - base < 1.5 * h;
      if (at_ground && nrows >= 2) {
        std::vector<double> rest;
        for (int j = 1; j + 1 < nrows; ++j) rest.push_back(gap(j));
        const double ref = rest.empty() ? gap(0) : median(rest);
        if (differs(0, 1) || std::abs(gap(0) - ref) > 0.25 * ref) ground = 0;
      }
      const int lo = ground + 1, remaining = nrows - lo;
      if (remaining >= 2) {
        const int last = nrows - 1;
        std::vector<double> rest;
        for (int j = lo; j + 1 < last; ++j) rest.push_back(gap(j));
        const double ref = rest.empty() ? gap(last - 1) : median(rest);
        if (differs(last, last - 1) || std::abs(gap(last - 1) - ref) > 0.25 * ref ||
            f.t1 - ct[static_cast<std::size_t>(last)] < 0.2 * gap(last - 1))
          top = last;
      } else if (remaining == 1) {
        const double mt = f.t1 - ct[static_cast<std::size_t>(lo)];
        const double mb = ct[static_cast<std::size_t>(lo)] - f.t0;
        if (mt < mb && mt < 0.35 * (f.t1 - f.t0)) top = lo;
      }
      // The ground and top rows' own lattices.
      auto learn_row = [&](int j, RowObs& obs, bool is_top) {
        const std::vector<double> c = clusters(row_s[static_cast<std::size_t>(j)], 0.75 * h);
        bool reg = true;
        int slots = 1;
        const double sp = spacing_of(c, reg, slots);
        if (!reg) m.lattice_like = false;
        if (sp > 0) obs.ss.push_back(sp);
        obs.s0.push_back(c.front() - f.s0);
        obs.s1.push_back(f.s1 - c.back());
        obs.width.push_back(f.s1 - f.s0);
        if (is_top) {
          obs.offset.push_back(f.t1 - ct[static_cast<std::size_t>(j)]);
          if (j > 0) obs.gap.push_back(gap(j - 1));
        } else {
          obs.offset.push_back(height0 + ct[static_cast<std::size_t>(j)] * k_up - base);
        }
        ++obs.votes;
        if (c.size() == 2 && std::max(c.front() - f.s0, f.s1 - c.back()) < 0.2 * (c[1] - c[0]))
          ++obs.edge_votes;
        const int n = static_cast<int>(row_s[static_cast<std::size_t>(j)].size());
        FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
        FacadeRow& row = is_top ? L.top : L.ground;
        if (n > obs.best) {
          obs.best = n;
          row.slots_s = slots;
          row.mask.assign(static_cast<std::size_t>(slots), 0);
          for (double x : row_s[static_cast<std::size_t>(j)]) {
            const int a = sp > 0 ? static_cast<int>(std::lround((x - c.front()) / sp)) : 0;
            if (a >= 0 && a < slots) row.mask[static_cast<std::size_t>(a)] = 1;
          }
        }
      };
      PerKind& k = per[static_cast<std::size_t>(key)];
      if (ground >= 0) learn_row(ground, k.ground, false);
      if (top >= 0) learn_row(top, k.top, true);
    }
    // The regular rows.
    const int first = ground + 1, last = top >= 0 ? top - 1 : nrows - 1;
    FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
    m.lattice[static_cast<std::size_t>(key)].lights += static_cast<int>(on[ur].size());
    if (first > last) continue;
    std::vector<double> ms, mt;
    for (std::size_t q = 0; q < s.size(); ++q)
      if (row_of[q] >= first && row_of[q] <= last) {
        ms.push_back(s[q]);
        mt.push_back(t[q]);
      }
    const std::vector<double> cs = clusters(ms, 0.75 * h);
    const std::vector<double> cmt(ct.begin() + first, ct.begin() + last + 1);
    bool regular = true;
    PerKind& k = per[static_cast<std::size_t>(key)];
    ++k.main_regions;
    int slots_s = 1, slots_t = 1;
    const double sps = spacing_of(cs, regular, slots_s), spt = spacing_of(cmt, regular, slots_t);
    if (!regular) m.lattice_like = false;
    if (sps > 0) k.ss.push_back(sps);
    if (spt > 0) k.st.push_back(spt);
    k.s0.push_back(cs.front() - f.s0);
    {
      const double mid_s = middle_along(shell, f.s, f.origin);
      for (double c : cs) k.cols.push_back(c - mid_s);
      k.col_margin.push_back(std::min(cs.front() - f.s0, f.s1 - cs.back()));
      if (!wall) {
        const double mid_t = middle_along(shell, f.t, f.origin);
        for (double c : cmt) k.rows.push_back(c - mid_t);
        k.row_margin.push_back(std::min(cmt.front() - f.t0, f.t1 - cmt.back()));
      }
    }
    k.s1.push_back(f.s1 - cs.back());
    if (wall) {
      wall_margins.push_back(cs.front() - f.s0);
      wall_margins.push_back(f.s1 - cs.back());
      wall_widths.push_back(f.s1 - f.s0);
      if (sps > 0) wall_spacings.push_back(sps);
    }
    ++k.votes;
    if (cs.size() == 2 && std::max(cs.front() - f.s0, f.s1 - cs.back()) < 0.2 * (cs[1] - cs[0]))
      ++k.edge_votes;
    // Walls: the first regular row's height above the building's base (floors go on across
    // setbacks); roofs and undersides: its distance from the region's lower edge.
    k.t0.push_back(wall ? height0 + cmt.front() * k_up - base : cmt.front() - f.t0);
    k.t1.push_back(f.t1 - cmt.back());
    k.fill.push_back(static_cast<double>(ms.size()) / static_cast<double>(slots_s * slots_t));
    const double box = std::max(f.s1 - f.s0, h) * std::max(f.t1 - f.t0, h);
    const bool first_lit = best_lights[static_cast<std::size_t>(key)] == 0;
    L.min_lit_area = first_lit ? box : std::min(L.min_lit_area, box);
    L.min_lit_s = first_lit ? f.s1 - f.s0 : std::min(L.min_lit_s, f.s1 - f.s0);
    L.min_lit_t = first_lit ? f.t1 - f.t0 : std::min(L.min_lit_t, f.t1 - f.t0);
    if (static_cast<int>(ms.size()) > best_lights[static_cast<std::size_t>(key)]) {
      best_lights[static_cast<std::size_t>(key)] = static_cast<int>(ms.size());
      L.slots_s = slots_s;
      L.slots_t = slots_t;
      L.mask.assign(static_cast<std::size_t>(slots_s * slots_t), 0);
      for (std::size_t q = 0; q < ms.size(); ++q) {
        const int a = sps > 0 ? static_cast<int>(std::lround((ms[q] - cs.front()) / sps)) : 0;
        const int b = spt > 0 ? static_cast<int>(std::lround((mt[q] - cmt.front()) / spt)) : 0;
        if (a >= 0 && a < slots_s && b >= 0 && b < slots_t)
          L.mask[static_cast<std::size_t>(a + slots_s * b)] = 1;
      }
    }
  }
  // Margins are a lower bound (as many columns as fit, centred) unless walls of different widths
  // show one fixed inset (least_margin_range).  The wall rows' kinds (regular, ground, top) pooled
  // over the facings: where their ranges meet, one least margin serves them all (the edge
  // clearance of the building's walls), taken at the smallest of their spacings, so a row of few
  // lights on the walls (doors 4 m apart) is told its margin by the rows of many (windows).
  enum { kRegularRows = 0, kGroundRows = 1, kTopRows = 2 };
  std::array<std::optional<MarginRange>, 3> ranges;
  ranges[kRegularRows] = least_margin_range(wall_margins, wall_widths, median(wall_spacings), h);
  for (int which = kGroundRows; which <= kTopRows; ++which) {
    std::vector<double> pooled, widths, spacings;
    int edge_votes = 0, votes = 0;
    for (int w = kWallSector0; w < kWallSector0 + 4; ++w) {
      const PerKind& k = per[static_cast<std::size_t>(w)];
      const RowObs& o = which == kGroundRows ? k.ground : k.top;
      pooled.insert(pooled.end(), o.s0.begin(), o.s0.end());
      pooled.insert(pooled.end(), o.s1.begin(), o.s1.end());
      widths.insert(widths.end(), o.width.begin(), o.width.end());
      spacings.insert(spacings.end(), o.ss.begin(), o.ss.end());
      edge_votes += o.edge_votes;
      votes += o.votes;
    }
    if (2 * edge_votes <= votes)
      ranges[static_cast<std::size_t>(which)] =
          least_margin_range(pooled, widths, median(spacings), h);
  }
  std::optional<double> shared;
  {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity(), spacing = hi;
    int n = 0;
    for (const std::optional<MarginRange>& r : ranges)
      if (r) {
        lo = std::max(lo, r->lo);
        hi = std::min(hi, r->hi);
        spacing = std::min(spacing, r->spacing);
        ++n;
      }
    if (n > 1 && lo <= hi) shared = least_margin_in(MarginRange{lo, hi, spacing}, spacing);
  }
  auto wall_least_of = [&](int which, double spacing) -> std::optional<double> {
    const std::optional<MarginRange>& r = ranges[static_cast<std::size_t>(which)];
    if (!r) return std::nullopt;
    return shared ? *shared : least_margin_in(*r, spacing);
  };
  const std::optional<double> wall_least =
      ranges[kRegularRows] ? wall_least_of(kRegularRows, ranges[kRegularRows]->spacing)
                           : std::nullopt;
  // A fixed inset is the walls' one clearance from their edges: every facing takes the smallest
  // margin seen on any lit wall, the rest of each wall's margin being its whole count's remainder
  // (a 2.5 m lattice shows 1.00 m on 12 m walls and 1.25 m on 10 m walls; a 6 m wall facing like
  // the 10 m ones took 1.25 m and two columns for three).
  std::optional<double> fixed_inset;
  if (!ranges[kRegularRows] && !wall_margins.empty())
    fixed_inset = *std::min_element(wall_margins.begin(), wall_margins.end());
  for (int key = 0; key < kFacadeKeys; ++key) {
    FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
    const PerKind& k = per[static_cast<std::size_t>(key)];
    L.lit = L.lights > 0;
    if (!L.lit) continue;
    // Ground and top rows' margins: a lower bound too when they differ from wall to wall.
    auto finish_row = [&](RowObs PerKind::*which, FacadeRow FacadeLattice::*row_of_lattice) {
      const RowObs& obs = k.*which;
      FacadeRow& row = L.*row_of_lattice;
      if (obs.votes == 0) return;
      row.present = true;
      row.offset = median(obs.offset);
      row.gap = median(obs.gap);
      row.spacing_s = median(obs.ss);
      row.margin_s0 = median(obs.s0);
      row.margin_s1 = median(obs.s1);
      row.edge = 2 * obs.edge_votes > obs.votes;
      if (!row.edge) {
        const int kind = which == &PerKind::ground ? kGroundRows : kTopRows;
        if (const std::optional<double> least = wall_least_of(kind, row.spacing_s)) {
          row.margin_s0 = row.margin_s1 = *least;
          row.margin_bound = true;
        }
      }
    };
    finish_row(&PerKind::ground, &FacadeLattice::ground);
    finish_row(&PerKind::top, &FacadeLattice::top);
    L.rows = k.main_regions > 0;
    if (!L.rows) continue;
    L.spacing_s = median(k.ss);
    L.spacing_t = median(k.st);
    L.margin_s0 = median(k.s0);
    L.margin_s1 = median(k.s1);
    L.edge = 2 * k.edge_votes > k.votes;
    if (key < kRoofKey && wall_least && !L.edge) {
      L.margin_s0 = L.margin_s1 = *wall_least;
      L.margin_bound = true;
    } else if (key < kRoofKey && fixed_inset && !L.edge) {
      L.margin_s0 = L.margin_s1 = *fixed_inset;
    }
    // A wall's regular rows are one lattice of floors from the building's base: a region whose
    // lit rows start higher (a crypt's entablature above its recessed front wall, a setback's
    // upper walls) shows a floor of that lattice, so each first-row height is taken down by
    // whole row spacings to the lowest one's before the median (their median mixed the floors:
    // 2.66 m for rows at 1.06 m and 4.26 m, and the lowest rows were lost).
    std::vector<double> t0 = k.t0;
    if (key < kRoofKey && L.spacing_t > 0 && !t0.empty()) {
      const double lowest = *std::min_element(t0.begin(), t0.end());
      for (double& x : t0) x -= L.spacing_t * std::round((x - lowest) / L.spacing_t);
    }
    L.margin_t0 = median(t0);
    L.margin_t1 = median(k.t1);
    L.fill = median(k.fill);
    if (L.fill < 0.3 && !L.edge) m.lattice_like = false;
    if (!L.edge && k.main_regions >= 2 && lattice_phase(k.cols, L.spacing_s, h, L.phase_s) &&
        (key < kRoofKey || lattice_phase(k.rows, L.spacing_t, h, L.phase_t))) {
      L.aligned = true;
      L.least_margin_s = *std::min_element(k.col_margin.begin(), k.col_margin.end());
      if (key >= kRoofKey)
        L.least_margin_t = *std::min_element(k.row_margin.begin(), k.row_margin.end());
    }
  }
  return m;
}

std::optional<FacadeLightModel> facade_model(const VoxelShell& shell, const MatrixX3d& lights,
                                             const Vector3d& up, bool choose_reading) {
  const FacadeRegions regions = facade_regions(shell, up);
  if (!is_building(regions, static_cast<int>(shell.centers.rows())) || !is_upright(regions, up))
    return std::nullopt;
  FacadeLightModel model = learn_facade_lights(shell, regions, lights, up);
  if (!model.lattice_like ||
      static_cast<double>(model.sources.size()) < 0.8 * static_cast<double>(lights.rows()))
    return std::nullopt;
  // Centred on each region, or on the building-wide lattice: the reading that lays the
  // example's own lights back (lights within a quarter of their least spacing found, less those
  // laid on none), centring where they tie.
  bool any_aligned = false;
  for (const FacadeLattice& L : model.lattice) any_aligned |= L.lit && L.aligned;
  if (choose_reading && any_aligned && lights.rows() <= kSelfCheckLights) {
    double least = std::numeric_limits<double>::infinity();
    for (int a = 0; a < lights.rows(); ++a)
      for (int b = a + 1; b < lights.rows(); ++b)
        least = std::min(least, (lights.row(a) - lights.row(b)).norm());
    const double radius = 0.25 * least;
    auto score = [&](const Placements& laid) {
      std::vector<char> found(static_cast<std::size_t>(lights.rows()), 0);
      int stray = 0;
      for (int q = 0; q < laid.size(); ++q) {
        bool hit = false;
        for (int a = 0; a < lights.rows(); ++a)
          if ((laid.positions.row(q) - lights.row(a)).norm() <= radius) {
            found[static_cast<std::size_t>(a)] = 1;
            hit = true;
          }
        stray += hit ? 0 : 1;
      }
      return std::count(found.begin(), found.end(), 1) - stray;
    };
    const long centred = score(lay_facade_lights(model, shell, regions, Matrix3d::Identity()));
    if (centred < lights.rows()) {  // centring lays every light back: nothing to choose
      model.aligned = true;
      const long aligned = score(lay_facade_lights(model, shell, regions, Matrix3d::Identity()));
      model.aligned = aligned > centred;
    }
  }
  return model;
}

bool lays_as_facades(const TriangleMesh& mesh, const MatrixX3d& lights, double voxel_size,
                     const Vector3d& up) {
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    throw std::invalid_argument("facade lattice: the voxel size must be finite and > 0");
  if (lights.rows() == 0 || mesh.F.rows() == 0) return false;
  const VoxelShell shell = voxelize_shell(mesh, voxel_size);
  if (shell.centers.rows() == 0) return false;
  const std::optional<FacadeLightModel> model = facade_model(shell, lights, up, false);
  if (!model) return false;
  // Lit wall facings, and a roof or underside lit as a 2-D lattice (a row of lights above a
  // facade's top edge is not one).  A region counts from kMinFacadeLights lights on: fewer,
  // e.g. a dozen lights scattered at random over a box-like prop (a lantern, a gravestone),
  // fit some lattice on every facing and are better kept in place by the MST.
  constexpr int kMinFacadeLights = 4;
  int lit = 0;
  for (int key = 0; key < kFacadeKeys; ++key) {
    const FacadeLattice& L = model->lattice[static_cast<std::size_t>(key)];
    if (L.lit && L.lights >= kMinFacadeLights &&
        (key < kRoofKey || (L.spacing_s > 0 && L.spacing_t > 0)))
      ++lit;
  }
  return lit >= 2;
}

namespace {

/// lay_facade_lights with the building-wide lattices (FacadeLightModel::aligned) moved by
/// `half` (0 or 1/2 of a spacing, along s and t); adds the area of the regions it lays lattices
/// on (voxels x h^2 / 1.7, as FacadeLattice::area) to lit_area.
Placements lay_lattices(const FacadeLightModel& m, const VoxelShell& shell,
                        const FacadeRegions& regions, const Matrix3d& to_example,
                        const Eigen::Vector2d& half, double& lit_area) {
  const double h = shell.voxel_size;
  const Vector3d up = (to_example.transpose() * m.up).normalized();
  const Vector3d ref_s = target_reference_s(regions, up, m, to_example);
  double base = std::numeric_limits<double>::infinity();
  for (int v = 0; v < shell.centers.rows(); ++v)
    base = std::min(base, shell.closest_point.row(v).dot(up));
  // Pooled wall lattice, for sectors the example has no wall in.
  int pooled = -1;
  for (int key = kWallSector0; key < kWallSector0 + 4; ++key)
    if (m.lattice[static_cast<std::size_t>(key)].lit &&
        (pooled < 0 || m.lattice[static_cast<std::size_t>(key)].lights >
                           m.lattice[static_cast<std::size_t>(pooled)].lights))
      pooled = key;
  // A strip too small for lights is judged against the smallest lit wall of any facing: a wall's
  // size is no property of its facing, and a 45-degree facet falls to either sector beside it
  // (a chamfered corner's 2.8 m facet was lit under a 10 m wall's sector and left dark under a
  // 12 m wall's, a quarter of which it is not).
  struct LitSize {
    double area = 0, s = 0, t = 0;
  };
  LitSize wall_least_lit;
  bool any_wall = false;
  for (int key = kWallSector0; key < kWallSector0 + 4; ++key) {
    const FacadeLattice& W = m.lattice[static_cast<std::size_t>(key)];
    if (!W.lit || !W.rows) continue;  // min_lit_* are the regular rows' regions'
    if (!any_wall || W.min_lit_area < wall_least_lit.area) wall_least_lit.area = W.min_lit_area;
    if (!any_wall || W.min_lit_s < wall_least_lit.s) wall_least_lit.s = W.min_lit_s;
    if (!any_wall || W.min_lit_t < wall_least_lit.t) wall_least_lit.t = W.min_lit_t;
    any_wall = true;
  }
  const detail::SynthVoxelLookup lookup(shell);
  std::vector<char> used(static_cast<std::size_t>(shell.centers.rows()), 0);
  std::vector<int> voxels, sources;
  std::vector<Vector3d> points;
  for (int r : regions.major) {
    const FacadeRegion& reg = regions.regions[static_cast<std::size_t>(r)];
    const Vector3d n_ex = to_example * reg.normal;
    int key = key_of(reg, n_ex, m);
    if (key < kRoofKey) {
      // A wall facing halfway between a lit and an unlit facing of the example (within 10
      // degrees of their sectors' boundary) is left dark: the example does not say which it is
      // (an octagon's 45-degree facets from one lit facing).
      auto lit = [&](int sector) {
        const FacadeLattice& S = m.lattice[static_cast<std::size_t>(kWallSector0 + sector)];
        return S.present ? S.lit : pooled >= 0;
      };
      const double rel = sector_position(n_ex, m);
      const double frac = rel - std::floor(rel);
      const int below = ((static_cast<int>(std::floor(rel)) % 4) + 4) % 4;
      if (std::abs(frac - 0.5) < 1.0 / 9.0 && lit(below) != lit((below + 1) % 4)) continue;
      if (!m.lattice[static_cast<std::size_t>(key)].present) key = pooled;
    }
    if (key < 0) continue;
    const FacadeLattice& L = m.lattice[static_cast<std::size_t>(key)];
    if (!L.lit) continue;
    const RegionFrame f = region_frame(shell, lookup, reg, up, ref_s);
    const bool wall = key < kRoofKey;
    const LitSize least =
        wall && any_wall ? wall_least_lit : LitSize{L.min_lit_area, L.min_lit_s, L.min_lit_t};
    if (std::max(f.s1 - f.s0, h) * std::max(f.t1 - f.t0, h) < 0.25 * least.area &&
        (f.s1 - f.s0 < 0.25 * least.s || f.t1 - f.t0 < 0.25 * least.t))
      continue;
    lit_area += static_cast<double>(reg.voxels.size()) * h * h / 1.7;
    // The surface a light needs around it: kEdgeReach x h, but no more than half the example's
    // smallest margin (a coarse grid's corner windows lie about a voxel from the edges).
    double smallest = L.rows ? std::min({L.margin_s0, L.margin_s1, L.margin_t0, L.margin_t1})
                             : std::numeric_limits<double>::infinity();
    for (const FacadeRow* row : {&L.ground, &L.top})
      if (row->present) smallest = std::min({smallest, row->margin_s0, row->margin_s1});
    if (L.top.present) smallest = std::min(smallest, L.top.offset);
    if (m.aligned && L.aligned && L.rows)  // its least margins: the example's lights by an edge
      smallest =
          std::min({smallest, L.least_margin_s, key < kRoofKey ? smallest : L.least_margin_t});
    const double reach = std::clamp(0.5 * smallest, 0.0, kEdgeReach * h);
    // Ledges and undersides nearer than h (2 h for a top row's undersides) drop a lattice point,
    // but never nearer than the example's own lights stand to one (a tenth below that).
    const double ledge_reach = std::min(h, 0.9 * m.ledge_clearance);
    const double underside_reach = std::min(2.0 * h, 0.9 * m.underside_clearance);

    // ledge_test: a lattice point within h of a horizontal surface is dropped (under a window
    // box's ledge); on a top row only within 2 h of an underside (an awning, an eave), since the
    // example keeps its top row that near the roof edge.
    auto place = [&](double s, double t, bool ledge_test = true) {
      const Vector3d p = f.origin + s * f.s + t * f.t;
      int best = -1;
      double best_cost = std::numeric_limits<double>::infinity();
      Vector3d best_at = p;
      bool ledge = false;  // a wall point within h of a horizontal surface (under a ledge)
      for (int v : lookup.within(p, 2.0 * h)) {
        const Vector3d nv = shell.normal.row(v).transpose();
        const double to_v = (p - shell.closest_point.row(v).transpose()).norm();
        if (wall && (ledge_test ? std::abs(nv.dot(up)) >= 0.5 && to_v < ledge_reach
                                : nv.dot(up) <= -0.5 && to_v < underside_reach))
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
      if (ledge || best < 0 || used[static_cast<std::size_t>(best)]) return;
      if (!surrounded(shell, lookup, f, best_at, reach)) return;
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
      if (source < 0) return;
      voxels.push_back(best);
      sources.push_back(source);
      points.push_back(best_at);
    };
    // Columns of one row: centred at the spacing, or one at each edge's margin.
    // A wall's run at height t: the s extent of its voxels' closest points near t, taken out to
    // the box's edges where it comes within 1.5 h of them; so a row on a gable end, a shed's side
    // or a hipped end is centred (and its edge columns put) on the wall as wide as it is there,
    // not on its box.  A row of windows or doors (rows of some height) takes the narrower of the
    // runs half a window's height above and below t (closest points within h / 2 of t +- that
    // half height); a top row (roof-edge lights: points) the run within h of t.  Lights are
    // points, so no example shows a window's height: it is taken as kWindowHeight x the row
    // spacing (at least 2 h; 2 h where there is one row), a prior.
    // Roofs and undersides take their box.
    const double half_window = 0.5 * std::max(2.0 * h, kWindowHeight * L.spacing_t);
    std::vector<Eigen::Vector2d> st_points;
    if (wall) {
      st_points.reserve(reg.voxels.size());
      for (int v : reg.voxels) {
        const Vector3d d = shell.closest_point.row(v).transpose() - f.origin;
        st_points.emplace_back(d.dot(f.s), d.dot(f.t));
      }
    }
    auto run_at = [&](double t, bool point) {
      std::pair<double, double> run(f.s0, f.s1);
      if (!wall) return run;
      constexpr double kInf = std::numeric_limits<double>::infinity();
      double lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf};  // below t, above t
      for (const Eigen::Vector2d& q : st_points) {
        const double dt = q.y() - t;
        if (point ? std::abs(dt) > h : std::abs(std::abs(dt) - half_window) > 0.5 * h) continue;
        for (int b = 0; b < 2; ++b)
          if (point || (b == 0) == (dt < 0.0)) {
            lo[b] = std::min(lo[b], q.x());
            hi[b] = std::max(hi[b], q.x());
          }
      }
      double a = kInf, z = -kInf;
      for (int b = 0; b < 2; ++b)
        if (lo[b] <= hi[b]) {
          a = a == kInf ? lo[b] : std::max(a, lo[b]);
          z = z == -kInf ? hi[b] : std::min(z, hi[b]);
        }
      if (!(a <= z)) return run;
      if (a - f.s0 >= 1.5 * h) run.first = a;
      if (f.s1 - z >= 1.5 * h) run.second = z;
      return run;
    };
    auto columns = [&](double t, bool point, double spacing, double m0, double m1, bool edge,
                       bool bound) {
      const auto [s0, s1] = run_at(t, point);
      if (!edge)
        return lattice_line(s0, s1, spacing, m0, m1, true, (bound ? 0.5 : 1.0) * h, !bound);
      std::vector<double> c;
      if (s1 - s0 - m0 - m1 >= h) c = {s0 + m0, s1 - m1};
      return c;
    };
    auto lay_row = [&](double t, const FacadeRow& row, bool ledge_test) {
      const std::vector<double> cols = columns(t, !ledge_test, row.spacing_s, row.margin_s0,
                                               row.margin_s1, row.edge, row.margin_bound);
      const int offset = (static_cast<int>(cols.size()) - row.slots_s) / 2;
      for (std::size_t i = 0; i < cols.size(); ++i) {
        const int ie = ((static_cast<int>(i) - offset) % row.slots_s + row.slots_s) % row.slots_s;
        if (row.mask[static_cast<std::size_t>(ie)]) place(cols[i], t, ledge_test);
      }
    };
    const double height0 = f.origin.dot(up);
    const double k_up = std::max(f.t.dot(up), 1e-6);
    const bool at_ground = height0 + f.t0 * k_up - base < 1.5 * h;
    double t_top = std::numeric_limits<double>::infinity(), top_gap = 0.0;
    if (wall && L.top.present) {
      t_top = f.t1 - L.top.offset;
      top_gap = L.top.gap;
      if (t_top >= f.t0 - h) lay_row(t_top, L.top, false);
    }
    double t_ground = -std::numeric_limits<double>::infinity();
    if (wall && L.ground.present && at_ground) {
      t_ground = (base + L.ground.offset - height0) / k_up;
      if (t_ground <= f.t1 + h && t_ground < t_top - 0.5 * top_gap)
        lay_row(t_ground, L.ground, true);
    }
    if (!L.rows) continue;
    // The building-wide lattice (FacadeLightModel::aligned): its points at least the example's
    // least margin inside the region's box (h / 2 slack), their mask slots counted from the
    // lattice's first point in the box.
    const bool aligned = m.aligned && L.aligned;
    auto aligned_line = [&](double lo, double hi, double mid, double phase, double spacing,
                            double margin) {
      std::vector<double> out;
      const double a = lo + margin - 0.5 * h, z = hi - margin + 0.5 * h;
      if (spacing <= 0) {
        if (mid + phase >= a && mid + phase <= z) out.push_back(mid + phase);
        return out;
      }
      for (double k = std::ceil((a - mid - phase) / spacing); mid + phase + k * spacing <= z; ++k)
        out.push_back(mid + phase + k * spacing);
      return out;
    };
    std::vector<double> rows;
    if (wall) {
      // Regular rows from the building's base, kept inside the region between its margins.
      const double lo = (base + L.margin_t0 - height0) / k_up;
      const double bottom = f.t0 + std::min(L.margin_t0, 0.1 * L.spacing_t) - 1.0 * h;
      const double top = f.t1 - L.margin_t1 + 1.0 * h;
      const double step = L.spacing_t > 0 ? L.spacing_t / k_up : 0.0;
      for (int j = 0;; ++j) {
        const double t = lo + j * step;
        if (t > top || (step == 0 && j > 0)) break;
        rows.push_back(t >= bottom && t < t_top - 0.5 * top_gap ? t : f.t0 - 1e9);
        if (step == 0) break;
      }
    } else if (aligned) {
      rows = aligned_line(f.t0, f.t1, middle_along(shell, f.t, f.origin),
                          L.phase_t + half.y() * L.spacing_t, L.spacing_t, L.least_margin_t);
    } else {
      rows = lattice_line(f.t0, f.t1, L.spacing_t, L.margin_t0, L.margin_t1, true, 1.0 * h);
    }
    const std::vector<double> aligned_cols =
        aligned ? aligned_line(f.s0, f.s1, middle_along(shell, f.s, f.origin),
                               L.phase_s + half.x() * L.spacing_s, L.spacing_s, L.least_margin_s)
                : std::vector<double>();
    for (std::size_t j = 0; j < rows.size(); ++j) {
      if (rows[j] < f.t0 - 1e8) continue;  // a floor below this region (a setback's upper walls)
      const std::vector<double> cols = aligned ? aligned_cols
                                               : columns(rows[j], false, L.spacing_s, L.margin_s0,
                                                         L.margin_s1, L.edge, L.margin_bound);
      const int offset = (static_cast<int>(cols.size()) - L.slots_s) / 2;
      for (std::size_t i = 0; i < cols.size(); ++i) {
        const int ie = ((static_cast<int>(i) - offset) % L.slots_s + L.slots_s) % L.slots_s;
        const int jj = static_cast<int>(j);
        const int je = jj < L.slots_t ? jj : (L.slots_t > 1 ? 1 + (jj - 1) % (L.slots_t - 1) : 0);
        if (!L.mask[static_cast<std::size_t>(ie + L.slots_s * je)]) continue;
        place(cols[i], rows[j]);
      }
    }
  }
  return copied_placements(voxels, points, sources);
}

}  // namespace

Placements lay_facade_lights(const FacadeLightModel& m, const VoxelShell& shell,
                             const FacadeRegions& regions, const Matrix3d& to_example) {
  if (regions.voxel_region.size() != shell.centers.rows())
    throw std::invalid_argument("facade lattice: the regions do not belong to this shell");
  double lit_area = 0.0;
  Placements best = lay_lattices(m, shell, regions, to_example, Eigen::Vector2d::Zero(), lit_area);
  if (!m.aligned) return best;
  // A building-wide lattice keeps the example's phase on the example, but on a target of other
  // proportions the phase is a half-spacing toss-up (a front 1.3x as wide takes four columns at
  // it, five at the other): the phase whose lights per m^2 of the lit kinds' regions come
  // nearest the example's (the example's phase where they tie).
  double example_lights = 0.0, example_area = 0.0;
  for (const FacadeLattice& L : m.lattice)
    if (L.lit) {
      example_lights += L.lights;
      example_area += L.area;
    }
  if (!(example_area > 0.0) || !(lit_area > 0.0)) return best;
  const double density = example_lights / example_area;
  auto off = [&](const Placements& p, double area) {
    return std::abs(std::log(std::max(p.size(), 1) / area / density));
  };
  double best_off = off(best, lit_area);
  for (const Eigen::Vector2d half :
       {Eigen::Vector2d(0.5, 0.0), Eigen::Vector2d(0.0, 0.5), Eigen::Vector2d(0.5, 0.5)}) {
    double area = 0.0;
    Placements p = lay_lattices(m, shell, regions, to_example, half, area);
    if (area > 0.0 && off(p, area) < best_off - 1e-9) {
      best_off = off(p, area);
      best = std::move(p);
    }
  }
  return best;
}

}  // namespace light_transfer

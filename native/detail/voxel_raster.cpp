// Exact shell rasterization: slabs of the lattice, columns along each triangle's steepest axis,
// each triangle clipped to the reach of its slab and column.
#include "detail/voxel_raster.h"

#include <openvdb/math/Proximity.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

namespace light_transfer::detail {
namespace {

using openvdb::math::Vec3d;

/// A triangle as the rasterizer needs it.
struct Triangle {
  Vec3d a, b, c;                 ///< world units.
  Vec3d lo, hi;                  ///< bounding box, voxel units.
  std::array<Vec3d, 3> corners;  ///< a, b, c in voxel units.
  Vec3d normal;                  ///< unit normal.
  int column = 2;                ///< axis (1 or 2) along which a slab's columns run.
  bool clip = false;             ///< clipped to each slab (wider than kClipWiderThan).
};

/// A point of one slab within the radius of one triangle.
struct Candidate {
  std::int32_t j, k, triangle;
  double d2;
};

/// A convex polygon, voxel units: a triangle cut by the two planes of a slab (at most 5 corners:
/// each plane adds at most one, the cut corners lying exactly on it).
struct Polygon {
  std::array<Vec3d, 5> corners;
  int size = 0;
};

/// Below this share of the unit normal on the column axis, columns take the clipped polygon's
/// whole range rather than the plane's interval (which would be longer).
constexpr double kSteepEnough = 0.05;
/// A triangle at most this many voxels across on both in-slab axes takes its box's ranges in
/// every slab (a constant work per slab: clipping would cost more than it saves); a wider one is
/// clipped to each slab's reach, so that a long one's work grows with its length, not its square.
constexpr double kClipWiderThan = 4.0;
/// Where the plane's interval of a column is longer than this (voxels), a clipped triangle's
/// columns also take the range of its part within the radius of their line.
constexpr double kLongPlaneInterval = 4.0;
/// A slab whose (j, k) box has at most this many cells keeps its nearest triangles in a dense
/// array (1.5 MB per thread); a larger one sorts its candidates.
constexpr std::int64_t kDenseCells = std::int64_t{1} << 17;

Triangle prepare(const MatrixX3d& V, const std::array<int, 3>& tri, double h) {
  Triangle t;
  const auto vec = [&](int i) { return Vec3d(V(i, 0), V(i, 1), V(i, 2)); };
  t.a = vec(tri[0]);
  t.b = vec(tri[1]);
  t.c = vec(tri[2]);
  t.corners = {t.a / h, t.b / h, t.c / h};
  for (int d = 0; d < 3; ++d) {
    t.lo[d] = std::min({t.a[d], t.b[d], t.c[d]}) / h;
    t.hi[d] = std::max({t.a[d], t.b[d], t.c[d]}) / h;
  }
  t.normal = (t.b - t.a).cross(t.c - t.a);
  t.normal.normalize();
  t.column = std::abs(t.normal[2]) >= std::abs(t.normal[1]) ? 2 : 1;
  t.clip = std::max(t.hi[1] - t.lo[1], t.hi[2] - t.lo[2]) > kClipWiderThan;
  return t;
}

/// The part of `in` on the side of the plane p[axis] = bound where sign * (p[axis] - bound) <= 0
/// (Sutherland-Hodgman).  A cut corner lies on its edge, exactly on the plane, its other
/// coordinates within the edge's range up to rounding, which the radius' padding covers.
Polygon clip_side(const Polygon& in, int axis, double bound, double sign) {
  Polygon out;
  for (int q = 0; q < in.size; ++q) {
    const Vec3d& p0 = in.corners[static_cast<std::size_t>(q)];
    const Vec3d& p1 = in.corners[static_cast<std::size_t>((q + 1) % in.size)];
    const bool in0 = sign * (p0[axis] - bound) <= 0.0, in1 = sign * (p1[axis] - bound) <= 0.0;
    // At most two sign changes around a triangle, and a cut corner is inside the second plane:
    // never more corners than the array holds.
    if (out.size == static_cast<int>(out.corners.size())) break;
    if (in0) out.corners[static_cast<std::size_t>(out.size++)] = p0;
    if (in0 != in1 && out.size < static_cast<int>(out.corners.size())) {
      const double f = (bound - p0[axis]) / (p1[axis] - p0[axis]);  // in [0, 1]: opposite sides
      Vec3d cut = p0 + (p1 - p0) * f;
      cut[axis] = bound;
      out.corners[static_cast<std::size_t>(out.size++)] = cut;
    }
  }
  return out;
}

/// The part of t within `radius` of the plane x = i, the only part a point of slab i can be
/// within the radius of.
Polygon slab_polygon(const Triangle& t, double x, double radius) {
  Polygon p;
  p.size = 3;
  std::copy(t.corners.begin(), t.corners.end(), p.corners.begin());
  return clip_side(clip_side(p, 0, x - radius, -1.0), 0, x + radius, 1.0);
}

/// The lattice range [first, last] (empty: first > last) within `radius` of the part of p with
/// lo <= q[cut] <= hi, on `axis`: the range of p's edges clipped to that band, whose ends are the
/// band part's corners.
std::pair<std::int64_t, std::int64_t> grown_range(
    const Polygon& p, int axis, double radius, int cut = 0,
    double lo = -std::numeric_limits<double>::infinity(),
    double hi = std::numeric_limits<double>::infinity()) {
  double least = std::numeric_limits<double>::infinity(), most = -least;
  for (int q = 0; q < p.size; ++q) {
    const Vec3d& p0 = p.corners[static_cast<std::size_t>(q)];
    const Vec3d& p1 = p.corners[static_cast<std::size_t>((q + 1) % p.size)];
    double f0 = 0.0, f1 = 1.0;  // the edge's part within the band, as fractions of it
    const double run = p1[cut] - p0[cut];
    if (run == 0.0) {
      if (!(p0[cut] >= lo && p0[cut] <= hi)) continue;
    } else {
      double fa = (lo - p0[cut]) / run, fb = (hi - p0[cut]) / run;
      if (fa > fb) std::swap(fa, fb);
      f0 = std::max(f0, fa);
      f1 = std::min(f1, fb);
      if (f0 > f1) continue;
    }
    for (const double f : {f0, f1}) {
      const double v = f == 0.0   ? p0[axis]
                       : f == 1.0 ? p1[axis]
                                  : p0[axis] + (p1[axis] - p0[axis]) * f;
      least = std::min(least, v);
      most = std::max(most, v);
    }
  }
  if (!(least <= most)) return {1, 0};
  return {static_cast<std::int64_t>(std::ceil(least - radius)),
          static_cast<std::int64_t>(std::floor(most + radius))};
}

/// Triangle t's reach in slab x: its part there (clipped triangles only) and the lattice ranges
/// on the two in-slab axes within the radius of that part (of t's box when not clipped).
struct SlabReach {
  Polygon part;
  std::array<std::pair<std::int64_t, std::int64_t>, 3> range{};  // [1] and [2]
};

SlabReach slab_reach(const Triangle& t, double x, double radius) {
  SlabReach r;
  if (t.clip) r.part = slab_polygon(t, x, radius);
  for (int d = 1; d < 3; ++d) {
    r.range[static_cast<std::size_t>(d)] =
        t.clip ? grown_range(r.part, d, radius)
               : std::pair{static_cast<std::int64_t>(std::ceil(t.lo[d] - radius)),
                           static_cast<std::int64_t>(std::floor(t.hi[d] + radius))};
  }
  return r;
}

/// The candidates of slab i from triangle t: every lattice point of the slab within the radius
/// (voxel units, padded) of t, tested exactly; emit(j, k, d2) for each; `tests` counts the tests.
/// A point within the radius of t is within it of t's part in the slab's reach (slab_polygon),
/// and of that part's piece within the radius of its o line.  A clipped t's o range is its part's,
/// grown by the radius, and each o line takes the c range of its piece where the plane's interval
/// is long or missing (the plane nearly parallel to c); every line's range is cut to the plane's
/// interval where the plane is steep along c.  The work is then about the points within the
/// radius of t, whatever t's shape (a needle along any direction walks a few points per voxel of
/// its length).
template <class Emit>
void slab_candidates(const Triangle& t, std::int32_t i, double h, double radius, double max_d2,
                     std::uint64_t& tests, const Emit& emit) {
  const int c = t.column, o = 3 - c;  // column axis and the other in-slab axis
  const auto first = [](double v) { return static_cast<std::int64_t>(std::ceil(v)); };
  const auto last = [](double v) { return static_cast<std::int64_t>(std::floor(v)); };
  const double x = static_cast<double>(i);
  const SlabReach reach = slab_reach(t, x, radius);
  const auto [o0, o1] = reach.range[static_cast<std::size_t>(o)];
  const auto slab_c = reach.range[static_cast<std::size_t>(c)];
  const double nc = t.normal[c];
  const bool steep = std::abs(nc) >= kSteepEnough;
  const double half = radius / std::abs(nc);
  const bool per_line = t.clip && !(steep && 2.0 * half <= kLongPlaneInterval);
  const double along_x = t.normal[0] * (x - t.corners[0][0]);
  Vec3d p(x * h, 0.0, 0.0), uvw;
  for (std::int64_t ov = o0; ov <= o1; ++ov) {
    const double at = static_cast<double>(ov);
    auto [c0, c1] =
        per_line ? grown_range(reach.part, c, radius, o, at - radius, at + radius) : slab_c;
    if (steep) {  // |n . (P - A)| <= radius: an interval of the column
      const double mid = t.corners[0][c] - (along_x + t.normal[o] * (at - t.corners[0][o])) / nc;
      c0 = std::max(c0, first(mid - half));
      c1 = std::min(c1, last(mid + half));
    }
    p[o] = at * h;
    for (std::int64_t cv = c0; cv <= c1; ++cv) {
      p[c] = static_cast<double>(cv) * h;
      ++tests;
      const double d2 =
          (openvdb::math::closestPointOnTriangleToPoint(t.a, t.b, t.c, p, uvw) - p).lengthSqr();
      if (!(d2 <= max_d2)) continue;
      emit(static_cast<std::int32_t>(o == 1 ? ov : cv), static_cast<std::int32_t>(o == 1 ? cv : ov),
           d2);
    }
  }
}

}  // namespace

std::vector<ShellVoxel> rasterize_shell(const MatrixX3d& V,
                                        const std::vector<std::array<int, 3>>& tris, double h,
                                        double max_squared_distance,
                                        const ProgressCallback& progress, double fraction_lo,
                                        double fraction_hi, std::uint64_t* point_tests) {
  const std::string stage = "voxelize: distance field";
  report_progress(progress, fraction_lo, stage);
  const std::size_t n = tris.size();
  std::vector<Triangle> info(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t t = r.begin(); t != r.end(); ++t)
                        info[t] = prepare(V, tris[t], h);
                    });
  // The radius in voxels, padded so that rounding in the intervals never loses a point (each
  // point found is then tested exactly).
  double extent = 1.0;
  for (const Triangle& t : info)
    for (int d = 0; d < 3; ++d) extent = std::max({extent, std::abs(t.lo[d]), std::abs(t.hi[d])});
  const double radius = std::sqrt(max_squared_distance) / h + 1e-6 + 1e-12 * extent;

  // (slab, triangle) pairs, sorted: each slab's triangles in increasing id.
  constexpr std::int64_t kOffset = std::int64_t{1} << 31;
  std::vector<std::uint64_t> pairs;
  for (std::size_t t = 0; t < n; ++t) {
    const auto i0 = static_cast<std::int64_t>(std::ceil(info[t].lo[0] - radius));
    const auto i1 = static_cast<std::int64_t>(std::floor(info[t].hi[0] + radius));
    for (std::int64_t i = i0; i <= i1; ++i)
      pairs.push_back(static_cast<std::uint64_t>(i + kOffset) << 32 |
                      static_cast<std::uint64_t>(t));
  }
  tbb::parallel_sort(pairs.begin(), pairs.end());
  std::vector<std::size_t> slab_begin;  // start of each slab's run of pairs, then pairs.size()
  for (std::size_t p = 0; p < pairs.size(); ++p)
    if (p == 0 || (pairs[p] >> 32) != (pairs[p - 1] >> 32)) slab_begin.push_back(p);
  const std::size_t slabs = slab_begin.size();
  slab_begin.push_back(pairs.size());

  std::vector<std::vector<ShellVoxel>> found(slabs);
  struct Scratch {
    std::vector<Candidate> candidates;  // sparse slabs
    std::vector<double> d2;             // dense slabs: per (j, k) cell, the nearest so far
    std::vector<std::int32_t> nearest;
    std::uint64_t tests = 0;  // closest-point tests made
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  const auto run_slab = [&](std::size_t s) {
    Scratch& work = scratch.local();
    const auto i =
        static_cast<std::int32_t>(static_cast<std::int64_t>(pairs[slab_begin[s]] >> 32) - kOffset);
    const auto triangle_at = [&](std::size_t p) {
      return static_cast<std::int32_t>(pairs[p] & 0xffffffffu);
    };
    // The slab's (j, k) box: the union of its triangles' parts in its reach, grown.
    std::int64_t j0 = std::numeric_limits<std::int64_t>::max(), k0 = j0, j1 = -j0, k1 = -j0;
    for (std::size_t p = slab_begin[s]; p < slab_begin[s + 1]; ++p) {
      const SlabReach reach = slab_reach(info[static_cast<std::size_t>(triangle_at(p))],
                                         static_cast<double>(i), radius);
      const auto [jp0, jp1] = reach.range[1];
      const auto [kp0, kp1] = reach.range[2];
      if (jp0 > jp1 || kp0 > kp1) continue;
      j0 = std::min(j0, jp0);
      j1 = std::max(j1, jp1);
      k0 = std::min(k0, kp0);
      k1 = std::max(k1, kp1);
    }
    std::vector<ShellVoxel>& out = found[s];
    const std::int64_t nj = j1 - j0 + 1, nk = k1 - k0 + 1;
    if (nj > 0 && nk > 0 && nj * nk <= kDenseCells) {
      // Dense: the nearest per cell, triangles in increasing id (a tie keeps the lower id).
      const auto cells = static_cast<std::size_t>(nj * nk);
      work.d2.assign(cells, std::numeric_limits<double>::infinity());
      work.nearest.assign(cells, -1);
      for (std::size_t p = slab_begin[s]; p < slab_begin[s + 1]; ++p) {
        const std::int32_t t = triangle_at(p);
        slab_candidates(info[static_cast<std::size_t>(t)], i, h, radius, max_squared_distance,
                        work.tests, [&](std::int32_t j, std::int32_t k, double d2) {
                          const auto cell = static_cast<std::size_t>((j - j0) * nk + (k - k0));
                          if (d2 < work.d2[cell]) {
                            work.d2[cell] = d2;
                            work.nearest[cell] = t;
                          }
                        });
      }
      for (std::size_t cell = 0; cell < cells; ++cell)
        if (work.nearest[cell] >= 0)
          out.push_back({i, static_cast<std::int32_t>(j0 + static_cast<std::int64_t>(cell) / nk),
                         static_cast<std::int32_t>(k0 + static_cast<std::int64_t>(cell) % nk),
                         work.nearest[cell]});
      return;
    }
    // Sparse: every candidate, sorted; nearest first, exact ties to the lowest triangle id.
    std::vector<Candidate>& cand = work.candidates;
    cand.clear();
    for (std::size_t p = slab_begin[s]; p < slab_begin[s + 1]; ++p) {
      const std::int32_t t = triangle_at(p);
      slab_candidates(info[static_cast<std::size_t>(t)], i, h, radius, max_squared_distance,
                      work.tests, [&](std::int32_t j, std::int32_t k, double d2) {
                        cand.push_back({j, k, t, d2});
                      });
    }
    std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) {
      return std::tie(x.j, x.k, x.d2, x.triangle) < std::tie(y.j, y.k, y.d2, y.triangle);
    });
    for (std::size_t q = 0; q < cand.size(); ++q)
      if (q == 0 || cand[q].j != cand[q - 1].j || cand[q].k != cand[q - 1].k)
        out.push_back({i, cand[q].j, cand[q].k, cand[q].triangle});
  };
  // Chunks of slabs in parallel, progress (and a chance to cancel) between them.
  // Small enough that a cancel is seen within a few milliseconds on a large shell.
  const std::size_t chunk_pairs = std::max<std::size_t>(1 << 12, pairs.size() / 256);
  for (std::size_t s0 = 0; s0 < slabs;) {
    std::size_t s1 = s0 + 1;
    while (s1 < slabs && slab_begin[s1] - slab_begin[s0] < chunk_pairs) ++s1;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(s0, s1, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t s = r.begin(); s != r.end(); ++s) run_slab(s);
                      });
    report_progress(progress,
                    fraction_lo + (fraction_hi - fraction_lo) *
                                      static_cast<double>(slab_begin[s1]) /
                                      static_cast<double>(std::max<std::size_t>(1, pairs.size())),
                    stage);
    s0 = s1;
  }
  std::vector<std::uint64_t>().swap(pairs);
  if (point_tests != nullptr) {
    *point_tests = 0;
    for (const Scratch& work : scratch) *point_tests += work.tests;
  }
  std::size_t total = 0;
  for (const auto& f : found) total += f.size();
  std::vector<ShellVoxel> out;
  out.reserve(total);
  for (auto& f : found) {
    out.insert(out.end(), f.begin(), f.end());
    std::vector<ShellVoxel>().swap(f);
  }
  return out;
}

}  // namespace light_transfer::detail

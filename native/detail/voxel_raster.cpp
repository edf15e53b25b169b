// Exact shell rasterization: slabs of the lattice, columns along each triangle's steepest axis.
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

namespace light_transfer::detail {
namespace {

using openvdb::math::Vec3d;

/// A triangle as the rasterizer needs it.
struct Triangle {
  Vec3d a, b, c;   ///< world units.
  Vec3d lo, hi;    ///< bounding box, voxel units.
  Vec3d anchor;    ///< a, voxel units.
  Vec3d normal;    ///< unit normal.
  int column = 2;  ///< axis (1 or 2) along which a slab's columns run.
};

/// A point of one slab within the radius of one triangle.
struct Candidate {
  std::int32_t j, k, triangle;
  double d2;
};

/// Below this share of the unit normal on the column axis, columns take the box's whole range
/// rather than the plane's interval (which would be longer).
constexpr double kSteepEnough = 0.05;
/// A slab whose (j, k) box has at most this many cells keeps its nearest triangles in a dense
/// array (1.5 MB per thread); a larger one sorts its candidates.
constexpr std::int64_t kDenseCells = std::int64_t{1} << 17;

Triangle prepare(const MatrixX3d& V, const std::array<int, 3>& tri, double h) {
  Triangle t;
  const auto vec = [&](int i) { return Vec3d(V(i, 0), V(i, 1), V(i, 2)); };
  t.a = vec(tri[0]);
  t.b = vec(tri[1]);
  t.c = vec(tri[2]);
  for (int d = 0; d < 3; ++d) {
    t.lo[d] = std::min({t.a[d], t.b[d], t.c[d]}) / h;
    t.hi[d] = std::max({t.a[d], t.b[d], t.c[d]}) / h;
  }
  t.anchor = t.a / h;
  t.normal = (t.b - t.a).cross(t.c - t.a);
  t.normal.normalize();
  t.column = std::abs(t.normal[2]) >= std::abs(t.normal[1]) ? 2 : 1;
  return t;
}

/// The candidates of slab i from triangle t: every lattice point of the slab within the radius
/// (voxel units, padded) of t's plane and box, tested exactly; emit(j, k, d2) for each.
template <class Emit>
void slab_candidates(const Triangle& t, std::int32_t i, double h, double radius, double max_d2,
                     const Emit& emit) {
  const int c = t.column, o = 3 - c;  // column axis and the other in-slab axis
  const auto first = [](double v) { return static_cast<std::int64_t>(std::ceil(v)); };
  const auto last = [](double v) { return static_cast<std::int64_t>(std::floor(v)); };
  const std::int64_t o0 = first(t.lo[o] - radius), o1 = last(t.hi[o] + radius);
  const std::int64_t c0_box = first(t.lo[c] - radius), c1_box = last(t.hi[c] + radius);
  const double nc = t.normal[c];
  const bool steep = std::abs(nc) >= kSteepEnough;
  const double x = static_cast<double>(i);
  const double along_x = t.normal[0] * (x - t.anchor[0]);
  Vec3d p(x * h, 0.0, 0.0), uvw;
  for (std::int64_t ov = o0; ov <= o1; ++ov) {
    std::int64_t c0 = c0_box, c1 = c1_box;
    if (steep) {  // |n . (P - A)| <= radius: an interval of the column
      const double mid =
          t.anchor[c] - (along_x + t.normal[o] * (static_cast<double>(ov) - t.anchor[o])) / nc;
      const double half = radius / std::abs(nc);
      c0 = std::max(c0, first(mid - half));
      c1 = std::min(c1, last(mid + half));
    }
    p[o] = static_cast<double>(ov) * h;
    for (std::int64_t cv = c0; cv <= c1; ++cv) {
      p[c] = static_cast<double>(cv) * h;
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
                                        double fraction_hi) {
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
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  const auto run_slab = [&](std::size_t s) {
    Scratch& work = scratch.local();
    const auto i =
        static_cast<std::int32_t>(static_cast<std::int64_t>(pairs[slab_begin[s]] >> 32) - kOffset);
    const auto triangle_at = [&](std::size_t p) {
      return static_cast<std::int32_t>(pairs[p] & 0xffffffffu);
    };
    // The slab's (j, k) box: the union of its triangles' grown boxes.
    std::int64_t j0 = std::numeric_limits<std::int64_t>::max(), k0 = j0, j1 = -j0, k1 = -j0;
    for (std::size_t p = slab_begin[s]; p < slab_begin[s + 1]; ++p) {
      const Triangle& t = info[static_cast<std::size_t>(triangle_at(p))];
      j0 = std::min(j0, static_cast<std::int64_t>(std::ceil(t.lo[1] - radius)));
      k0 = std::min(k0, static_cast<std::int64_t>(std::ceil(t.lo[2] - radius)));
      j1 = std::max(j1, static_cast<std::int64_t>(std::floor(t.hi[1] + radius)));
      k1 = std::max(k1, static_cast<std::int64_t>(std::floor(t.hi[2] + radius)));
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
                        [&](std::int32_t j, std::int32_t k, double d2) {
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
                      [&](std::int32_t j, std::int32_t k, double d2) {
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

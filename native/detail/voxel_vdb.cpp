// OpenVDB part of the voxel shell: meshToVolume with the closest-polygon index grid.
#include "detail/voxel_vdb.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/util/NullInterrupter.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>

namespace light_transfer::detail {
namespace {

void initialize_openvdb_once() {
  static const bool initialized = [] {
    openvdb::initialize();
    return true;
  }();
  (void)initialized;
}

/// Forwards OpenVDB's interrupter calls (from any thread) to a ProgressCallback, at most one at a
/// time and about every 50 ms, and remembers a cancellation or an exception thrown by it.
class ProgressInterrupter final : public openvdb::util::NullInterrupter {
 public:
  ProgressInterrupter(const ProgressCallback& progress, double lo, double hi)
      : progress_(progress), lo_(lo), hi_(hi) {}

  bool wasInterrupted(int percent = -1) override {
    if (stop_.load(std::memory_order_relaxed)) return true;
    if (!progress_) return false;
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    const auto now = std::chrono::steady_clock::now();
    if (percent < 0 && now - last_ < std::chrono::milliseconds(50)) return false;
    last_ = now;
    if (percent >= 0) percent_ = std::clamp(percent, 0, 100);
    try {
      report_progress(progress_, lo_ + (hi_ - lo_) * percent_ / 100.0, "voxelize: distance field");
    } catch (...) {
      error_ = std::current_exception();
      stop_.store(true);
      return true;
    }
    return false;
  }

  /// Rethrows what stopped the conversion, if anything did.
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  const ProgressCallback& progress_;
  double lo_, hi_;
  int percent_ = 0;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_{};
  std::atomic<bool> stop_{false};
  std::exception_ptr error_;
};

}  // namespace

VoxelCandidates vdb_shell_candidates(const MatrixX3d& V,
                                     const std::vector<std::array<int, 3>>& tris, double voxel_size,
                                     double max_distance_voxels, const ProgressCallback& progress,
                                     double fraction_lo, double fraction_hi) {
  initialize_openvdb_once();
  using openvdb::Vec3I;
  using openvdb::Vec3s;

  // Index-space points (centre of voxel (i, j, k) at (i, j, k)), and only the vertices used.
  std::vector<Vec3s> points(static_cast<std::size_t>(V.rows()));
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, V.rows()),
                    [&](const tbb::blocked_range<Eigen::Index>& r) {
                      for (Eigen::Index i = r.begin(); i != r.end(); ++i)
                        points[static_cast<std::size_t>(i)] =
                            Vec3s(static_cast<float>(V(i, 0) / voxel_size),
                                  static_cast<float>(V(i, 1) / voxel_size),
                                  static_cast<float>(V(i, 2) / voxel_size));
                    });
  std::vector<Vec3I> triangles(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t)
    triangles[t] =
        Vec3I(static_cast<openvdb::Index32>(tris[t][0]), static_cast<openvdb::Index32>(tris[t][1]),
              static_cast<openvdb::Index32>(tris[t][2]));
  openvdb::tools::QuadAndTriangleDataAdapter<Vec3s, Vec3I> adapter(points, triangles);
  // The points are already in index space and only distances depend on the transform: a unit
  // transform keeps them in voxels, so that no voxel size is too small for OpenVDB (a scale
  // below ~2e-3 is "Non-zero scale values required", a float voxel size near 0 an empty grid).
  const auto transform = openvdb::math::Transform::createLinearTransform(1.0);

  openvdb::Int32Grid index_grid(static_cast<openvdb::Int32>(openvdb::util::INVALID_IDX));
  ProgressInterrupter interrupter(progress, fraction_lo, fraction_hi);
  // A band of 2 voxels keeps OpenVDB's exact first pass: every voxel within sqrt(3)/2 of a
  // triangle plus its 26 neighbours, each with its closest polygon.
  openvdb::FloatGrid::Ptr distance = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
      interrupter, adapter, *transform, 2.0f, 2.0f, openvdb::tools::UNSIGNED_DISTANCE_FIELD,
      &index_grid);
  interrupter.rethrow();
  report_progress(progress, fraction_hi, "voxelize: distance field");

  // Collect the voxels within max_distance_voxels (the distances are in voxels), leaf by leaf.
  const float max_voxels = static_cast<float>(max_distance_voxels);
  std::vector<const openvdb::FloatTree::LeafNodeType*> leaves;
  leaves.reserve(distance->tree().leafCount());
  distance->tree().getNodes(leaves);
  std::vector<std::vector<std::array<std::int32_t, 3>>> per_leaf(leaves.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size()),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t l = r.begin(); l != r.end(); ++l) {
                        for (auto it = leaves[l]->cbeginValueOn(); it; ++it) {
                          if (!(*it <= max_voxels)) continue;
                          const openvdb::Coord c = it.getCoord();
                          per_leaf[l].push_back({c.x(), c.y(), c.z()});
                        }
                      }
                    });
  VoxelCandidates out;
  std::size_t total = 0;
  for (const auto& p : per_leaf) total += p.size();
  out.ijk.reserve(total);
  for (auto& p : per_leaf) {
    out.ijk.insert(out.ijk.end(), p.begin(), p.end());
    std::vector<std::array<std::int32_t, 3>>().swap(p);
  }
  std::sort(out.ijk.begin(), out.ijk.end());

  // Candidate polygons: the closest polygon of the voxel and of its 26 neighbours (two passes,
  // count then fill, so that no per-voxel scratch is kept).
  const std::size_t n = out.ijk.size();
  const openvdb::Int32Tree& index_tree = index_grid.tree();
  const auto gather = [&](openvdb::tree::ValueAccessor<const openvdb::Int32Tree>& acc,
                          std::size_t v, std::array<std::int32_t, 27>& list) {
    const auto& c = out.ijk[v];
    int m = 0;
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const openvdb::Int32 id = acc.getValue(openvdb::Coord(c[0] + di, c[1] + dj, c[2] + dk));
          if (id < 0 || static_cast<std::size_t>(id) >= tris.size()) continue;
          if (std::find(list.begin(), list.begin() + m, id) != list.begin() + m) continue;
          list[static_cast<std::size_t>(m++)] = id;
        }
    std::sort(list.begin(), list.begin() + m);
    return m;
  };
  out.offsets.assign(n + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      openvdb::tree::ValueAccessor<const openvdb::Int32Tree> acc(index_tree);
                      std::array<std::int32_t, 27> list{};
                      for (std::size_t v = r.begin(); v != r.end(); ++v)
                        out.offsets[v + 1] = gather(acc, v, list);
                    });
  for (std::size_t v = 0; v < n; ++v) out.offsets[v + 1] += out.offsets[v];
  out.triangles.resize(static_cast<std::size_t>(out.offsets[n]));
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        openvdb::tree::ValueAccessor<const openvdb::Int32Tree> acc(index_tree);
        std::array<std::int32_t, 27> list{};
        for (std::size_t v = r.begin(); v != r.end(); ++v) {
          const int m = gather(acc, v, list);
          std::copy(list.begin(), list.begin() + m, out.triangles.begin() + out.offsets[v]);
        }
      });
  return out;
}

}  // namespace light_transfer::detail

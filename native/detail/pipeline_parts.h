// Helpers of the one-call pipeline: splitting meshes into parts and measuring light layouts.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "lights.h"
#include "transfer_lights.h"
#include "types.h"

namespace light_transfer::detail {

/// The faces of `mesh` with label l as a compact mesh of their own, for l in [0, count).
/// @param[out] faces  per part, the indices of its faces in `mesh`.
std::vector<TriangleMesh> split_parts(const TriangleMesh& mesh, const VectorXi& labels, int count,
                                      std::vector<std::vector<int>>* faces);

/// Light count, density and spacing figures of lights on a part of the given area.
PartFigures part_figures(const MatrixX3d& positions, double area);

/// The rows of a light set, in the order given.
Lights select_lights(const Lights& all, const std::vector<int>& rows);

/// Shell voxels shared by the jobs of one run: a job takes its estimate before it voxelizes and
/// gives it back when its shells are freed; a job waits while the others hold too much.  A job
/// asking for more than the whole budget runs when nothing else holds any (voxelize_shell then
/// fails with the budget's clear error if the shell really is that large).  Thread-safe.
class VoxelBudget {
 public:
  explicit VoxelBudget(std::int64_t total) : total_(total) {}
  /// Blocks until n fits beside what is held (or nothing is held), then takes it.
  void acquire(std::int64_t n);
  void release(std::int64_t n);
  std::int64_t total() const { return total_; }
  /// Most voxels held at once so far.
  std::int64_t peak() const;

 private:
  const std::int64_t total_;
  std::int64_t held_ = 0, peak_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable freed_;
};

/// Holds voxels of a VoxelBudget for a scope.
class BudgetHold {
 public:
  BudgetHold(VoxelBudget* budget, std::int64_t n) : budget_(budget), n_(n) {
    if (budget_) budget_->acquire(n_);
  }
  ~BudgetHold() {
    if (budget_) budget_->release(n_);
  }
  BudgetHold(const BudgetHold&) = delete;
  BudgetHold& operator=(const BudgetHold&) = delete;

 private:
  VoxelBudget* budget_;
  std::int64_t n_;
};

/// Shell voxels of a mesh of the given area at voxel size h, estimated before voxelizing from
/// the tube volume 2 r A (r = h sqrt(3) / 2) over h^3, with 30 % for folds: an upper estimate
/// on flat-walled parts, about right on curved ones.
std::int64_t estimate_shell_voxels(double area, double h);

/// Surface area of a mesh, world units^2.
double mesh_area(const TriangleMesh& mesh);

}  // namespace light_transfer::detail

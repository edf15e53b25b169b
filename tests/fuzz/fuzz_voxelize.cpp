// Shell voxelization (voxelize_shell) of small soups at any scale, with h from a resolution
// (voxel_size_for) or a raw float, under a small voxel budget.
#include <cmath>
#include <tuple>

#include "fuzz_common.h"
#include "voxel_shell.h"

namespace lt = light_transfer;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  const std::uint8_t mode = in.u8();
  const float raw_h = in.f32();
  const lt::TriangleMesh mesh =
      (mode & 1) ? fuzz::raw_mesh(in, 24, 32) : fuzz::grid_mesh(in, 24, 32);
  double h = 0.0;
  if (mode & 2) {
    h = raw_h;
  } else if (!fuzz::documented_errors_only(
                 [&] { h = lt::voxel_size_for(mesh.V, 1 + (mode >> 2) % 48); })) {
    return 0;
  }
  lt::VoxelShell shell;
  if (!fuzz::documented_errors_only([&] { shell = lt::voxelize_shell(mesh, h, 200'000); })) {
    return 0;
  }
  const auto n = shell.ijk.rows();
  fuzz::check(n > 0, "an empty shell");
  fuzz::check(shell.centers.rows() == n && shell.closest_face.size() == n &&
                  shell.closest_point.rows() == n && shell.normal.rows() == n,
              "sizes");
  const double reach = h * std::sqrt(3.0) / 2.0;
  for (Eigen::Index v = 0; v < n; ++v) {
    const int i = shell.ijk(v, 0), j = shell.ijk(v, 1), k = shell.ijk(v, 2);
    fuzz::check(shell.find(i, j, k) == v, "find disagrees");
    if (v > 0) {
      fuzz::check(std::make_tuple(shell.ijk(v - 1, 0), shell.ijk(v - 1, 1), shell.ijk(v - 1, 2)) <
                      std::make_tuple(i, j, k),
                  "ijk not sorted and unique");
    }
    fuzz::check(shell.closest_face(v) >= 0 && shell.closest_face(v) < mesh.F.rows(), "face");
    const double distance = (shell.centers.row(v) - shell.closest_point.row(v)).norm();
    fuzz::check(distance <= reach * (1.0 + 1e-6), "a voxel farther than h*sqrt(3)/2");
    fuzz::check(std::abs(shell.normal.row(v).norm() - 1.0) < 1e-6, "normal not unit");
  }
  return 0;
}

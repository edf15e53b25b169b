// Mesh file reading (read_mesh_file) and intake of what it reads, for one format: the input is
// the file's bytes; LIGHT_TRANSFER_FUZZ_EXTENSION (".obj", ".off", ".ply", ".stl") names the
// format, as the reader chooses by extension.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_common.h"
#include "mesh_intake.h"
#include "mesh_io.h"

namespace lt = light_transfer;

namespace {

std::string temp_path() {
  const auto dir = std::filesystem::temp_directory_path();
  return (dir / ("light_transfer_fuzz_" + std::to_string(getpid()) + LIGHT_TRANSFER_FUZZ_EXTENSION))
      .string();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = temp_path();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  lt::MeshFile file;
  if (!fuzz::documented_errors_only([&] { file = lt::read_mesh_file(path); })) return 0;
  // What read_mesh_file promises of a file it accepts.
  const auto& mesh = file.mesh;
  fuzz::check(mesh.V.rows() > 0 && file.polygon_count > 0, "no vertices or no polygons");
  fuzz::check(file.face_to_polygon.size() == mesh.F.rows(), "face_to_polygon size");
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      fuzz::check(mesh.F(f, c) >= 0 && mesh.F(f, c) < mesh.V.rows(), "index out of range");
    }
    fuzz::check(file.face_to_polygon(f) >= 0 && file.face_to_polygon(f) < file.polygon_count,
                "face_to_polygon out of range");
    fuzz::check(f == 0 || file.face_to_polygon(f) >= file.face_to_polygon(f - 1),
                "face_to_polygon not in file order");
  }
  if (mesh.F.rows() == 0) return 0;
  fuzz::documented_errors_only([&] { lt::intake_mesh(mesh.V, mesh.F); });
  return 0;
}

// Mesh intake (intake_mesh) on arbitrary small soups: any float (NaN, infinities, 1e38), any
// index, any weld tolerance (out-of-range ones must be refused).
#include <set>

#include "fuzz_common.h"
#include "mesh_intake.h"

namespace lt = light_transfer;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  lt::IntakeParameters params;
  const std::uint8_t tolerance = in.u8();
  // 0, CGAL-sized steps up to 1e-3, and now and then a value the validation must refuse.
  params.weld_tolerance = tolerance < 250 ? 1e-3 * std::pow(tolerance / 249.0, 4.0)
                                          : (tolerance == 250 ? -1e-9 : 1e-3 * (tolerance - 249));
  const lt::TriangleMesh input = fuzz::raw_mesh(in, 64, 96);
  lt::IntakeResult result;
  if (!fuzz::documented_errors_only([&] { result = lt::intake_mesh(input.V, input.F, params); })) {
    return 0;
  }
  const auto& mesh = result.mesh;
  fuzz::check(mesh.F.rows() > 0 && mesh.V.allFinite(), "empty or non-finite output");
  fuzz::check(result.face_to_input.size() == mesh.F.rows(), "face_to_input size");
  fuzz::check(result.input_to_face.size() == input.F.rows(), "input_to_face size");
  // A repeated face is merged into the first (merged_duplicates): it maps to that face's output
  // face, whose face_to_input is the first.  Every output face comes from exactly one input face.
  int kept = 0, merged = 0;
  for (Eigen::Index f = 0; f < input.F.rows(); ++f) {
    const int out = result.input_to_face(f);
    if (out < 0) continue;
    fuzz::check(out < mesh.F.rows(), "input_to_face out of range");
    const int first = result.face_to_input(out);
    fuzz::check(first >= 0 && first <= f && result.input_to_face(first) == out, "maps disagree");
    if (first == f)
      ++kept;
    else
      ++merged;
  }
  fuzz::check(kept == mesh.F.rows(), "an output face from no input face");
  fuzz::check(merged == result.merged_duplicates, "merged count");
  fuzz::check(kept + merged + result.dropped_degenerate == input.F.rows(), "dropped count");
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    std::set<int> corners;
    for (int c = 0; c < 3; ++c) {
      fuzz::check(mesh.F(f, c) >= 0 && mesh.F(f, c) < mesh.V.rows(), "index out of range");
      corners.insert(mesh.F(f, c));
    }
    fuzz::check(corners.size() == 3, "a kept face repeats a vertex");
  }
  return 0;
}

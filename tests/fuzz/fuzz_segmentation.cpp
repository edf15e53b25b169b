// SDF segmentation (segment_sdf) of small meshes after intake, over its whole parameter range
// (rays kept low: each input must stay cheap).
#include <vector>

#include "fuzz_common.h"
#include "mesh_intake.h"
#include "sdf_segmentation.h"

namespace lt = light_transfer;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  lt::SegmentationParameters params;
  params.cone_angle = 0.05 + 3.05 * in.unit();  // (0, pi)
  params.rays = 1 + in.u8() % 12;
  params.clusters = 1 + in.u8() % 20;
  params.smoothing = in.unit();
  params.min_part_area = 0.499 * in.unit();
  const lt::TriangleMesh input = fuzz::grid_mesh(in, 48, 80);
  lt::TriangleMesh mesh;
  if (!fuzz::documented_errors_only([&] { mesh = lt::intake_mesh(input.V, input.F).mesh; })) {
    return 0;
  }
  lt::Segmentation segmentation;
  if (!fuzz::documented_errors_only([&] { segmentation = lt::segment_sdf(mesh, params); })) {
    return 0;
  }
  const auto faces = mesh.F.rows();
  fuzz::check(segmentation.labels.size() == faces && segmentation.sdf.size() == faces, "sizes");
  fuzz::check(segmentation.sdf.allFinite() && (segmentation.sdf.array() >= 0.0).all(),
              "sdf not finite and >= 0");
  fuzz::check(segmentation.part_count >= 1 && segmentation.part_count <= faces, "part_count");
  std::vector<char> seen(static_cast<std::size_t>(segmentation.part_count), 0);
  int next = 0;
  for (Eigen::Index f = 0; f < faces; ++f) {
    const int label = segmentation.labels(f);
    fuzz::check(label >= 0 && label < segmentation.part_count, "label out of range");
    if (!seen[label]) {
      fuzz::check(label == next++, "labels not in order of first face");
      seen[label] = 1;
    }
  }
  fuzz::check(next == segmentation.part_count, "a part without faces");
  return 0;
}

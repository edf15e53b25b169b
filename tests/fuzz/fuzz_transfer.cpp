// A small whole transfer (transfer_lights): one example mesh with a few lights and one or two
// targets, each method, segmentation on or off, a low resolution (each input must stay cheap).
#include <cmath>
#include <limits>
#include <vector>

#include "fuzz_common.h"
#include "transfer_lights.h"

namespace lt = light_transfer;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  lt::TransferParameters params;
  const std::uint8_t flags = in.u8();
  static const char* const kMethods[] = {"auto", "mst", "synthesis", "auto"};
  params.method = kMethods[flags & 3];
  params.segment_example = flags & 4;
  params.segment_targets = flags & 8;
  params.reuse_copies = flags & 16;
  if (flags & 32) params.max_match_distance = std::numeric_limits<double>::infinity();
  const bool two_targets = flags & 64;
  params.segmentation.rays = 1 + in.u8() % 8;
  params.segmentation.clusters = 1 + in.u8() % 6;
  params.voxelization.resolution = 4 + in.u8() % 13;
  params.voxelization.voxel_budget = 200'000;
  params.seed = in.u8();
  params.threads = 1;

  const int light_count = 1 + in.u8() % 6;
  float scale = in.f32();
  if (!std::isfinite(scale) || scale == 0.0f) scale = 1.0f;
  lt::Lights lights;
  lights.positions.resize(light_count, 3);
  lights.colors.resize(light_count, 3);
  lights.energies.resize(light_count);
  lights.radii.resize(light_count);
  for (int i = 0; i < light_count; ++i) {
    for (int c = 0; c < 3; ++c)
      lights.positions(i, c) = static_cast<std::int8_t>(in.u8()) * double{scale};
    for (int c = 0; c < 3; ++c) lights.colors(i, c) = in.unit();
    lights.energies(i) = in.u8();
    lights.radii(i) = in.unit();
  }
  const std::vector<lt::TriangleMesh> examples{fuzz::grid_mesh(in, 24, 40)};
  std::vector<lt::TriangleMesh> targets{fuzz::grid_mesh(in, 24, 40)};
  if (two_targets) targets.push_back(fuzz::grid_mesh(in, 24, 40));

  lt::TransferResult result;
  if (!fuzz::documented_errors_only(
          [&] { result = lt::transfer_lights(examples, lights, targets, params); })) {
    return 0;
  }
  const int k = result.lights.size();
  fuzz::check(result.lights.colors.rows() == k && result.lights.energies.size() == k &&
                  result.lights.radii.size() == k && result.target.size() == k &&
                  result.example_part.size() == k && static_cast<int>(result.method.size()) == k &&
                  result.source_a.size() == k && result.source_b.size() == k &&
                  result.blend.size() == k,
              "result arrays of different lengths");
  fuzz::check(result.lights.positions.allFinite(), "a light position is not finite");
  for (int i = 0; i < k; ++i) {
    fuzz::check(result.target(i) >= 0 && result.target(i) < static_cast<int>(targets.size()),
                "target index");
    fuzz::check(result.method[i] == "mst" || result.method[i] == "synthesis", "method name");
    fuzz::check(result.source_a(i) >= 0 && result.source_a(i) < light_count &&
                    result.source_b(i) >= 0 && result.source_b(i) < light_count,
                "source light index");
    fuzz::check(result.blend(i) >= 0.0 && result.blend(i) <= 1.0, "blend outside [0, 1]");
  }
  fuzz::check(!result.report.target_parts.empty(), "no target part in the report");
  return 0;
}

// The run-wide budgets: how much a run may ask of the machine before it is refused with a clear
// error (std::invalid_argument naming the stage and the budget, before the memory is taken).
// The user-set ranges (resolution, voxel_budget, ...) are in parameter_ranges.h; these are fixed.
#pragma once

#include <cstdint>

namespace light_transfer {

/// Most example lights in one run.  Each costs a few hundred bytes through the pipeline (its
/// attach voxel, foot, tree edge and report row); a million is ~0.5 GB and minutes of work.
constexpr std::int64_t kMaxExampleLights = 1'000'000;

/// Most example lights on one example part (the MST's tree over them, the synthesis' light
/// texture).  The MST needs O(shell + K) memory (no K x K matrix), so this bounds time, not
/// memory: 100k lights is one Dijkstra and 100k short A* paths per target.
constexpr std::int64_t kMaxLightsPerPart = 100'000;

/// Most lights a layout method may place on one target part (an MST chain measured far longer on
/// the target than on the example asks for that many more lights).
constexpr std::int64_t kMaxPlacedPerPart = 1'000'000;

/// Most lights one run may return (~130 bytes each in the result: 650 MB).
constexpr std::int64_t kMaxOutputLights = 5'000'000;

/// Most texels of a quilting canvas or source image: value (4 bytes), label (4), mask (1) and
/// the filled mask (1), ~10 bytes per texel, so 2^26 texels (8192 x 8192) is ~700 MB; a 20000^2
/// canvas (4 GB) is refused.
constexpr std::int64_t kMaxQuiltTexels = std::int64_t{1} << 26;

/// Most ray-triangle tests the SDF's rays may spend beyond an ordinary mesh's, summed over
/// faces and rays (detail::ray_box_overlap * rays).  Long thin triangles that meet at one vertex
/// or lie side by side cannot be told apart by Embree's boxes: n of them cost about n^2 tests a
/// ray.  5e7 at the default 25 rays is a polygon of about 7,000 vertices fanned around one
/// corner (about 4 s of rays); a 10^5-gon (about 2.5e11) is refused in milliseconds instead of
/// taking about 15 minutes.
constexpr double kMaxRayBoxTests = 1.25e9;

}  // namespace light_transfer

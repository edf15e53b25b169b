// The range of every numeric run parameter: one table read by the core's validation, the Python
// bindings (as data), TransferOptions, the command line, the headless script and the panel.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace light_transfer {

/// The kind of value a parameter holds.
enum class ParameterType {
  integer,  ///< a signed integer (int or int64 in the stage structs).
  seed,     ///< an unsigned 64-bit integer, [0, 2^64 - 1]: min / max below are not used.
  real,     ///< a double.
};

/// One parameter's accepted values: [min, max] (an end is excluded where *_open), and 0 also
/// where zero_means_auto.  soft_min / soft_max bound the panel's sliders only.
struct ParameterRange {
  std::string_view name;  ///< flat TransferOptions name (api.py), also the CLI flag --name.
  ParameterType type;
  double min, max;
  bool min_open = false, max_open = false;
  bool zero_means_auto = false;           ///< 0 is accepted besides [min, max] ("automatic").
  double soft_min = 0.0, soft_max = 0.0;  ///< slider bounds; 0, 0 = the hard bounds.
  std::string_view why;  ///< one line: why the range is what it is (README "Limits").
  /// Whose parameter it is: "transfer" (a TransferParameters field, a TransferOptions field, a
  /// command-line flag and a panel property) or a stage's own (its native function's argument).
  std::string_view stage = "transfer";
};

constexpr double kUnbounded = std::numeric_limits<double>::infinity();

/// Every numeric parameter of TransferParameters, by its flat name.
inline constexpr std::array<ParameterRange, 19> kParameterRanges{{
    {"clusters", ParameterType::integer, 1, 20, false, false, false, 2, 12,
     "CGAL's SDF soft clustering: more than 20 kinds gives slivers, not parts"},
    {"smoothing", ParameterType::real, 0, 1, false, false, false, 0, 1,
     "CGAL's graph-cut smoothing lambda is defined on [0, 1]"},
    {"min_part_area", ParameterType::real, 0, 0.5, false, true, false, 0, 0.2,
     "a share of the surface: at 0.5 or more every part would merge into one"},
    {"resolution", ParameterType::integer, 4, 1024, false, false, false, 8, 256,
     "voxels along a pair's longest side: below 4 there is no shell, above 1024 no memory"},
    {"insertion_factor", ParameterType::real, 0, 10, true, false, false, 0.1, 4,
     "segments per example spacing: 0 places nothing, above 10 lights overlap"},
    {"merge_ratio", ParameterType::real, 0, 1, false, true, false, 0, 1,
     "a share of the example's edge length: 1 or more would merge every edge"},
    {"max_match_distance", ParameterType::real, 0, kUnbounded, false, false, false, 0, 4,
     "a descriptor distance: any value >= 0 (inf lights every part)"},
    {"block_size", ParameterType::integer, 4, 256, false, false, true, 0, 64,
     "quilting block in texels, 0 = four light spacings; above 256 a block is the whole canvas"},
    {"overlap", ParameterType::real, 0, 0.5, true, false, false, 0.05, 0.5,
     "a share of the block: 0 leaves seams, above one half blocks overlap twice"},
    {"tolerance", ParameterType::real, 0, 10, false, false, false, 0, 1,
     "candidates within (1 + tolerance) x the best error"},
    {"threshold", ParameterType::real, 0, 1, true, true, false, 0.01, 0.99,
     "a light-texture intensity: 0 makes every texel a light, 1 none"},
    {"voxel_budget", ParameterType::integer, 1000, 2e9, false, false, false, 10000, 2e8,
     "shell voxels alive at once (about 80 bytes each): 2e9 is ~160 GB"},
    {"seed", ParameterType::seed, 0, 0, false, false, false, 0, 0, "any unsigned 64-bit integer"},
    {"threads", ParameterType::integer, 0, 1024, false, false, false, 0, 64,
     "worker threads, 0 = all cores"},
    // Not a TransferParameters field: the mesh intake's (IntakeParameters).
    {"weld_tolerance", ParameterType::real, 0, 1e-3, false, false, false, 0, 1e-4,
     "a share of the bounding-box diagonal: above 0.1 % welding joins separate details",
     "mesh intake"},
    // Not TransferParameters fields: the segmentation's (SegmentationParameters, segment_sdf).
    {"cone_angle", ParameterType::real, 0, 3.14159265358979323846, true, true, false, 0, 0,
     "the SDF ray cone's opening, radians: a cone of pi or more is a half-space", "segmentation"},
    {"rays", ParameterType::integer, 1, 1000, false, false, false, 0, 0,
     "SDF rays per face: above 1000 the cost grows with no change in the values", "segmentation"},
    {"merge_contrast", ParameterType::real, 0, 10, false, false, false, 0, 0,
     "largest log-SDF difference (plus concavity) at which adjacent parts merge: 0 merges none",
     "segmentation"},
    {"concavity_weight", ParameterType::real, 0, 100, false, false, false, 0, 0,
     "weight of a boundary's mean concave dihedral angle in that merge cost: 0 ignores it",
     "segmentation"},
}};

/// The range of parameter `name`.
/// @throws std::invalid_argument for a name that is not in kParameterRanges.
inline const ParameterRange& parameter_range(std::string_view name) {
  for (const ParameterRange& r : kParameterRanges)
    if (r.name == name) return r;
  throw std::invalid_argument("parameter ranges: no parameter named '" + std::string(name) + "'");
}

/// Whether `value` is accepted by `range` (NaN never is).  For ParameterType::seed every value
/// of the unsigned 64-bit type is, which callers enforce by the type.
inline bool in_range(const ParameterRange& range, double value) {
  if (range.type == ParameterType::seed) return value >= 0.0;
  if (std::isnan(value)) return false;
  if (range.zero_means_auto && value == 0.0) return true;
  const bool above = range.min_open ? value > range.min : value >= range.min;
  const bool below = range.max_open ? value < range.max : value <= range.max;
  return above && below;
}

/// The range as text: "[4, 1024]", "(0, 10]", "0 or [4, 256]", "[0, inf]".
inline std::string range_text(const ParameterRange& range) {
  if (range.type == ParameterType::seed) return "[0, 2^64 - 1]";
  std::ostringstream s;
  s.precision(10);
  if (range.zero_means_auto) s << "0 or ";
  s << (range.min_open ? "(" : "[") << range.min << ", ";
  if (std::isinf(range.max))
    s << "inf";
  else
    s << range.max;
  s << (range.max_open ? ")" : "]");
  return s.str();
}

/// Throws when `value` is outside the range of parameter `name`.
/// @param[in] stage  prefix of the message ("transfer", "segmentation", ...).
/// @throws std::invalid_argument "<stage>: <name> must be in <range> (got <value>)".
inline void check_parameter(std::string_view stage, std::string_view name, double value) {
  const ParameterRange& range = parameter_range(name);
  if (in_range(range, value)) return;
  std::ostringstream s;
  s.precision(10);
  s << stage << ": " << name << " must be in " << range_text(range) << " (got " << value << ")";
  throw std::invalid_argument(s.str());
}

}  // namespace light_transfer

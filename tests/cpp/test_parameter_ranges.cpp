#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "mesh_intake.h"
#include "parameter_ranges.h"
#include "transfer_parameters.h"

namespace lt = light_transfer;

namespace {

/// v as an int field holds it; a value no int holds (NaN, beyond its range) as INT_MIN, which
/// every range refuses (converting it would be undefined behaviour, which UBSan reports).
int to_int(double v) {
  const bool fits = std::isfinite(v) && v >= std::numeric_limits<int>::min() &&
                    v <= std::numeric_limits<int>::max();
  return fits ? static_cast<int>(v) : std::numeric_limits<int>::min();
}

/// Sets the TransferParameters field of flat name `name` (the names the bindings use).
void set_field(lt::TransferParameters& p, const std::string& name, double v) {
  if (name == "clusters")
    p.segmentation.clusters = to_int(v);
  else if (name == "smoothing")
    p.segmentation.smoothing = v;
  else if (name == "min_part_area")
    p.segmentation.min_part_area = v;
  else if (name == "resolution")
    p.voxelization.resolution = to_int(v);
  else if (name == "insertion_factor")
    p.mst.insertion_factor = v;
  else if (name == "merge_ratio")
    p.mst.merge_ratio = v;
  else if (name == "max_match_distance")
    p.max_match_distance = v;
  else if (name == "block_size")
    p.synthesis.block_size = to_int(v);
  else if (name == "overlap")
    p.synthesis.overlap = v;
  else if (name == "tolerance")
    p.synthesis.tolerance = v;
  else if (name == "threshold")
    p.synthesis.threshold = v;
  else if (name == "voxel_budget")
    p.voxelization.voxel_budget = std::isfinite(v) && std::abs(v) < 9e18
                                      ? static_cast<std::int64_t>(v)
                                      : std::numeric_limits<std::int64_t>::min();
  else if (name == "threads")
    p.threads = to_int(v);
  else
    throw std::logic_error("no field " + name);
}

}  // namespace

TEST(ParameterRanges, TheCoreRefusesJustOutsideAndAcceptsTheEdges) {
  std::set<std::string> seen;
  for (const lt::ParameterRange& r : lt::kParameterRanges) {
    const std::string name(r.name);
    EXPECT_TRUE(seen.insert(name).second) << "twice: " << name;
    if (r.type == lt::ParameterType::seed || r.stage != "transfer") continue;
    const bool integer = r.type == lt::ParameterType::integer;
    const double below = r.min_open ? r.min : integer ? r.min - 1 : std::nextafter(r.min, -1e300);
    const double above = std::isinf(r.max) ? r.max  // nothing is above an infinite max
                         : r.max_open      ? r.max
                         : integer         ? r.max + 1
                                           : std::nextafter(r.max, 1e300);
    for (const double bad : {below, above, std::nan("")}) {
      if (std::isinf(bad) || (r.zero_means_auto && bad == 0.0)) continue;
      lt::TransferParameters p;
      set_field(p, name, bad);
      try {
        lt::validate_transfer_parameters(p);
        ADD_FAILURE() << name << " = " << bad << " accepted";
      } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("transfer: " + name + " must be in"),
                  std::string::npos)
            << e.what();
      }
    }
    for (const double edge : {r.min, r.max}) {
      if ((edge == r.min && r.min_open) || (edge == r.max && r.max_open)) continue;
      lt::TransferParameters p;
      set_field(p, name, edge);
      EXPECT_NO_THROW(lt::validate_transfer_parameters(p)) << name << " = " << edge;
    }
  }
  EXPECT_EQ(seen.size(), lt::kParameterRanges.size());
  lt::TransferParameters zero_block;
  zero_block.synthesis.block_size = 0;  // automatic
  EXPECT_NO_THROW(lt::validate_transfer_parameters(zero_block));
}

TEST(ParameterRanges, DefaultsLieInTheirRanges) {
  const lt::TransferParameters p;
  EXPECT_NO_THROW(lt::validate_transfer_parameters(p));
  EXPECT_TRUE(
      lt::in_range(lt::parameter_range("weld_tolerance"), lt::IntakeParameters{}.weld_tolerance));
  EXPECT_THROW(lt::parameter_range("no_such"), std::invalid_argument);
  EXPECT_EQ(lt::range_text(lt::parameter_range("block_size")), "0 or [4, 256]");
  EXPECT_EQ(lt::range_text(lt::parameter_range("insertion_factor")), "(0, 10]");
  EXPECT_EQ(lt::range_text(lt::parameter_range("max_match_distance")), "[0, inf]");
}

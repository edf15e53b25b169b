// The target part list as rows (part, descriptor, match, distance), and its rebuild when the
// parts of some target meshes are replaced (by whole meshes, or by copies of the example).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "transfer_stages.h"

namespace light_transfer::detail {

/// Target parts with their descriptors, matched example parts and match distances, row by row.
struct PartRows {
  std::vector<TransferPart> parts;
  std::vector<PartDescriptor> descriptors;
  std::vector<int> match;
  std::vector<double> distance;

  void push(TransferPart part, PartDescriptor descriptor, int matched, double d) {
    parts.push_back(std::move(part));
    descriptors.push_back(std::move(descriptor));
    match.push_back(matched);
    distance.push_back(d);
  }
  bool empty() const { return parts.empty(); }
};

/// [begin, end) of each target mesh's run of parts (the part list keeps a mesh's parts together,
/// in mesh order).
std::vector<std::pair<std::size_t, std::size_t>> parts_by_mesh(
    const std::vector<TransferPart>& target_parts);

/// Rebuilds the target part list and its matches in order, mesh by mesh: the rows of
/// replacement[g] in place of group g's parts where it is not empty, group g's own parts (moved
/// out of target_parts and matches) where it is.
/// @param groups       parts_by_mesh(target_parts).
/// @param replacement  one entry per group; its rows are moved out.
void replace_part_rows(std::vector<TransferPart>& target_parts, PartMatches& matches,
                       const std::vector<std::pair<std::size_t, std::size_t>>& groups,
                       std::vector<PartRows>& replacement);

}  // namespace light_transfer::detail

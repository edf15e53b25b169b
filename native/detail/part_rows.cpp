#include "detail/part_rows.h"

namespace light_transfer::detail {

std::vector<std::pair<std::size_t, std::size_t>> parts_by_mesh(
    const std::vector<TransferPart>& target_parts) {
  std::vector<std::pair<std::size_t, std::size_t>> groups;
  for (std::size_t i = 0; i < target_parts.size(); ++i)
    if (groups.empty() || target_parts[i].mesh != target_parts[groups.back().first].mesh)
      groups.push_back({i, i + 1});
    else
      groups.back().second = i + 1;
  return groups;
}

void replace_part_rows(std::vector<TransferPart>& target_parts, PartMatches& matches,
                       const std::vector<std::pair<std::size_t, std::size_t>>& groups,
                       std::vector<PartRows>& replacement) {
  PartRows out;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    PartRows& r = replacement[g];
    if (!r.empty()) {
      for (std::size_t k = 0; k < r.parts.size(); ++k)
        out.push(std::move(r.parts[k]), std::move(r.descriptors[k]), r.match[k], r.distance[k]);
      continue;
    }
    for (std::size_t i = groups[g].first; i < groups[g].second; ++i) {
      const auto row = static_cast<Eigen::Index>(i);
      out.push(std::move(target_parts[i]), std::move(matches.target[i]), matches.match[row],
               matches.distance[row]);
    }
  }
  target_parts = std::move(out.parts);
  matches.target = std::move(out.descriptors);
  matches.match =
      Eigen::Map<const VectorXi>(out.match.data(), static_cast<Eigen::Index>(out.match.size()));
  matches.distance = Eigen::Map<const VectorXd>(out.distance.data(),
                                                static_cast<Eigen::Index>(out.distance.size()));
}

}  // namespace light_transfer::detail

#include "example_pieces.h"

#include <tbb/parallel_for.h>

#include <cmath>

#include "detail/pipeline_parts.h"
#include "part_descriptor.h"
#include "refine_lights.h"

namespace light_transfer {

int add_example_pieces(std::vector<TransferPart>& example_parts, ExampleLights& example_lights,
                       const Lights& lights, const std::vector<TransferPart>& target_parts,
                       PartMatches& matches, const TransferParameters& params,
                       const ProgressCallback& progress) {
  if (!params.segment_targets || params.segment_example) return 0;
  const int n0 = static_cast<int>(example_parts.size());
  std::vector<std::vector<TransferPart>> pieces(static_cast<std::size_t>(n0));
  tbb::parallel_for(0, n0, [&](int e) {
    const TransferPart& whole = example_parts[static_cast<std::size_t>(e)];
    std::vector<TransferPart> split =
        split_into_parts(whole.geometry, whole.mesh, true, true, params.segmentation, progress);
    if (split.size() > 1) pieces[static_cast<std::size_t>(e)] = std::move(split);
  });
  DescriptorParameters dp;
  dp.seed = params.seed;
  const VectorXd none;
  std::vector<PartDescriptor> described;
  for (int e = 0; e < n0; ++e) {
    auto& split = pieces[static_cast<std::size_t>(e)];
    if (split.empty()) continue;
    // The whole part's lights, each to its nearest piece.
    const Lights own = example_lights.lights[static_cast<std::size_t>(e)];  // copies: the
    // vectors grow below
    const std::vector<int> rows = example_lights.rows[static_cast<std::size_t>(e)];
    std::vector<VectorXd> offsets(split.size());
    if (own.size() > 0)
      for (std::size_t p = 0; p < split.size(); ++p)
        offsets[p] = signed_surface_offsets(split[p].geometry, own.positions);
    std::vector<std::vector<int>> mine(split.size());
    for (int i = 0; i < own.size(); ++i) {
      std::size_t best = 0;
      for (std::size_t p = 1; p < split.size(); ++p)
        if (std::abs(offsets[p][i]) < std::abs(offsets[best][i])) best = p;
      mine[best].push_back(i);
    }
    for (std::size_t p = 0; p < split.size(); ++p) {
      std::vector<int> whole_rows;
      VectorXd o(static_cast<Eigen::Index>(mine[p].size()));
      for (std::size_t j = 0; j < mine[p].size(); ++j) {
        whole_rows.push_back(rows[static_cast<std::size_t>(mine[p][j])]);
        o[static_cast<Eigen::Index>(j)] = offsets[p][mine[p][j]];
      }
      example_lights.lights.push_back(detail::select_lights(lights, whole_rows));
      example_lights.offsets.push_back(std::move(o));
      example_lights.rows.push_back(std::move(whole_rows));
      split[p].sdf = matches.sdf_term ? split[p].sdf : none;
      described.push_back(describe_part(split[p].geometry, split[p].sdf, dp));
      example_parts.push_back(std::move(split[p]));
    }
  }
  if (described.empty()) return 0;
  matches.example.insert(matches.example.end(), described.begin(), described.end());
  // Parts of split targets: the nearer of their match and the nearest piece.
  std::vector<int> split_parts;
  for (std::size_t i = 0; i < target_parts.size(); ++i) {
    const bool alone =
        (i == 0 || target_parts[i - 1].mesh != target_parts[i].mesh) &&
        (i + 1 == target_parts.size() || target_parts[i + 1].mesh != target_parts[i].mesh);
    if (!alone) split_parts.push_back(static_cast<int>(i));
  }
  std::vector<PartDescriptor> queries;
  for (int i : split_parts) queries.push_back(matches.target[static_cast<std::size_t>(i)]);
  VectorXd distance;
  const VectorXi piece = match_parts(described, queries, params.max_match_distance, &distance);
  for (std::size_t q = 0; q < split_parts.size(); ++q) {
    const auto i = static_cast<Eigen::Index>(split_parts[q]);
    const auto k = static_cast<Eigen::Index>(q);
    if (piece[k] >= 0 && (matches.match[i] < 0 || distance[k] < matches.distance[i])) {
      matches.match[i] = n0 + piece[k];
      matches.distance[i] = distance[k];
    }
  }
  return static_cast<int>(described.size());
}

}  // namespace light_transfer

#include "transfer_stages.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "congruent_meshes.h"
#include "detail/cancel_flag.h"
#include "detail/part_rows.h"
#include "detail/pipeline_parts.h"
#include "facade_regions.h"
#include "facade_turn.h"
#include "mesh_intake.h"
#include "patch_synthesis.h"
#include "refine_lights.h"
#include "run_budgets.h"
#include "sdf_segmentation.h"
#include "voxel_shell.h"

namespace light_transfer {

TriangleMesh intake_for_transfer(const TriangleMesh& mesh, int index, const char* kind,
                                 const ProgressCallback& progress) {
  try {
    return intake_mesh(mesh.V, mesh.F, {}, progress).mesh;
  } catch (const std::invalid_argument& e) {
    std::ostringstream s;
    s << "transfer: " << kind << " " << index << ": " << e.what();
    throw std::invalid_argument(s.str());
  }
}

bool matching_needs_sdf(std::size_t example_meshes, const TransferParameters& params) {
  return params.segment_example || params.segment_targets || example_meshes > 1 ||
         std::isfinite(params.max_match_distance);
}

std::vector<TransferPart> split_into_parts(TriangleMesh mesh, int index, bool segment,
                                           bool need_sdf, const SegmentationParameters& params,
                                           const ProgressCallback& progress) {
  std::vector<TransferPart> parts;
  if (!segment && !need_sdf) {
    parts.push_back({index, 0, std::move(mesh), VectorXd(), nullptr, VectorXi()});
    return parts;
  }
  Segmentation seg;
  if (segment) {
    seg = segment_sdf(mesh, params, progress);
  } else {
    seg.sdf = shape_diameter(mesh, params, progress);
    seg.part_count = 1;
  }
  if (!segment || seg.part_count <= 1) {
    parts.push_back({index, 0, std::move(mesh), std::move(seg.sdf), nullptr, VectorXi()});
    return parts;
  }
  std::vector<std::vector<int>> faces;
  std::vector<TriangleMesh> pieces = detail::split_parts(mesh, seg.labels, seg.part_count, &faces);
  const auto whole = std::make_shared<const TriangleMesh>(std::move(mesh));
  for (int l = 0; l < seg.part_count; ++l) {
    if (faces[l].empty()) continue;
    TransferPart p{index, l, std::move(pieces[l]), VectorXd(), whole, VectorXi()};
    const auto n = static_cast<Eigen::Index>(faces[l].size());
    p.sdf.resize(n);
    p.faces.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      p.faces[i] = faces[l][static_cast<std::size_t>(i)];
      p.sdf[i] = seg.sdf[p.faces[i]];
    }
    parts.push_back(std::move(p));
  }
  return parts;
}

namespace {

/// Relative distance within which alike parts tie for a light, and how near their areas must
/// be to count as alike: a light at the centre of a ring of identical parts (a lantern's four
/// panes) is as near each of them to the last digits.
constexpr double kLightTie = 1e-3;
constexpr double kAlikeArea = 0.02;

/// The parts that take a light: the nearest (least `distance(c)`, which is infinite for a part
/// that may not take it) and every part of about its area as near to within kLightTie.  A
/// light shared by symmetric parts goes to each of them, so that whichever of them a target
/// part matches brings it; merge_across_parts keeps one light where several parts of one
/// target place it.  Given to one of them only, which target pane matched the lit one was a
/// tie of descriptors: a double lantern got 0, 2 or 4 lights by its pose.
template <class Distance>
std::vector<std::size_t> parts_taking_light(std::size_t count, const Distance& distance,
                                            const std::vector<double>& area) {
  std::size_t best = count;
  for (std::size_t c = 0; c < count; ++c)
    if (std::isfinite(distance(c)) && (best == count || distance(c) < distance(best))) best = c;
  if (best == count) return {};
  std::vector<std::size_t> out{best};
  const double reach = distance(best) * (1.0 + kLightTie);
  for (std::size_t c = 0; c < count; ++c)
    if (c != best && std::isfinite(distance(c)) && distance(c) <= reach &&
        std::abs(area[c] - area[best]) <= kAlikeArea * std::max(area[c], area[best]))
      out.push_back(c);
  return out;
}

}  // namespace

ExampleLights assign_example_lights(const std::vector<TransferPart>& parts, const Lights& lights) {
  if (parts.empty()) throw std::invalid_argument("transfer: no example parts");
  const int ne = static_cast<int>(parts.size());
  const int k = lights.size();
  std::vector<VectorXd> offsets(ne);
  tbb::parallel_for(0, ne, [&](int e) {
    offsets[e] = signed_surface_offsets(parts[e].geometry, lights.positions);
  });
  std::vector<double> diagonal(ne), area(ne);
  for (int e = 0; e < ne; ++e) {
    const MatrixX3d& V = parts[e].geometry.V;
    diagonal[e] = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
    area[e] = detail::mesh_area(parts[e].geometry);
  }
  ExampleLights out;
  out.rows.resize(ne);
  for (int i = 0; i < k; ++i) {
    std::vector<std::size_t> taking = parts_taking_light(
        static_cast<std::size_t>(ne), [&](std::size_t e) { return std::abs(offsets[e][i]); }, area);
    if (taking.empty()) taking.push_back(0);
    const int best = static_cast<int>(taking.front());
    const double limit = kMaxLightDistance * diagonal[best];
    if (std::abs(offsets[best][i]) > limit) {
      std::ostringstream s;
      s << "transfer: light assignment: example light " << i << " at (" << lights.positions.row(i)
        << ") is " << std::abs(offsets[best][i]) << " from the nearest example part (" << best
        << "), farther than " << kMaxLightDistance << " x its bounding-box diagonal (" << limit
        << "); move the light next to the part it lights or add that part to the example";
      throw std::invalid_argument(s.str());
    }
    for (const std::size_t e : taking) out.rows[e].push_back(i);
  }
  out.lights.resize(ne);
  out.offsets.resize(ne);
  for (int e = 0; e < ne; ++e) {
    out.lights[e] = detail::select_lights(lights, out.rows[e]);
    out.offsets[e].resize(static_cast<Eigen::Index>(out.rows[e].size()));
    for (std::size_t j = 0; j < out.rows[e].size(); ++j)
      out.offsets[e][static_cast<Eigen::Index>(j)] = offsets[e][out.rows[e][j]];
  }
  return out;
}

PartMatches match_target_parts(const std::vector<TransferPart>& example_parts,
                               const std::vector<TransferPart>& target_parts, double max_distance,
                               std::uint64_t seed, const ProgressCallback& progress) {
  detail::CancelFlag cancel(progress, "describing parts");
  const int ne = static_cast<int>(example_parts.size());
  const int nt = static_cast<int>(target_parts.size());
  PartMatches out;
  out.example.resize(ne);
  out.target.resize(nt);
  DescriptorParameters dp;
  dp.seed = seed;
  out.sdf_term = true;
  for (const auto* set : {&example_parts, &target_parts})
    for (const auto& p : *set) out.sdf_term = out.sdf_term && p.sdf.size() != 0;
  const VectorXd none;
  tbb::parallel_for(0, ne + nt, [&](int i) {
    if (!cancel.poll(static_cast<double>(i) / (ne + nt))) return;
    const TransferPart& p = i < ne ? example_parts[i] : target_parts[i - ne];
    PartDescriptor d = describe_part(p.geometry, out.sdf_term ? p.sdf : none, dp);
    (i < ne ? out.example[i] : out.target[i - ne]) = std::move(d);
  });
  cancel.check(1.0);
  out.match = match_parts(out.example, out.target, max_distance, &out.distance);
  return out;
}

bool reads_as_building(const TriangleMesh& mesh) {
  // Read with its walls square to the voxel axes, as the synthesis will lay it (facade_turn.h),
  // the voxel sized by that squared box.
  const TriangleMesh square = squared(mesh);
  const Vector3d extent = square.V.colwise().maxCoeff() - square.V.colwise().minCoeff();
  const double h = extent.maxCoeff() / kBuildingResolution;
  if (!(h > 0.0)) return false;
  const VoxelShell shell = voxelize_shell(square, h);
  if (shell.centers.rows() == 0) return false;
  const FacadeRegions regions = facade_regions(shell, kFacadeUp);
  return is_building(regions, static_cast<int>(shell.centers.rows())) &&
         is_upright(regions, kFacadeUp);
}

int match_far_buildings(const std::vector<TransferPart>& example_parts,
                        const std::vector<TransferPart>& target_parts, PartMatches& matches,
                        double max_distance) {
  std::vector<int> candidates;
  for (std::size_t t = 0; t < target_parts.size(); ++t) {
    const auto r = static_cast<Eigen::Index>(t);
    if (matches.match[r] < 0 && matches.distance[r] <= kBuildingReach * max_distance)
      candidates.push_back(static_cast<int>(t));
  }
  // A segmented part only where it holds half its whole target's area or more and the whole
  // reads as a building too (a box joined to a round tower), not a box-like piece of a prop
  // (the Kenney lantern's largest piece holds a quarter of it).
  std::map<const TriangleMesh*, bool> whole_building;
  auto in_building = [&](const TransferPart& p) {
    if (!p.whole) return true;
    if (detail::mesh_area(p.geometry) < 0.5 * detail::mesh_area(*p.whole)) return false;
    const auto it = whole_building.find(p.whole.get());
    if (it != whole_building.end()) return it->second;
    return whole_building[p.whole.get()] = reads_as_building(*p.whole);
  };
  if (candidates.empty()) return 0;
  std::vector<PartDescriptor> described;
  for (int t : candidates) described.push_back(matches.target[static_cast<std::size_t>(t)]);
  const VectorXi nearest =
      match_parts(matches.example, described, std::numeric_limits<double>::infinity());
  std::vector<char> building(example_parts.size(), 2);  // 2: not yet known
  int matched = 0;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const auto e = static_cast<std::size_t>(nearest[static_cast<Eigen::Index>(k)]);
    if (building[e] == 2) building[e] = reads_as_building(example_parts[e].geometry);
    if (!building[e]) continue;
    const auto t = static_cast<std::size_t>(candidates[k]);
    if (!in_building(target_parts[t]) || !reads_as_building(target_parts[t].geometry)) continue;
    matches.match[static_cast<Eigen::Index>(t)] = static_cast<int>(e);
    ++matched;
  }
  return matched;
}

ExampleSegments segment_example_parts(const std::vector<TransferPart>& example_parts,
                                      const SegmentationParameters& params, bool sdf_term,
                                      std::uint64_t seed, const ProgressCallback& progress) {
  const int ne = static_cast<int>(example_parts.size());
  std::vector<std::vector<TransferPart>> per_part(static_cast<std::size_t>(ne));
  tbb::parallel_for(0, ne, [&](int e) {
    const TransferPart& p = example_parts[static_cast<std::size_t>(e)];
    if (p.whole || p.sdf.size() == 0 || p.sdf.size() != p.geometry.F.rows()) return;
    const Segmentation seg = segment_from_sdf(p.geometry, p.sdf, params, progress);
    if (seg.part_count <= 1) return;
    std::vector<std::vector<int>> faces;
    std::vector<TriangleMesh> pieces =
        detail::split_parts(p.geometry, seg.labels, seg.part_count, &faces);
    for (int l = 0; l < seg.part_count; ++l) {
      if (faces[l].empty()) continue;
      TransferPart s{p.mesh, l, std::move(pieces[l]), VectorXd(), nullptr, VectorXi()};
      s.parent = e;
      s.sdf.resize(static_cast<Eigen::Index>(faces[l].size()));
      for (std::size_t i = 0; i < faces[l].size(); ++i)
        s.sdf[static_cast<Eigen::Index>(i)] = p.sdf[faces[l][i]];
      per_part[static_cast<std::size_t>(e)].push_back(std::move(s));
    }
  });
  ExampleSegments out;
  for (auto& v : per_part)
    for (auto& s : v) out.parts.push_back(std::move(s));
  out.descriptors.resize(out.parts.size());
  out.used.assign(out.parts.size(), 0);
  DescriptorParameters dp;
  dp.seed = seed;
  const VectorXd none;
  tbb::parallel_for(std::size_t{0}, out.parts.size(), [&](std::size_t i) {
    out.descriptors[i] =
        describe_part(out.parts[i].geometry, sdf_term ? out.parts[i].sdf : none, dp);
  });
  return out;
}

int append_example_segments(ExampleSegments segments, std::vector<TransferPart>& example_parts,
                            ExampleLights& lights, PartMatches& matches) {
  const int ne = static_cast<int>(example_parts.size());
  std::vector<int> index(segments.parts.size(), -1);  // segment -> its new example part
  int added = 0;
  for (std::size_t j = 0; j < segments.parts.size(); ++j)
    if (segments.used[j]) index[j] = ne + added++;
  if (added == 0) return 0;
  // Every segment of a used parent comes along, so that each of the parent's lights has its
  // nearest segment among them.
  std::vector<char> parent_used(static_cast<std::size_t>(ne), 0);
  for (std::size_t j = 0; j < segments.parts.size(); ++j)
    if (segments.used[j]) parent_used[static_cast<std::size_t>(segments.parts[j].parent)] = 1;
  added = 0;
  for (std::size_t j = 0; j < segments.parts.size(); ++j)
    index[j] = parent_used[static_cast<std::size_t>(segments.parts[j].parent)] ? ne + added++ : -1;
  std::vector<std::size_t> kept;
  for (std::size_t j = 0; j < segments.parts.size(); ++j)
    if (index[j] >= 0) kept.push_back(j);
  // Each light of a parent goes to its nearest segment (signed offsets to each segment).
  std::vector<VectorXd> offsets(kept.size());
  tbb::parallel_for(std::size_t{0}, kept.size(), [&](std::size_t k) {
    const TransferPart& s = segments.parts[kept[k]];
    offsets[k] = signed_surface_offsets(
        s.geometry, lights.lights[static_cast<std::size_t>(s.parent)].positions);
  });
  lights.lights.resize(static_cast<std::size_t>(ne) + kept.size());
  lights.offsets.resize(static_cast<std::size_t>(ne) + kept.size());
  lights.rows.resize(static_cast<std::size_t>(ne) + kept.size());
  std::vector<double> area(kept.size());
  for (std::size_t k = 0; k < kept.size(); ++k)
    area[k] = detail::mesh_area(segments.parts[kept[k]].geometry);
  std::vector<std::vector<int>> local(kept.size());  // rows within the parent's lights
  for (int e = 0; e < ne; ++e) {
    if (!parent_used[static_cast<std::size_t>(e)]) continue;
    for (int i = 0; i < lights.lights[static_cast<std::size_t>(e)].size(); ++i) {
      const auto distance = [&](std::size_t k) {
        return segments.parts[kept[k]].parent == e ? std::abs(offsets[k][i])
                                                   : std::numeric_limits<double>::infinity();
      };
      for (const std::size_t k : parts_taking_light(kept.size(), distance, area))
        local[k].push_back(i);
    }
  }
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const TransferPart& s = segments.parts[kept[k]];
    const auto e = static_cast<std::size_t>(s.parent);
    const std::size_t at = static_cast<std::size_t>(ne) + k;
    lights.lights[at] = detail::select_lights(lights.lights[e], local[k]);
    lights.offsets[at].resize(static_cast<Eigen::Index>(local[k].size()));
    for (std::size_t q = 0; q < local[k].size(); ++q) {
      lights.offsets[at][static_cast<Eigen::Index>(q)] = offsets[k][local[k][q]];
      lights.rows[at].push_back(lights.rows[e][static_cast<std::size_t>(local[k][q])]);
    }
  }
  for (Eigen::Index t = 0; t < matches.match.size(); ++t)
    if (matches.match[t] <= -2)
      matches.match[t] = index[static_cast<std::size_t>(-2 - matches.match[t])];
  for (std::size_t k = 0; k < kept.size(); ++k) {
    example_parts.push_back(std::move(segments.parts[kept[k]]));
    matches.example.push_back(std::move(segments.descriptors[kept[k]]));
  }
  return static_cast<int>(kept.size());
}

namespace {

/// The parts of one target joined back into one mesh, with their SDF (empty if any lacks one):
/// the mesh they were split from when they carry it, else their faces glued together.
TransferPart join_parts(const std::vector<TransferPart>& parts, std::size_t begin,
                        std::size_t end) {
  if (const auto& source = parts[begin].whole) {
    TransferPart whole{parts[begin].mesh, 0, *source, VectorXd(), nullptr, VectorXi()};
    bool sdf = true;
    for (std::size_t i = begin; i < end; ++i)
      sdf = sdf && parts[i].whole == source && parts[i].sdf.size() == parts[i].faces.size();
    if (sdf) {
      whole.sdf = VectorXd::Zero(source->F.rows());
      for (std::size_t i = begin; i < end; ++i)
        for (Eigen::Index f = 0; f < parts[i].faces.size(); ++f)
          whole.sdf[parts[i].faces[f]] = parts[i].sdf[f];
    }
    return whole;
  }
  Eigen::Index nv = 0, nf = 0;
  bool sdf = true;
  for (std::size_t i = begin; i < end; ++i) {
    nv += parts[i].geometry.V.rows();
    nf += parts[i].geometry.F.rows();
    sdf = sdf && parts[i].sdf.size() == parts[i].geometry.F.rows();
  }
  TransferPart whole{parts[begin].mesh, 0, {}, VectorXd(), nullptr, VectorXi()};
  whole.geometry.V.resize(nv, 3);
  whole.geometry.F.resize(nf, 3);
  if (sdf) whole.sdf.resize(nf);
  Eigen::Index v = 0, f = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const TriangleMesh& g = parts[i].geometry;
    whole.geometry.V.middleRows(v, g.V.rows()) = g.V;
    whole.geometry.F.middleRows(f, g.F.rows()) = g.F.array() + static_cast<int>(v);
    if (sdf) whole.sdf.segment(f, g.F.rows()) = parts[i].sdf;
    v += g.V.rows();
    f += g.F.rows();
  }
  return whole;
}

}  // namespace

int take_whole_matches(std::vector<TransferPart>& target_parts, PartMatches& matches,
                       double max_distance, std::uint64_t seed, const ProgressCallback& progress,
                       const std::vector<TransferPart>* example_parts, ExampleSegments* segments) {
  detail::CancelFlag cancel(progress, "describing parts");
  const auto groups = detail::parts_by_mesh(target_parts);
  std::vector<std::size_t> split;  // the groups of several parts
  for (std::size_t g = 0; g < groups.size(); ++g)
    if (groups[g].second - groups[g].first > 1) split.push_back(g);
  if (split.empty()) return 0;
  DescriptorParameters dp;
  dp.seed = seed;
  std::vector<TransferPart> wholes(split.size());
  std::vector<PartDescriptor> described(split.size());
  tbb::parallel_for(std::size_t{0}, split.size(), [&](std::size_t k) {
    if (!cancel.poll(static_cast<double>(k) / split.size())) return;
    wholes[k] = join_parts(target_parts, groups[split[k]].first, groups[split[k]].second);
    if (!matches.sdf_term) wholes[k].sdf.resize(0);
    described[k] = describe_part(wholes[k].geometry, wholes[k].sdf, dp);
  });
  cancel.check(1.0);
  VectorXd whole_distance;
  VectorXi whole_match = match_parts(matches.example, described, max_distance, &whole_distance);
  // A whole that is an example part up to a similarity (a mirrored copy whose inverted winding
  // turned its SDF inside out, say) is that part's copy whatever its descriptor says.
  std::vector<char> congruent(split.size(), 0);
  if (example_parts)
    tbb::parallel_for(std::size_t{0}, split.size(), [&](std::size_t k) {
      for (std::size_t e = 0; e < example_parts->size() && !congruent[k]; ++e)
        if (surface_congruence((*example_parts)[e].geometry, wholes[k].geometry)) {
          congruent[k] = 1;
          whole_match[static_cast<Eigen::Index>(k)] = static_cast<int>(e);
          whole_distance[static_cast<Eigen::Index>(k)] =
              descriptor_distance(matches.example[e], described[k]);
        }
    });
  // A whole beyond max_distance but within kBuildingReach of it, where it and its nearest
  // example part both read as buildings (a setback tower lit from a plain one).
  std::vector<char> building(example_parts ? example_parts->size() : 0, 2);  // 2: not yet known
  if (example_parts) {
    VectorXd far_distance;
    const VectorXi nearest = match_parts(matches.example, described,
                                         std::numeric_limits<double>::infinity(), &far_distance);
    for (std::size_t k = 0; k < split.size(); ++k) {
      const auto r = static_cast<Eigen::Index>(k);
      if (whole_match[r] >= 0 || congruent[k] ||
          !(far_distance[r] <= kBuildingReach * max_distance))
        continue;
      const auto e = static_cast<std::size_t>(nearest[r]);
      if (building[e] == 2) building[e] = reads_as_building((*example_parts)[e].geometry);
      if (building[e] && reads_as_building(wholes[k].geometry)) whole_match[r] = nearest[r];
    }
  }
  // Each part's nearest example segment (segments.parts[j] as -2 - j).
  VectorXi segment_match;
  VectorXd segment_distance;
  if (segments && !segments->parts.empty())
    segment_match = match_parts(segments->descriptors, matches.target,
                                std::numeric_limits<double>::infinity(), &segment_distance);
  const auto area_mean = [&](std::size_t begin, std::size_t end, const VectorXd& d) {
    double sum = 0.0, weight = 0.0;
    for (std::size_t i = begin; i < end; ++i) {
      const double a = matches.target[i].area;
      sum += a * d[static_cast<Eigen::Index>(i)];
      weight += a;
    }
    return weight > 0.0 ? sum / weight : 0.0;
  };
  std::vector<int> taken_as(groups.size(), -1);  // index into wholes, or -1: keep the parts
  int taken = 0;
  for (std::size_t k = 0; k < split.size(); ++k) {
    const auto [begin, end] = groups[split[k]];
    const double parts_best =
        matches.distance
            .segment(static_cast<Eigen::Index>(begin), static_cast<Eigen::Index>(end - begin))
            .minCoeff();
    const double whole = whole_distance[static_cast<Eigen::Index>(k)];
    const bool copy =
        whole_match[static_cast<Eigen::Index>(k)] >= 0 && (whole <= kCopyDistance || congruent[k]);
    bool take = whole_match[static_cast<Eigen::Index>(k)] >= 0 && (whole < parts_best || copy);
    if (segment_match.size() != 0 && !copy) {
      // The parts against the example parts and segments together, beside the explanation
      // chosen so far (the whole, or the parts against the example parts).
      VectorXd nearest = matches.distance;
      for (std::size_t i = begin; i < end; ++i)
        nearest[static_cast<Eigen::Index>(i)] = std::min(
            nearest[static_cast<Eigen::Index>(i)], segment_distance[static_cast<Eigen::Index>(i)]);
      const double by_segments = area_mean(begin, end, nearest);
      const double chosen = take ? whole : area_mean(begin, end, matches.distance);
      // ... and only where the target holds more pieces than the example part it is explained
      // by (a double lantern, copies side by side): a stretched fence has its example's spikes,
      // each nearer the example's spikes than the whole is to the whole, but no more of them.
      std::map<int, int> parents;
      for (std::size_t i = begin; i < end; ++i)
        ++parents[segments
                      ->parts[static_cast<std::size_t>(segment_match[static_cast<Eigen::Index>(i)])]
                      .parent];
      int parent = parents.begin()->first;
      for (const auto& [e, n] : parents)
        if (n > parents[parent]) parent = e;
      std::size_t pieces = 0;
      for (const TransferPart& s : segments->parts) pieces += s.parent == parent ? 1 : 0;
      const bool more = static_cast<double>(end - begin) >= kMorePieces * pieces;
      if (more && chosen > kNearExplanation && by_segments <= kSegmentGain * chosen) {
        take = false;
        for (std::size_t i = begin; i < end; ++i) {
          const auto r = static_cast<Eigen::Index>(i);
          if (segment_distance[r] < matches.distance[r]) {
            matches.distance[r] = segment_distance[r];
            matches.match[r] = segment_distance[r] <= max_distance ? -2 - segment_match[r] : -1;
            if (matches.match[r] <= -2)
              segments->used[static_cast<std::size_t>(segment_match[r])] = 1;
          }
        }
      }
    }
    if (take) {
      taken_as[split[k]] = static_cast<int>(k);
      ++taken;
    }
  }
  if (taken == 0) return 0;
  std::vector<detail::PartRows> rows(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g)
    if (const int k = taken_as[g]; k >= 0)
      rows[g].push(std::move(wholes[k]), std::move(described[k]), whole_match[k],
                   whole_distance[k]);
  detail::replace_part_rows(target_parts, matches, groups, rows);
  return taken;
}

std::vector<ExampleMethod> choose_methods(const ExampleLights& lights,
                                          const TransferParameters& params,
                                          const std::vector<int>& parents, int meshes,
                                          const ProgressCallback& progress) {
  const int ne = static_cast<int>(lights.lights.size());
  int named = ne;  // parts an override may name: the segments appended after them may not
  for (int p : parents) named -= p >= 0 ? 1 : 0;
  if (meshes >= 0) named = meshes;
  for (const auto& [part, m] : params.method_overrides)
    if (part >= named) {
      std::ostringstream s;
      s << "transfer: method_overrides: example " << (meshes >= 0 ? "mesh " : "part ") << part
        << " does not exist (the example has " << named << (meshes >= 0 ? " meshes)" : " parts)");
      throw std::invalid_argument(s.str());
    }
  std::vector<ExampleMethod> out(ne);
  for (int e = 0; e < ne; ++e) {
    if (lights.lights[e].size() == 0) continue;
    ExampleMethod& m = out[e];
    // Past kMaxLightsPerPart neither method runs (both refuse, naming the budget): no minutes
    // of classifying first.
    if (lights.lights[e].size() <= kMaxLightsPerPart)
      m.classification = classify_layout(lights.lights[e].positions, {}, progress);
    std::string chosen = params.method;
    m.source = params.method == "auto" ? "auto" : "option";
    const int own =
        static_cast<std::size_t>(e) < parents.size() && parents[static_cast<std::size_t>(e)] >= 0
            ? parents[static_cast<std::size_t>(e)]
            : e;
    const auto o = params.method_overrides.find(own);
    if (o != params.method_overrides.end()) {
      chosen = o->second;
      m.source = "override";
    }
    m.method = chosen == "auto" ? m.classification.method : parse_layout_method(chosen);
  }
  return out;
}

}  // namespace light_transfer

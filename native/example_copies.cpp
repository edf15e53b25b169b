#include "example_copies.h"

#include <tbb/parallel_for.h>

#include <memory>
#include <utility>

#include "congruent_meshes.h"
#include "detail/cancel_flag.h"
#include "detail/match_surface_sampling.h"
#include "detail/part_rows.h"
#include "detail/pipeline_parts.h"
#include "detail/refine_surface_query.h"

namespace light_transfer {
namespace {

/// A rest of the mesh within this many of a copy's bounding-box diagonals of it is attached.
constexpr double kAttachedGap = 0.02;
/// A rest touching an attached rest is attached too when its bounding-box diagonal is under this
/// share of the copy's.
constexpr double kAttachedPiece = 0.5;
/// Surface samples each way for that test.
constexpr int kAttachedSamples = 2000;

/// The faces of `mesh` listed in `faces` as a compact mesh (vertices in their order).
TriangleMesh sub_mesh(const TriangleMesh& mesh, const std::vector<int>& faces) {
  std::vector<int> index(static_cast<std::size_t>(mesh.V.rows()), -1);
  for (int f : faces)
    for (int k = 0; k < 3; ++k) index[static_cast<std::size_t>(mesh.F(f, k))] = 0;
  TriangleMesh out;
  int n = 0;
  for (int& i : index)
    if (i == 0) i = n++;
  out.V.resize(n, 3);
  for (std::size_t v = 0; v < index.size(); ++v)
    if (index[v] >= 0) out.V.row(index[v]) = mesh.V.row(static_cast<Eigen::Index>(v));
  out.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (int k = 0; k < 3; ++k)
      out.F(static_cast<Eigen::Index>(i), k) = index[static_cast<std::size_t>(mesh.F(faces[i], k))];
  return out;
}

/// The new parts of one target mesh, with their descriptors and matches (empty: keep its parts).
struct Replacement {
  detail::PartRows rows;
  int copies = 0;  ///< the first `copies` parts are copies of example parts
};

Replacement replace_mesh(const std::vector<TransferPart>& example_parts,
                         const std::vector<std::unique_ptr<CongruenceSurface>>& example_surfaces,
                         const ExampleLights& lights, const std::vector<TransferPart>& target_parts,
                         std::size_t begin, std::size_t end, const PartMatches& matches,
                         double max_distance, std::uint64_t seed) {
  Replacement out;
  const TransferPart& first = target_parts[begin];
  if (!first.whole && end - begin != 1) return out;
  const TriangleMesh& whole = first.whole ? *first.whole : first.geometry;
  std::vector<char> claimed(static_cast<std::size_t>(whole.F.rows()), 0);
  for (std::size_t e = 0; e < example_parts.size(); ++e) {
    const TransferPart& ex = example_parts[e];
    // Only whole example meshes: a segment of a segmented example (a lantern's pane, a box) has
    // copies all over other meshes that are no copies of the example.
    if (ex.parent >= 0 || ex.whole || e >= lights.lights.size() || lights.lights[e].size() == 0)
      continue;
    for (const ContainedCopy& c : find_contained_copies(*example_surfaces[e], whole)) {
      std::size_t taken = 0;
      for (int f : c.faces) taken += claimed[static_cast<std::size_t>(f)] ? 1 : 0;
      if (2 * taken > c.faces.size()) continue;  // mostly another example part's copy
      for (int f : c.faces) claimed[static_cast<std::size_t>(f)] = 1;
      TransferPart part{first.mesh,  static_cast<int>(out.rows.parts.size()),
                        ex.geometry, VectorXd(),
                        nullptr,     VectorXi()};
      for (Eigen::Index v = 0; v < part.geometry.V.rows(); ++v)
        part.geometry.V.row(v) = c.transform.apply(ex.geometry.V.row(v).transpose()).transpose();
      if (c.mirrored) part.geometry.F.col(0).swap(part.geometry.F.col(2));
      if (ex.sdf.size() > 0) part.sdf = c.transform.scale * ex.sdf;
      PartDescriptor d = matches.example[e];
      d.area *= c.transform.scale * c.transform.scale;
      d.mean_pair *= c.transform.scale;
      out.rows.parts.push_back(std::move(part));
      out.rows.descriptors.push_back(std::move(d));
      out.rows.match.push_back(static_cast<int>(e));
      out.rows.distance.push_back(0.0);
    }
  }
  out.copies = static_cast<int>(out.rows.parts.size());
  if (out.rows.parts.empty()) return out;
  // What is left of the mesh, per part it belonged to.
  double whole_area = 0.0, left_area = 0.0;
  std::vector<std::pair<std::size_t, std::vector<int>>> left;  // (part, its faces left)
  for (std::size_t i = begin; i < end; ++i) {
    const TransferPart& p = target_parts[i];
    std::vector<int> rows;
    const Eigen::Index n = p.geometry.F.rows();
    for (Eigen::Index f = 0; f < n; ++f) {
      const int w = p.faces.size() == n ? p.faces[f] : static_cast<int>(f);
      if (!claimed[static_cast<std::size_t>(w)]) rows.push_back(static_cast<int>(f));
    }
    if (!rows.empty()) left.emplace_back(i, std::move(rows));
  }
  whole_area = detail::mesh_area(whole);
  for (const auto& [i, rows] : left)
    left_area += detail::mesh_area(sub_mesh(target_parts[i].geometry, rows));
  if (!(left_area > 1e-3 * whole_area)) return out;
  DescriptorParameters dp;
  dp.seed = seed;
  std::vector<PartDescriptor> described;
  for (const auto& [i, rows] : left) {
    const TransferPart& p = target_parts[i];
    TransferPart rest{p.mesh, p.label, sub_mesh(p.geometry, rows), VectorXd(), nullptr, VectorXi()};
    if (p.sdf.size() == p.geometry.F.rows()) {
      rest.sdf.resize(static_cast<Eigen::Index>(rows.size()));
      for (std::size_t k = 0; k < rows.size(); ++k)
        rest.sdf[static_cast<Eigen::Index>(k)] = p.sdf[rows[k]];
    }
    described.push_back(describe_part(rest.geometry, matches.sdf_term ? rest.sdf : VectorXd(), dp));
    out.rows.parts.push_back(std::move(rest));
  }
  VectorXd distance;
  const VectorXi match = match_parts(matches.example, described, max_distance, &distance);
  // A rest that touches a copy (a base, a sign's arm, a post's lamp bracket) is part of that
  // object, which the example shows without it: it stays unlit, and so does a smaller piece
  // touching such a rest (a sign's board hung on its arm, not on the copy).  A rest apart from
  // every copy and from what is attached to one is another object in the mesh and is matched
  // like any part.
  const auto diagonal = [](const TriangleMesh& g) {
    return (g.V.colwise().maxCoeff() - g.V.colwise().minCoeff()).norm();
  };
  // A piece of the mesh as the touching test reads it: its surface, vertices and samples.
  struct Piece {
    const TriangleMesh& mesh;
    detail::SurfaceQuery surface;
    MatrixX3d samples;
  };
  const auto piece = [&](const TriangleMesh& g) {
    return Piece{g, detail::SurfaceQuery(g), detail::sample_surface(g, kAttachedSamples, seed)};
  };
  // Within `gap` of each other: vertices and surface samples each way (an arm through a post has
  // no vertex near it).
  const auto touching = [&](const Piece& a, const Piece& b, double gap) {
    const auto near = [&](const detail::SurfaceQuery& surface, const MatrixX3d& points) {
      for (Eigen::Index v = 0; v < points.rows(); ++v) {
        const Vector3d q = points.row(v).transpose();
        if ((surface.closest_point(q) - q).norm() <= gap) return true;
      }
      return false;
    };
    return near(a.surface, b.mesh.V) || near(b.surface, a.mesh.V) || near(a.surface, b.samples) ||
           near(b.surface, a.samples);
  };
  std::vector<Piece> copies, rests;
  copies.reserve(static_cast<std::size_t>(out.copies));
  rests.reserve(described.size());
  for (int k = 0; k < out.copies; ++k)
    copies.push_back(piece(out.rows.parts[static_cast<std::size_t>(k)].geometry));
  for (std::size_t k = 0; k < described.size(); ++k)
    rests.push_back(piece(out.rows.parts[static_cast<std::size_t>(out.copies) + k].geometry));
  std::vector<int> attached_to(described.size(), -1);  // the copy a rest belongs to
  std::vector<std::size_t> reached;                    // attached rests, in the order found
  for (std::size_t k = 0; k < described.size(); ++k)
    for (int c = 0; c < out.copies && attached_to[k] < 0; ++c) {
      const Piece& copy = copies[static_cast<std::size_t>(c)];
      if (touching(copy, rests[k], kAttachedGap * diagonal(copy.mesh))) {
        attached_to[k] = c;
        reached.push_back(k);
      }
    }
  // Through attached rests, to pieces under kAttachedPiece x the copy's diagonal (a neighbouring
  // building of the copy's size in a joined block is no piece of it).
  for (std::size_t r = 0; r < reached.size(); ++r) {
    const std::size_t k = reached[r];
    const auto c = static_cast<std::size_t>(attached_to[k]);
    const double size = diagonal(copies[c].mesh);
    for (std::size_t j = 0; j < described.size(); ++j) {
      if (attached_to[j] >= 0 || !(diagonal(rests[j].mesh) <= kAttachedPiece * size)) continue;
      if (touching(rests[k], rests[j], kAttachedGap * size)) {
        attached_to[j] = static_cast<int>(c);
        reached.push_back(j);
      }
    }
  }
  for (std::size_t k = 0; k < described.size(); ++k) {
    TransferPart& rest = out.rows.parts[static_cast<std::size_t>(out.copies) + k];
    const bool attached = attached_to[k] >= 0;
    const bool lit = !attached && match[static_cast<Eigen::Index>(k)] >= 0;
    if (attached)
      rest.unlit_reason =
          "attached to a copy of an example part in the same mesh (lit as that copy)";
    out.rows.descriptors.push_back(std::move(described[k]));
    out.rows.match.push_back(lit ? match[static_cast<Eigen::Index>(k)] : -1);
    out.rows.distance.push_back(distance[static_cast<Eigen::Index>(k)]);
  }
  return out;
}

}  // namespace

int split_out_example_copies(const std::vector<TransferPart>& example_parts,
                             const ExampleLights& lights, std::vector<TransferPart>& target_parts,
                             PartMatches& matches, double max_distance, std::uint64_t seed,
                             const ProgressCallback& progress) {
  detail::CancelFlag cancel(progress, "finding copies of the example");
  const auto groups = detail::parts_by_mesh(target_parts);
  // Each example part's anchor, tree and points, built by the first mesh that needs them.
  std::vector<std::unique_ptr<CongruenceSurface>> example_surfaces;
  for (const TransferPart& ex : example_parts)
    example_surfaces.push_back(std::make_unique<CongruenceSurface>(ex.geometry));
  std::vector<Replacement> replaced(groups.size());
  tbb::parallel_for(std::size_t{0}, groups.size(), [&](std::size_t g) {
    if (!cancel.poll(static_cast<double>(g) / static_cast<double>(groups.size()))) return;
    replaced[g] = replace_mesh(example_parts, example_surfaces, lights, target_parts,
                               groups[g].first, groups[g].second, matches, max_distance, seed);
  });
  cancel.check(1.0);
  int found = 0;
  for (const Replacement& r : replaced) found += r.copies;
  if (found == 0) return 0;
  std::vector<detail::PartRows> rows(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) rows[g] = std::move(replaced[g].rows);
  detail::replace_part_rows(target_parts, matches, groups, rows);
  return found;
}

}  // namespace light_transfer

#include "mst_transfer.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/kruskal_min_spanning_tree.hpp>
#include <cmath>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "detail/cancel_flag.h"
#include "detail/match_point_stats.h"
#include "detail/mst_nearest.h"
#include "run_budgets.h"
#include "shell_geodesics.h"

namespace light_transfer {

namespace {

constexpr char kStage[] = "mst transfer";
constexpr double kInf = std::numeric_limits<double>::infinity();
/// Blend fractions this close to 0 or 1 count as the edge's end light itself.
constexpr double kSnapFraction = 1e-9;

/// Union-find whose root is always the lowest index of its set (deterministic representatives).
class LowestRootSets {
 public:
  explicit LowestRootSets(int n) : parent_(static_cast<std::size_t>(n)) {
    for (int i = 0; i < n; ++i) parent_[static_cast<std::size_t>(i)] = i;
  }
  int find(int i) {
    while (parent_[static_cast<std::size_t>(i)] != i) {
      auto& p = parent_[static_cast<std::size_t>(i)];
      p = parent_[static_cast<std::size_t>(p)];
      i = p;
    }
    return i;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[static_cast<std::size_t>(a)] = b;
  }

 private:
  std::vector<int> parent_;
};

struct EdgeWeight {
  double weight = 0.0;
};
using LightGraph = boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS,
                                         boost::no_property, EdgeWeight>;

Vector3d row(const MatrixX3d& m, Eigen::Index i) { return Vector3d(m(i, 0), m(i, 1), m(i, 2)); }

void validate_example(const VoxelShell& example_shell, const MatrixX3d& example_lights) {
  if (example_lights.rows() == 0) throw std::invalid_argument("mst transfer: no example lights");
  if (example_lights.rows() > kMaxLightsPerPart)
    throw std::invalid_argument("mst transfer: " + std::to_string(example_lights.rows()) +
                                " example lights on one part; at most kMaxLightsPerPart = " +
                                std::to_string(kMaxLightsPerPart) + " (run_budgets.h)");
  if (!example_lights.allFinite())
    throw std::invalid_argument("mst transfer: example light positions must be finite");
  if (example_shell.centers.rows() == 0)
    throw std::invalid_argument("mst transfer: the example shell has no voxels");
}

void validate_target(const VoxelShell& target_shell, const MstParameters& params) {
  if (target_shell.centers.rows() == 0)
    throw std::invalid_argument("mst transfer: the target shell has no voxels");
  if (!(params.insertion_factor > 0.0 && params.insertion_factor <= 10.0))
    throw std::invalid_argument("mst transfer: insertion_factor must be in (0, 10]");
  if (!(params.merge_ratio >= 0.0 && params.merge_ratio < 1.0))
    throw std::invalid_argument("mst transfer: merge_ratio must be in [0, 1)");
}

void validate(const VoxelShell& example_shell, const MatrixX3d& example_lights,
              const VoxelShell& target_shell, const MstParameters& params) {
  validate_example(example_shell, example_lights);
  validate_target(target_shell, params);
}

/// Shell edges of the 26-neighbourhood counted once: the 13 offsets after (0, 0, 0) in
/// lexicographic order.
std::vector<Eigen::Vector3i> forward_offsets() {
  std::vector<Eigen::Vector3i> out;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        if (dx > 0 || (dx == 0 && (dy > 0 || (dy == 0 && dz > 0)))) out.emplace_back(dx, dy, dz);
  return out;
}

/// Candidate pairs (source a < source b) -> shortest boundary-crossing length, from the
/// multi-source distances and nearest sources.
std::vector<std::pair<std::pair<int, int>, double>> voronoi_candidates(
    const VoxelShell& shell, const VectorXd& dist, const std::vector<int>& nearest,
    detail::CancelFlag& cancel) {
  const double h = shell.voxel_size;
  const double lengths[4] = {0.0, h, h * std::sqrt(2.0), h * std::sqrt(3.0)};
  const auto offsets = forward_offsets();
  std::vector<std::pair<std::pair<int, int>, double>> out;
  for (Eigen::Index v = 0; v < shell.ijk.rows(); ++v) {
    if ((v & 1023) == 0) cancel.tick(0.4 + 0.1 * static_cast<double>(v) / shell.ijk.rows());
    const int sv = nearest[static_cast<std::size_t>(v)];
    if (sv < 0) continue;
    for (const auto& o : offsets) {
      const int u =
          shell.find(shell.ijk(v, 0) + o.x(), shell.ijk(v, 1) + o.y(), shell.ijk(v, 2) + o.z());
      if (u < 0) continue;
      const int su = nearest[static_cast<std::size_t>(u)];
      if (su < 0 || su == sv) continue;
      const double w = dist[v] + lengths[o.cwiseAbs().sum()] + dist[u];
      out.push_back({{std::min(su, sv), std::max(su, sv)}, w});
    }
  }
  std::sort(out.begin(), out.end());
  // Keep the shortest crossing per pair (the first after sorting).
  out.erase(std::unique(out.begin(), out.end(),
                        [](const auto& x, const auto& y) { return x.first == y.first; }),
            out.end());
  return out;
}

/// The example tree over the lights (see prepare_mst_example).  Lengths are the Voronoi
/// crossing lengths (geodesic), the Euclidean distance (joins) or 0 (coincident).
MstTree example_tree(const VoxelShell& shell, const ShellGraph& graph, const VectorXi& attach,
                     detail::CancelFlag& cancel) {
  const int k = static_cast<int>(attach.size());
  std::vector<int> sources(attach.data(), attach.data() + k);
  std::sort(sources.begin(), sources.end());
  sources.erase(std::unique(sources.begin(), sources.end()), sources.end());
  const int ns = static_cast<int>(sources.size());
  std::vector<int> first_light(static_cast<std::size_t>(ns), -1);  // lowest light per source
  std::vector<int> source_of(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    const int s = static_cast<int>(std::lower_bound(sources.begin(), sources.end(), attach[i]) -
                                   sources.begin());
    source_of[static_cast<std::size_t>(i)] = s;
    if (first_light[static_cast<std::size_t>(s)] < 0) first_light[static_cast<std::size_t>(s)] = i;
  }
  cancel.check(0.05);
  std::vector<int> nearest;
  const VectorXd dist = graph.distances(sources, &nearest);
  cancel.check(0.4);
  const auto candidates = voronoi_candidates(shell, dist, nearest, cancel);
  cancel.check(0.5);

  LightGraph g(static_cast<std::size_t>(k));
  LowestRootSets components(ns);
  double max_geodesic = 0.0;
  for (const auto& [pair, w] : candidates) {
    components.unite(pair.first, pair.second);
    max_geodesic = std::max(max_geodesic, w);
    boost::add_edge(static_cast<std::size_t>(first_light[static_cast<std::size_t>(pair.first)]),
                    static_cast<std::size_t>(first_light[static_cast<std::size_t>(pair.second)]),
                    EdgeWeight{w}, g);
  }
  for (int i = 0; i < k; ++i) {
    const int f = first_light[static_cast<std::size_t>(source_of[static_cast<std::size_t>(i)])];
    if (f != i)
      boost::add_edge(static_cast<std::size_t>(f), static_cast<std::size_t>(i), EdgeWeight{0.0}, g);
  }
  // Joins between shell components: the Euclidean MST of the source voxels holds a shortest
  // edge across every cut, so its crossing edges are enough candidates.
  const double join_offset = 2.0 * max_geodesic + 1.0;
  bool several = false;
  for (int s = 1; s < ns && !several; ++s) several = components.find(s) != components.find(0);
  if (several) {
    MatrixX3d centers(ns, 3);
    for (int s = 0; s < ns; ++s) centers.row(s) = shell.centers.row(sources[s]);
    for (const auto& [a, b] : detail::euclidean_mst(centers)) {
      if (components.find(a) == components.find(b)) continue;
      const double w = join_offset + (centers.row(a) - centers.row(b)).norm();
      boost::add_edge(static_cast<std::size_t>(first_light[static_cast<std::size_t>(a)]),
                      static_cast<std::size_t>(first_light[static_cast<std::size_t>(b)]),
                      EdgeWeight{w}, g);
    }
  }
  std::vector<LightGraph::edge_descriptor> chosen;
  boost::kruskal_minimum_spanning_tree(g, std::back_inserter(chosen),
                                       boost::weight_map(boost::get(&EdgeWeight::weight, g)));
  std::vector<std::pair<std::pair<int, int>, double>> pairs;
  for (const auto& e : chosen) {
    const int a = static_cast<int>(boost::source(e, g));
    const int b = static_cast<int>(boost::target(e, g));
    pairs.push_back({{std::min(a, b), std::max(a, b)}, g[e].weight});
  }
  std::sort(pairs.begin(), pairs.end());

  MstTree tree;
  const auto n = static_cast<Eigen::Index>(pairs.size());
  tree.edges.resize(n, 2);
  tree.example_length.resize(n);
  tree.target_length = VectorXd::Zero(n);
  tree.kind.resize(n);
  tree.attach = attach;
  for (Eigen::Index e = 0; e < n; ++e) {
    const auto [ab, w] = pairs[static_cast<std::size_t>(e)];
    const auto [a, b] = ab;
    tree.edges(e, 0) = a;
    tree.edges(e, 1) = b;
    if (attach[a] == attach[b]) {
      tree.kind[e] = static_cast<int>(MstEdgeKind::kCoincident);
      tree.example_length[e] = 0.0;
    } else if (w < join_offset) {
      tree.kind[e] = static_cast<int>(MstEdgeKind::kGeodesic);
      tree.example_length[e] = w;
    } else {
      tree.kind[e] = static_cast<int>(MstEdgeKind::kJoin);
      tree.example_length[e] =
          (row(shell.centers, attach[a]) - row(shell.centers, attach[b])).norm();
    }
  }
  return tree;
}

/// Smoothing passes ([1 2 1] / 4, ends fixed) applied to a voxel path before measuring it.  The
/// 26-neighbour staircase overestimates a straight line by up to 8 % depending on its direction
/// against the grid (so a rotated target would measure longer than its example); smoothing over a
/// few voxels removes that anisotropy while keeping the path's shape at the light spacing.
constexpr int kPathSmoothing = 12;

/// One tree edge's path on a shell: its voxels and a smoothed polyline (one point per voxel) from
/// the exact foot point of one light to the other's, with cumulative arc length.
struct EdgePath {
  std::vector<int> voxels;
  std::vector<Vector3d> points;
  std::vector<double> arc;  ///< cumulative arc length at each point, world units
  double length() const { return arc.empty() ? 0.0 : arc.back(); }
};

EdgePath shell_path(const ShellGraph& graph, const VoxelShell& shell, int from, int to,
                    const Vector3d& foot_from, const Vector3d& foot_to) {
  EdgePath p;
  if (from == to) {
    p.voxels = {from, to};
  } else {
    p.voxels = graph.path(from, to);
    if (p.voxels.empty()) p.voxels = {from, to};  // other component: a straight segment
  }
  const std::size_t n = p.voxels.size();
  p.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) p.points[i] = row(shell.centers, p.voxels[i]);
  p.points.front() = foot_from;
  p.points.back() = foot_to;
  std::vector<Vector3d> next = p.points;
  for (int pass = 0; pass < kPathSmoothing && n > 2; ++pass) {
    for (std::size_t i = 1; i + 1 < n; ++i)
      next[i] = 0.25 * (p.points[i - 1] + p.points[i + 1]) + 0.5 * p.points[i];
    std::swap(next, p.points);
  }
  p.arc.assign(n, 0.0);
  for (std::size_t i = 1; i < n; ++i)
    p.arc[i] = p.arc[i - 1] + (p.points[i] - p.points[i - 1]).norm();
  return p;
}

/// The point at arc-length fraction f of a path, and the path voxel nearest to it.
std::pair<Vector3d, int> point_on_path(const EdgePath& p, double f) {
  const double s = std::clamp(f, 0.0, 1.0) * p.length();
  const auto it = std::upper_bound(p.arc.begin(), p.arc.end(), s);
  if (it == p.arc.end()) return {p.points.back(), p.voxels.back()};
  const auto hi = static_cast<std::size_t>(it - p.arc.begin());
  if (hi == 0) return {p.points.front(), p.voxels.front()};
  const std::size_t lo = hi - 1;
  const double span = p.arc[hi] - p.arc[lo];
  const double t = span > 0.0 ? (s - p.arc[lo]) / span : 0.0;
  return {p.points[lo] + t * (p.points[hi] - p.points[lo]), t < 0.5 ? p.voxels[lo] : p.voxels[hi]};
}

/// The foot of point q on the surface near shell voxel v: q projected onto the tangent plane of
/// v's closest surface point, or that closest point when the projection strays beyond one voxel.
Vector3d foot_on_shell(const VoxelShell& shell, int v, const Vector3d& q) {
  const Vector3d c = row(shell.closest_point, v);
  const Vector3d n = row(shell.normal, v);
  const Vector3d foot = q - (q - c).dot(n) * n;
  return (foot - row(shell.centers, v)).norm() <= shell.voxel_size ? foot : c;
}

/// A geodesic edge whose target / example length ratio strays from the ratio of its straight
/// chords (the mapped feet against the example's) by more than this share took another route on
/// one shell than on the other (thin bars or spikes voxelize differently when turned, a gap is
/// bridged on one shell only): the chord ratio counts for it instead.  Twice the 8 % + 8 % that
/// two lattice paths can differ by with their direction, well below the detours seen (a fence
/// string between spike tips measured 1.4-2.6x on a rigid copy).
constexpr double kDetour = 0.3;

struct Placement {
  int voxel;
  Vector3d position;
  int a, b;
  double blend;
};

/// The target-side context of the chain walk.
struct ChainTarget {
  const MstTree& tree;
  const VectorXd& ratio;  ///< per edge, the target / example length counted (see kDetour).
  const VectorXd& chord;  ///< per edge, the ratio of the straight chords (0 where unknown).
  const VectorXi& mapped;
  const MatrixX3d& target_feet;
  const std::vector<EdgePath>& paths;
  const MstParameters& params;
};

/// Places the lights of one geodesic chain (nodes[0] .. nodes.back() along `edges`), or unites its
/// nodes into `sets` when it collapses.  The remainder of the example spacings is carried along
/// the chain.
void place_on_chain(const ChainTarget& c, const std::vector<int>& nodes,
                    const std::vector<int>& edges, LowestRootSets& sets,
                    std::vector<Placement>& inserted) {
  const MstTree& tree = c.tree;
  std::vector<double> cum{0.0};
  for (int ce : edges) cum.push_back(cum.back() + c.ratio[ce]);
  const double spans = cum.back();
  if (spans < c.params.merge_ratio) {
    for (int v : nodes) sets.unite(nodes[0], v);
    return;
  }
  // Either measure may keep the example's count: thin bars and spikes voxelize differently on a
  // turned or slightly stretched copy, and their geodesics then differ by 10-15 % where the
  // chords do not.
  double chord_spans = 0.0;
  for (int ce : edges) chord_spans += c.chord[ce] > 0.0 ? c.chord[ce] : c.ratio[ce];
  const MstChainCount count = mst_chain_count(c.params.insertion_factor,
                                              static_cast<int>(edges.size()), spans, chord_spans);
  const bool keep = count.keeps;
  const double wanted = count.count;
  if (!(wanted + static_cast<double>(inserted.size()) < static_cast<double>(kMaxPlacedPerPart)))
    throw std::invalid_argument(
        "mst transfer: the target part would get more than kMaxPlacedPerPart = " +
        std::to_string(kMaxPlacedPerPart) +
        " lights (run_budgets.h; its tree measures that many example spacings: lower "
        "insertion_factor or the target's size)");
  const long m = std::max(1L, std::lround(wanted));
  // With the example's own segments (alpha = 1, a rigid or near-rigid copy) each interior light
  // is its example light, at the point the mapping puts it; otherwise equal steps.
  const bool own_nodes = keep && m == static_cast<long>(edges.size());
  std::size_t i = 1;
  for (long j = 1; j < m; ++j) {
    if (own_nodes) {
      const int v = nodes[static_cast<std::size_t>(j)];
      inserted.push_back({c.mapped[v], row(c.target_feet, v), v, v, 0.0});
      continue;
    }
    const double u = spans * static_cast<double>(j) / static_cast<double>(m);
    while (i + 1 < cum.size() && u >= cum[i]) ++i;
    const double width = cum[i] - cum[i - 1];
    double f = width > 0.0 ? (u - cum[i - 1]) / width : 0.0;
    f = std::clamp(f, 0.0, 1.0);
    const int ce = edges[i - 1];
    int a = nodes[i - 1];
    int b = nodes[i];
    const bool forward = tree.edges(ce, 0) == a;
    auto [pos, vox] = point_on_path(c.paths[static_cast<std::size_t>(ce)], forward ? f : 1.0 - f);
    double blend = f;
    if (f < kSnapFraction) {
      b = a;
      blend = 0.0;
    } else if (f > 1.0 - kSnapFraction) {
      a = b;
      blend = 0.0;
    }
    inserted.push_back({vox, pos, a, b, blend});
  }
}

/// One light per end node or collapsed set (the member whose mapped foot is nearest the set's
/// centroid), in example order.
std::vector<Placement> end_nodes(const ChainTarget& c, const std::vector<char>& is_end,
                                 LowestRootSets& sets) {
  const int k = static_cast<int>(c.mapped.size());
  std::vector<Placement> out;
  std::vector<std::vector<int>> members(static_cast<std::size_t>(k));
  for (int v = 0; v < k; ++v) members[static_cast<std::size_t>(sets.find(v))].push_back(v);
  std::vector<char> done(static_cast<std::size_t>(k), 0);
  for (int v = 0; v < k; ++v) {
    if (!is_end[static_cast<std::size_t>(v)] && sets.find(v) == v && members[v].size() == 1)
      continue;  // an interior chain node: replaced by the lights placed along its chain
    const int root = sets.find(v);
    if (done[static_cast<std::size_t>(root)]) continue;
    done[static_cast<std::size_t>(root)] = 1;
    const auto& set = members[static_cast<std::size_t>(root)];
    Vector3d centroid = Vector3d::Zero();
    for (int w : set) centroid += row(c.target_feet, w);
    centroid /= static_cast<double>(set.size());
    int best = set.front();
    double best_d = kInf;
    for (int w : set) {
      const double d = (row(c.target_feet, w) - centroid).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best = w;
      }
    }
    out.push_back({c.mapped[best], row(c.target_feet, best), best, best, 0.0});
  }
  return out;
}

Placements to_placements(const std::vector<Placement>& out) {
  Placements result;
  const auto n = static_cast<Eigen::Index>(out.size());
  result.voxel.resize(n);
  result.positions.resize(n, 3);
  result.source_a.resize(n);
  result.source_b.resize(n);
  result.blend.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& p = out[static_cast<std::size_t>(i)];
    result.voxel[i] = p.voxel;
    result.positions.row(i) = p.position.transpose();
    result.source_a[i] = p.a;
    result.source_b[i] = p.b;
    result.blend[i] = p.blend;
  }
  return result;
}

/// Cuts the measured tree into chains (paths between nodes of degree != 2; non-geodesic edges
/// alone) and places the lights along them (see transfer_mst): end nodes first, then the
/// inserted lights chain by chain.
Placements place_along_chains(const ChainTarget& c) {
  const MstTree& tree = c.tree;
  const int k = static_cast<int>(c.mapped.size());
  const auto n_edges = static_cast<int>(tree.edges.rows());
  std::vector<std::vector<std::pair<int, int>>> adj(static_cast<std::size_t>(k));
  for (int e = 0; e < n_edges; ++e) {
    adj[static_cast<std::size_t>(tree.edges(e, 0))].emplace_back(tree.edges(e, 1), e);
    adj[static_cast<std::size_t>(tree.edges(e, 1))].emplace_back(tree.edges(e, 0), e);
  }
  std::vector<char> is_end(static_cast<std::size_t>(k), 0);
  for (int v = 0; v < k; ++v) {
    auto& nb = adj[static_cast<std::size_t>(v)];
    std::sort(nb.begin(), nb.end());
    bool end = nb.size() != 2;
    for (const auto& [w, e] : nb)
      end = end || tree.kind[e] != static_cast<int>(MstEdgeKind::kGeodesic);
    is_end[static_cast<std::size_t>(v)] = end;
  }
  LowestRootSets sets(k);
  std::vector<Placement> inserted;
  std::vector<char> used(static_cast<std::size_t>(n_edges), 0);
  for (int start = 0; start < k; ++start) {
    if (!is_end[static_cast<std::size_t>(start)]) continue;
    for (const auto& [first_nb, first_edge] : adj[static_cast<std::size_t>(start)]) {
      if (used[static_cast<std::size_t>(first_edge)]) continue;
      std::vector<int> nodes{start};  // walk the chain
      std::vector<int> edges;
      int cur = start;
      int e = first_edge;
      while (true) {
        used[static_cast<std::size_t>(e)] = 1;
        edges.push_back(e);
        const int next = tree.edges(e, 0) == cur ? tree.edges(e, 1) : tree.edges(e, 0);
        nodes.push_back(next);
        if (is_end[static_cast<std::size_t>(next)]) break;
        const auto& nb = adj[static_cast<std::size_t>(next)];
        e = nb[0].second == e ? nb[1].second : nb[0].second;
        cur = next;
      }
      const auto kind = static_cast<MstEdgeKind>(tree.kind[edges[0]]);
      if (kind == MstEdgeKind::kCoincident) continue;  // both lights kept, nothing inserted
      if (kind == MstEdgeKind::kJoin) {
        if (tree.target_length[edges[0]] < c.params.merge_ratio * tree.example_length[edges[0]])
          sets.unite(nodes[0], nodes[1]);
        continue;
      }
      place_on_chain(c, nodes, edges, sets, inserted);
    }
  }
  std::vector<Placement> out = end_nodes(c, is_end, sets);
  out.insert(out.end(), inserted.begin(), inserted.end());
  return to_placements(out);
}

}  // namespace

MstChainCount mst_chain_count(double insertion_factor, int segments, double spans,
                              double chord_spans) {
  // The share: twice the 26-neighbour direction bias left after smoothing, well below the 1.4x
  // of a stretched target; without it a long chain of a copy would gain or lose a light and
  // shift every light along it.
  constexpr double kKeepCount = 0.08;
  const double expected = insertion_factor * static_cast<double>(segments);
  const bool keeps = std::abs(insertion_factor * spans - expected) <= kKeepCount * expected ||
                     std::abs(insertion_factor * chord_spans - expected) <= kKeepCount * expected;
  return {keeps ? expected : insertion_factor * spans, keeps};
}

MstExample prepare_mst_example(const VoxelShell& example_shell, const MatrixX3d& example_lights,
                               const ProgressCallback& progress) {
  validate_example(example_shell, example_lights);
  detail::CancelFlag cancel(progress, kStage);
  cancel.check(0.0);
  const int k = static_cast<int>(example_lights.rows());
  MstExample ex;
  ex.voxel_size = example_shell.voxel_size;
  ex.light_count = k;
  const VectorXi attach = detail::nearest_shell_voxels(example_shell, example_lights);
  ex.feet.resize(k, 3);
  for (int i = 0; i < k; ++i)
    ex.feet.row(i) = foot_on_shell(example_shell, attach[i], row(example_lights, i)).transpose();
  const ShellGraph graph(example_shell);
  cancel.check(0.02);
  ex.tree = k > 1 ? example_tree(example_shell, graph, attach, cancel) : MstTree{};
  ex.tree.attach = attach;
  MstTree& tree = ex.tree;
  const auto n_edges = static_cast<int>(tree.edges.rows());
  tree.target_length = VectorXd::Zero(n_edges);
  tree.kind.conservativeResize(n_edges);
  tree.example_length.conservativeResize(n_edges);
  // Example lengths along the smoothed paths between the feet (the target side measures alike).
  const double coincident = 1e-6 * example_shell.voxel_size;
  tbb::parallel_for(0, n_edges, [&](int e) {
    if (!cancel.poll(0.5 + 0.5 * e / n_edges)) return;
    const int a = tree.edges(e, 0);
    const int b = tree.edges(e, 1);
    if (tree.kind[e] == static_cast<int>(MstEdgeKind::kGeodesic)) {
      tree.example_length[e] =
          shell_path(graph, example_shell, attach[a], attach[b], row(ex.feet, a), row(ex.feet, b))
              .length();
      if (tree.example_length[e] <= coincident)
        tree.kind[e] = static_cast<int>(MstEdgeKind::kCoincident);
    } else if (tree.kind[e] == static_cast<int>(MstEdgeKind::kJoin)) {
      tree.example_length[e] = (row(ex.feet, a) - row(ex.feet, b)).norm();
    }
  });
  cancel.check(1.0);
  return ex;
}

Placements transfer_mst(const VoxelShell& example_shell, const PartFrame& example_frame,
                        const MatrixX3d& example_lights, const VoxelShell& target_shell,
                        const PartFrame& target_frame, const MstParameters& params,
                        const ProgressCallback& progress, MstTree* tree_out) {
  validate(example_shell, example_lights, target_shell, params);
  const MstExample ex = prepare_mst_example(
      example_shell, example_lights,
      [&](double f, const std::string& s) { return !progress || progress(0.6 * f, s); });
  return transfer_mst(
      ex, example_frame, target_shell, target_frame, params,
      [&](double f, const std::string& s) { return !progress || progress(0.6 + 0.4 * f, s); },
      tree_out);
}

Placements transfer_mst(const MstExample& ex, const PartFrame& example_frame,
                        const VoxelShell& target_shell, const PartFrame& target_frame,
                        const MstParameters& params, const ProgressCallback& progress,
                        MstTree* tree_out) {
  validate_target(target_shell, params);
  if (ex.light_count == 0) throw std::invalid_argument("mst transfer: no example lights");
  detail::CancelFlag cancel(progress, kStage);
  cancel.check(0.0);
  const int k = ex.light_count;
  // Map the lights' feet into the target through the unit cubes, to the nearest target voxel in
  // world units: in the unit cube a part 10x longer than it is wide has its long axis compressed
  // 10x, so "nearest" there jumps voxels along it (two lights 2.5 voxels apart along a rotated
  // bridge's deck mapped to one voxel).
  const MatrixX3d unit = to_unit_cube(example_frame, ex.feet);
  const MatrixX3d mapped_points = from_unit_cube(target_frame, unit);
  const VectorXi mapped = detail::nearest_shell_voxels(target_shell, mapped_points);
  MatrixX3d target_feet(k, 3);
  for (int i = 0; i < k; ++i)
    target_feet.row(i) = foot_on_shell(target_shell, mapped[i], row(mapped_points, i)).transpose();

  MstTree tree = ex.tree;
  tree.mapped = mapped;
  const auto n_edges = static_cast<int>(tree.edges.rows());
  tree.target_length = VectorXd::Zero(n_edges);

  // Measure each geodesic edge on the target along a smoothed path between the lights' feet.
  std::vector<EdgePath> paths(static_cast<std::size_t>(n_edges));
  if (n_edges > 0) {
    const ShellGraph target_graph(target_shell);
    cancel.check(0.1);
    tbb::parallel_for(0, n_edges, [&](int e) {
      if (!cancel.poll(0.1 + 0.8 * e / n_edges)) return;
      const int a = tree.edges(e, 0);
      const int b = tree.edges(e, 1);
      if (tree.kind[e] == static_cast<int>(MstEdgeKind::kGeodesic)) {
        auto& path = paths[static_cast<std::size_t>(e)];
        path = shell_path(target_graph, target_shell, mapped[a], mapped[b], row(target_feet, a),
                          row(target_feet, b));
        tree.target_length[e] = path.length();
      } else if (tree.kind[e] == static_cast<int>(MstEdgeKind::kJoin)) {
        tree.target_length[e] = (row(target_feet, a) - row(target_feet, b)).norm();
      }
    });
    cancel.check(0.9);
  }
  // Per edge, the ratio counted: the geodesic one unless it strays from the chords' (kDetour).
  VectorXd ratio = VectorXd::Zero(n_edges), chords = VectorXd::Zero(n_edges);
  for (int e = 0; e < n_edges; ++e) {
    const int a = tree.edges(e, 0), b = tree.edges(e, 1);
    if (!(tree.example_length[e] > 0.0)) continue;
    ratio[e] = tree.target_length[e] / tree.example_length[e];
    const double chord_s = (row(ex.feet, a) - row(ex.feet, b)).norm();
    if (tree.kind[e] != static_cast<int>(MstEdgeKind::kGeodesic) || !(chord_s > 0.0)) continue;
    const double chord = (row(mapped_points, a) - row(mapped_points, b)).norm() / chord_s;
    chords[e] = chord;
    if (chord > 0.0 && std::abs(ratio[e] / chord - 1.0) > kDetour) ratio[e] = chord;
  }
  Placements result = place_along_chains({tree, ratio, chords, mapped, target_feet, paths, params});
  if (tree_out) *tree_out = std::move(tree);
  cancel.check(1.0);
  return result;
}

}  // namespace light_transfer

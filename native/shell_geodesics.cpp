// Geodesics on a voxel shell: Boost Graph Library Dijkstra on a compressed-sparse-row graph.
#include "shell_geodesics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <boost/graph/astar_search.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <boost/property_map/function_property_map.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace light_transfer {
namespace {

/// Edge property: the number of non-zero coordinate steps (1 face, 2 edge, 3 corner neighbour).
struct Step {
  std::uint8_t order = 1;
};

using Graph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, Step,
                                                 boost::no_property, std::uint32_t, std::uint32_t>;
using Vertex = boost::graph_traits<Graph>::vertex_descriptor;
using Edge = boost::graph_traits<Graph>::edge_descriptor;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Thrown by the visitor to stop Dijkstra once the target is settled.
struct TargetReached {};

class StopAtTarget : public boost::default_dijkstra_visitor {
 public:
  explicit StopAtTarget(Vertex target) : target_(target) {}
  void examine_vertex(Vertex u, const Graph&) const {
    if (u == target_) throw TargetReached{};
  }

 private:
  Vertex target_;
};

/// Records, for every vertex reached through a relaxed edge, the source its parent came from.
class NearestSource : public boost::default_dijkstra_visitor {
 public:
  explicit NearestSource(std::vector<int>* nearest) : nearest_(nearest) {}
  void edge_relaxed(Edge e, const Graph& g) const {
    (*nearest_)[boost::target(e, g)] = (*nearest_)[boost::source(e, g)];
  }

 private:
  std::vector<int>* nearest_;
};

/// The A* counterpart of StopAtTarget; records every vertex it discovers (the only ones whose
/// distance, cost and colour A* changes).
class AstarStopAtTarget : public boost::default_astar_visitor {
 public:
  AstarStopAtTarget(Vertex target, std::vector<Vertex>* touched)
      : target_(target), touched_(touched) {}
  void discover_vertex(Vertex u, const Graph&) const { touched_->push_back(u); }
  void examine_vertex(Vertex u, const Graph&) const {
    if (u == target_) throw TargetReached{};
  }

 private:
  Vertex target_;
  std::vector<Vertex>* touched_;
};

/// Per-thread A* state kept clean between calls (distances and costs infinite, colours white),
/// so that a path costs O(voxels visited), not O(shell voxels) of fills and allocations.
struct AstarScratch {
  std::vector<double> dist, cost;
  std::vector<Vertex> pred, touched;
  std::vector<boost::default_color_type> color;

  void fit(std::size_t n) {
    if (dist.size() >= n) return;
    dist.resize(n, kInfinity);
    cost.resize(n, kInfinity);
    pred.resize(n);
    color.resize(n, boost::white_color);
  }
  void clean() {
    for (Vertex v : touched) {
      dist[v] = kInfinity;
      cost[v] = kInfinity;
      color[v] = boost::white_color;
    }
    touched.clear();
  }
};

AstarScratch& astar_scratch() {
  thread_local AstarScratch scratch;
  return scratch;
}

/// Straight-line distance between voxel centres: a consistent A* heuristic, since every edge is
/// exactly as long as the straight line between its voxel centres.
class StraightLine : public boost::astar_heuristic<Graph, double> {
 public:
  StraightLine(const std::vector<std::array<std::int32_t, 3>>* ijk, Vertex target, double h)
      : ijk_(ijk), target_(target), h_(h) {}
  double operator()(Vertex u) const {
    const auto& a = (*ijk_)[u];
    const auto& b = (*ijk_)[target_];
    const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return h_ * std::sqrt(x * x + y * y + z * z);
  }

 private:
  const std::vector<std::array<std::int32_t, 3>>* ijk_;
  Vertex target_;
  double h_;
};

}  // namespace

struct ShellGraph::Impl {
  Graph graph;
  std::vector<std::array<std::int32_t, 3>> ijk;  // voxel coordinates, for the A* heuristic
  double h = 0.0;
  std::array<double, 4> length{};  // world length of a step of each order
  int n = 0;

  void check(int v, const char* what) const {
    if (v < 0 || v >= n) {
      std::ostringstream msg;
      msg << "shell graph: " << what << " " << v << " is not a voxel index in [0, " << n << ")";
      throw std::invalid_argument(msg.str());
    }
  }

  auto weights() const {
    return boost::make_function_property_map<Edge, double>(
        [this](const Edge& e) { return length[graph[e].order]; });
  }

  /// A* from a to b with the straight-line heuristic, stopping once b is settled: the path's
  /// voxels (a first; empty when unreachable) and its length (infinity when unreachable).
  std::vector<int> astar(int a, int b, double* length) const {
    AstarScratch& w = astar_scratch();
    w.fit(static_cast<std::size_t>(n));
    auto index = boost::get(boost::vertex_index, graph);
    const auto s = static_cast<Vertex>(a), t = static_cast<Vertex>(b);
    const StraightLine heuristic(&ijk, t, h);
    w.dist[s] = 0.0;
    w.cost[s] = heuristic(s);
    w.pred[s] = s;
    w.touched.push_back(s);
    try {
      boost::astar_search_no_init(graph, s, heuristic, AstarStopAtTarget(t, &w.touched),
                                  boost::make_iterator_property_map(w.pred.begin(), index),
                                  boost::make_iterator_property_map(w.cost.begin(), index),
                                  boost::make_iterator_property_map(w.dist.begin(), index),
                                  weights(),
                                  boost::make_iterator_property_map(w.color.begin(), index), index,
                                  std::less<double>(), std::plus<double>(), kInfinity, 0.0);
    } catch (const TargetReached&) {
    } catch (...) {
      w.clean();
      throw;
    }
    const double d = w.dist[t];
    if (length) *length = d;
    std::vector<int> out;
    if (std::isfinite(d))
      for (Vertex v = t;; v = w.pred[v]) {
        out.push_back(static_cast<int>(v));
        if (v == s) break;
      }
    w.clean();
    std::reverse(out.begin(), out.end());
    return out;
  }

  /// Runs Dijkstra from the sources, filling dist and pred.  With a target, stops once it is
  /// settled.  With nearest, fills it with the index (into sources) of each vertex's source.
  void run(const std::vector<int>& sources, std::vector<double>& dist, std::vector<Vertex>& pred,
           int target, std::vector<int>* nearest) const {
    dist.assign(static_cast<std::size_t>(n), kInfinity);
    pred.resize(static_cast<std::size_t>(n));
    for (int v = 0; v < n; ++v) pred[static_cast<std::size_t>(v)] = static_cast<Vertex>(v);
    if (nearest) nearest->assign(static_cast<std::size_t>(n), -1);
    std::vector<Vertex> starts;
    starts.reserve(sources.size());
    for (std::size_t s = 0; s < sources.size(); ++s) {
      check(sources[s], "source");
      const auto v = static_cast<std::size_t>(sources[s]);
      if (nearest && (*nearest)[v] < 0) (*nearest)[v] = static_cast<int>(s);
      starts.push_back(static_cast<Vertex>(v));
    }
    std::sort(starts.begin(), starts.end());
    starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
    auto index = boost::get(boost::vertex_index, graph);
    auto dmap = boost::make_iterator_property_map(dist.begin(), index);
    auto pmap = boost::make_iterator_property_map(pred.begin(), index);
    std::vector<boost::default_color_type> color(static_cast<std::size_t>(n));
    auto cmap = boost::make_iterator_property_map(color.begin(), index);
    const auto compare = std::less<double>();
    const auto combine = std::plus<double>();
    try {
      if (target >= 0) {
        boost::dijkstra_shortest_paths(graph, starts.begin(), starts.end(), pmap, dmap, weights(),
                                       index, compare, combine, kInfinity, 0.0,
                                       StopAtTarget(static_cast<Vertex>(target)), cmap);
      } else if (nearest) {
        boost::dijkstra_shortest_paths(graph, starts.begin(), starts.end(), pmap, dmap, weights(),
                                       index, compare, combine, kInfinity, 0.0,
                                       NearestSource(nearest), cmap);
      } else {
        boost::dijkstra_shortest_paths(graph, starts.begin(), starts.end(), pmap, dmap, weights(),
                                       index, compare, combine, kInfinity, 0.0,
                                       boost::default_dijkstra_visitor(), cmap);
      }
    } catch (const TargetReached&) {
    }
  }
};

namespace {

using EdgeList = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

/// Edges of one block of voxels, rows sorted by source voxel; blocks are joined in order, so the
/// graph does not depend on the thread schedule.
struct EdgeChunk {
  EdgeList edges;
  std::vector<Step> steps;
  void emit(int v, int u, int order) {
    edges.emplace_back(static_cast<std::uint32_t>(v), static_cast<std::uint32_t>(u));
    steps.push_back(Step{static_cast<std::uint8_t>(order)});
  }
};

/// The 26-neighbour edges of voxels sorted by (i, j, k): sorted voxels form columns of equal
/// (i, j) with increasing k; the 9 neighbouring columns are looked up once per column (binary
/// search), then each is swept with a pointer.
std::vector<EdgeChunk> sorted_edges(const VoxelShell& shell, int n) {
  std::vector<std::pair<int, int>> key;
  std::vector<int> first;
  for (int v = 0; v < n; ++v) {
    const std::pair<int, int> ij{shell.ijk(v, 0), shell.ijk(v, 1)};
    if (key.empty() || key.back() != ij) {
      key.push_back(ij);
      first.push_back(v);
    }
  }
  first.push_back(n);
  const int columns = static_cast<int>(key.size());
  constexpr int kColumnsPerChunk = 1024;
  std::vector<EdgeChunk> chunks(
      static_cast<std::size_t>((columns + kColumnsPerChunk - 1) / kColumnsPerChunk));
  tbb::parallel_for(0, static_cast<int>(chunks.size()), [&](int chunk) {
    EdgeChunk& out = chunks[static_cast<std::size_t>(chunk)];
    const int end = std::min(columns, (chunk + 1) * kColumnsPerChunk);
    // A voxel of a surface shell has about 10-20 of its 26 neighbours: one reservation instead
    // of a dozen doublings (and copies) of the chunk's lists.
    const auto voxels =
        static_cast<std::size_t>(first[static_cast<std::size_t>(end)] -
                                 first[static_cast<std::size_t>(chunk) * kColumnsPerChunk]);
    out.edges.reserve(18 * voxels);
    out.steps.reserve(18 * voxels);
    for (int c = chunk * kColumnsPerChunk; c < end; ++c) {
      std::array<int, 9> ptr{}, stop{}, lateral{};
      int count = 0;
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj) {
          const std::pair<int, int> want{key[static_cast<std::size_t>(c)].first + di,
                                         key[static_cast<std::size_t>(c)].second + dj};
          const auto it = std::lower_bound(key.begin(), key.end(), want);
          if (it == key.end() || *it != want) continue;
          const auto col = static_cast<std::size_t>(it - key.begin());
          ptr[static_cast<std::size_t>(count)] = first[col];
          stop[static_cast<std::size_t>(count)] = first[col + 1];
          lateral[static_cast<std::size_t>(count)] = (di != 0) + (dj != 0);
          ++count;
        }
      for (int v = first[static_cast<std::size_t>(c)]; v < first[static_cast<std::size_t>(c) + 1];
           ++v) {
        const int k = shell.ijk(v, 2);
        for (std::size_t q = 0; q < static_cast<std::size_t>(count); ++q) {
          while (ptr[q] < stop[q] && shell.ijk(ptr[q], 2) < k - 1) ++ptr[q];
          for (int u = ptr[q]; u < stop[q] && shell.ijk(u, 2) <= k + 1; ++u)
            if (u != v) out.emit(v, u, lateral[q] + (shell.ijk(u, 2) != k));
        }
      }
    }
  });
  return chunks;
}

/// The 26-neighbour edges of an indexed shell in any order (26 lookups per voxel).
std::vector<EdgeChunk> indexed_edges(const VoxelShell& shell, int n) {
  constexpr int kChunk = 8192;
  std::vector<EdgeChunk> chunks(static_cast<std::size_t>((n + kChunk - 1) / kChunk));
  tbb::parallel_for(0, static_cast<int>(chunks.size()), [&](int chunk) {
    EdgeChunk& out = chunks[static_cast<std::size_t>(chunk)];
    const int end = std::min(n, (chunk + 1) * kChunk);
    for (int v = chunk * kChunk; v < end; ++v) {
      std::array<std::pair<int, int>, 26> row{};
      std::size_t m = 0;
      const int i = shell.ijk(v, 0), j = shell.ijk(v, 1), k = shell.ijk(v, 2);
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk) {
            if (di == 0 && dj == 0 && dk == 0) continue;
            const int u = shell.find(i + di, j + dj, k + dk);
            if (u >= 0) row[m++] = {u, (di != 0) + (dj != 0) + (dk != 0)};
          }
      std::sort(row.begin(), row.begin() + static_cast<std::ptrdiff_t>(m));
      for (std::size_t q = 0; q < m; ++q) out.emit(v, row[q].first, row[q].second);
    }
  });
  return chunks;
}

}  // namespace

ShellGraph::ShellGraph(const VoxelShell& shell) : impl_(std::make_unique<Impl>()) {
  const Eigen::Index rows = shell.ijk.rows();
  if (rows > std::numeric_limits<int>::max() / 2)
    throw std::invalid_argument("shell graph: too many voxels");
  if (rows > 0 && !(shell.voxel_size > 0.0))
    throw std::invalid_argument("shell graph: the shell's voxel size must be > 0");
  const int n = static_cast<int>(rows);
  impl_->n = n;
  const double h = shell.voxel_size;
  impl_->length = {0.0, h, h * std::sqrt(2.0), h * std::sqrt(3.0)};
  impl_->h = h;
  impl_->ijk.resize(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v)
    impl_->ijk[static_cast<std::size_t>(v)] = {shell.ijk(v, 0), shell.ijk(v, 1), shell.ijk(v, 2)};
  const auto less = [&](Eigen::Index a, Eigen::Index b) {
    return std::tie(shell.ijk(a, 0), shell.ijk(a, 1), shell.ijk(a, 2)) <
           std::tie(shell.ijk(b, 0), shell.ijk(b, 1), shell.ijk(b, 2));
  };
  bool sorted = true;
  for (Eigen::Index v = 1; v < rows && sorted; ++v) sorted = less(v - 1, v);
  if (!sorted && n > 0 && shell.find(shell.ijk(0, 0), shell.ijk(0, 1), shell.ijk(0, 2)) != 0)
    throw std::invalid_argument(
        "shell graph: the voxels are neither sorted by (i, j, k) nor indexed (call build_index)");

  std::vector<EdgeChunk> chunks = sorted ? sorted_edges(shell, n) : indexed_edges(shell, n);
  std::size_t m = 0;
  for (const EdgeChunk& c : chunks) m += c.edges.size();
  EdgeList edges;
  std::vector<Step> steps;
  edges.reserve(m);
  steps.reserve(m);
  for (EdgeChunk& c : chunks) {
    edges.insert(edges.end(), c.edges.begin(), c.edges.end());
    steps.insert(steps.end(), c.steps.begin(), c.steps.end());
    c = EdgeChunk{};
  }
  impl_->graph = Graph(boost::edges_are_sorted, edges.begin(), edges.end(), steps.begin(),
                       static_cast<std::uint32_t>(n));
}

ShellGraph::~ShellGraph() = default;
ShellGraph::ShellGraph(ShellGraph&&) noexcept = default;
ShellGraph& ShellGraph::operator=(ShellGraph&&) noexcept = default;

int ShellGraph::voxel_count() const { return impl_->n; }

VectorXd ShellGraph::distances(int source) const {
  return distances(std::vector<int>{source}, nullptr);
}

VectorXd ShellGraph::distances(const std::vector<int>& sources, std::vector<int>* nearest) const {
  if (sources.empty()) throw std::invalid_argument("shell graph: no source voxel given");
  std::vector<double> dist;
  std::vector<Vertex> pred;
  impl_->run(sources, dist, pred, -1, nearest);
  return Eigen::Map<const VectorXd>(dist.data(), static_cast<Eigen::Index>(dist.size()));
}

std::vector<int> ShellGraph::path(int a, int b, double* length) const {
  impl_->check(a, "path start");
  impl_->check(b, "path end");
  return impl_->astar(a, b, length);
}

}  // namespace light_transfer

// Geodesics on a voxel shell: Boost Graph Library Dijkstra on a compressed-sparse-row graph.
#include "shell_geodesics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <boost/property_map/function_property_map.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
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

}  // namespace

struct ShellGraph::Impl {
  Graph graph;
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
  if (n > 0 && shell.find(shell.ijk(0, 0), shell.ijk(0, 1), shell.ijk(0, 2)) != 0)
    throw std::invalid_argument("shell graph: the shell has no index (call build_index)");

  // Neighbours of each voxel, counted then filled (sorted by target for the CSR graph).
  std::vector<std::uint32_t> degree(static_cast<std::size_t>(n) + 1, 0);
  const auto neighbours = [&](int v, auto&& emit) {
    const int i = shell.ijk(v, 0), j = shell.ijk(v, 1), k = shell.ijk(v, 2);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          if (di == 0 && dj == 0 && dk == 0) continue;
          const int u = shell.find(i + di, j + dj, k + dk);
          if (u >= 0) emit(u, static_cast<std::uint8_t>((di != 0) + (dj != 0) + (dk != 0)));
        }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v != r.end(); ++v) {
      std::uint32_t d = 0;
      neighbours(v, [&](int, std::uint8_t) { ++d; });
      degree[static_cast<std::size_t>(v) + 1] = d;
    }
  });
  for (std::size_t v = 0; v < static_cast<std::size_t>(n); ++v) degree[v + 1] += degree[v];
  const std::size_t m = degree[static_cast<std::size_t>(n)];
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges(m);
  std::vector<Step> steps(m);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v != r.end(); ++v) {
      std::size_t e = degree[static_cast<std::size_t>(v)];
      neighbours(v, [&](int u, std::uint8_t order) {
        edges[e] = {static_cast<std::uint32_t>(v), static_cast<std::uint32_t>(u)};
        steps[e].order = order;
        ++e;
      });
    }
  });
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
  std::vector<double> dist;
  std::vector<Vertex> pred;
  impl_->run({a}, dist, pred, b, nullptr);
  const double d = dist[static_cast<std::size_t>(b)];
  if (length) *length = d;
  std::vector<int> out;
  if (!std::isfinite(d)) return out;
  for (Vertex v = static_cast<Vertex>(b);; v = pred[v]) {
    out.push_back(static_cast<int>(v));
    if (v == static_cast<Vertex>(a)) break;
  }
  std::reverse(out.begin(), out.end());
  return out;
}

}  // namespace light_transfer

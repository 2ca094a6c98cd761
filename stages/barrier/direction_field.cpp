// The two-level direction field of paper 3.2: constrained, cotan-weighted
// [PP93] Laplacian smoothing with reprojection into the tangent plane, first
// on the sites' Delaunay graph, then on the surface triangulation.

#include "stages/barrier/direction_field.h"

#include "engine/errors.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace scales {
namespace {

Vec3d tangent_unit(const Vec3d& v, const Vec3d& n) {
  const Vec3d t = v - OpenMesh::dot(v, n) * n;
  const double len = t.norm();
  return len > 1e-12 ? t / len : Vec3d(0, 0, 0);
}

Vec3d any_tangent(const Vec3d& n) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) < std::abs(n[k])) k = i;
  Vec3d e(0, 0, 0);
  e[k] = 1;
  return tangent_unit(e, n);
}

//! cot of the angle at c in triangle (a, b, c); nullopt when degenerate.
std::optional<double> cot_at(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d u = a - c, v = b - c;
  const double cross = OpenMesh::cross(u, v).norm();
  if (!(cross > 1e-12 * u.norm() * v.norm())) return std::nullopt;
  return OpenMesh::dot(u, v) / cross;
}

//! Positive edge weights from accumulated cotans: raised to min_weight x the
//! mean positive weight; edges with no (valid) triangle get the mean.
int finish_weights(std::vector<double>& w, const std::vector<char>& has_triangle, double min_weight) {
  double sum = 0;
  size_t n = 0;
  for (size_t e = 0; e < w.size(); ++e)
    if (has_triangle[e] && w[e] > 0) {
      sum += w[e];
      ++n;
    }
  const double mean = n ? sum / n : 1.0;
  int fallback = 0;
  for (size_t e = 0; e < w.size(); ++e) {
    if (!has_triangle[e]) {
      w[e] = mean;
      ++fallback;
    } else {
      w[e] = std::max(w[e], min_weight * mean);
    }
  }
  return fallback;
}

//! A weighted undirected graph in compressed rows, both directions stored.
struct Graph {
  std::vector<int> offset;       // n + 1
  std::vector<int> neighbour;
  std::vector<double> weight;
  std::vector<std::array<int, 2>> edges;
  std::vector<double> edge_weight;
};

Graph make_graph(int n, std::vector<std::array<int, 2>> edges, std::vector<double> weights) {
  Graph g;
  g.offset.assign(n + 1, 0);
  for (const auto& e : edges) {
    ++g.offset[e[0] + 1];
    ++g.offset[e[1] + 1];
  }
  for (int i = 0; i < n; ++i) g.offset[i + 1] += g.offset[i];
  g.neighbour.resize(g.offset[n]);
  g.weight.resize(g.offset[n]);
  std::vector<int> fill(g.offset.begin(), g.offset.end() - 1);
  for (size_t e = 0; e < edges.size(); ++e) {
    const auto [a, b] = edges[e];
    g.neighbour[fill[a]] = b;
    g.weight[fill[a]++] = weights[e];
    g.neighbour[fill[b]] = a;
    g.weight[fill[b]++] = weights[e];
  }
  g.edges = std::move(edges);
  g.edge_weight = std::move(weights);
  return g;
}

double dirichlet_energy(const Graph& g, const std::vector<Vec3d>& d) {
  // Serial sum in edge order: the same figure for any thread count.
  double e = 0;
  for (size_t k = 0; k < g.edges.size(); ++k)
    e += g.edge_weight[k] * (d[g.edges[k][0]] - d[g.edges[k][1]]).sqrnorm();
  return e;
}

struct SmoothOutcome {
  int iterations = 0;
  bool converged = false;
};

//! Jacobi steps of the constrained smoothing: every free node takes the
//! weighted mean of its neighbours' previous directions, projected into its
//! tangent plane and normalised. Held nodes and isolated nodes stay put.
SmoothOutcome smooth(const Graph& g, const std::vector<Vec3d>& normals, const std::vector<char>& held,
                     std::vector<Vec3d>& dir, const FieldParams& params) {
  const int n = static_cast<int>(dir.size());
  // Row-normalised weights, once: the step is then a plain weighted sum.
  std::vector<double> weight(g.weight.size());
  for (int i = 0; i < n; ++i) {
    double wsum = 0;
    for (int k = g.offset[i]; k < g.offset[i + 1]; ++k) wsum += g.weight[k];
    for (int k = g.offset[i]; k < g.offset[i + 1]; ++k) weight[k] = g.weight[k] / wsum;
  }
  std::vector<Vec3d> next(dir);
  const double tol2 = params.tolerance * params.tolerance;
  SmoothOutcome out;
  for (int it = 0; it < params.iterations; ++it) {
    const double change2 = tbb::parallel_reduce(
        tbb::blocked_range<int>(0, n, 1024), 0.0,
        [&](const tbb::blocked_range<int>& r, double local) {
          for (int i = r.begin(); i != r.end(); ++i) {
            if (held[i] || g.offset[i] == g.offset[i + 1]) {
              next[i] = dir[i];
              continue;
            }
            double sx = 0, sy = 0, sz = 0;
            for (int k = g.offset[i]; k < g.offset[i + 1]; ++k) {
              const Vec3d& d = dir[g.neighbour[k]];
              sx += weight[k] * d[0];
              sy += weight[k] * d[1];
              sz += weight[k] * d[2];
            }
            const Vec3d& nm = normals[i];
            const double dn = sx * nm[0] + sy * nm[1] + sz * nm[2];
            const Vec3d t(sx - dn * nm[0], sy - dn * nm[1], sz - dn * nm[2]);
            const double len2 = t.sqrnorm();
            // Neighbours that cancel out (a singularity): keep the direction.
            next[i] = len2 > 1e-24 ? t / std::sqrt(len2) : dir[i];
            local = std::max(local, (next[i] - dir[i]).sqrnorm());
          }
          return local;
        },
        [](double a, double b) { return std::max(a, b); });
    dir.swap(next);
    out.iterations = it + 1;
    if (change2 < tol2) {
      out.converged = true;
      break;
    }
  }
  return out;
}

//! Angle-weighted unit vertex normals.
std::vector<Vec3d> vertex_normals(const TriMesh& mesh) {
  std::vector<Vec3d> normals(mesh.n_vertices(), Vec3d(0, 0, 0));
  for (auto f : mesh.faces()) {
    std::array<VertexHandle, 3> v;
    int i = 0;
    for (auto fv : mesh.fv_range(f)) v[i++] = fv;
    Vec3d fn = OpenMesh::cross(mesh.point(v[1]) - mesh.point(v[0]), mesh.point(v[2]) - mesh.point(v[0]));
    const double len = fn.norm();
    if (!(len > 0)) continue;
    fn /= len;
    for (int k = 0; k < 3; ++k) {
      const Vec3d a = mesh.point(v[(k + 1) % 3]) - mesh.point(v[k]);
      const Vec3d b = mesh.point(v[(k + 2) % 3]) - mesh.point(v[k]);
      const double la = a.norm(), lb = b.norm();
      if (la == 0 || lb == 0) continue;
      normals[v[k].idx()] += fn * std::acos(std::clamp(OpenMesh::dot(a, b) / (la * lb), -1.0, 1.0));
    }
  }
  for (auto& n : normals) {
    const double len = n.norm();
    n = len > 0 ? n / len : Vec3d(0, 0, 1);
  }
  return normals;
}

}  // namespace

FieldResult smooth_site_directions(std::vector<Site>& sites, const SiteGraph& graph,
                                   const FieldParams& params) {
  const int n = static_cast<int>(sites.size());
  auto check = [&](int id, const std::string& what) {
    if (id < 0 || id >= n)
      throw InvalidInput("site graph: " + what + " names site " + std::to_string(id) + " of " +
                         std::to_string(n));
  };

  // The edge set: the graph's edges and every triangle side, each once.
  std::vector<std::array<int, 2>> edges;
  edges.reserve(graph.edges.size() + 3 * graph.triangles.size());
  for (size_t e = 0; e < graph.edges.size(); ++e) {
    auto [a, b] = graph.edges[e];
    check(a, "edge " + std::to_string(e));
    check(b, "edge " + std::to_string(e));
    if (a == b) continue;
    edges.push_back({std::min(a, b), std::max(a, b)});
  }
  for (size_t t = 0; t < graph.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = graph.triangles[t][k], b = graph.triangles[t][(k + 1) % 3];
      check(a, "triangle " + std::to_string(t));
      if (a != b) edges.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());

  // Cotan weights: each triangle adds cot(angle)/2 to the side opposite the angle.
  std::vector<double> w(edges.size(), 0.0);
  std::vector<char> has_triangle(edges.size(), 0);
  auto edge_index = [&](int a, int b) {
    const std::array<int, 2> key{std::min(a, b), std::max(a, b)};
    return std::lower_bound(edges.begin(), edges.end(), key) - edges.begin();
  };
  for (const auto& tri : graph.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3], c = tri[(k + 2) % 3];
      if (a == b || b == c || a == c) break;
      const auto cot = cot_at(sites[a].position, sites[b].position, sites[c].position);
      if (!cot) continue;
      const auto e = edge_index(a, b);
      w[e] += 0.5 * *cot;
      has_triangle[e] = 1;
    }
  FieldResult result;
  result.fallback_edges = finish_weights(w, has_triangle, params.min_weight);
  const Graph g = make_graph(n, std::move(edges), std::move(w));

  std::vector<Vec3d> dir(n), normals(n);
  std::vector<char> held(n, 0);
  for (int i = 0; i < n; ++i) {
    dir[i] = sites[i].frame.ox;
    normals[i] = sites[i].frame.oz;
    held[i] = sites[i].lateral ? 1 : 0;
  }
  result.energy_before = dirichlet_energy(g, dir);
  const SmoothOutcome o = smooth(g, normals, held, dir, params);
  result.iterations = o.iterations;
  result.converged = o.converged;
  result.energy_after = dirichlet_energy(g, dir);

  for (int i = 0; i < n; ++i) {
    if (sites[i].lateral) continue;
    Vec3d ox = tangent_unit(dir[i], normals[i]);
    if (ox.sqrnorm() == 0) ox = any_tangent(normals[i]);
    sites[i].frame.ox = ox;
    sites[i].frame.oy = OpenMesh::cross(normals[i], ox);
  }
  return result;
}

SurfaceField smooth_surface_field(const TriMesh& surface, const std::vector<int>& vertex_site,
                                  const std::vector<Site>& sites,
                                  const std::vector<int>& held_vertices, const FieldParams& params,
                                  const std::vector<Vec3d>& held_directions) {
  const int nv = static_cast<int>(surface.n_vertices());
  if (static_cast<int>(vertex_site.size()) != nv)
    throw InvalidInput("surface field: " + std::to_string(vertex_site.size()) +
                       " vertex sites for " + std::to_string(nv) + " vertices");
  if (!held_directions.empty() && held_directions.size() != held_vertices.size())
    throw InvalidInput("surface field: " + std::to_string(held_directions.size()) +
                       " held directions for " + std::to_string(held_vertices.size()) +
                       " held vertices");
  for (int v = 0; v < nv; ++v)
    if (vertex_site[v] >= static_cast<int>(sites.size()))
      throw InvalidInput("surface field: vertex " + std::to_string(v) + " names site " +
                         std::to_string(vertex_site[v]) + " of " + std::to_string(sites.size()));

  const std::vector<Vec3d> normals = vertex_normals(surface);
  auto active = [&](int v) { return vertex_site[v] >= 0; };

  // Edges between taking-part vertices, with cotan weights from all their faces.
  std::vector<int> edge_slot(surface.n_edges(), -1);
  std::vector<std::array<int, 2>> edges;
  for (auto e : surface.edges()) {
    const auto h = surface.halfedge_handle(e, 0);
    const int a = surface.from_vertex_handle(h).idx(), b = surface.to_vertex_handle(h).idx();
    if (!active(a) || !active(b)) continue;
    edge_slot[e.idx()] = static_cast<int>(edges.size());
    edges.push_back({std::min(a, b), std::max(a, b)});
  }
  std::vector<double> w(edges.size(), 0.0);
  std::vector<char> has_triangle(edges.size(), 0);
  for (auto f : surface.faces())
    for (auto h : surface.fh_range(f)) {
      const int slot = edge_slot[surface.edge_handle(h).idx()];
      if (slot < 0) continue;
      const auto cot = cot_at(surface.point(surface.from_vertex_handle(h)),
                              surface.point(surface.to_vertex_handle(h)),
                              surface.point(surface.to_vertex_handle(surface.next_halfedge_handle(h))));
      if (!cot) continue;
      w[slot] += 0.5 * *cot;
      has_triangle[slot] = 1;
    }
  finish_weights(w, has_triangle, params.min_weight);
  const Graph g = make_graph(nv, std::move(edges), std::move(w));

  // Initial field: each vertex inherits its Voronoi site's direction.
  std::vector<Vec3d> dir(nv, Vec3d(0, 0, 0));
  for (int v = 0; v < nv; ++v) {
    if (!active(v)) continue;
    dir[v] = tangent_unit(sites[vertex_site[v]].frame.ox, normals[v]);
    if (dir[v].sqrnorm() == 0) dir[v] = any_tangent(normals[v]);
  }
  std::vector<char> held(nv, 0);
  for (size_t i = 0; i < held_vertices.size(); ++i) {
    const int v = held_vertices[i];
    if (v < 0 || v >= nv)
      throw InvalidInput("surface field: held vertex " + std::to_string(v) + " of " + std::to_string(nv));
    if (!active(v)) continue;  // outside the growth region: takes no part
    held[v] = 1;
    if (!held_directions.empty()) {
      const Vec3d t = tangent_unit(held_directions[i], normals[v]);
      if (t.sqrnorm() > 0) dir[v] = t;
    }
  }
  // Inactive vertices have no edges, so they keep the zero vector.

  SurfaceField field;
  field.energy_before = dirichlet_energy(g, dir);
  const SmoothOutcome o = smooth(g, normals, held, dir, params);
  field.iterations = o.iterations;
  field.converged = o.converged;
  field.energy_after = dirichlet_energy(g, dir);
  field.directions = std::move(dir);
  return field;
}

}  // namespace scales

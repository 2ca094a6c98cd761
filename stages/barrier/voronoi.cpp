//! Discrete restricted Voronoi diagram (paper 3; Teichmann & Teller, "Polygonal
//! approximation of Voronoi diagrams of a set of triangles in three dimensions",
//! MIT LCS TR 766, 1997): the dual site graph and the face subdivision of a
//! vertex colouring (engine/mesh/site_coloring).

#include "stages/barrier/voronoi.h"

#include "engine/core/errors.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/site_coloring.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

namespace scales {


SiteGraph site_graph(const TriMesh& surface, const VoronoiColoring& coloring) {
  if (coloring.site.size() != surface.n_vertices())
    throw InvalidInput("site_graph: the coloring has " + std::to_string(coloring.site.size()) +
                       " entries for a mesh of " + std::to_string(surface.n_vertices()) + " vertices");
  SiteGraph g;
  const auto& col = coloring.site;
  for (auto e : surface.edges()) {
    const auto h = surface.halfedge_handle(e, 0);
    const int a = col[surface.from_vertex_handle(h).idx()];
    const int b = col[surface.to_vertex_handle(h).idx()];
    if (a >= 0 && b >= 0 && a != b) g.edges.push_back({std::min(a, b), std::max(a, b)});
  }
  for (auto f : surface.faces()) {
    std::array<int, 3> t;
    int k = 0;
    for (auto v : surface.fv_range(f)) t[k++] = col[v.idx()];
    std::sort(t.begin(), t.end());
    if (t[0] >= 0 && t[0] != t[1] && t[1] != t[2]) g.triangles.push_back(t);
  }
  std::sort(g.edges.begin(), g.edges.end());
  g.edges.erase(std::unique(g.edges.begin(), g.edges.end()), g.edges.end());
  std::sort(g.triangles.begin(), g.triangles.end());
  g.triangles.erase(std::unique(g.triangles.begin(), g.triangles.end()), g.triangles.end());
  return g;
}

namespace {

//! Rejects flags, a coloring or site ids that do not fit the surface and sites.
void check_subdivision_input(const TriMesh& surface, const std::vector<char>& growth_faces,
                             const VoronoiColoring& coloring, const std::vector<Site>& sites) {
  check_face_flags(surface, growth_faces, "subdivide_by_coloring");
  const int nv = static_cast<int>(surface.n_vertices());
  if (static_cast<int>(coloring.site.size()) != nv)
    throw InvalidInput("subdivide_by_coloring: the coloring has " +
                       std::to_string(coloring.site.size()) + " entries for a mesh of " +
                       std::to_string(nv) + " vertices");
  for (int c : coloring.site)
    if (c >= static_cast<int>(sites.size()))
      throw InvalidInput("subdivide_by_coloring: the coloring names site " + std::to_string(c) +
                         " of " + std::to_string(sites.size()));
}

//! Per edge: where along it (from halfedge 0's start) the two sites'
//! distances are equal, by bisection, clamped to [0.1, 0.9]; -1 for an edge
//! that is not bicoloured or touches no growth face.
std::vector<double> split_parameters(const TriMesh& surface, const std::vector<char>& growth_faces,
                                     const std::vector<int>& col, const std::vector<Site>& sites, double alpha) {
  constexpr double kClampLo = 0.1, kClampHi = 0.9;
  constexpr int kBisections = 30;
  const int ne = static_cast<int>(surface.n_edges());
  std::vector<double> edge_t(ne, -1.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, ne, 512), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) {
      const EdgeHandle e(i);
      const auto h0 = surface.halfedge_handle(e, 0), h1 = surface.halfedge_handle(e, 1);
      const auto f0 = surface.face_handle(h0), f1 = surface.face_handle(h1);
      const bool growth = (f0.is_valid() && growth_faces[f0.idx()]) ||
                          (f1.is_valid() && growth_faces[f1.idx()]);
      const int a = col[surface.from_vertex_handle(h0).idx()];
      const int b = col[surface.to_vertex_handle(h0).idx()];
      if (!growth || a < 0 || b < 0 || a == b) continue;
      const Vec3d p = surface.point(surface.from_vertex_handle(h0));
      const Vec3d q = surface.point(surface.to_vertex_handle(h0));
      double lo = 0, hi = 1;
      for (int it = 0; it < kBisections; ++it) {
        const double mid = 0.5 * (lo + hi);
        const Vec3d x = p + mid * (q - p);
        if (site_distance(x, sites[a], alpha) < site_distance(x, sites[b], alpha)) lo = mid;
        else hi = mid;
      }
      edge_t[i] = std::clamp(0.5 * (lo + hi), kClampLo, kClampHi);
    }
  });
  return edge_t;
}

//! points: the surface's vertices, then one per split edge (in edge order),
//! with out.vertex_site (a split point: the lower of its two sites) and
//! out.split_edges. Returns per edge its split point, -1 when unsplit.
std::vector<int> add_split_points(const TriMesh& surface, const std::vector<int>& col,
                                  const std::vector<double>& edge_t, std::vector<Vec3d>& points,
                                  RestrictedVoronoi& out) {
  const int ne = static_cast<int>(surface.n_edges());
  points.reserve(surface.n_vertices());
  for (auto v : surface.vertices()) points.push_back(surface.point(v));
  out.vertex_site.assign(col.begin(), col.end());
  std::vector<int> edge_vertex(ne, -1);
  for (int i = 0; i < ne; ++i) {
    if (edge_t[i] < 0) continue;
    const auto h0 = surface.halfedge_handle(EdgeHandle(i), 0);
    const auto va = surface.from_vertex_handle(h0), vb = surface.to_vertex_handle(h0);
    edge_vertex[i] = static_cast<int>(points.size());
    points.push_back(surface.point(va) + edge_t[i] * (surface.point(vb) - surface.point(va)));
    out.vertex_site.push_back(std::min(col[va.idx()], col[vb.idx()]));
    ++out.split_edges;
  }
  return edge_vertex;
}

//! One face to subdivide: its corners v (in halfedge order from the face's
//! halfedge), the split point m[k] of its edge v_k v_k+1 (-1: none), and how
//! many edges are split.
struct FaceSplit {
  std::array<int, 3> v, m;
  int splits = 0;
};

//! Per face, its FaceSplit.
std::vector<FaceSplit> face_splits(const TriMesh& surface, const std::vector<int>& edge_vertex) {
  const int nf = static_cast<int>(surface.n_faces());
  std::vector<FaceSplit> fs(nf);
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 1024), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) {
      auto h = surface.halfedge_handle(FaceHandle(i));
      FaceSplit& s = fs[i];
      for (int k = 0; k < 3; ++k, h = surface.next_halfedge_handle(h)) {
        s.v[k] = surface.from_vertex_handle(h).idx();
        s.m[k] = edge_vertex[surface.edge_handle(h).idx()];
        s.splits += s.m[k] >= 0;
      }
    }
  });
  return fs;
}

//! Serial, in face order, so that the ids are stable: face_offset (per face,
//! its first piece; nf + 1 entries) and, per face with three split edges, a
//! centre point at the mean of its split points (`centre`, -1 elsewhere;
//! appended to points and out.vertex_site, counted in out.centre_vertices).
//! \throw InternalError when a growth face has a corner without a site.
void number_pieces(const std::vector<char>& growth_faces, const std::vector<int>& col,
                   const std::vector<FaceSplit>& fs, std::vector<Vec3d>& points, RestrictedVoronoi& out,
                   std::vector<int>& face_offset, std::vector<int>& centre) {
  const int nf = static_cast<int>(fs.size());
  face_offset.assign(nf + 1, 0);
  centre.assign(nf, -1);
  for (int i = 0; i < nf; ++i) {
    const FaceSplit& s = fs[i];
    if (growth_faces[i])
      for (int k = 0; k < 3; ++k)
        if (col[s.v[k]] < 0)
          throw InternalError("subdivide_by_coloring: vertex " + std::to_string(s.v[k]) +
                              " of growth face " + std::to_string(i) + " has no site");
    static constexpr int kPieces[4] = {1, 2, 3, 6};
    face_offset[i + 1] = face_offset[i] + kPieces[s.splits];
    if (s.splits == 3) {
      centre[i] = static_cast<int>(points.size());
      points.push_back((points[s.m[0]] + points[s.m[1]] + points[s.m[2]]) / 3.0);
      const bool g = growth_faces[i];
      out.vertex_site.push_back(
          g ? std::min({col[s.v[0]], col[s.v[1]], col[s.v[2]]}) : -1);
      ++out.centre_vertices;
    }
  }
}

//! The cosine of the smallest angle of the 3D triangle (a, b, c), the one
//! opposite its shortest edge (1 when an edge has no length).
double cos_smallest_angle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double la = (b - c).sqrnorm(), lb = (c - a).sqrnorm(), lc = (a - b).sqrnorm();
  const double s = std::min({la, lb, lc});
  if (!(s > 0)) return 1;
  return (la + lb + lc - 2 * s) / (2 * std::sqrt(la * lb * lc / s));
}

//! For the convex quad (p0, p1, p2, p3): whether the diagonal p0 p2 gives
//! triangles with a larger smallest angle than p1 p3 (ties: p0 p2).
bool first_diagonal_better(const std::vector<Vec3d>& points, int p0, int p1, int p2, int p3) {
  const Vec3d &a = points[p0], &b = points[p1], &c = points[p2], &d = points[p3];
  const double first = std::max(cos_smallest_angle(a, b, c), cos_smallest_angle(a, c, d));
  const double second = std::max(cos_smallest_angle(a, b, d), cos_smallest_angle(b, c, d));
  return first <= second;
}

//! The pieces, from face_offset on, in the input's orientation (each listed
//! counter-clockwise like its face), with out.face_region: a piece's region
//! is the colour of its original corner, -1 outside the growth region. A
//! face with two split edges cuts its quad along the diagonal with the larger
//! smallest angle, and so does each corner quad of a face with three.
std::vector<std::array<int, 3>> cut_faces(const std::vector<char>& growth_faces, const std::vector<int>& col,
                                          const std::vector<FaceSplit>& fs, const std::vector<Vec3d>& points,
                                          const std::vector<int>& face_offset, const std::vector<int>& centre,
                                          RestrictedVoronoi& out) {
  const int nf = static_cast<int>(fs.size());
  const int n_out = face_offset[nf];
  std::vector<std::array<int, 3>> tris(n_out);
  out.face_region.assign(n_out, -1);
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 512), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) {
      const FaceSplit& s = fs[i];
      const bool g = growth_faces[i];
      int o = face_offset[i];
      auto emit = [&](int a, int b, int c, int colour_vertex) {
        tris[o] = {a, b, c};
        out.face_region[o] = g ? col[colour_vertex] : -1;
        ++o;
      };
      const auto& v = s.v;
      const auto& m = s.m;
      if (s.splits == 0) {
        emit(v[0], v[1], v[2], v[0]);
      } else if (s.splits == 1) {
        const int k = m[0] >= 0 ? 0 : (m[1] >= 0 ? 1 : 2);
        const int a = v[k], b = v[(k + 1) % 3], c = v[(k + 2) % 3];
        emit(a, m[k], c, a);
        emit(m[k], b, c, b);
      } else if (s.splits == 2) {
        const int k = m[0] < 0 ? 0 : (m[1] < 0 ? 1 : 2);  // the unsplit edge v_k v_k+1
        const int a = v[k], b = v[(k + 1) % 3], c = v[(k + 2) % 3];
        const int mbc = m[(k + 1) % 3], mca = m[(k + 2) % 3];
        emit(mbc, c, mca, c);
        // The quad a b mbc mca (convex: a triangle less a corner), cut along
        // the diagonal whose two triangles have the larger smallest angle.
        if (first_diagonal_better(points, a, b, mbc, mca)) {
          emit(a, b, mbc, a);
          emit(a, mbc, mca, a);
        } else {
          emit(a, b, mca, a);
          emit(b, mbc, mca, b);
        }
      } else {
        // Each corner's quad v_k m_k c m_{k-1} (convex: c is the centroid of
        // the splits), cut along v_k c or along m_{k-1} m_k, whichever
        // leaves the larger smallest angle: the region boundary m c m stays.
        const int c = centre[i];
        for (int k = 0; k < 3; ++k) {
          const int mp = m[(k + 2) % 3];
          if (first_diagonal_better(points, v[k], m[k], c, mp)) {
            emit(v[k], m[k], c, v[k]);
            emit(v[k], c, mp, v[k]);
          } else {
            emit(v[k], m[k], mp, v[k]);
            emit(m[k], c, mp, v[k]);
          }
        }
      }
    }
  });
  return tris;
}

//! out.mesh from points and pieces: input vertices keep their ids, new ones
//! follow. In one pass over the half-edges (the same mesh add_face makes,
//! without its serial fan updates); add_face only to name the piece when
//! that declines. \throw InternalError on a non-manifold subdivision.
void build_subdivided_mesh(const std::vector<Vec3d>& points, const std::vector<std::array<int, 3>>& tris,
                           RestrictedVoronoi& out) {
  if (build_trimesh(points, tris, out.mesh)) return;
  const int n_out = static_cast<int>(tris.size());
  out.mesh.reserve(points.size(), points.size() + n_out, n_out);
  for (const auto& p : points) out.mesh.add_vertex(p);
  for (int i = 0; i < n_out; ++i) {
    const auto f = out.mesh.add_face(VertexHandle(tris[i][0]), VertexHandle(tris[i][1]),
                                     VertexHandle(tris[i][2]));
    if (!f.is_valid())
      throw InternalError("subdivide_by_coloring: piece " + std::to_string(i) +
                          " could not be added (non-manifold subdivision)");
  }
}

}  // namespace

RestrictedVoronoi subdivide_by_coloring(const TriMesh& surface,
                                        const std::vector<char>& growth_faces,
                                        const VoronoiColoring& coloring,
                                        const std::vector<Site>& sites, double alpha) {
  check_subdivision_input(surface, growth_faces, coloring, sites);
  const auto& col = coloring.site;
  const std::vector<double> edge_t = split_parameters(surface, growth_faces, col, sites, alpha);
  RestrictedVoronoi out;
  std::vector<Vec3d> points;
  const std::vector<int> edge_vertex = add_split_points(surface, col, edge_t, points, out);
  const std::vector<FaceSplit> fs = face_splits(surface, edge_vertex);
  std::vector<int> face_offset, centre;
  number_pieces(growth_faces, col, fs, points, out, face_offset, centre);
  const std::vector<std::array<int, 3>> tris = cut_faces(growth_faces, col, fs, points, face_offset, centre, out);
  build_subdivided_mesh(points, tris, out);
  return out;
}

}  // namespace scales

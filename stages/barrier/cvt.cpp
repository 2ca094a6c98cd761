//! Anisotropic Lloyd iteration (paper 3.3; S. P. Lloyd, "Least squares
//! quantization in PCM", 1982; Du, Faber & Gunzburger, "Centroidal Voronoi
//! tessellations", SIAM Review 1999) on the vertex-lumped discrete measure.

#include "stages/barrier/cvt.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"
#include "engine/mesh/site_coloring.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace scales {

namespace {

//! A third of each growth face's area to each of its corners.
std::vector<double> vertex_masses(const TriMesh& surface, const std::vector<char>& growth_faces) {
  std::vector<double> mass(surface.n_vertices(), 0.0);
  for (auto f : surface.faces()) {
    if (!growth_faces[f.idx()]) continue;
    auto h = surface.halfedge_handle(f);
    const Vec3d a = surface.point(surface.from_vertex_handle(h));
    const Vec3d b = surface.point(surface.to_vertex_handle(h));
    const Vec3d c = surface.point(surface.to_vertex_handle(surface.next_halfedge_handle(h)));
    const double third = OpenMesh::cross(b - a, c - a).norm() / 6.0;
    for (auto v : surface.fv_range(f)) mass[v.idx()] += third;
  }
  return mass;
}

double energy_of(const std::vector<double>& mass, const VoronoiColoring& coloring) {
  double e = 0;  // serial, in vertex order: the same sum for any thread count
  for (std::size_t i = 0; i < mass.size(); ++i)
    if (coloring.site[i] >= 0) e += mass[i] * coloring.distance[i] * coloring.distance[i];
  return e;
}

//! A unit tangent vector at normal `n` from `d`, else from `fallback`, else
//! any; `from_d` tells whether `d` gave it.
Vec3d tangent_unit(const Vec3d& d, const Vec3d& fallback, const Vec3d& n, bool& from_d) {
  from_d = true;
  for (const Vec3d& c : {d, fallback}) {
    Vec3d t = c - OpenMesh::dot(c, n) * n;
    const double len = t.norm();
    if (len > 1e-9) return t / len;
    from_d = false;
  }
  const Vec3d axis = std::abs(n[0]) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
  return OpenMesh::cross(n, axis).normalized();
}

//! Whether Lloyd's iteration has settled: the energy changed by less than
//! `tolerance` (relative) over the last step, or over the last two. The
//! second test ends a period-2 cycle: where the normal guard of the
//! colouring applies (thin parts), a recolouring can raise the energy, and a
//! site near one can flip between two positions for ever (on the fish one
//! site does from step ~8 on, +-0.07 % of the energy, so a one-step test
//! never passes and every run took the step limit).
bool settled(const std::vector<double>& energy, double tolerance) {
  const std::size_t k = energy.size() - 1;
  const double e = energy[k];
  if (std::abs(energy[k - 1] - e) / e < tolerance) return true;
  return k >= 2 && std::abs(energy[k - 2] - e) / e < tolerance;
}

}  // namespace

double cvt_energy(const TriMesh& surface, const std::vector<char>& growth_faces,
                  const VoronoiColoring& coloring) {
  if (growth_faces.size() != surface.n_faces() || coloring.site.size() != surface.n_vertices())
    throw InvalidInput("cvt_energy: the region flags or the coloring do not match the mesh");
  return energy_of(vertex_masses(surface, growth_faces), coloring);
}

CvtResult run_cvt(const TriMesh& surface, const std::vector<char>& growth_faces,
                  std::vector<Site>& sites, const SurfaceQuery& query,
                  const DirectionAt& direction_at, const CvtParams& params) {
  if (growth_faces.size() != surface.n_faces())
    throw InvalidInput("run_cvt: the growth-region flags have " +
                       std::to_string(growth_faces.size()) + " entries for a mesh of " +
                       std::to_string(surface.n_faces()) + " faces");
  if (sites.empty()) throw InvalidInput("run_cvt: no scale-sites");
  if (!(params.alpha >= 0)) throw InvalidInput("run_cvt: alpha must be >= 0");
  if (params.factor && params.factor->size() != surface.n_vertices())
    throw InvalidInput("run_cvt: the sizing field has " + std::to_string(params.factor->size()) +
                       " values for a mesh of " + std::to_string(surface.n_vertices()) + " vertices");
  std::vector<double> mass = vertex_masses(surface, growth_faces);
  if (params.factor)  // the weighted CVT of section 6: density f^-4
    for (std::size_t v = 0; v < mass.size(); ++v) {
      const double f2 = (*params.factor)[v] * (*params.factor)[v];
      mass[v] /= f2 * f2;
    }
  const int nv = static_cast<int>(surface.n_vertices());
  const int ns = static_cast<int>(sites.size());

  CvtResult out;
  // Recolouring after a step searches only where a site could have changed.
  IncrementalColoring coloring(surface, growth_faces, params.alpha);
  const VoronoiColoring& colors = coloring.update(sites);
  out.energy.push_back(energy_of(mass, colors));
  if (!(out.energy.back() > 0)) throw InvalidInput("run_cvt: the growth region has no area");

  std::vector<int> start(ns + 1), members(nv);
  std::vector<Site> moved(ns);
  std::vector<char> rejected(ns);
  std::vector<double> move(ns);
  // A site whose region kept exactly its vertices has the same centroid, so
  // its projection and new frame are those computed last time: reuse them
  // (unless they depended on its old frame, the degenerate-direction case).
  std::vector<Site> projected(ns);
  std::vector<char> reusable(ns, 0), cached(ns, 0), projected_now(ns, 0);
  std::vector<int> previous_site;
  for (int it = 1; it <= params.max_iterations; ++it) {
    throw_if_interrupted("cvt");
    // Each site's vertices, in vertex order (counting sort).
    std::fill(start.begin(), start.end(), 0);
    for (int v = 0; v < nv; ++v)
      if (colors.site[v] >= 0) ++start[colors.site[v] + 1];
    for (int s = 0; s < ns; ++s) start[s + 1] += start[s];
    {
      std::vector<int> fill(start.begin(), start.end() - 1);
      for (int v = 0; v < nv; ++v)
        if (colors.site[v] >= 0) members[fill[colors.site[v]]++] = v;
    }

    tbb::parallel_for(tbb::blocked_range<int>(0, ns, 16), [&](const tbb::blocked_range<int>& r) {
      for (int s = r.begin(); s != r.end(); ++s) {
        moved[s] = sites[s];
        projected_now[s] = 0;
        rejected[s] = 0;
        move[s] = 0;
        if (sites[s].lateral || start[s] == start[s + 1]) continue;
        double m = 0, e_old = 0;
        Vec3d c(0, 0, 0);
        for (int k = start[s]; k < start[s + 1]; ++k) {
          const int v = members[k];
          m += mass[v];
          c += mass[v] * surface.point(VertexHandle(v));
          e_old += mass[v] * colors.distance[v] * colors.distance[v];
        }
        if (!(m > 0)) continue;
        c /= m;
        if (!reusable[s]) {
          projected_now[s] = 1;
          const SurfacePoint q = query.closest_point(c);
          Site& next = projected[s];
          next = sites[s];
          next.position = q.point;
          next.frame.oz = query.normal_at(q);
          bool from_field = false;
          next.frame.ox = tangent_unit(direction_at(q, next.frame.oz), sites[s].frame.ox,
                                       next.frame.oz, from_field);
          next.frame.oy = OpenMesh::cross(next.frame.oz, next.frame.ox);
          if (params.factor) {
            double f = 0;
            int k = 0;
            for (auto v : surface.fv_range(q.face)) f += q.barycentric[k++] * (*params.factor)[v.idx()];
            next.size = f;
          }
          cached[s] = from_field;
        }
        const Site& next = projected[s];
        // With the region's vertices fixed, keep the move only if it lowers its energy.
        double e_new = 0;
        for (int k = start[s]; k < start[s + 1]; ++k) {
          const int v = members[k];
          const double d = site_distance(surface.point(VertexHandle(v)), next, params.alpha);
          e_new += mass[v] * d * d;
        }
        if (e_new > e_old) {
          rejected[s] = 1;
          continue;
        }
        move[s] = (next.position - sites[s].position).norm();
        moved[s] = next;
      }
    });
    sites.swap(moved);
    out.projections += std::count(projected_now.begin(), projected_now.end(), 1);
    out.rejected_moves += static_cast<int>(std::count(rejected.begin(), rejected.end(), 1));
    out.last_max_move = *std::max_element(move.begin(), move.end());
    out.iterations = it;

    previous_site.assign(colors.site.begin(), colors.site.end());
    coloring.update(sites);
    // Sites that lost or gained a vertex need a new projection.
    reusable = cached;
    for (int v = 0; v < nv; ++v)
      if (previous_site[v] != colors.site[v]) {
        if (previous_site[v] >= 0) reusable[previous_site[v]] = 0;
        if (colors.site[v] >= 0) reusable[colors.site[v]] = 0;
      }
    out.recolored_vertices += static_cast<long>(nv) - std::count(colors.site.begin(), colors.site.end(), -1);
    out.searched_vertices += coloring.searched_vertices();
    out.energy.push_back(energy_of(mass, colors));
    if (settled(out.energy, params.tolerance)) {
      out.converged = true;
      break;
    }
  }
  out.coloring = colors;
  std::vector<char> used(ns, 0);
  for (int s : out.coloring.site)
    if (s >= 0) used[s] = 1;
  out.empty_sites = static_cast<int>(std::count(used.begin(), used.end(), 0));
  return out;
}

}  // namespace scales

#include "stages/barrier/input_mesh.h"

#include "engine/core/errors.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/mesh/topology.h"

#include <spdlog/spdlog.h>

#include <array>
#include <vector>

namespace scales {

double signed_volume(const TriMesh& mesh) {
  // Tetrahedra from the centroid of the bounding box, not the origin: the
  // terms stay the size of the mesh, so a model far from the origin keeps
  // its digits.
  Vec3d lo(0, 0, 0), hi(0, 0, 0);
  bool first = true;
  for (const auto v : mesh.vertices()) {
    const Vec3d& p = mesh.point(v);
    if (first) lo = hi = p;
    first = false;
    lo.minimize(p);
    hi.maximize(p);
  }
  const Vec3d c = 0.5 * (lo + hi);
  double volume = 0;
  for (const auto f : mesh.faces()) {
    std::array<Vec3d, 3> p;
    int i = 0;
    for (const auto v : mesh.fv_range(f)) p[i++] = mesh.point(v) - c;
    volume += (p[0] % p[1]) | p[2];
  }
  return volume / 6;
}

InputMeshRepairs check_input_mesh(MeshData& data, const RepairSpec& repair, const std::string& name) {
  InputMeshRepairs done;
  TriMesh& mesh = data.mesh;
  if (data.removed_degenerate_faces > 0) {
    const std::string what = std::to_string(data.removed_degenerate_faces) + " degenerate face" +
                             (data.removed_degenerate_faces == 1 ? "" : "s") +
                             " (zero area or a repeated vertex): " + data.degenerate_faces_where;
    if (repair.degenerate_faces == RepairSpec::DegenerateFaces::error)
      throw InvalidInput(name + ": " + what +
                         "; remove them from the mesh, or set repair.degenerate_faces: remove (which leaves a hole "
                         "where one sat inside a closed surface)");
    spdlog::warn("{}: removed {} (repair.degenerate_faces: remove)", name, what);
    done.removed_degenerate_faces = data.removed_degenerate_faces;
  }

  if (mesh.n_faces() > 1) {
    bool shared = false;
    for (const auto e : mesh.edges())
      if (!mesh.is_boundary(e)) {
        shared = true;
        break;
      }
    if (!shared)
      throw InvalidInput(name + ": a triangle soup: no two of its " + std::to_string(mesh.n_faces()) +
                         " faces share an edge (" + std::to_string(mesh.n_vertices()) +
                         " vertices); weld the coincident vertices first (e.g. Blender's Merge by Distance)");
  }

  const Topology topology = compute_topology(mesh);
  if (!topology.closed) return done;
  done.signed_volume = signed_volume(mesh);
  if (done.signed_volume >= 0) return done;
  if (repair.inside_out == RepairSpec::InsideOut::error)
    throw InvalidInput(name + ": the mesh is inside out: it is closed and its signed volume is " +
                       std::to_string(done.signed_volume) +
                       " < 0 (its normals point inwards); flip its faces, or leave repair.inside_out at flip");
  // Every face turned around: the same vertices (and their attributes) and
  // faces in the same order, so face attributes and groups still apply.
  std::vector<Vec3d> points;
  points.reserve(mesh.n_vertices());
  for (const auto v : mesh.vertices()) points.push_back(mesh.point(v));
  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(mesh.n_faces());
  for (const auto f : mesh.faces()) {
    std::array<int, 3> t;
    int i = 0;
    for (const auto v : mesh.fv_range(f)) t[i++] = v.idx();
    triangles.push_back({t[0], t[2], t[1]});
  }
  TriMesh flipped;
  if (!build_trimesh(points, triangles, flipped))
    throw InternalError(name + ": turning the inside-out mesh around failed");
  // The corner UVs follow their vertices into the turned faces' order.
  if (!data.face_uv.empty()) {
    for (const auto f : flipped.faces()) {
      const auto& t = triangles[f.idx()];
      const CornerUvs old = data.face_uv[f.idx()];  // old[k] is the UV of the old face's k-th corner: t = {0, 2, 1}
      CornerUvs turned;
      int k = 0;
      for (const auto v : flipped.fv_range(f)) turned[k++] = v.idx() == t[0] ? old[0] : v.idx() == t[1] ? old[2] : old[1];
      data.face_uv[f.idx()] = turned;
    }
  }
  mesh = std::move(flipped);
  done.flipped = true;
  spdlog::warn("{}: the mesh is inside out (closed, signed volume {:.6g} < 0): every face turned around so that "
               "the scales grow outwards (repair.inside_out: flip)",
               name, done.signed_volume);
  return done;
}

}  // namespace scales

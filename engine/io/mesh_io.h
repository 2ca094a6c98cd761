#pragma once
//! Mesh readers and writers. Readers: OBJ (with `vt` texture coordinates),
//! PLY (ASCII and binary, vertex colours, extra vertex properties, texture
//! coordinates as face `texcoord` lists or vertex s/t), OFF, STL; polygons are triangulated,
//! unreferenced vertices dropped, degenerate faces removed with a warning, and
//! every defect that makes a mesh unusable is an InvalidInput that names the
//! file and the element. Writers are chosen by extension (PLY binary by
//! default, OBJ, OFF) and are atomic: a temporary file in the same folder,
//! then a rename.

#include "engine/core/mesh.h"
#include "engine/mesh/mesh_arrays.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace scales {

//! A mesh as read from a file, with the attributes the growth region may use.
struct MeshData {
  TriMesh mesh;
  //! Per vertex of `mesh`, RGB colour; empty when the file has none.
  std::vector<std::array<std::uint8_t, 3>> vertex_colors;
  //! Extra per-vertex scalar properties of a PLY (name -> value per vertex of `mesh`).
  std::map<std::string, std::vector<double>> vertex_properties;
  //! Extra per-face scalar properties of a PLY, e.g. `scale_id`, `proxy_id`
  //! (name -> value per face of `mesh`; a polygon's value goes to each of its triangles).
  std::map<std::string, std::vector<double>> face_properties;
  //! Per face of `mesh`, the texture coordinates of its corners in the
  //! face's vertex order (OBJ `vt`, PLY face `texcoord` lists or vertex
  //! s/t, u/v, texture_u/texture_v), and whether it has them; both empty
  //! when the file has none.
  std::vector<CornerUvs> face_uv;
  std::vector<char> has_uv;
  //! OBJ groups and objects (`g name`, `o name`): name -> face indices of
  //! `mesh` (after triangulation), in increasing order.
  std::map<std::string, std::vector<int>> face_groups;
  //! Faces removed as degenerate while reading: triangles of zero area or with
  //! a repeated vertex, and polygons with fewer than three distinct corners.
  int removed_degenerate_faces = 0;
  //! The first few of them, as "face 3 (line 12); face 9 (line 18); and 2
  //! more" (file numbering), for the message that refuses them.
  std::string degenerate_faces_where;
};

//! Reads a mesh. \throw MissingFile when it cannot be opened.
//! \throw InvalidInput naming the file and what is wrong: unknown format,
//! NaN/Inf coordinates, no faces, indices out of range, non-manifold edges or
//! vertices (how many, and the first few by index and position).
MeshData read_mesh(const std::filesystem::path& file);

//! Reads the polylines (`l` elements) of an OBJ file, e.g. a lateral line.
//! \throw MissingFile; InvalidInput when the file has no `l` element or bad indices.
std::vector<std::vector<Vec3d>> read_obj_polylines(const std::filesystem::path& file);

//! The attributes written with a mesh (empty vectors = not written): per
//! face, and the per-vertex shading height.
struct FaceAttributes {
  std::vector<int> scale_id;            //!< PLY `int scale_id`; OBJ `g scale_<id>` groups
  std::vector<std::uint8_t> proxy_id;   //!< PLY `uchar proxy_id` (kSurfaceProxyId: kept surface)
  //! Per face: the scale's seeded uniform [0,1) value (0 on the kept
  //! surface). PLY `float scale_rand`.
  std::vector<float> scale_rand;
  //! Per vertex (index of `mesh`'s vertices): the height above the skin,
  //! normalised to [0,1] per scale (1 at the scale's highest point, 0 on the
  //! weld and the kept surface). PLY vertex `float height`.
  std::vector<float> vertex_height;
  //! Per face, the texture coordinates of its corners in the face's vertex
  //! order, or none (`has_uv` 0: e.g. the surface outside the scales). PLY:
  //! `list uchar float texcoord` (6 or 0 values); OBJ: `vt` and `f v/vt`.
  std::vector<CornerUvs> face_uv;
  std::vector<char> has_uv;
};

//! A file written in full (and synced) to a temporary beside its target, not
//! yet in place: `commit` renames it over the target; destroying it
//! uncommitted removes the temporary, so the target stays as it was.
class StagedFile {
public:
  StagedFile(std::filesystem::path target, std::filesystem::path temporary);
  StagedFile(StagedFile&& other) noexcept;
  StagedFile& operator=(StagedFile&& other) noexcept;
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile();

  //! Renames the temporary over the target.
  //! \throw CannotWrite naming the target (the temporary is then removed).
  void commit();

private:
  void discard() noexcept;
  std::filesystem::path target_, temporary_;  //!< temporary_ empty: committed or discarded
};

//! How a mesh is written, beyond its attributes.
struct MeshWriteOptions {
  //! PLY, OBJ, OFF: vertex coordinates as 32-bit floats (PLY `property float
  //! x`; OBJ and OFF: the shortest text of the nearest float), as renderers
  //! and glTF take them; false: doubles, exact. (glTF is always float.)
  bool single_precision = false;
  //! glTF: one primitive per proxy id (`output.gltf_split: proxy`) instead of one.
  bool gltf_split_by_proxy = false;
  //! glTF: normals are smooth within a scale and split at the weld (and
  //! wherever two faces of one scale meet) at a dihedral angle above this.
  double crease_angle_deg = 60;
};

//! Writes a mesh, format by extension (.ply binary, .obj, .off, .glb, .gltf;
//! no or another extension: CannotWrite). Atomic: writes a temporary beside
//! it (engine/io/output_files.h), then renames.
//! \throw CannotWrite naming the file when it cannot be written.
void write_mesh(const std::filesystem::path& file, const TriMesh& mesh,
                const FaceAttributes& attributes = {}, const MeshWriteOptions& options = {});
//! write_mesh of flat arrays (attributes by point and triangle index); the
//! same bytes as the TriMesh the arrays make (glTF builds that TriMesh, and
//! throws CannotWrite where the arrays do not make one).
void write_mesh(const std::filesystem::path& file, const MeshArrays& mesh,
                const FaceAttributes& attributes = {}, const MeshWriteOptions& options = {});

//! write_mesh without the rename: the run writes its output while it
//! validates the mesh, and puts it in place only once it may.
//! \throw CannotWrite naming the file.
StagedFile stage_mesh(const std::filesystem::path& file, const TriMesh& mesh,
                      const FaceAttributes& attributes = {}, const MeshWriteOptions& options = {});
//! stage_mesh of flat arrays. \throw CannotWrite naming the file, also for a
//! triangle corner out of range.
StagedFile stage_mesh(const std::filesystem::path& file, const MeshArrays& mesh,
                      const FaceAttributes& attributes = {}, const MeshWriteOptions& options = {});

//! Writes `bytes` to `file` atomically, like write_mesh (reports, dumps).
//! \throw CannotWrite naming the file.
void write_file_atomically(const std::filesystem::path& file, const std::string& bytes);

//! write_file_atomically without the rename. \throw CannotWrite naming the file.
StagedFile stage_bytes(const std::filesystem::path& file, const std::string& bytes);

}  // namespace scales

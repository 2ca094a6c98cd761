#pragma once
//! glTF 2.0 output (internal to engine/io: mesh_writers.cpp dispatches .glb
//! and .gltf here). One mesh, one node, one scene, one default material; one
//! primitive, or one per proxy id (MeshWriteOptions::gltf_split_by_proxy).
//!
//! A glTF vertex carries one normal and one UV, so a mesh vertex becomes one
//! glTF vertex per smoothing group around it (and per distinct UV within a
//! group). Two faces at a vertex are in one group when they meet along an
//! edge, belong to the same scale (equal scale_id, proxy_id and scale_rand)
//! and their dihedral angle is at most `crease_angle_deg`. The file is thus
//! split at every weld: it is for rendering, not the watertight mesh (PLY
//! and OBJ are).
//!
//! Attributes (float, tightly packed, 4-byte aligned; only those given):
//!   POSITION    VEC3, with the min/max glTF requires
//!   NORMAL      VEC3, unit: angle-weighted mean of the group's face normals
//!   TEXCOORD_0  VEC2 when FaceAttributes::face_uv is given: (u, 1 - v), since
//!               the engine's UVs (PLY, OBJ) have their origin bottom left and
//!               glTF's is top left; faces without UVs get (0, 0)
//!   _SCALE_ID   SCALAR: the face's scale id (-1: kept surface)
//!   _PROXY_ID   SCALAR: the face's proxy id (255: kept surface)
//!   _SCALE_RAND SCALAR: the scale's seeded [0,1) value
//!   _HEIGHT     SCALAR: FaceAttributes::vertex_height of the mesh vertex
//! Indices: UNSIGNED_INT, the faces in the mesh's order.
//!
//! The bytes depend on the mesh and the options only (not on the thread count).

#include "engine/io/mesh_io.h"

#include <cstddef>
#include <functional>
#include <string>

namespace scales {

//! Where the bytes of a file go, in order: appends them to the file being written.
using ByteSink = std::function<void(const char* data, std::size_t size)>;

//! Which glTF container to write.
enum class GltfContainer {
  binary,  //!< .glb: a JSON chunk and a BIN chunk
  text,    //!< .gltf: JSON with the buffer embedded as a base64 data URI
};

//! Writes `mesh` as glTF to `sink`, in chunks of a few MiB (the sink may
//! throw, e.g. on interrupt; nothing is then left half-built in memory).
//! `attributes` are sized as stage_mesh checks. `file` names the target in errors.
//! \throw CannotWrite naming `file`: a mesh without faces, more than 2^32-1
//! glTF vertices, or (.glb) a file of 4 GiB or more.
void write_gltf(const std::string& file, const TriMesh& mesh, const FaceAttributes& attributes,
                const MeshWriteOptions& options, GltfContainer container, const ByteSink& sink);

}  // namespace scales

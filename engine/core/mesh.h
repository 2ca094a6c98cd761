#pragma once
//! The one surface mesh type of the pipeline: an OpenMesh triangle mesh with
//! double-precision points. CGAL algorithms run on it directly through
//! CGAL/boost/graph/graph_traits_TriMesh_ArrayKernelT.h (see surface_query.cpp).

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <array>
#include <cstdint>

namespace scales {

struct MeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  using TexCoord2D = OpenMesh::Vec2d;
  using Color = OpenMesh::Vec3uc;
  VertexAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::PrevHalfedge);
};

using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;
using Vec2d = OpenMesh::Vec2d;
using Vec2f = OpenMesh::Vec2f;
//! The texture coordinates of a face's three corners, in its vertex order.
//! Single precision, as they are written (PLY float, OBJ `vt`): an assembled
//! mesh carries millions of them, and doubles would double the memory that
//! every stage after synthesis fills for nothing.
using CornerUvs = std::array<Vec2f, 3>;
using Vec3d = OpenMesh::Vec3d;
using VertexHandle = TriMesh::VertexHandle;
using FaceHandle = TriMesh::FaceHandle;
using HalfedgeHandle = TriMesh::HalfedgeHandle;
using EdgeHandle = TriMesh::EdgeHandle;

//! Per-face property names used on output meshes (see mesh_io.h).
inline constexpr const char* kScaleIdProperty = "scale_id";  // int, -1 = no scale
inline constexpr const char* kProxyIdProperty = "proxy_id";  // uchar
inline constexpr const char* kScaleRandProperty = "scale_rand";  // float, per face
inline constexpr const char* kHeightProperty = "height";  // float, per vertex
//! The proxy_id of the faces of the surface kept outside the scales (a
//! proxy_id < 255 is an index into the run's proxies).
inline constexpr std::uint8_t kSurfaceProxyId = 255;

}  // namespace scales

// glTF 2.0 writer (gltf_writer.h), in three steps:
//  1. split (split_vertices): per mesh vertex, in parallel, walk the faces
//     around it, cut the fan into smoothing groups and each group into its
//     distinct UVs; each piece is one glTF vertex. Fixed blocks of vertices
//     are split into their own lists, then placed by a prefix sum, so the
//     numbering (mesh vertex order, then walk order) is the same for any
//     thread count.
//  2. primitives (make_primitives): faces and glTF vertices bucketed by
//     primitive, keeping their order (a counting sort, linear).
//  3. serialise: the JSON first (every size is known by then), then the
//     binary buffer, view by view, formatted in bounded chunks in parallel
//     and handed to the sink, so no second copy of the mesh is built.
// The container is written by hand, not through tinygltf: its writer would
// want the whole buffer in memory (twice, for .gltf's base64), and the
// format's few objects are simple to emit deterministically.

#include "engine/io/gltf_writer.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace scales {
namespace {

using Vec3f = OpenMesh::Vec3f;

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kGrain = 8192;                          // elements per parallel task
constexpr std::size_t kChunkElements = std::size_t(1) << 18;  // elements per sink call (<= 3 MiB)

// glTF enums (glTF 2.0 spec, 5.1 accessor.componentType, 5.11 bufferView.target).
constexpr int kFloat = 5126, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

std::string cannot_write(const std::string& file, const std::string& why) {
  return file + ": cannot write the file: " + why;
}

template <class T>
char* store_le(char* out, T value) {
  std::memcpy(out, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(out, out + sizeof(T));
  return out + sizeof(T);
}

bool is_deleted(const TriMesh& mesh, FaceHandle fh) { return mesh.has_face_status() && mesh.status(fh).deleted(); }
bool is_deleted(const TriMesh& mesh, VertexHandle vh) {
  return mesh.has_vertex_status() && mesh.status(vh).deleted();
}

// ------------------------------------------------------------ step 1: split

//! Per face (by face index), what the split reads many times: its corners'
//! vertex indices in the face's vertex order (fv_range, the order of
//! FaceAttributes::face_uv) and its unit normal (0 for a degenerate face).
struct FaceTables {
  std::vector<std::array<int, 3>> corners;
  std::vector<Vec3d> normal;
};

FaceTables face_tables(const TriMesh& mesh) {
  FaceTables t;
  t.corners.assign(mesh.n_faces(), {-1, -1, -1});
  t.normal.assign(mesh.n_faces(), Vec3d(0, 0, 0));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.n_faces(), kGrain), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const FaceHandle fh(static_cast<int>(i));
      if (is_deleted(mesh, fh)) continue;
      int k = 0;
      for (const VertexHandle vh : mesh.fv_range(fh)) t.corners[i][k++] = vh.idx();
      const auto& c = t.corners[i];
      const Vec3d n = OpenMesh::cross(mesh.point(VertexHandle(c[1])) - mesh.point(VertexHandle(c[0])),
                                      mesh.point(VertexHandle(c[2])) - mesh.point(VertexHandle(c[0])));
      const double length = n.norm();
      if (length > 0 && std::isfinite(length)) t.normal[i] = n / length;
    }
  });
  return t;
}

//! What decides whether two faces at a vertex share a glTF vertex.
struct SplitRules {
  const TriMesh& mesh;
  const FaceTables& faces;
  const FaceAttributes& attributes;
  double cos_crease;  //!< faces whose normals' dot product is below this meet at a crease

  //! Same scale: every per-face attribute given is equal (scale_rand bit for bit).
  bool same_scale(int f, int g) const {
    const FaceAttributes& a = attributes;
    if (!a.scale_id.empty() && a.scale_id[f] != a.scale_id[g]) return false;
    if (!a.proxy_id.empty() && a.proxy_id[f] != a.proxy_id[g]) return false;
    if (!a.scale_rand.empty() &&
        std::bit_cast<std::uint32_t>(a.scale_rand[f]) != std::bit_cast<std::uint32_t>(a.scale_rand[g]))
      return false;
    return true;
  }
  //! Two faces across an edge are shaded as one smooth surface.
  bool smooth(int f, int g) const {
    return same_scale(f, g) && OpenMesh::dot(faces.normal[f], faces.normal[g]) >= cos_crease;
  }
  //! The glTF texture coordinate of corner `k` of face `f`: (u, 1 - v), or (0, 0).
  Vec2f uv(int f, int k) const {
    if (attributes.has_uv.empty() || !attributes.has_uv[f]) return Vec2f(0, 0);
    const Vec2f& t = attributes.face_uv[f][k];
    return Vec2f(t[0], 1.0f - t[1]);
  }
};

//! One glTF vertex of a mesh vertex, as split_vertex finds it.
struct LocalVertex {
  int group = 0;  //!< smoothing group around the mesh vertex
  int face = 0;   //!< the face of its first corner (its per-face attributes)
  Vec2f uv;
};

//! The split of one mesh vertex; reused from vertex to vertex (no allocation
//! once its vectors have grown).
struct VertexSplit {
  std::vector<std::pair<std::size_t, int>> corners;  //!< (corner 3*face+k, local vertex), walk order
  std::vector<LocalVertex> vertices;
  std::vector<Vec3d> group_normal;  //!< per group: angle-weighted sum of its face normals
  std::vector<HalfedgeHandle> ring;  //!< scratch: incoming halfedges around the vertex
  std::vector<char> cut;             //!< scratch: no smooth edge between ring[i] and ring[i+1]
};

//! Splits the faces around `vh` into glTF vertices (see gltf_writer.h).
//! Walks the incoming halfedges h -> opposite(next(h)): consecutive ones
//! lie in faces that share the edge next(h). Starting after a cut makes every
//! smoothing group a contiguous run of the walk, so a group's UVs are found
//! among the local vertices made since it began.
void split_vertex(const SplitRules& rules, VertexHandle vh, VertexSplit& out) {
  const TriMesh& mesh = rules.mesh;
  out.corners.clear();
  out.vertices.clear();
  out.group_normal.clear();
  out.ring.clear();
  const HalfedgeHandle outgoing = mesh.halfedge_handle(vh);
  if (!outgoing.is_valid() || is_deleted(mesh, vh)) return;  // isolated: no glTF vertex
  const HalfedgeHandle first = mesh.opposite_halfedge_handle(outgoing);
  HalfedgeHandle h = first;
  do {
    out.ring.push_back(h);
    h = mesh.opposite_halfedge_handle(mesh.next_halfedge_handle(h));
  } while (h != first && out.ring.size() <= mesh.n_halfedges());
  const std::size_t n = out.ring.size();
  auto face_at = [&](std::size_t i) { return mesh.face_handle(out.ring[i % n]).idx(); };  // -1: boundary

  out.cut.assign(n, 0);
  std::size_t start = 0;
  bool any_cut = false;
  for (std::size_t i = 0; i < n; ++i) {
    const int f = face_at(i), g = face_at(i + 1);
    out.cut[i] = f < 0 || g < 0 || !rules.smooth(f, g);
    if (out.cut[i] && !any_cut) start = (i + 1) % n, any_cut = true;
  }

  const Vec3d p = mesh.point(vh);
  bool new_group = true;
  std::size_t group_first_vertex = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = (start + j) % n;
    const int f = face_at(i);
    if (f < 0) {
      new_group = true;
      continue;
    }
    if (new_group) {
      out.group_normal.emplace_back(0, 0, 0);
      group_first_vertex = out.vertices.size();
      new_group = false;
    }
    const int group = static_cast<int>(out.group_normal.size()) - 1;
    const auto& c = rules.faces.corners[f];
    const int k = c[0] == vh.idx() ? 0 : c[1] == vh.idx() ? 1 : 2;
    // Angle weights make the normal independent of how the surface is
    // triangulated (a fan of slivers does not outweigh one wide face).
    const Vec3d a = mesh.point(VertexHandle(c[(k + 1) % 3])) - p, b = mesh.point(VertexHandle(c[(k + 2) % 3])) - p;
    const double angle = std::atan2(OpenMesh::cross(a, b).norm(), OpenMesh::dot(a, b));
    out.group_normal.back() += angle * rules.faces.normal[f];

    const Vec2f uv = rules.uv(f, k);
    int local = -1;
    for (std::size_t l = group_first_vertex; l < out.vertices.size() && local < 0; ++l)
      if (out.vertices[l].uv == uv) local = static_cast<int>(l);
    if (local < 0) {
      local = static_cast<int>(out.vertices.size());
      out.vertices.push_back({group, f, uv});
    }
    out.corners.emplace_back(3 * static_cast<std::size_t>(f) + static_cast<std::size_t>(k), local);
    if (out.cut[i]) new_group = true;
  }
}

//! The glTF vertices of the whole mesh, numbered in mesh vertex order.
struct Split {
  std::size_t count = 0;                     //!< glTF vertices
  std::vector<std::uint32_t> corner_vertex;  //!< by corner 3*face index+k: its glTF vertex
  std::vector<int> mesh_vertex;              //!< by glTF vertex: the mesh vertex index
  std::vector<int> face;                     //!< by glTF vertex: a face it belongs to
  std::vector<Vec3f> normal;                 //!< by glTF vertex: unit
  std::vector<Vec2f> uv;                     //!< by glTF vertex (empty without UVs)
};

//! The unit normal of a group; a group of degenerate faces only (a zero sum)
//! gets +z, since glTF requires unit normals.
Vec3f unit_normal(const Vec3d& sum) {
  const double length = sum.norm();
  if (!(length > 0) || !std::isfinite(length)) return Vec3f(0, 0, 1);
  const Vec3d n = sum / length;
  return Vec3f(static_cast<float>(n[0]), static_cast<float>(n[1]), static_cast<float>(n[2]));
}

//! Splits every mesh vertex. Each fixed block of kSplitBlock mesh vertices
//! is walked once, by one task, into its own lists, with block-relative
//! numbers; a prefix sum over the blocks then places them. Fixed blocks (not
//! the scheduler's ranges) keep the numbering independent of the threads,
//! and one walk per vertex (the walk's halfedge and point reads are cache
//! misses, the bulk of the time) instead of a counting walk and a filling one.
constexpr std::size_t kSplitBlock = 16384;

Split split_vertices(const std::string& file, const SplitRules& rules) {
  const TriMesh& mesh = rules.mesh;
  const bool has_uv = !rules.attributes.has_uv.empty();
  const std::size_t n_vertices = mesh.n_vertices(), n_blocks = (n_vertices + kSplitBlock - 1) / kSplitBlock;
  struct Block {
    std::vector<int> mesh_vertex, face;
    std::vector<Vec3f> normal;
    std::vector<Vec2f> uv;
  };
  std::vector<Block> blocks(n_blocks);
  Split split;
  split.corner_vertex.assign(3 * mesh.n_faces(), 0);  // block-relative until placed
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 1), [&](const auto& range) {
    VertexSplit scratch;
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      Block& block = blocks[b];
      // At least one glTF vertex a mesh vertex, a tenth more at the welds
      // and creases of a run's output: few reallocations.
      const std::size_t expected = kSplitBlock + kSplitBlock / 8;
      block.mesh_vertex.reserve(expected), block.face.reserve(expected), block.normal.reserve(expected);
      if (has_uv) block.uv.reserve(expected);
      for (std::size_t v = b * kSplitBlock; v < std::min(n_vertices, (b + 1) * kSplitBlock); ++v) {
        split_vertex(rules, VertexHandle(static_cast<int>(v)), scratch);
        const std::size_t base = block.face.size();
        for (const auto& [corner, local] : scratch.corners)
          split.corner_vertex[corner] = static_cast<std::uint32_t>(base + static_cast<std::size_t>(local));
        for (const LocalVertex& local : scratch.vertices) {
          block.mesh_vertex.push_back(static_cast<int>(v));
          block.face.push_back(local.face);
          block.normal.push_back(unit_normal(scratch.group_normal[static_cast<std::size_t>(local.group)]));
          if (has_uv) block.uv.push_back(local.uv);
        }
      }
    }
  });
  throw_if_interrupted("writing");
  std::vector<std::size_t> first(n_blocks + 1, 0);
  for (std::size_t b = 0; b < n_blocks; ++b) first[b + 1] = first[b] + blocks[b].face.size();
  split.count = first[n_blocks];
  if (split.count > std::numeric_limits<std::uint32_t>::max())
    throw CannotWrite(cannot_write(file, "the glTF would have " + std::to_string(split.count) +
                                             " vertices, more than its 32-bit indices address (4294967295)"));
  // Place the blocks: each corner's number moves by its vertex's block's first.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.n_faces(), kGrain), [&](const auto& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f)
      for (std::size_t k = 0; k < 3; ++k)
        if (const int v = rules.faces.corners[f][k]; v >= 0)
          split.corner_vertex[3 * f + k] += static_cast<std::uint32_t>(first[static_cast<std::size_t>(v) / kSplitBlock]);
  });
  split.mesh_vertex.resize(split.count);
  split.face.resize(split.count);
  split.normal.resize(split.count);
  if (has_uv) split.uv.resize(split.count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 1), [&](const auto& range) {
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      Block& block = blocks[b];
      const auto at = static_cast<std::ptrdiff_t>(first[b]);
      std::copy(block.mesh_vertex.begin(), block.mesh_vertex.end(), split.mesh_vertex.begin() + at);
      std::copy(block.face.begin(), block.face.end(), split.face.begin() + at);
      std::copy(block.normal.begin(), block.normal.end(), split.normal.begin() + at);
      if (has_uv) std::copy(block.uv.begin(), block.uv.end(), split.uv.begin() + at);
      block = Block{};  // its memory back at once
    }
  });
  throw_if_interrupted("writing");
  return split;
}

// ------------------------------------------------------------ step 2: primitives

//! The primitives: one, or one per proxy id present (increasing, so the kept
//! surface's 255 comes last). A glTF vertex belongs to the primitive of its
//! faces (the split never joins faces of different proxy ids).
struct Primitives {
  std::vector<int> proxy_id;                          //!< per primitive; -1: the one primitive of all faces
  std::vector<std::vector<int>> faces;                //!< per primitive: face indices, mesh order
  std::vector<std::vector<std::uint32_t>> vertices;   //!< per primitive: glTF vertices, split order
  std::vector<std::uint32_t> index_in_primitive;      //!< by glTF vertex
};

Primitives make_primitives(const TriMesh& mesh, const FaceAttributes& attributes, const Split& split,
                           bool by_proxy) {
  by_proxy = by_proxy && !attributes.proxy_id.empty();
  std::array<int, 256> primitive_of_proxy{};
  primitive_of_proxy.fill(-1);
  Primitives p;
  if (by_proxy) {
    std::array<bool, 256> present{};
    for (const FaceHandle fh : mesh.faces()) present[attributes.proxy_id[static_cast<std::size_t>(fh.idx())]] = true;
    for (int id = 0; id < 256; ++id)
      if (present[static_cast<std::size_t>(id)]) {
        primitive_of_proxy[static_cast<std::size_t>(id)] = static_cast<int>(p.proxy_id.size());
        p.proxy_id.push_back(id);
      }
  } else {
    p.proxy_id.push_back(-1);
  }
  auto primitive_of_face = [&](int f) {
    return by_proxy ? static_cast<std::size_t>(primitive_of_proxy[attributes.proxy_id[static_cast<std::size_t>(f)]])
                    : std::size_t(0);
  };
  const std::size_t n = p.proxy_id.size();
  p.faces.resize(n);
  p.vertices.resize(n);
  std::vector<std::size_t> face_count(n, 0), vertex_count(n, 0);
  for (const FaceHandle fh : mesh.faces()) ++face_count[primitive_of_face(fh.idx())];
  for (std::size_t g = 0; g < split.count; ++g) ++vertex_count[primitive_of_face(split.face[g])];
  for (std::size_t i = 0; i < n; ++i) p.faces[i].reserve(face_count[i]), p.vertices[i].reserve(vertex_count[i]);
  for (const FaceHandle fh : mesh.faces()) p.faces[primitive_of_face(fh.idx())].push_back(fh.idx());
  p.index_in_primitive.resize(split.count);
  for (std::size_t g = 0; g < split.count; ++g) {
    auto& list = p.vertices[primitive_of_face(split.face[g])];
    p.index_in_primitive[g] = static_cast<std::uint32_t>(list.size());
    list.push_back(static_cast<std::uint32_t>(g));
  }
  return p;
}

// ------------------------------------------------------------ step 3: serialise

//! One buffer view and its accessor: `count` elements of `components`
//! 4-byte values, formatted by `fill(begin, end, out)` (elements
//! [begin, end) into `out`, little-endian; called in parallel on disjoint ranges).
struct View {
  std::string attribute;  //!< the primitive's attribute name; "" for the indices
  std::size_t count = 0;
  int components = 1;
  std::function<void(std::size_t begin, std::size_t end, char* out)> fill;
  std::array<float, 3> min{}, max{};  //!< POSITION only
  std::size_t byte_offset = 0;

  std::size_t element_bytes() const { return 4 * static_cast<std::size_t>(components); }
  std::size_t byte_length() const { return count * element_bytes(); }
};

//! The views of one primitive, in buffer order: POSITION, NORMAL, TEXCOORD_0,
//! the application attributes that are given, then the indices.
std::vector<View> primitive_views(const TriMesh& mesh, const FaceAttributes& attributes, const Split& split,
                                  const Primitives& primitives, std::size_t primitive) {
  const std::vector<std::uint32_t>& vertices = primitives.vertices[primitive];
  const std::vector<int>& faces = primitives.faces[primitive];
  std::vector<View> views;
  auto per_vertex = [&](std::string name, int components, auto&& element) {
    View view;
    view.attribute = std::move(name);
    view.count = vertices.size();
    view.components = components;
    view.fill = [&vertices, element, bytes = view.element_bytes()](std::size_t begin, std::size_t end, char* out) {
      for (std::size_t i = begin; i != end; ++i) element(vertices[i], out + (i - begin) * bytes);
    };
    views.push_back(std::move(view));
  };
  auto position = [&mesh, &split](std::uint32_t g) {
    const Vec3d& p = mesh.point(VertexHandle(split.mesh_vertex[g]));
    return std::array<float, 3>{static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
  };
  per_vertex("POSITION", 3, [position](std::uint32_t g, char* out) {
    for (const float x : position(g)) out = store_le<float>(out, x);
  });
  // glTF requires the position accessor's bounds.
  views.back().min.fill(std::numeric_limits<float>::infinity());
  views.back().max.fill(-std::numeric_limits<float>::infinity());
  for (const std::uint32_t g : vertices) {
    const std::array<float, 3> p = position(g);
    for (std::size_t k = 0; k < 3; ++k) {
      views.back().min[k] = std::min(views.back().min[k], p[k]);
      views.back().max[k] = std::max(views.back().max[k], p[k]);
    }
  }
  per_vertex("NORMAL", 3, [&split](std::uint32_t g, char* out) {
    for (int k = 0; k < 3; ++k) out = store_le<float>(out, split.normal[g][k]);
  });
  if (!split.uv.empty())
    per_vertex("TEXCOORD_0", 2, [&split](std::uint32_t g, char* out) {
      for (int k = 0; k < 2; ++k) out = store_le<float>(out, split.uv[g][k]);
    });
  if (!attributes.scale_id.empty())
    per_vertex("_SCALE_ID", 1, [&](std::uint32_t g, char* out) {
      store_le<float>(out, static_cast<float>(attributes.scale_id[static_cast<std::size_t>(split.face[g])]));
    });
  if (!attributes.proxy_id.empty())
    per_vertex("_PROXY_ID", 1, [&](std::uint32_t g, char* out) {
      store_le<float>(out, static_cast<float>(attributes.proxy_id[static_cast<std::size_t>(split.face[g])]));
    });
  if (!attributes.scale_rand.empty())
    per_vertex("_SCALE_RAND", 1, [&](std::uint32_t g, char* out) {
      store_le<float>(out, attributes.scale_rand[static_cast<std::size_t>(split.face[g])]);
    });
  if (!attributes.vertex_height.empty())
    per_vertex("_HEIGHT", 1, [&](std::uint32_t g, char* out) {
      store_le<float>(out, attributes.vertex_height[static_cast<std::size_t>(split.mesh_vertex[g])]);
    });
  View indices;
  indices.count = faces.size();
  indices.components = 3;
  indices.fill = [&faces, &split, &primitives](std::size_t begin, std::size_t end, char* out) {
    for (std::size_t i = begin; i != end; ++i)
      for (std::size_t k = 0; k < 3; ++k)
        out = store_le<std::uint32_t>(
            out, primitives.index_in_primitive[split.corner_vertex[3 * static_cast<std::size_t>(faces[i]) + k]]);
  };
  views.push_back(std::move(indices));
  return views;
}

//! The shortest text that reads back as `value` (JSON has no inf/nan: the
//! bounds are of finite positions; a non-finite one is written as 0).
void append_number(std::string& out, float value) {
  if (!std::isfinite(value)) value = 0;
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

void append_floats(std::string& out, const std::array<float, 3>& values) {
  out += '[';
  for (std::size_t k = 0; k < 3; ++k) {
    if (k) out += ',';
    append_number(out, values[k]);
  }
  out += ']';
}

//! The glTF JSON, up to and without its closing `}]}`: its last member is
//! `buffers`, and for a .gltf the buffer's base64 data follow `data_prefix`.
std::string gltf_json(const std::vector<std::vector<View>>& views, const Primitives& primitives,
                      std::size_t buffer_bytes, GltfContainer container) {
  std::string json = R"({"asset":{"version":"2.0","generator":"scales )" SCALES_VERSION R"("},)"
                     R"("scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0,"name":"scales"}],)"
                     R"("materials":[{"name":"scales","pbrMetallicRoughness":)"
                     R"({"baseColorFactor":[0.8,0.8,0.8,1],"metallicFactor":0,"roughnessFactor":0.5}}],)"
                     R"("meshes":[{"name":"scales","primitives":[)";
  std::size_t accessor = 0;
  for (std::size_t p = 0; p < views.size(); ++p) {
    json += p ? ",{" : "{";
    json += R"("attributes":{)";
    for (std::size_t a = 0; a + 1 < views[p].size(); ++a) {
      if (a) json += ',';
      json += '"' + views[p][a].attribute + "\":" + std::to_string(accessor++);
    }
    json += R"(},"indices":)" + std::to_string(accessor++) + R"(,"material":0,"mode":4)";
    if (primitives.proxy_id[p] >= 0) json += R"(,"extras":{"proxy_id":)" + std::to_string(primitives.proxy_id[p]) + "}";
    json += '}';
  }
  json += "]}],\"accessors\":[";
  std::size_t index = 0;
  for (const auto& list : views)
    for (const View& view : list) {
      if (index) json += ',';
      static const char* const kType[] = {"", "SCALAR", "VEC2", "VEC3"};
      json += R"({"bufferView":)" + std::to_string(index) + R"(,"componentType":)" +
              std::to_string(view.attribute.empty() ? kUnsignedInt : kFloat) +
              R"(,"count":)" + std::to_string(view.attribute.empty() ? 3 * view.count : view.count) +
              R"(,"type":")" + (view.attribute.empty() ? "SCALAR" : kType[view.components]) + '"';
      if (view.attribute == "POSITION") {
        json += ",\"min\":";
        append_floats(json, view.min);
        json += ",\"max\":";
        append_floats(json, view.max);
      }
      json += '}';
      ++index;
    }
  json += "],\"bufferViews\":[";
  index = 0;
  for (const auto& list : views)
    for (const View& view : list) {
      if (index++) json += ',';
      json += R"({"buffer":0,"byteOffset":)" + std::to_string(view.byte_offset) + R"(,"byteLength":)" +
              std::to_string(view.byte_length()) + R"(,"target":)" +
              std::to_string(view.attribute.empty() ? kElementArrayBuffer : kArrayBuffer) + '}';
    }
  json += R"(],"buffers":[{"byteLength":)" + std::to_string(buffer_bytes);
  if (container == GltfContainer::text) json += R"(,"uri":"data:application/octet-stream;base64,)";
  return json;
}

//! Hands the buffer's bytes to `sink`: each view in order, in chunks of
//! kChunkElements elements formatted in parallel into one reused buffer.
void write_buffer(const std::vector<std::vector<View>>& views, const ByteSink& sink) {
  std::vector<char> chunk;
  for (const auto& list : views)
    for (const View& view : list)
      for (std::size_t begin = 0; begin < view.count; begin += kChunkElements) {
        const std::size_t end = std::min(view.count, begin + kChunkElements);
        chunk.resize((end - begin) * view.element_bytes());
        tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, kGrain), [&](const auto& range) {
          view.fill(range.begin(), range.end(), chunk.data() + (range.begin() - begin) * view.element_bytes());
        });
        sink(chunk.data(), chunk.size());
      }
}

//! Base64 (RFC 4648, with padding) of a byte stream handed over in pieces of
//! any size: up to two bytes wait for the next piece.
class Base64Sink {
public:
  explicit Base64Sink(const ByteSink& sink) : sink_(sink) {}

  void write(const char* data, std::size_t size) {
    text_.clear();
    std::size_t i = 0;
    while (pending_ < 3 && pending_ > 0 && i < size) held_[pending_++] = static_cast<unsigned char>(data[i++]);
    if (pending_ == 3) encode(held_[0], held_[1], held_[2]), pending_ = 0;
    for (; i + 3 <= size; i += 3)
      encode(static_cast<unsigned char>(data[i]), static_cast<unsigned char>(data[i + 1]),
             static_cast<unsigned char>(data[i + 2]));
    for (; i < size; ++i) held_[pending_++] = static_cast<unsigned char>(data[i]);
    sink_(text_.data(), text_.size());
  }

  //! Encodes the last one or two bytes, with '=' padding.
  void finish() {
    text_.clear();
    if (pending_ > 0) {
      const unsigned a = held_[0], b = pending_ > 1 ? held_[1] : 0;
      text_ += kAlphabet[a >> 2];
      text_ += kAlphabet[((a & 3) << 4) | (b >> 4)];
      text_ += pending_ > 1 ? kAlphabet[(b & 15) << 2] : '=';
      text_ += '=';
      pending_ = 0;
    }
    sink_(text_.data(), text_.size());
  }

private:
  static constexpr const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  void encode(unsigned a, unsigned b, unsigned c) {
    text_ += kAlphabet[a >> 2];
    text_ += kAlphabet[((a & 3) << 4) | (b >> 4)];
    text_ += kAlphabet[((b & 15) << 2) | (c >> 6)];
    text_ += kAlphabet[c & 63];
  }

  const ByteSink& sink_;
  std::string text_;
  unsigned char held_[3] = {0, 0, 0};
  std::size_t pending_ = 0;
};

void append_u32(std::string& out, std::uint32_t value) {
  char bytes[4];
  store_le<std::uint32_t>(bytes, value);
  out.append(bytes, 4);
}

}  // namespace

void write_gltf(const std::string& file, const TriMesh& mesh, const FaceAttributes& attributes,
                const MeshWriteOptions& options, GltfContainer container, const ByteSink& sink) {
  std::size_t live_faces = 0;
  for ([[maybe_unused]] const FaceHandle fh : mesh.faces()) ++live_faces;
  if (live_faces == 0) throw CannotWrite(cannot_write(file, "the mesh has no faces (a glTF needs at least one)"));

  const FaceTables faces = face_tables(mesh);
  const SplitRules rules{mesh, faces, attributes, std::cos(options.crease_angle_deg * kPi / 180.0)};
  const Split split = split_vertices(file, rules);
  const Primitives primitives = make_primitives(mesh, attributes, split, options.gltf_split_by_proxy);

  std::vector<std::vector<View>> views;
  std::size_t buffer_bytes = 0;
  for (std::size_t p = 0; p < primitives.proxy_id.size(); ++p) {
    views.push_back(primitive_views(mesh, attributes, split, primitives, p));
    for (View& view : views.back()) view.byte_offset = buffer_bytes, buffer_bytes += view.byte_length();
  }
  std::string json = gltf_json(views, primitives, buffer_bytes, container);
  throw_if_interrupted("writing");

  if (container == GltfContainer::text) {
    sink(json.data(), json.size());
    Base64Sink base64(sink);
    write_buffer(views, [&](const char* data, std::size_t size) { base64.write(data, size); });
    base64.finish();
    const std::string end = "\"}]}\n";
    sink(end.data(), end.size());
    return;
  }
  // GLB (glTF 2.0 spec, 4.4): a 12-byte header, then the JSON chunk padded
  // with spaces and the BIN chunk (every view is a multiple of 4 bytes long).
  json += "}]}";
  json.append((4 - json.size() % 4) % 4, ' ');
  const std::size_t total = 12 + 8 + json.size() + 8 + buffer_bytes;
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw CannotWrite(cannot_write(file, "the GLB would be " + std::to_string(total) +
                                             " bytes, beyond the format's 4 GiB; write .gltf or .ply"));
  std::string head = "glTF";
  append_u32(head, 2);
  append_u32(head, static_cast<std::uint32_t>(total));
  append_u32(head, static_cast<std::uint32_t>(json.size()));
  head += "JSON";
  head += json;
  append_u32(head, static_cast<std::uint32_t>(buffer_bytes));
  head += std::string("BIN\0", 4);
  sink(head.data(), head.size());
  write_buffer(views, sink);
}

}  // namespace scales

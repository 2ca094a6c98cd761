// Mesh writers, of a TriMesh or of flat arrays: binary little-endian PLY
// (with per-face scale_id / proxy_id / scale_rand and per-vertex height), OBJ
// (scales as `g scale_<id>` groups), OFF, and glTF 2.0 (.glb, .gltf:
// gltf_writer.cpp, on a TriMesh). Written atomically: a
// temporary beside the target, flushed and synced, then renamed over it. A
// failure leaves the target as it was. PLY goes out in bounded chunks, so a
// mesh of millions of faces needs no second copy of itself in memory; OBJ and
// OFF (text, for small meshes and tools) are built whole, then written.
// Output is deterministic: the same mesh gives the same bytes.

#include "engine/io/mesh_io.h"

#include "engine/core/errors.h"
#include "engine/io/gltf_writer.h"
#include "engine/io/output_files.h"
#include "engine/mesh/mesh_builder.h"
#include "engine/system/interrupt.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <system_error>
#include <utility>

#include <fcntl.h>
#include <unistd.h>

namespace scales {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

//! Appends the shortest decimal text that reads back as exactly `value`.
//! The shortest text that reads back as `value` (a float prints as a float).
template <class Number>
void append_number(std::string& out, Number value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

//! What the writers read of a mesh: `vertex_count()` vertices and
//! `face_count()` triangles by output number, the point of each vertex, the
//! corners of each face (output numbers, in the face's order), and the index
//! of each element in the mesh, by which FaceAttributes are given.
//! ArraysSource and TriMeshSource are the two.
class ArraysSource {
public:
  explicit ArraysSource(const MeshArrays& mesh) : mesh_(mesh) {}
  std::size_t vertex_count() const { return mesh_.points.size(); }
  std::size_t face_count() const { return mesh_.triangles.size(); }
  const Vec3d& point(std::size_t v) const { return mesh_.points[v]; }
  const std::array<int, 3>& corners(std::size_t f) const { return mesh_.triangles[f]; }
  std::size_t vertex_index(std::size_t v) const { return v; }
  std::size_t face_index(std::size_t f) const { return f; }

private:
  const MeshArrays& mesh_;
};

//! A TriMesh's live (not deleted) vertices and faces, numbered in order.
class TriMeshSource {
public:
  explicit TriMeshSource(const TriMesh& mesh) : mesh_(mesh), number_(mesh.n_vertices(), -1) {
    vertex_.reserve(mesh.n_vertices());
    face_.reserve(mesh.n_faces());
    for (const VertexHandle vh : mesh.vertices()) {
      number_[vh.idx()] = static_cast<int>(vertex_.size());
      vertex_.push_back(vh.idx());
    }
    for (const FaceHandle fh : mesh.faces()) face_.push_back(fh.idx());
  }
  std::size_t vertex_count() const { return vertex_.size(); }
  std::size_t face_count() const { return face_.size(); }
  const Vec3d& point(std::size_t v) const { return mesh_.point(VertexHandle(vertex_[v])); }
  std::array<int, 3> corners(std::size_t f) const {
    std::array<int, 3> t;
    int k = 0;
    for (const VertexHandle vh : mesh_.fv_range(FaceHandle(face_[f]))) t[k++] = number_[vh.idx()];
    return t;
  }
  std::size_t vertex_index(std::size_t v) const { return static_cast<std::size_t>(vertex_[v]); }
  std::size_t face_index(std::size_t f) const { return static_cast<std::size_t>(face_[f]); }

private:
  const TriMesh& mesh_;
  std::vector<int> number_;        //!< by vertex index: its output number
  std::vector<int> vertex_, face_;  //!< by output number: the element's index
};

//! Stores `value` little-endian at `out` (a fixed-size record field).
template <class T>
char* store_le(char* out, T value) {
  std::memcpy(out, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(out, out + sizeof(T));
  return out + sizeof(T);
}

//! Binary PLY, handed to `sink` in chunks of at most kPlyChunkRecords records.
//! Every record's size is known in advance, so the records of a chunk are
//! stored at prefix-summed offsets in parallel (millions of scale faces are
//! formatted in a fraction of the time of a serial append), into one buffer
//! that every chunk reuses.
constexpr std::size_t kPlyChunkRecords = std::size_t(1) << 19;

//! The PLY header: the elements and the properties that `attributes` give.
std::string ply_header(std::size_t n_vertices, std::size_t n_faces, const FaceAttributes& attributes,
                       bool single_precision) {
  const char* coordinate = single_precision ? "float" : "double";
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by scales\nelement vertex " +
                       std::to_string(n_vertices) + "\n";
  for (const char* axis : {"x", "y", "z"}) header += std::string("property ") + coordinate + " " + axis + "\n";
  if (!attributes.vertex_height.empty()) header += std::string("property float ") + kHeightProperty + "\n";
  header += "element face " + std::to_string(n_faces) + "\nproperty list uchar int vertex_indices\n";
  if (!attributes.scale_id.empty()) header += std::string("property int ") + kScaleIdProperty + "\n";
  if (!attributes.proxy_id.empty()) header += std::string("property uchar ") + kProxyIdProperty + "\n";
  if (!attributes.scale_rand.empty()) header += std::string("property float ") + kScaleRandProperty + "\n";
  if (!attributes.has_uv.empty()) header += "property list uchar float texcoord\n";
  return header + "end_header\n";
}

//! The bytes of one chunk, reused by the next: grown without zeroing,
//! since every byte of a chunk is stored before it is handed on (a
//! vector's resize zeroed and copied tens of MB for nothing).
class ChunkBuffer {
public:
  char* reserve(std::size_t bytes) {
    if (bytes > capacity_) data_.reset(new char[bytes]), capacity_ = bytes;
    return data_.get();
  }

private:
  std::unique_ptr<char[]> data_;
  std::size_t capacity_ = 0;
};

//! Formats the records [0, count) into chunks of kPlyChunkRecords, each in
//! parallel: `size(i)` is record i's byte size, `store(i, at)` writes it.
template <class Size, class Store>
void write_records(std::size_t count, const Size& size, const Store& store, ChunkBuffer& buffer,
                   const ByteSink& sink) {
  constexpr std::size_t kGrain = 8192;
  std::vector<std::size_t> offset;  // of each record of the chunk in `buffer`
  for (std::size_t first = 0; first < count; first += kPlyChunkRecords) {
    const std::size_t n = std::min(kPlyChunkRecords, count - first);
    offset.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) offset[i + 1] = offset[i] + size(first + i);
    char* bytes = buffer.reserve(offset.back());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) store(first + i, bytes + offset[i]);
    });
    sink(bytes, offset.back());
  }
}

template <class Source>
void write_ply(const Source& mesh, const FaceAttributes& attributes, bool single_precision, const ByteSink& sink) {
  const std::string header = ply_header(mesh.vertex_count(), mesh.face_count(), attributes, single_precision);
  sink(header.data(), header.size());

  ChunkBuffer buffer;
  const bool heights = !attributes.vertex_height.empty();
  const std::size_t vertex_record =
      3 * (single_precision ? sizeof(float) : sizeof(double)) + (heights ? sizeof(float) : 0);
  write_records(
      mesh.vertex_count(), [&](std::size_t) { return vertex_record; },
      [&](std::size_t v, char* at) {
        const Vec3d& p = mesh.point(v);
        for (int k = 0; k < 3; ++k)
          at = single_precision ? store_le<float>(at, static_cast<float>(p[k])) : store_le<double>(at, p[k]);
        if (heights) store_le<float>(at, attributes.vertex_height[mesh.vertex_index(v)]);
      },
      buffer, sink);

  const bool scale_ids = !attributes.scale_id.empty(), proxy_ids = !attributes.proxy_id.empty();
  const bool scale_rands = !attributes.scale_rand.empty(), uv = !attributes.has_uv.empty();
  const std::size_t face_record = 1 + 3 * 4 + (scale_ids ? 4 : 0) + (proxy_ids ? 1 : 0) + (scale_rands ? 4 : 0);
  write_records(
      mesh.face_count(),
      [&](std::size_t f) {  // sizes vary with the UVs
        return face_record + (uv ? 1 + (attributes.has_uv[mesh.face_index(f)] ? 6 * sizeof(float) : 0) : 0);
      },
      [&](std::size_t f, char* at) {
        const std::size_t index = mesh.face_index(f);
        at = store_le<std::uint8_t>(at, 3);
        for (const int v : mesh.corners(f)) at = store_le<std::int32_t>(at, v);
        if (scale_ids) at = store_le<std::int32_t>(at, attributes.scale_id[index]);
        if (proxy_ids) at = store_le<std::uint8_t>(at, attributes.proxy_id[index]);
        if (scale_rands) at = store_le<float>(at, attributes.scale_rand[index]);
        if (uv) {
          const bool has = attributes.has_uv[index] != 0;
          at = store_le<std::uint8_t>(at, has ? 6 : 0);
          if (has)
            for (const Vec2f& t : attributes.face_uv[index])
              for (int k = 0; k < 2; ++k) at = store_le<float>(at, t[k]);
        }
      },
      buffer, sink);
}

//! Appends "x y z\n" (shortest round-trip numbers, of the float nearest
//! each coordinate with `single_precision`).
void append_point_line(std::string& out, const Vec3d& p, bool single_precision) {
  for (int k = 0; k < 3; ++k) {
    if (single_precision) append_number(out, static_cast<float>(p[k]));
    else append_number(out, p[k]);
    out += k < 2 ? ' ' : '\n';
  }
}

template <class Source>
std::string obj_bytes(const Source& mesh, const FaceAttributes& attributes, bool single_precision) {
  std::string out = "# written by scales\n";
  out.reserve(64 * mesh.vertex_count() + 24 * mesh.face_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    out += "v ";
    append_point_line(out, mesh.point(v), single_precision);
  }
  // Texture coordinates: one `vt` per corner of each face that has them.
  const bool uv = !attributes.has_uv.empty();
  std::vector<int> first_vt;
  if (uv) {
    first_vt.assign(mesh.face_count(), 0);
    int next = 1;
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
      const std::size_t index = mesh.face_index(f);
      if (!attributes.has_uv[index]) continue;
      first_vt[f] = next;
      next += 3;
      for (const Vec2f& t : attributes.face_uv[index]) {
        out += "vt ";
        append_number(out, t[0]);
        out += ' ';
        append_number(out, t[1]);
        out += '\n';
      }
    }
  }
  // One `g` line wherever the scale changes: the faces keep their order.
  bool first = true;
  int current = 0;
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    const std::size_t index = mesh.face_index(f);
    if (!attributes.scale_id.empty()) {
      const int id = attributes.scale_id[index];
      if (first || id != current) {
        out += id < 0 ? std::string("g surface\n") : "g scale_" + std::to_string(id) + "\n";
        current = id;
        first = false;
      }
    }
    out += 'f';
    int corner = 0;
    for (const int v : mesh.corners(f)) {
      out += ' ';
      out += std::to_string(v + 1);
      if (uv && attributes.has_uv[index]) {
        out += '/';
        out += std::to_string(first_vt[f] + corner);
      }
      ++corner;
    }
    out += '\n';
  }
  return out;
}

template <class Source>
std::string off_bytes(const Source& mesh, bool single_precision) {
  std::string out =
      "OFF\n" + std::to_string(mesh.vertex_count()) + " " + std::to_string(mesh.face_count()) + " 0\n";
  out.reserve(64 * mesh.vertex_count() + 24 * mesh.face_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) append_point_line(out, mesh.point(v), single_precision);
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    out += '3';
    for (const int v : mesh.corners(f)) {
      out += ' ';
      out += std::to_string(v);
    }
    out += '\n';
  }
  return out;
}

//! Writes what `produce` hands its sink to a new temporary beside `target`
//! (create_temporary) and syncs it.
//! Whatever `produce` throws removes the temporary and propagates.
StagedFile stage_file(const fs::path& target, const std::function<void(const ByteSink&)>& produce) {
  const std::string name = target.string();
  const Temporary created = create_temporary(target);  // O_EXCL | O_NOFOLLOW (output_files.h)
  const int fd = created.fd;
  const fs::path& temporary = created.path;
  auto fail = [&](const std::string& why, bool remove_temporary) {
    if (remove_temporary) ::unlink(temporary.c_str());
    keep_on_interrupt(temporary.string());
    throw CannotWrite(name + ": cannot write the file: " + why);
  };
  [[maybe_unused]] std::size_t file_size = 0;  // bytes handed to the file so far
  const ByteSink sink = [&](const char* data, std::size_t size) {
    std::size_t written = 0;
    while (written < size) {
      const ssize_t n = ::write(fd, data + written, size - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0)
        throw CannotWrite(name + ": cannot write the file: " + (n < 0 ? std::strerror(errno) : "nothing written"));
      written += static_cast<std::size_t>(n);
    }
#if defined(__linux__)
    // Start the disk writes of what is written so far now, so that they run
    // while the rest is produced and the fsync below has little left to wait
    // for (0.1 s of a 150 MB mesh). A hint: failure changes nothing.
    file_size += size;
    (void)::sync_file_range(fd, 0, static_cast<off_t>(file_size), SYNC_FILE_RANGE_WRITE);
#endif
  };
  try {
    produce(sink);
  } catch (...) {  // the sink's CannotWrite, or whatever producing threw
    ::close(fd);
    ::unlink(temporary.c_str());
    keep_on_interrupt(temporary.string());
    throw;
  }
  if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) {  // EINVAL: a target that cannot sync
    const std::string why = std::strerror(errno);
    ::close(fd);
    fail(why, true);
  }
  if (::close(fd) != 0) fail(std::strerror(errno), true);
  return StagedFile(target, temporary);
}

}  // namespace

StagedFile stage_bytes(const fs::path& target, const std::string& bytes) {
  return stage_file(target, [&](const ByteSink& sink) { sink(bytes.data(), bytes.size()); });
}

StagedFile::StagedFile(fs::path target, fs::path temporary)
    : target_(std::move(target)), temporary_(std::move(temporary)) {}

StagedFile::StagedFile(StagedFile&& other) noexcept
    : target_(std::move(other.target_)), temporary_(std::exchange(other.temporary_, {})) {}

StagedFile& StagedFile::operator=(StagedFile&& other) noexcept {
  if (this != &other) {
    discard();
    target_ = std::move(other.target_);
    temporary_ = std::exchange(other.temporary_, {});
  }
  return *this;
}

StagedFile::~StagedFile() { discard(); }

void StagedFile::discard() noexcept {
  if (!temporary_.empty()) {
    ::unlink(temporary_.c_str());
    try {
      keep_on_interrupt(temporary_.string());
    } catch (...) {  // out of memory: the watchdog then unlinks a name that is gone
    }
  }
  temporary_.clear();
}

void StagedFile::commit() {
  if (temporary_.empty()) throw CannotWrite(target_.string() + ": cannot write the file: nothing staged");
  std::error_code ec;
  fs::rename(temporary_, target_, ec);
  if (ec) {
    const std::string why = "cannot rename " + temporary_.string() + " to it: " + ec.message();
    discard();
    throw CannotWrite(target_.string() + ": cannot write the file: " + why);
  }
  keep_on_interrupt(temporary_.string());
  temporary_.clear();
}

namespace {

//! \throw CannotWrite when an attribute is not one value per element of a
//! mesh of `n_vertices` and `n_faces` (by index, deleted ones too).
void check_attributes(const std::string& name, std::size_t n_vertices, std::size_t n_faces,
                      const FaceAttributes& attributes) {
  for (const auto& [what, size] : {std::pair<const char*, std::size_t>{kScaleIdProperty, attributes.scale_id.size()},
                                   {kProxyIdProperty, attributes.proxy_id.size()},
                                   {kScaleRandProperty, attributes.scale_rand.size()},
                                   {"has_uv", attributes.has_uv.size()}})
    if (size != 0 && size != n_faces)
      throw CannotWrite(name + ": cannot write the file: " + what + " has " + std::to_string(size) +
                        " values for " + std::to_string(n_faces) + " faces");
  if (!attributes.vertex_height.empty() && attributes.vertex_height.size() != n_vertices)
    throw CannotWrite(name + ": cannot write the file: " + kHeightProperty + " has " +
                      std::to_string(attributes.vertex_height.size()) + " values for " +
                      std::to_string(n_vertices) + " vertices");
  if (attributes.face_uv.size() != attributes.has_uv.size())
    throw CannotWrite(name + ": cannot write the file: face_uv and has_uv differ in size");
}

//! stage_mesh for either source; `gltf(sink, container)` writes the glTF.
template <class Source, class Gltf>
StagedFile stage_source(const fs::path& file, const Source& mesh, const FaceAttributes& attributes,
                        const MeshWriteOptions& options, const Gltf& gltf) {
  const std::string name = file.string();
  const std::string extension = lower(file.extension().string());
  // A mesh's bytes go out in chunks: a signal stops the write between two
  // (the temporary is then removed).
  auto interruptible = [](const ByteSink& sink) {
    return [&sink](const char* data, std::size_t size) {
      throw_if_interrupted("writing");
      sink(data, size);
    };
  };
  const bool single = options.single_precision;
  if (extension == ".ply")
    return stage_file(file, [&](const ByteSink& sink) { write_ply(mesh, attributes, single, interruptible(sink)); });
  if (extension == ".glb" || extension == ".gltf") {
    const GltfContainer container = extension == ".glb" ? GltfContainer::binary : GltfContainer::text;
    return stage_file(file, [&](const ByteSink& sink) { gltf(interruptible(sink), container); });
  }
  if (extension == ".obj") return stage_bytes(file, obj_bytes(mesh, attributes, single));
  if (extension == ".off") return stage_bytes(file, off_bytes(mesh, single));
  throw CannotWrite(name + ": cannot write the file: unsupported output format " +
                    (extension.empty() ? std::string("(no extension)") : "'" + extension + "'") +
                    " (supported: .ply, .obj, .off, .glb, .gltf)");
}

}  // namespace

StagedFile stage_mesh(const std::filesystem::path& file, const TriMesh& mesh, const FaceAttributes& attributes,
                      const MeshWriteOptions& options) {
  const std::string name = file.string();
  check_attributes(name, mesh.n_vertices(), mesh.n_faces(), attributes);
  return stage_source(file, TriMeshSource(mesh), attributes, options, [&](const ByteSink& sink, GltfContainer container) {
    write_gltf(name, mesh, attributes, options, container, sink);
  });
}

StagedFile stage_mesh(const std::filesystem::path& file, const MeshArrays& mesh, const FaceAttributes& attributes,
                      const MeshWriteOptions& options) {
  const std::string name = file.string();
  check_attributes(name, mesh.points.size(), mesh.triangles.size(), attributes);
  for (const auto& t : mesh.triangles)
    for (const int v : t)
      if (v < 0 || static_cast<std::size_t>(v) >= mesh.points.size())
        throw CannotWrite(name + ": cannot write the file: a face has vertex " + std::to_string(v) + " of " +
                          std::to_string(mesh.points.size()));
  return stage_source(file, ArraysSource(mesh), attributes, options, [&](const ByteSink& sink, GltfContainer container) {
    // glTF's normals are found around each vertex: that needs connectivity.
    TriMesh built;
    if (const int face = fill_trimesh(mesh, built); face >= 0)
      throw CannotWrite(name + ": cannot write the file: face " + std::to_string(face) +
                        " makes the mesh non-manifold, which glTF normals need it not to be");
    write_gltf(name, built, attributes, options, container, sink);
  });
}

void write_mesh(const std::filesystem::path& file, const TriMesh& mesh, const FaceAttributes& attributes,
                const MeshWriteOptions& options) {
  stage_mesh(file, mesh, attributes, options).commit();
}

void write_mesh(const std::filesystem::path& file, const MeshArrays& mesh, const FaceAttributes& attributes,
                const MeshWriteOptions& options) {
  stage_mesh(file, mesh, attributes, options).commit();
}

void write_file_atomically(const std::filesystem::path& file, const std::string& bytes) {
  stage_bytes(file, bytes).commit();
}

}  // namespace scales

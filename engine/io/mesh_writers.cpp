// Mesh writers: binary little-endian PLY (with per-face scale_id / proxy_id /
// scale_rand and per-vertex height), OBJ (scales as `g scale_<id>` groups),
// OFF, and glTF 2.0 (.glb, .gltf: gltf_writer.cpp). Written atomically: a
// temporary beside the target, flushed and synced, then renamed over it. A
// failure leaves the target as it was. PLY goes out in bounded chunks, so a
// mesh of millions of faces needs no second copy of itself in memory; OBJ and
// OFF (text, for small meshes and tools) are built whole, then written.
// Output is deterministic: the same mesh gives the same bytes.

#include "engine/io/mesh_io.h"

#include "engine/core/errors.h"
#include "engine/io/gltf_writer.h"
#include "engine/io/output_files.h"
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

//! Vertex numbers 0..n-1 over the live (not deleted) vertices.
std::vector<int> vertex_numbers(const TriMesh& mesh, int& count) {
  std::vector<int> number(mesh.n_vertices(), -1);
  count = 0;
  for (const VertexHandle vh : mesh.vertices()) number[vh.idx()] = count++;
  return number;
}

int live_faces(const TriMesh& mesh) {
  int count = 0;
  for ([[maybe_unused]] const FaceHandle fh : mesh.faces()) ++count;
  return count;
}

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

void write_ply(const TriMesh& mesh, const FaceAttributes& attributes, const ByteSink& sink) {
  int n_vertices = 0;
  const std::vector<int> number = vertex_numbers(mesh, n_vertices);
  const int n_faces = live_faces(mesh);

  std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment written by scales\nelement vertex " +
      std::to_string(n_vertices) +
      "\nproperty double x\nproperty double y\nproperty double z\n";
  const bool heights = !attributes.vertex_height.empty();
  if (heights) header += std::string("property float ") + kHeightProperty + "\n";
  header += "element face " + std::to_string(n_faces) + "\nproperty list uchar int vertex_indices\n";
  const bool scale_ids = !attributes.scale_id.empty(), proxy_ids = !attributes.proxy_id.empty();
  const bool scale_rands = !attributes.scale_rand.empty();
  if (scale_ids) header += std::string("property int ") + kScaleIdProperty + "\n";
  if (proxy_ids) header += std::string("property uchar ") + kProxyIdProperty + "\n";
  if (scale_rands) header += std::string("property float ") + kScaleRandProperty + "\n";
  const bool uv = !attributes.has_uv.empty();
  if (uv) header += "property list uchar float texcoord\n";
  header += "end_header\n";
  sink(header.data(), header.size());

  constexpr std::size_t kGrain = 8192;
  std::vector<char> buffer;
  std::vector<std::size_t> offset;  // of each record of the chunk in `buffer`
  // Chunks of the live elements, in order: `records` holds the chunk's handles.
  auto for_each_chunk = [](auto range, auto& records, auto&& format) {
    records.clear();
    for (const auto handle : range) {
      records.push_back(handle);
      if (records.size() == kPlyChunkRecords) format(), records.clear();
    }
    if (!records.empty()) format();
  };

  std::vector<VertexHandle> vertices;
  vertices.reserve(std::min<std::size_t>(kPlyChunkRecords, mesh.n_vertices()));
  for_each_chunk(mesh.vertices(), vertices, [&] {
    const std::size_t record = 3 * sizeof(double) + (heights ? sizeof(float) : 0);
    buffer.resize(record * vertices.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertices.size(), kGrain), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const Vec3d& p = mesh.point(vertices[i]);
        char* at = buffer.data() + record * i;
        for (int k = 0; k < 3; ++k) at = store_le<double>(at, p[k]);
        if (heights) at = store_le<float>(at, attributes.vertex_height[vertices[i].idx()]);
      }
    });
    sink(buffer.data(), buffer.size());
  });

  std::vector<FaceHandle> faces;
  faces.reserve(std::min<std::size_t>(kPlyChunkRecords, mesh.n_faces()));
  for_each_chunk(mesh.faces(), faces, [&] {
    // Record sizes vary with the valence and the UVs.
    offset.assign(faces.size() + 1, 0);
    for (std::size_t i = 0; i < faces.size(); ++i) {
      std::size_t size =
          1 + 4 * mesh.valence(faces[i]) + (scale_ids ? 4 : 0) + (proxy_ids ? 1 : 0) + (scale_rands ? 4 : 0);
      if (uv) size += 1 + (attributes.has_uv[faces[i].idx()] ? 6 * sizeof(float) : 0);
      offset[i + 1] = offset[i] + size;
    }
    buffer.resize(offset.back());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, faces.size(), kGrain), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const FaceHandle fh = faces[i];
        char* at = buffer.data() + offset[i];
        at = store_le<std::uint8_t>(at, static_cast<std::uint8_t>(mesh.valence(fh)));
        for (const VertexHandle vh : mesh.fv_range(fh)) at = store_le<std::int32_t>(at, number[vh.idx()]);
        if (scale_ids) at = store_le<std::int32_t>(at, attributes.scale_id[fh.idx()]);
        if (proxy_ids) at = store_le<std::uint8_t>(at, attributes.proxy_id[fh.idx()]);
        if (scale_rands) at = store_le<float>(at, attributes.scale_rand[fh.idx()]);
        if (uv) {
          const bool has = attributes.has_uv[fh.idx()] != 0;
          at = store_le<std::uint8_t>(at, has ? 6 : 0);
          if (has)
            for (const Vec2f& t : attributes.face_uv[fh.idx()])
              for (int k = 0; k < 2; ++k) at = store_le<float>(at, t[k]);
        }
      }
    });
    sink(buffer.data(), buffer.size());
  });
}

//! Appends "x y z\n" (shortest round-trip numbers).
void append_point_line(std::string& out, const Vec3d& p) {
  append_number(out, p[0]);
  out += ' ';
  append_number(out, p[1]);
  out += ' ';
  append_number(out, p[2]);
  out += '\n';
}

std::string obj_bytes(const TriMesh& mesh, const FaceAttributes& attributes) {
  int n_vertices = 0;
  const std::vector<int> number = vertex_numbers(mesh, n_vertices);
  std::string out = "# written by scales\n";
  out.reserve(64 * static_cast<std::size_t>(n_vertices) + 24 * mesh.n_faces());
  for (const VertexHandle vh : mesh.vertices()) {
    out += "v ";
    append_point_line(out, mesh.point(vh));
  }
  // Texture coordinates: one `vt` per corner of each face that has them.
  const bool uv = !attributes.has_uv.empty();
  std::vector<int> first_vt;
  if (uv) {
    first_vt.assign(mesh.n_faces(), 0);
    int next = 1;
    for (const FaceHandle fh : mesh.faces()) {
      if (!attributes.has_uv[fh.idx()]) continue;
      first_vt[fh.idx()] = next;
      next += 3;
      for (const Vec2f& t : attributes.face_uv[fh.idx()]) {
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
  for (const FaceHandle fh : mesh.faces()) {
    if (!attributes.scale_id.empty()) {
      const int id = attributes.scale_id[fh.idx()];
      if (first || id != current) {
        out += id < 0 ? std::string("g surface\n") : "g scale_" + std::to_string(id) + "\n";
        current = id;
        first = false;
      }
    }
    out += 'f';
    int corner = 0;
    for (const VertexHandle vh : mesh.fv_range(fh)) {
      out += ' ';
      out += std::to_string(number[vh.idx()] + 1);
      if (uv && attributes.has_uv[fh.idx()]) {
        out += '/';
        out += std::to_string(first_vt[fh.idx()] + corner);
      }
      ++corner;
    }
    out += '\n';
  }
  return out;
}

std::string off_bytes(const TriMesh& mesh) {
  int n_vertices = 0;
  const std::vector<int> number = vertex_numbers(mesh, n_vertices);
  std::string out = "OFF\n" + std::to_string(n_vertices) + " " + std::to_string(live_faces(mesh)) + " 0\n";
  out.reserve(64 * static_cast<std::size_t>(n_vertices) + 24 * mesh.n_faces());
  for (const VertexHandle vh : mesh.vertices()) {
    append_point_line(out, mesh.point(vh));
  }
  for (const FaceHandle fh : mesh.faces()) {
    int valence = 0;
    for ([[maybe_unused]] const VertexHandle vh : mesh.fv_range(fh)) ++valence;
    out += std::to_string(valence);
    for (const VertexHandle vh : mesh.fv_range(fh)) {
      out += ' ';
      out += std::to_string(number[vh.idx()]);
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

StagedFile stage_mesh(const std::filesystem::path& file, const TriMesh& mesh, const FaceAttributes& attributes,
                      const MeshWriteOptions& options) {
  const std::string name = file.string();
  const std::string extension = lower(file.extension().string());
  for (const auto& [what, size] : {std::pair<const char*, std::size_t>{kScaleIdProperty, attributes.scale_id.size()},
                                   {kProxyIdProperty, attributes.proxy_id.size()},
                                   {kScaleRandProperty, attributes.scale_rand.size()},
                                   {"has_uv", attributes.has_uv.size()}})
    if (size != 0 && size != mesh.n_faces())
      throw CannotWrite(name + ": cannot write the file: " + what + " has " + std::to_string(size) +
                        " values for " + std::to_string(mesh.n_faces()) + " faces");
  if (!attributes.vertex_height.empty() && attributes.vertex_height.size() != mesh.n_vertices())
    throw CannotWrite(name + ": cannot write the file: " + kHeightProperty + " has " +
                      std::to_string(attributes.vertex_height.size()) + " values for " +
                      std::to_string(mesh.n_vertices()) + " vertices");
  if (attributes.face_uv.size() != attributes.has_uv.size())
    throw CannotWrite(name + ": cannot write the file: face_uv and has_uv differ in size");
  // A mesh's bytes go out in chunks: a signal stops the write between two
  // (the temporary is then removed).
  auto interruptible = [](const ByteSink& sink) {
    return [&sink](const char* data, std::size_t size) {
      throw_if_interrupted("writing");
      sink(data, size);
    };
  };
  if (extension == ".ply")
    return stage_file(file, [&](const ByteSink& sink) { write_ply(mesh, attributes, interruptible(sink)); });
  if (extension == ".glb" || extension == ".gltf") {
    const GltfContainer container = extension == ".glb" ? GltfContainer::binary : GltfContainer::text;
    return stage_file(file, [&](const ByteSink& sink) {
      write_gltf(name, mesh, attributes, options, container, interruptible(sink));
    });
  }
  if (extension == ".obj") return stage_bytes(file, obj_bytes(mesh, attributes));
  if (extension == ".off") return stage_bytes(file, off_bytes(mesh));
  throw CannotWrite(name + ": cannot write the file: unsupported output format " +
                    (extension.empty() ? std::string("(no extension)") : "'" + extension + "'") +
                    " (supported: .ply, .obj, .off, .glb, .gltf)");
}

void write_mesh(const std::filesystem::path& file, const TriMesh& mesh, const FaceAttributes& attributes,
                const MeshWriteOptions& options) {
  stage_mesh(file, mesh, attributes, options).commit();
}

void write_file_atomically(const std::filesystem::path& file, const std::string& bytes) {
  stage_bytes(file, bytes).commit();
}

}  // namespace scales

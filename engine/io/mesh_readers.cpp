// Mesh readers: OBJ, PLY (ASCII, binary little and big endian), OFF, STL
// (ASCII and binary). Each parser turns the file into a PolygonSoup and
// build_mesh (polygon_soup.cpp) validates it and makes the TriMesh.
//
// The parsers trust nothing in the file: every count, index, number and byte
// is checked, and a malformed file is an InvalidInput that names the file and
// the place (line for text, element and row for binary), never a crash.

#include "engine/core/errors.h"
#include "engine/io/input_files.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/polygon_soup.h"
#include "engine/system/interrupt.h"
#include "engine/system/memory.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string_view>
#include <system_error>
#include <unordered_map>

namespace scales {
namespace {

namespace fs = std::filesystem;
using detail::PolygonSoup;

// ---------------------------------------------------------------------------
// Text helpers

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

void split(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
}

std::string_view strip_comment(std::string_view line) {
  const auto hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

//! A decimal floating-point number (also nan, inf); the whole token must be one.
bool parse_number(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, out);
  if (ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {  // overflow -> +-inf, underflow -> 0 or subnormal
    out = std::strtod(std::string(token).c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

bool parse_integer(std::string_view token, long long& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, out);
  return ec == std::errc() && ptr == end;
}

std::string quoted(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string out;
  for (const char c : token.substr(0, kMax))
    out += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  return "'" + out + (token.size() > kMax ? "...'" : "'");
}

//! Lines of a text, without their line break; numbered from 1.
class Lines {
public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const auto end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    if ((++number_ & 0xffff) == 0) throw_if_interrupted("reading a mesh");
    return true;
  }
  std::size_t number() const { return number_; }
  //! Offset just past the last line returned (and its line break).
  std::size_t offset() const { return pos_; }

private:
  std::string_view text_;
  std::size_t pos_ = 0, number_ = 0;
};

//! The error for `what` at the line `lines` has just returned, in file `name`.
InvalidInput line_error(const std::string& name, const Lines& lines, const std::string& what) {
  return InvalidInput(name + ": line " + std::to_string(lines.number()) + ": " + what);
}

//! A soup for file `name` whose face lines count vertices from `index_base`.
PolygonSoup empty_soup(const std::string& name, int index_base) {
  PolygonSoup soup;
  soup.file = name;
  soup.index_base = index_base;
  return soup;
}

std::uint8_t color_channel(double value, bool unit_range) {
  const double scaled = unit_range ? value * 255.0 : value;
  if (!(scaled > 0)) return 0;  // also NaN
  return scaled >= 255 ? 255 : static_cast<std::uint8_t>(std::lround(scaled));
}

// ---------------------------------------------------------------------------
// OBJ

struct ObjFile {
  PolygonSoup soup;
  std::vector<std::vector<long long>> polylines;
  std::vector<std::size_t> polyline_lines;
  std::size_t unknown_lines = 0, first_unknown_line = 0;
};

//! A `vt u [v [w]]` line's (u, v). `fail` throws with the line's number.
template <class Fail>
Vec2f parse_obj_texcoord(const std::vector<std::string_view>& tokens, Fail&& fail) {
  if (tokens.size() < 2 || tokens.size() > 4) fail("a texture coordinate has 1 to 3 numbers");
  double uv[2] = {0, 0};
  for (std::size_t i = 1; i < tokens.size(); ++i) {
    double value = 0;
    if (!parse_number(tokens[i], value) || !std::isfinite(value)) fail(quoted(tokens[i]) + " is not a finite number");
    if (i <= 2) uv[i - 1] = value;
  }
  return Vec2f(static_cast<float>(uv[0]), static_cast<float>(uv[1]));
}

//! The 0-based `vt` index of a face corner `v/vt[/vn]` (relative ones
//! resolved against the `texcoords` read so far), -1 when it has none.
template <class Fail>
long long obj_corner_texcoord(std::string_view token, std::size_t texcoords, Fail&& fail) {
  const auto slash = token.find('/');
  if (slash == std::string_view::npos) return -1;
  const std::string_view field = token.substr(slash + 1, token.find('/', slash + 1) - slash - 1);
  if (field.empty()) return -1;
  long long t = 0;
  if (!parse_integer(field, t) || t == 0) fail(quoted(token) + ": " + quoted(field) + " is not a texture coordinate index");
  t = t < 0 ? t + static_cast<long long>(texcoords) : t - 1;
  if (t < 0) fail(quoted(token) + ": the relative texture coordinate index points before the first");
  return t;
}

//! The faces' corner UVs from their `vt` indices, once the file is read (an
//! absolute index may name a `vt` given after the face). `fail(line, what)`.
template <class Fail>
void attach_obj_texcoords(PolygonSoup& soup, const std::vector<Vec2f>& texcoords,
                          const std::vector<long long>& corner_texcoord, Fail&& fail) {
  soup.corner_uvs.resize(corner_texcoord.size());
  soup.polygon_has_uv.assign(soup.polygons.size(), 0);
  for (std::size_t f = 0; f < soup.polygons.size(); ++f) {
    for (std::size_t c = soup.polygons.begin_of(f); c < soup.polygons.end_of(f); ++c) {
      const long long t = corner_texcoord[c];
      if (t < 0) break;
      if (t >= static_cast<long long>(texcoords.size()))
        fail(soup.polygon_lines[f], "texture coordinate " + std::to_string(t + 1) + " does not exist (" +
                                        std::to_string(texcoords.size()) + " 'vt' lines)");
      soup.corner_uvs[c] = texcoords[t];
      soup.polygon_has_uv[f] = 1;
    }
  }
}

ObjFile parse_obj(const std::string& name, std::string_view text) {
  ObjFile obj;
  PolygonSoup& soup = obj.soup;
  soup.file = name;
  soup.index_base = 1;
  auto fail = [&](std::size_t line, const std::string& what) -> void {
    throw InvalidInput(name + ": line " + std::to_string(line) + ": " + what);
  };

  std::vector<std::string_view> tokens;
  std::string joined;
  std::vector<std::string> groups;
  std::string object;
  std::map<std::vector<std::string>, int> group_ids;
  int group = -1;
  auto update_group = [&] {
    std::vector<std::string> names;
    if (!object.empty()) names.push_back(object);
    for (const auto& g : groups)
      if (std::find(names.begin(), names.end(), g) == names.end()) names.push_back(g);
    if (names.empty()) {
      group = -1;
      return;
    }
    const auto [it, inserted] = group_ids.emplace(names, static_cast<int>(soup.group_sets.size()));
    if (inserted) soup.group_sets.push_back(names);
    group = it->second;
  };
  std::vector<std::array<double, 3>> colors;
  std::size_t colored = 0;
  std::vector<long long> corners;  // of the current face or polyline
  // Texture coordinates: the `vt` list, and per face corner its `vt` index
  // (-1: none), resolved once the whole file is read.
  std::vector<Vec2f> texcoords;
  std::vector<long long> corner_texcoord;  // per flat corner of the faces, from the first with UVs on
  std::vector<long long> face_texcoords;   // of the current face
  bool any_texcoord = false;
  static const char* const kIgnored[] = {"vn", "vp", "s", "usemtl", "mtllib", "p", "curv", "curv2", "surf",
                                         "cstype", "deg", "bmat", "step", "parm", "trim", "hole", "scrv", "sp",
                                         "end", "con", "mg", "lod", "usemap", "maplib", "shadow_obj", "trace_obj",
                                         "ctech", "stech", "bevel", "c_interp", "d_interp", "call", "csh"};

  Lines lines(text);
  std::string_view line;
  while (lines.next(line)) {
    const std::size_t number = lines.number();
    if (!line.empty() && line.back() == '\\') {  // continuation lines
      joined.assign(line.substr(0, line.size() - 1));
      std::string_view more;
      while (lines.next(more)) {
        if (!more.empty() && more.back() == '\\') {
          joined.append(more.substr(0, more.size() - 1));
        } else {
          joined.append(more);
          break;
        }
      }
      line = joined;
    }
    split(strip_comment(line), tokens);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];

    if (keyword == "v") {
      if (tokens.size() < 4) fail(number, "a vertex needs three coordinates");
      double x[7] = {0, 0, 0, 0, 0, 0, 0};
      if (tokens.size() > 8) fail(number, "a vertex has at most 7 numbers");
      for (std::size_t i = 1; i < tokens.size(); ++i)
        if (!parse_number(tokens[i], x[i - 1])) fail(number, quoted(tokens[i]) + " is not a number");
      soup.points.emplace_back(x[0], x[1], x[2]);
      soup.point_lines.push_back(number);
      if (tokens.size() == 7) {  // x y z r g b, as MeshLab writes vertex colours
        colors.push_back({x[3], x[4], x[5]});
        ++colored;
      } else {
        colors.push_back({0, 0, 0});
      }
    } else if (keyword == "vt") {
      texcoords.push_back(parse_obj_texcoord(tokens, [&](const std::string& what) { fail(number, what); }));
    } else if (keyword == "f" || keyword == "fo" || keyword == "l") {
      corners.clear();
      face_texcoords.clear();
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        const std::string_view token = tokens[i];
        face_texcoords.push_back(keyword == "l" ? -1
                                                : obj_corner_texcoord(token, texcoords.size(), [&](const std::string& what) {
                                                    fail(number, what);
                                                  }));
        long long index = 0;
        if (!parse_integer(token.substr(0, token.find('/')), index))
          fail(number, quoted(token) + " is not a vertex index");
        if (index == 0) fail(number, "vertex index 0 is not valid (OBJ numbers vertices from 1)");
        if (index < 0) {  // relative to the vertices read so far
          const long long resolved = static_cast<long long>(soup.points.size()) + index;
          if (resolved < 0)
            fail(number, "relative vertex index " + std::string(token.substr(0, token.find('/'))) +
                             " points before the first vertex (" + std::to_string(soup.points.size()) +
                             " vertices so far)");
          corners.push_back(resolved);
        } else {
          corners.push_back(index - 1);
        }
      }
      if (keyword == "l") {
        obj.polylines.push_back(corners);
        obj.polyline_lines.push_back(number);
      } else {
        const std::size_t with = static_cast<std::size_t>(
            std::count_if(face_texcoords.begin(), face_texcoords.end(), [](long long t) { return t >= 0; }));
        if (with != 0 && with != face_texcoords.size())
          fail(number, "the face gives texture coordinates for " + std::to_string(with) + " of its " +
                           std::to_string(face_texcoords.size()) + " corners (all or none)");
        // Kept only once a face has UVs (the faces before get none): a mesh
        // without `vt` spends no memory on them.
        if (with != 0 && !any_texcoord) corner_texcoord.assign(soup.polygons.corner_count(), -1);
        any_texcoord = any_texcoord || with != 0;
        if (any_texcoord) corner_texcoord.insert(corner_texcoord.end(), face_texcoords.begin(), face_texcoords.end());
        soup.polygons.add_polygon(corners);
        soup.polygon_lines.push_back(number);
        soup.polygon_group.push_back(group);
      }
    } else if (keyword == "g") {
      groups.clear();
      for (std::size_t i = 1; i < tokens.size(); ++i) groups.emplace_back(tokens[i]);
      update_group();
    } else if (keyword == "o") {
      object.clear();
      for (std::size_t i = 1; i < tokens.size(); ++i) object += (i > 1 ? " " : "") + std::string(tokens[i]);
      update_group();
    } else if (std::find(std::begin(kIgnored), std::end(kIgnored), keyword) == std::end(kIgnored)) {
      if (obj.unknown_lines++ == 0) obj.first_unknown_line = number;
    }
  }

  if (any_texcoord)
    attach_obj_texcoords(soup, texcoords, corner_texcoord,
                         [&](std::size_t line, const std::string& what) { fail(line, what); });

  if (colored > 0 && colored == soup.points.size()) {
    bool unit = true;  // 0..1 floats, or 0..255 if any channel exceeds 1
    for (const auto& c : colors) unit = unit && c[0] <= 1 && c[1] <= 1 && c[2] <= 1;
    soup.colors.reserve(colors.size());
    for (const auto& c : colors)
      soup.colors.push_back({color_channel(c[0], unit), color_channel(c[1], unit), color_channel(c[2], unit)});
  }
  return obj;
}

PolygonSoup parse_obj_mesh(const std::string& name, std::string_view text) {
  ObjFile obj = parse_obj(name, text);
  if (obj.soup.polygons.empty()) {
    std::string what = name + ": the file has no faces ('f' lines)";
    if (obj.unknown_lines > 0)
      what += "; " + std::to_string(obj.unknown_lines) + " lines are not OBJ statements (first: line " +
              std::to_string(obj.first_unknown_line) + ")";
    throw InvalidInput(what);
  }
  return std::move(obj.soup);
}

// ---------------------------------------------------------------------------
// OFF (Geomview): [ST][C][N]OFF, counts, vertex lines, face lines; '#' comments.

PolygonSoup parse_off(const std::string& name, std::string_view text) {
  PolygonSoup soup = empty_soup(name, 0);
  Lines lines(text);
  std::string_view line;
  std::vector<std::string_view> tokens;
  auto fail = [&](const std::string& what) -> void { throw line_error(name, lines, what); };
  auto next_tokens = [&] {
    while (lines.next(line)) {
      split(strip_comment(line), tokens);
      if (!tokens.empty()) return true;
    }
    return false;
  };
  if (!next_tokens()) throw InvalidInput(name + ": the file is empty");

  bool texture = false, color = false, normal = false;
  std::size_t first = 0;
  const std::string_view head = tokens[0];
  long long dummy = 0;
  if (head.size() >= 3 && head.substr(head.size() - 3) == "OFF") {
    std::string_view prefix = head.substr(0, head.size() - 3);
    if (prefix.substr(0, 2) == "ST") texture = true, prefix.remove_prefix(2);
    if (!prefix.empty() && prefix.front() == 'C') color = true, prefix.remove_prefix(1);
    if (!prefix.empty() && prefix.front() == 'N') normal = true, prefix.remove_prefix(1);
    if (!prefix.empty() && (prefix.front() == '4' || prefix.front() == 'n'))
      fail("4-dimensional and n-dimensional OFF files are not supported");
    if (!prefix.empty()) fail("unknown OFF header keyword " + quoted(head));
    if (tokens.size() > 1 && tokens[1] == "BINARY")
      fail("binary OFF is not supported; convert the file to ASCII OFF, PLY or OBJ");
    first = 1;
    if (tokens.size() == 1) {
      if (!next_tokens()) throw InvalidInput(name + ": the file ends after the OFF header");
      first = 0;
    }
  } else if (!parse_integer(head, dummy)) {
    fail("not an OFF file: expected the 'OFF' header, found " + quoted(head));
  }
  if (tokens.size() < first + 2) fail("expected the vertex and face counts");
  long long n_vertices = 0, n_faces = 0;
  if (!parse_integer(tokens[first], n_vertices) || n_vertices < 0)
    fail(quoted(tokens[first]) + " is not a vertex count");
  if (!parse_integer(tokens[first + 1], n_faces) || n_faces < 0)
    fail(quoted(tokens[first + 1]) + " is not a face count");

  const auto cap = static_cast<long long>(text.size() / 2 + 1);  // a line has at least two bytes
  soup.points.reserve(static_cast<std::size_t>(std::min(n_vertices, cap)));
  soup.point_lines.reserve(soup.points.capacity());
  if (color) soup.colors.reserve(soup.points.capacity());
  for (long long i = 0; i < n_vertices; ++i) {
    if (!next_tokens())
      throw InvalidInput(name + ": the file ends after " + std::to_string(i) + " of " + std::to_string(n_vertices) +
                         " vertices");
    if (tokens.size() < 3) fail("vertex " + std::to_string(i) + " needs three coordinates");
    double x[3];
    for (int k = 0; k < 3; ++k)
      if (!parse_number(tokens[k], x[k])) fail(quoted(tokens[k]) + " is not a number");
    soup.points.emplace_back(x[0], x[1], x[2]);
    soup.point_lines.push_back(lines.number());
    if (color) {
      const std::size_t at = normal ? 6 : 3;
      if (tokens.size() < at + 3) fail("vertex " + std::to_string(i) + " has no colour (the header says COFF)");
      double c[3];
      bool unit = false;  // integers are 0..255, numbers with a point 0..1
      for (int k = 0; k < 3; ++k) {
        const std::string_view t = tokens[at + k];
        if (!parse_number(t, c[k])) fail(quoted(t) + " is not a colour value");
        unit = unit || t.find_first_of(".eE") != std::string_view::npos;
      }
      soup.colors.push_back({color_channel(c[0], unit), color_channel(c[1], unit), color_channel(c[2], unit)});
    }
  }
  (void)texture;

  const auto face_cap = static_cast<std::size_t>(std::min(n_faces, cap));
  soup.polygons.reserve(face_cap, 3 * face_cap);
  soup.polygon_lines.reserve(face_cap);
  for (long long f = 0; f < n_faces; ++f) {
    if (!next_tokens())
      throw InvalidInput(name + ": the file ends after " + std::to_string(f) + " of " + std::to_string(n_faces) +
                         " faces");
    long long n = 0;
    if (!parse_integer(tokens[0], n) || n < 0) fail(quoted(tokens[0]) + " is not a corner count");
    if (static_cast<long long>(tokens.size()) - 1 < n)
      fail("face " + std::to_string(f) + " announces " + std::to_string(n) + " corners but lists " +
           std::to_string(tokens.size() - 1));
    for (long long k = 0; k < n; ++k) {
      long long index = 0;
      if (!parse_integer(tokens[k + 1], index)) fail(quoted(tokens[k + 1]) + " is not a vertex index");
      soup.polygons.add_corner(index);
    }
    soup.polygons.end_polygon();
    soup.polygon_lines.push_back(lines.number());
  }
  return soup;
}

// ---------------------------------------------------------------------------
// PLY: header, then elements in the announced order, ASCII or binary.

enum class PlyType { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

std::optional<PlyType> ply_type(std::string_view name) {
  static const std::pair<const char*, PlyType> kTypes[] = {
      {"char", PlyType::int8},     {"int8", PlyType::int8},       {"uchar", PlyType::uint8},
      {"uint8", PlyType::uint8},   {"short", PlyType::int16},     {"int16", PlyType::int16},
      {"ushort", PlyType::uint16}, {"uint16", PlyType::uint16},   {"int", PlyType::int32},
      {"int32", PlyType::int32},   {"uint", PlyType::uint32},     {"uint32", PlyType::uint32},
      {"float", PlyType::float32}, {"float32", PlyType::float32}, {"double", PlyType::float64},
      {"float64", PlyType::float64}};
  for (const auto& [n, t] : kTypes)
    if (name == n) return t;
  return std::nullopt;
}

std::size_t size_of(PlyType t) {
  switch (t) {
    case PlyType::int8:
    case PlyType::uint8: return 1;
    case PlyType::int16:
    case PlyType::uint16: return 2;
    case PlyType::int32:
    case PlyType::uint32:
    case PlyType::float32: return 4;
    case PlyType::float64: return 8;
  }
  return 1;
}

bool is_integer(PlyType t) { return t != PlyType::float32 && t != PlyType::float64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;  // of the items, for a list
  bool list = false;
  PlyType count_type = PlyType::uint8;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

//! Values of an ASCII PLY body: whitespace-separated numbers.
class PlyAsciiSource {
public:
  PlyAsciiSource(std::string_view body, std::size_t first_line) : text_(body), line_(first_line) {}
  bool next(PlyType, double& out) {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) {
      problem_ = "the file ends early";
      return false;
    }
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    const std::string_view token = text_.substr(start, pos_ - start);
    if (!parse_number(token, out)) {
      problem_ = "line " + std::to_string(line_) + ": " + quoted(token) + " is not a number";
      return false;
    }
    return true;
  }
  bool has(double, PlyType) const { return true; }  // a wrong count runs out of values instead
  std::size_t line() const { return line_; }
  const std::string& problem() const { return problem_; }

private:
  std::string_view text_;
  std::size_t pos_ = 0, line_;
  std::string problem_;
};

//! Values of a binary PLY body, little or big endian.
class PlyBinarySource {
public:
  PlyBinarySource(std::string_view body, bool big_endian)
      : data_(body), swap_((std::endian::native == std::endian::big) != big_endian) {}
  bool next(PlyType t, double& out) {
    const std::size_t n = size_of(t);
    if (data_.size() - pos_ < n) {
      problem_ = "the file ends early (truncated binary data)";
      return false;
    }
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (swap_) std::reverse(b, b + n);
    switch (t) {
      case PlyType::int8: out = static_cast<signed char>(b[0]); break;
      case PlyType::uint8: out = b[0]; break;
      case PlyType::int16: out = load<std::int16_t>(b); break;
      case PlyType::uint16: out = load<std::uint16_t>(b); break;
      case PlyType::int32: out = load<std::int32_t>(b); break;
      case PlyType::uint32: out = load<std::uint32_t>(b); break;
      case PlyType::float32: out = load<float>(b); break;
      case PlyType::float64: out = load<double>(b); break;
    }
    return true;
  }
  //! Whether `count` more values of type t fit in what is left.
  bool has(double count, PlyType t) const {
    return count <= static_cast<double>((data_.size() - pos_) / size_of(t));
  }
  std::size_t line() const { return 0; }
  const std::string& problem() const { return problem_; }

private:
  template <class T>
  static T load(const unsigned char* b) {
    T value;
    std::memcpy(&value, b, sizeof value);
    return value;
  }
  std::string_view data_;
  std::size_t pos_ = 0;
  bool swap_;
  std::string problem_;
};

template <class Source>
void read_ply_body(Source& source, const std::vector<PlyElement>& elements, PolygonSoup& soup, bool text,
                   std::size_t budget) {
  const std::string& name = soup.file;
  bool seen_vertex = false, seen_face = false;
  for (const PlyElement& element : elements) {
    const bool is_vertex = element.name == "vertex" && !seen_vertex;
    const bool is_face = element.name == "face" && !seen_face;
    seen_vertex = seen_vertex || is_vertex;
    seen_face = seen_face || is_face;

    // What each property of the element is for.
    enum Role { skip, x, y, z, red, green, blue, extra, indices, texcoords };
    std::vector<Role> roles(element.properties.size(), skip);
    std::vector<std::vector<double>*> extras(element.properties.size(), nullptr);
    bool has_xyz[3] = {false, false, false}, has_rgb[3] = {false, false, false};
    bool unit_rgb = false, has_indices = false, has_texcoords = false;
    std::vector<float> row_uv;  // the texcoord list of the current face
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const PlyProperty& p = element.properties[k];
      if (is_vertex && !p.list) {
        static const char* const kRgb[3][2] = {{"red", "diffuse_red"}, {"green", "diffuse_green"},
                                               {"blue", "diffuse_blue"}};
        roles[k] = extra;
        for (int c = 0; c < 3; ++c) {
          if (p.name == std::string(1, static_cast<char>('x' + c)) && !has_xyz[c]) {
            roles[k] = static_cast<Role>(x + c);
            has_xyz[c] = true;
          } else if ((p.name == kRgb[c][0] || p.name == kRgb[c][1]) && !has_rgb[c]) {
            roles[k] = static_cast<Role>(red + c);
            has_rgb[c] = true;
            unit_rgb = unit_rgb || !is_integer(p.type);
          }
        }
      } else if (is_face && p.list && (p.name == "vertex_indices" || p.name == "vertex_index") && !has_indices) {
        roles[k] = indices;
        has_indices = true;
      } else if (is_face && p.list && (p.name == "texcoord" || p.name == "texcoords") && !has_texcoords) {
        roles[k] = texcoords;  // 2 values per corner, or none (as this project's writer gives them)
        has_texcoords = true;
      } else if (is_face && !p.list) {
        roles[k] = extra;
      }
    }
    const bool colored = has_rgb[0] && has_rgb[1] && has_rgb[2];
    if (is_vertex && !(has_xyz[0] && has_xyz[1] && has_xyz[2]))
      throw InvalidInput(name + ": the vertex element has no x, y and z properties");
    if (is_face && !has_indices)
      throw InvalidInput(name + ": the face element has no 'vertex_indices' list property");
    for (std::size_t k = 0; k < roles.size(); ++k) {
      if (roles[k] >= red && roles[k] <= blue && !colored) roles[k] = extra;  // a lone channel is just a value
      if (roles[k] == extra)
        extras[k] = &(is_vertex ? soup.point_properties : soup.polygon_properties)[element.properties[k].name];
    }

    if (element.properties.empty()) continue;  // rows without data
    // Reserve no more than the data can hold, whatever the header claims.
    const auto cap = static_cast<std::size_t>(std::min<long long>(element.count, static_cast<long long>(budget)));
    if (is_vertex) {
      soup.points.reserve(cap);
      advise_huge_pages(soup.points);
      if (colored) soup.colors.reserve(cap);
    }
    if (is_face) soup.polygons.reserve(cap, 3 * cap);  // triangles, as a rule
    for (auto* e : extras)
      if (e != nullptr) {
        e->reserve(cap);
        advise_huge_pages(*e);
      }

    for (long long row = 0; row < element.count; ++row) {
      auto fail = [&](const std::string& what) -> void {
        throw InvalidInput(name + ": element '" + element.name + "' " + std::to_string(row) + " (of " +
                           std::to_string(element.count) + "): " + what);
      };
      Vec3d point(0, 0, 0);
      std::array<std::uint8_t, 3> rgb{0, 0, 0};
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& p = element.properties[k];
        double value = 0;
        if (!p.list) {
          if (!source.next(p.type, value)) fail(source.problem());
          switch (roles[k]) {
            case x:
            case y:
            case z: point[roles[k] - x] = value; break;
            case red:
            case green:
            case blue: rgb[roles[k] - red] = color_channel(value, unit_rgb); break;
            case extra: extras[k]->push_back(value); break;
            default: break;
          }
          continue;
        }
        double count = 0;
        if (!source.next(p.count_type, count)) fail(source.problem());
        // Binary integers are integers: std::floor (a libm call per value) only
        // for text and binary floats.
        const bool count_whole = !text && is_integer(p.count_type);
        if (!(count >= 0) || (!count_whole && count != std::floor(count)) || count > 1e12)
          fail("list '" + p.name + "' has an invalid length " + detail::format_double(count));
        const auto n = static_cast<long long>(count);
        if (!source.has(count, p.type))
          fail("list '" + p.name + "' announces " + std::to_string(n) +
               " values but the file ends early (truncated binary data)");
        const bool items_whole = !text && is_integer(p.type);
        if (roles[k] == texcoords) row_uv.clear();
        for (long long i = 0; i < n; ++i) {
          if (!source.next(p.type, value)) fail(source.problem());
          if (roles[k] == texcoords) {
            if (!std::isfinite(value)) fail("texture coordinate " + detail::format_double(value) + " is not finite");
            row_uv.push_back(static_cast<float>(value));
          }
          if (roles[k] != indices) continue;
          if (!items_whole && (value != std::floor(value) || std::abs(value) > 9e18))
            fail("vertex index " + detail::format_double(value) + " is not an integer");
          soup.polygons.add_corner(static_cast<long long>(value));
        }
      }
      if (is_vertex) {
        soup.points.push_back(point);
        if (text) soup.point_lines.push_back(source.line());
        if (colored) soup.colors.push_back(rgb);
      }
      if (is_face && has_texcoords) {
        const std::size_t begin = soup.corner_uvs.size(), end = soup.polygons.corner_count();
        if (!row_uv.empty() && row_uv.size() != 2 * (end - begin))
          fail("list 'texcoord' has " + std::to_string(row_uv.size()) + " values for " +
               std::to_string(end - begin) + " corners (2 per corner, or none)");
        for (std::size_t c = begin; c < end; ++c)
          soup.corner_uvs.push_back(row_uv.empty() ? Vec2f(0, 0) : Vec2f(row_uv[2 * (c - begin)], row_uv[2 * (c - begin) + 1]));
        soup.polygon_has_uv.push_back(row_uv.empty() ? 0 : 1);
        row_uv.clear();
      }
      if (is_face) {
        soup.polygons.end_polygon();
        if (text) soup.polygon_lines.push_back(source.line());
      }
    }
  }
  if (!seen_vertex) throw InvalidInput(name + ": the file has no vertex element");
}

PolygonSoup parse_ply(const std::string& name, std::string_view bytes) {
  PolygonSoup soup = empty_soup(name, 0);
  Lines lines(bytes);
  std::string_view line;
  std::vector<std::string_view> tokens;
  auto fail = [&](const std::string& what) -> void { throw line_error(name, lines, what); };
  if (lines.next(line)) split(line, tokens);
  if (tokens.size() != 1 || tokens[0] != "ply")
    throw InvalidInput(name + ": not a PLY file (it does not start with 'ply')");

  enum class Format { none, ascii, little, big } format = Format::none;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (!ended && lines.next(line)) {
    split(line, tokens);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      if (tokens.size() < 2) fail("the format line names no format");
      if (tokens[1] == "ascii") format = Format::ascii;
      else if (tokens[1] == "binary_little_endian") format = Format::little;
      else if (tokens[1] == "binary_big_endian") format = Format::big;
      else fail("unknown format " + quoted(tokens[1]));
    } else if (keyword == "element") {
      long long count = 0;
      if (tokens.size() != 3 || !parse_integer(tokens[2], count) || count < 0)
        fail("expected 'element <name> <count>'");
      if (count > static_cast<long long>(INT32_MAX)) fail("element count " + std::string(tokens[2]) + " is too large");
      elements.push_back({std::string(tokens[1]), count, {}});
    } else if (keyword == "property") {
      if (elements.empty()) fail("a property before any element");
      PlyProperty p;
      if (tokens.size() == 5 && tokens[1] == "list") {
        const auto count_type = ply_type(tokens[2]);
        const auto item_type = ply_type(tokens[3]);
        if (!count_type || !is_integer(*count_type)) fail("invalid list length type " + quoted(tokens[2]));
        if (!item_type) fail("unknown property type " + quoted(tokens[3]));
        p = {std::string(tokens[4]), *item_type, true, *count_type};
      } else if (tokens.size() == 3) {
        const auto type = ply_type(tokens[1]);
        if (!type) fail("unknown property type " + quoted(tokens[1]));
        p = {std::string(tokens[2]), *type, false, PlyType::uint8};
      } else {
        fail("expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      elements.back().properties.push_back(p);
    } else if (keyword == "end_header") {
      ended = true;
    } else {
      fail("unknown header line " + quoted(keyword));
    }
  }
  if (!ended) throw InvalidInput(name + ": the PLY header has no 'end_header' line");
  if (format == Format::none) throw InvalidInput(name + ": the PLY header has no 'format' line");

  const std::string_view body = bytes.substr(lines.offset());
  if (format == Format::ascii) {
    PlyAsciiSource source(body, lines.number() + 1);
    read_ply_body(source, elements, soup, true, body.size() / 2 + 1);
  } else {
    PlyBinarySource source(body, format == Format::big);
    read_ply_body(source, elements, soup, false, body.size() + 1);
  }
  return soup;
}

// ---------------------------------------------------------------------------
// STL: triangles with their own corners; corners are merged by exact position.

class PositionMerger {
public:
  explicit PositionMerger(PolygonSoup& soup) : soup_(soup) {}
  long long add(Vec3d p) {
    for (int k = 0; k < 3; ++k)
      if (p[k] == 0) p[k] = 0;  // -0 and +0 are one position
    const Key key{p[0], p[1], p[2]};
    const auto [it, inserted] = index_.emplace(key, static_cast<long long>(soup_.points.size()));
    if (inserted) soup_.points.push_back(p);
    return it->second;
  }

private:
  using Key = std::array<double, 3>;
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::size_t h = 0xcbf29ce484222325ull;
      for (const double d : k) h = (h ^ std::bit_cast<std::uint64_t>(d)) * 0x100000001b3ull;
      return h ^ (h >> 29);
    }
  };
  PolygonSoup& soup_;
  std::unordered_map<Key, long long, Hash> index_;
};

bool finite(const Vec3d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

PolygonSoup parse_stl_binary(const std::string& name, std::string_view bytes, std::uint32_t n_facets) {
  PolygonSoup soup = empty_soup(name, 1);
  soup.numbered_vertices = false;
  PositionMerger merger(soup);
  soup.polygons.reserve(n_facets, 3 * static_cast<std::size_t>(n_facets));
  for (std::uint32_t f = 0; f < n_facets; ++f) {
    const char* facet = bytes.data() + 84 + 50 * static_cast<std::size_t>(f);
    for (int c = 0; c < 3; ++c) {
      float xyz[3];
      for (int k = 0; k < 3; ++k) {
        unsigned char b[4];
        std::memcpy(b, facet + 12 + 12 * c + 4 * k, 4);
        if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 4);
        std::memcpy(&xyz[k], b, 4);
      }
      const Vec3d p(xyz[0], xyz[1], xyz[2]);
      if (!finite(p))
        throw InvalidInput(name + ": facet " + std::to_string(f + 1) + ", corner " + std::to_string(c + 1) +
                           " has a non-finite coordinate (NaN or Inf): " + detail::format_point(p));
      soup.polygons.add_corner(merger.add(p));
    }
    soup.polygons.end_polygon();
  }
  return soup;
}

PolygonSoup parse_stl_ascii(const std::string& name, std::string_view text) {
  PolygonSoup soup = empty_soup(name, 1);
  soup.numbered_vertices = false;
  PositionMerger merger(soup);
  Lines lines(text);
  std::string_view line;
  std::vector<std::string_view> tokens;
  auto fail = [&](const std::string& what) -> void { throw line_error(name, lines, what); };
  bool in_facet = false;
  std::size_t facet_line = 0;
  std::vector<long long> corners;
  while (lines.next(line)) {
    split(line, tokens);
    if (tokens.empty()) continue;
    const std::string keyword = lower(std::string(tokens[0]));
    if (keyword == "solid" || keyword == "endsolid" || keyword == "outer" || keyword == "endloop") continue;
    if (keyword == "facet") {
      if (in_facet) fail("'facet' inside a facet (missing 'endfacet')");
      in_facet = true;
      facet_line = lines.number();
      corners.clear();
    } else if (keyword == "vertex") {
      if (!in_facet) fail("'vertex' outside a facet");
      if (tokens.size() != 4) fail("expected 'vertex x y z'");
      Vec3d p;
      for (int k = 0; k < 3; ++k)
        if (!parse_number(tokens[k + 1], p[k])) fail(quoted(tokens[k + 1]) + " is not a number");
      if (!finite(p))
        fail("facet " + std::to_string(soup.polygons.size() + 1) + ", corner " + std::to_string(corners.size() + 1) +
             " has a non-finite coordinate (NaN or Inf): " + detail::format_point(p));
      corners.push_back(merger.add(p));
    } else if (keyword == "endfacet") {
      if (!in_facet) fail("'endfacet' without 'facet'");
      in_facet = false;
      soup.polygons.add_polygon(corners);
      soup.polygon_lines.push_back(facet_line);
    } else {
      fail("unexpected " + quoted(tokens[0]) + " in an ASCII STL file");
    }
  }
  if (in_facet) throw InvalidInput(name + ": the file ends inside a facet (truncated)");
  return soup;
}

PolygonSoup parse_stl(const std::string& name, std::string_view bytes) {
  std::size_t start = 0;
  while (start < bytes.size() && is_space(bytes[start])) ++start;
  const bool solid = lower(std::string(bytes.substr(start, 5))) == "solid";
  if (bytes.size() >= 84) {
    std::uint32_t n = 0;
    unsigned char b[4];
    std::memcpy(b, bytes.data() + 80, 4);
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + 4);
    std::memcpy(&n, b, 4);
    const std::size_t needed = 84 + 50 * static_cast<std::size_t>(n);
    // Binary files may start with "solid" too: an exact size settles it.
    if (bytes.size() == needed || (!solid && bytes.size() > needed)) return parse_stl_binary(name, bytes, n);
    if (!solid)
      throw InvalidInput(name + ": binary STL announces " + std::to_string(n) + " triangles (" +
                         std::to_string(needed) + " bytes) but the file has " + std::to_string(bytes.size()) +
                         " bytes: it is truncated");
  } else if (!solid) {
    throw InvalidInput(name + ": not an STL file: too short for a binary STL and no 'solid' line");
  }
  return parse_stl_ascii(name, bytes);
}

// ---------------------------------------------------------------------------

std::string read_file(const fs::path& file) {
  std::error_code ec;
  if (fs::is_directory(file, ec)) throw MissingFile(file.string() + ": cannot open the file: it is a folder");
  return read_input_file(file);
}

bool blank(std::string_view bytes) {
  return std::all_of(bytes.begin(), bytes.end(), [](char c) { return is_space(c); });
}

}  // namespace

namespace detail {

PolygonSoup read_soup(const std::filesystem::path& file) {
  const std::string name = file.string();
  const std::string extension = lower(file.extension().string());
  static const char* const kSupported = "supported: .obj, .ply, .off, .stl";
  errno = 0;
  const std::string bytes = read_file(file);
  if (extension != ".obj" && extension != ".ply" && extension != ".off" && extension != ".stl")
    throw InvalidInput(name + ": unknown mesh format " +
                       (extension.empty() ? std::string("(no extension)") : "'" + extension + "'") + " (" +
                       kSupported + ")");
  if (blank(bytes)) throw InvalidInput(name + ": the file is empty");
  PolygonSoup soup;
  if (extension == ".obj") soup = parse_obj_mesh(name, bytes);
  else if (extension == ".ply") soup = parse_ply(name, bytes);
  else if (extension == ".off") soup = parse_off(name, bytes);
  else soup = parse_stl(name, bytes);
  return soup;
}

}  // namespace detail

MeshData read_mesh(const std::filesystem::path& file) { return detail::build_mesh(detail::read_soup(file)); }

std::vector<std::vector<Vec3d>> read_obj_polylines(const std::filesystem::path& file) {
  const std::string name = file.string();
  errno = 0;
  const std::string bytes = read_file(file);
  const ObjFile obj = parse_obj(name, bytes);
  if (obj.polylines.empty()) throw InvalidInput(name + ": the file has no polyline ('l' line)");
  const auto n = static_cast<long long>(obj.soup.points.size());
  std::vector<std::vector<Vec3d>> polylines;
  for (std::size_t i = 0; i < obj.polylines.size(); ++i) {
    const std::string where = name + ": line " + std::to_string(obj.polyline_lines[i]) + ": ";
    if (obj.polylines[i].size() < 2) throw InvalidInput(where + "a polyline needs at least two vertices");
    std::vector<Vec3d> points;
    for (const long long index : obj.polylines[i]) {
      if (index < 0 || index >= n)
        throw InvalidInput(where + "the polyline refers to vertex " + std::to_string(index + 1) + ", but the file has " +
                           std::to_string(n) + " vertices");
      const Vec3d& p = obj.soup.points[index];
      if (!finite(p))
        throw InvalidInput(where + "the polyline's vertex " + std::to_string(index + 1) + " (line " +
                           std::to_string(obj.soup.point_lines[index]) +
                           ") has a non-finite coordinate (NaN or Inf): " + detail::format_point(p));
      points.push_back(p);
    }
    polylines.push_back(std::move(points));
  }
  return polylines;
}

}  // namespace scales

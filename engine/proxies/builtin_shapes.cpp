// Built-in test shapes (see builtin_shapes.h). Each is built as a soup of
// points and consistently oriented triangles, then handed to OpenMesh once.
// Curved walls are bands of rings stitched by zip_rings; rings of a wall are
// offset by half a segment in turn so that its triangles are near-equilateral.

#include "engine/proxies/builtin_shapes.h"

#include "engine/core/errors.h"
#include "engine/mesh/ring_zip.h"
#include "engine/mesh/triangle_soup.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <unordered_map>

namespace scales {
namespace {

using Tri = std::array<int, 3>;
constexpr double kPi = M_PI;
constexpr double kHuge = 1e9;

using Soup = TriangleSoup;

//! A ring of `n` points p(angle) at angles 2 pi (i + offset) / n, offset in [0, 1).
template <class PointAt>
AngularRing make_ring(Soup& soup, int n, double offset, PointAt point_at) {
  AngularRing ring;
  ring.ids.reserve(n);
  ring.angles.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * (i + offset) / n;
    ring.ids.push_back(soup.add(point_at(a)));
    ring.angles.push_back(a);
  }
  return ring;
}

// ---------------------------------------------------------------- parameters

ShapeParam length_param(const std::string& name, double def, const std::string& doc) {
  return {name, def, 0.0, kHuge, true, false, doc};
}
ShapeParam count_param(const std::string& name, double def, double lo, double hi, const std::string& doc) {
  return {name, def, lo, hi, false, true, doc};
}

const std::map<std::string, std::vector<ShapeParam>>& param_table() {
  static const std::map<std::string, std::vector<ShapeParam>> table = {
      {"sphere",
       {length_param("radius", 1.0, "sphere radius"),
        count_param("subdivisions", 4, 0, 8, "icosahedron subdivision levels (20 * 4^s faces)")}},
      {"cylinder",
       {length_param("radius", 0.5, "cylinder radius"),
        length_param("height", 2.0, "cylinder height along z, centred on the origin"),
        count_param("segments", 64, 3, 4096, "vertices around the circumference"),
        count_param("rings", 0, 0, 4096, "bands along the axis; 0 = auto (near-equilateral triangles)")}},
      {"bent_cylinder",
       {length_param("radius", 0.5, "tube radius"),
        length_param("length", 4.0, "length of the axis arc"),
        {"bend_angle_deg", 90.0, 0.0, 180.0, true, false,
         "angle the axis turns through, degrees; the bend radius length / angle must exceed radius"},
        count_param("segments", 64, 3, 4096, "vertices around the circumference"),
        count_param("rings", 0, 0, 4096, "bands along the axis; 0 = auto (near-equilateral triangles)")}},
      {"torus",
       {length_param("major", 1.0, "distance from the centre to the tube axis"),
        length_param("minor", 0.35, "tube radius, less than major"),
        count_param("segments_u", 64, 3, 4096, "rings around the major circle"),
        count_param("segments_v", 0, 0, 4096, "vertices around the tube; 0 = auto (near-equilateral)")}},
      {"saddle",
       {length_param("size", 2.0, "side of the square domain, centred on the origin"),
        {"curvature", 0.5, -kHuge, kHuge, false, false, "k in z = k (x^2 - y^2)"},
        count_param("resolution", 32, 1, 2048, "grid cells per side")}},
      {"flat_patch",
       {length_param("size", 2.0, "side of the square in z = 0, centred on the origin"),
        count_param("resolution", 32, 1, 2048, "grid cells per side")}},
  };
  return table;
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

//! What `p` must be; its upper bound is said where it is a real one, and
//! always for a `value` beyond it.
std::string range_text(const ShapeParam& p, double value) {
  std::string lo = p.min_exclusive ? "> " + number(p.min_value) : ">= " + number(p.min_value);
  const bool say_max = p.max_value < kHuge || value > p.max_value;
  if (!say_max && p.min_value <= -kHuge) return "must be a finite number";
  if (!say_max) return (p.integer ? "must be a whole number " : "must be ") + lo;
  return std::string(p.integer ? "must be a whole number " : "must be ") + lo + " and <= " +
         number(p.max_value);
}

//! Resolved parameters of one shape: every declared name has a value.
class Params {
public:
  Params(const std::string& shape, const std::map<std::string, double>& given)
      : values_(resolve_shape_params(builtin_shape_params(shape), given, "mesh_params.", "builtin shape '" + shape + "'")) {}
  double real(const std::string& key) const { return values_.at(key); }
  int count(const std::string& key) const { return static_cast<int>(values_.at(key)); }

private:
  std::map<std::string, double> values_;
};

// ------------------------------------------------------------------- shapes

TriMesh sphere(const Params& p) {
  const double r = p.real("radius");
  const int levels = p.count("subdivisions");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Soup soup;
  for (const Vec3d& v : {Vec3d(-1, t, 0), Vec3d(1, t, 0), Vec3d(-1, -t, 0), Vec3d(1, -t, 0),
                         Vec3d(0, -1, t), Vec3d(0, 1, t), Vec3d(0, -1, -t), Vec3d(0, 1, -t),
                         Vec3d(t, 0, -1), Vec3d(t, 0, 1), Vec3d(-t, 0, -1), Vec3d(-t, 0, 1)}) {
    soup.add(v.normalized());
  }
  soup.tris = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
               {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
               {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    // One midpoint per edge, shared by its two faces.
    std::unordered_map<std::uint64_t, int> midpoint;
    midpoint.reserve(soup.tris.size() * 2);
    auto mid = [&](int a, int b) {
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                                static_cast<std::uint32_t>(std::max(a, b));
      auto [it, fresh] = midpoint.try_emplace(key, 0);
      if (fresh) it->second = soup.add((soup.points[a] + soup.points[b]).normalized());
      return it->second;
    };
    std::vector<Tri> next;
    next.reserve(soup.tris.size() * 4);
    for (const Tri& f : soup.tris) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    soup.tris = std::move(next);
  }
  for (Vec3d& v : soup.points) v *= r;
  return to_mesh(soup, "builtin shape 'sphere'");
}

//! Bands along an axis of `length` so that triangles with `segments` vertices
//! around radius `r` are near-equilateral.
int auto_rings(double r, double length, int segments) {
  const double row = (2.0 * kPi * r / segments) * std::sqrt(3.0) / 2.0;
  return std::max(1, static_cast<int>(std::lround(length / row)));
}

//! A capped tube of radius r along z in [0, length]: m + 1 wall rings of n
//! vertices and two caps of concentric rings (never a fan of slivers).
Soup capped_tube(double r, double length, int n, int m) {
  Soup soup;
  std::vector<AngularRing> wall;
  for (int k = 0; k <= m; ++k) {
    const double z = length * k / m;
    wall.push_back(make_ring(soup, n, 0.5 * (k % 2), [&](double a) {
      return Vec3d(r * std::cos(a), r * std::sin(a), z);
    }));
  }
  // Wall faces point outward when the higher ring is `a` (see zip_rings).
  for (int k = 0; k < m; ++k) zip_rings(wall[k + 1], wall[k], soup.tris);

  // Caps: concentric rings at ~ the wall's row height apart.
  const int cap_rings = std::max(1, static_cast<int>(std::lround(n / (kPi * std::sqrt(3.0)))));
  for (int end = 0; end < 2; ++end) {
    const double z = end == 0 ? 0.0 : length;
    AngularRing outer = end == 0 ? wall.front() : wall.back();
    for (int j = cap_rings - 1; j >= 0; --j) {
      AngularRing inner;
      if (j == 0) {
        inner.ids = {soup.add(Vec3d(0, 0, z))};
        inner.angles = {0.0};
      } else {
        const int nj = std::max(3, static_cast<int>(std::lround(static_cast<double>(n) * j / cap_rings)));
        const double rj = r * j / cap_rings;
        inner = make_ring(soup, nj, 0.5 * (j % 2), [&](double a) {
          return Vec3d(rj * std::cos(a), rj * std::sin(a), z);
        });
      }
      // Top cap faces +z with the inner ring as `a`; the bottom cap is flipped.
      if (end == 1) zip_rings(inner, outer, soup.tris);
      else zip_rings(outer, inner, soup.tris);
      outer = std::move(inner);
    }
  }
  return soup;
}

TriMesh cylinder(const Params& p) {
  const double r = p.real("radius"), h = p.real("height");
  const int n = p.count("segments");
  const int m = p.count("rings") > 0 ? p.count("rings") : auto_rings(r, h, n);
  Soup soup = capped_tube(r, h, n, m);
  for (Vec3d& v : soup.points) v[2] -= 0.5 * h;
  return to_mesh(soup, "builtin shape 'cylinder'");
}

TriMesh bent_cylinder(const Params& p) {
  const double r = p.real("radius"), length = p.real("length");
  const double angle = p.real("bend_angle_deg") * kPi / 180.0;
  const double bend = length / angle;
  if (!(bend > r)) {
    throw ConfigError("mesh_params.bend_angle_deg = " + number(p.real("bend_angle_deg")) +
                      " bends the axis on radius " + number(bend) + ", which must exceed radius = " +
                      number(r) + ": lower bend_angle_deg or radius, or raise length");
  }
  const int n = p.count("segments");
  const int m = p.count("rings") > 0 ? p.count("rings") : auto_rings(r, length, n);
  Soup soup = capped_tube(r, length, n, m);
  // Each cross-section z = s moves rigidly onto the arc of radius `bend` in the
  // xz-plane (centre (bend, 0, 0)); its x axis turns towards the centre.
  for (Vec3d& v : soup.points) {
    const double phi = v[2] / bend;
    const Vec3d axis(bend * (1.0 - std::cos(phi)), 0.0, bend * std::sin(phi));
    const Vec3d inward(std::cos(phi), 0.0, -std::sin(phi));
    v = axis + v[0] * inward + Vec3d(0.0, v[1], 0.0);
  }
  return to_mesh(soup, "builtin shape 'bent_cylinder'");
}

TriMesh torus(const Params& p) {
  const double major = p.real("major"), minor = p.real("minor");
  if (!(minor < major)) {
    throw ConfigError("mesh_params.minor = " + number(minor) + " is out of range: must be < major = " +
                      number(major));
  }
  const int nu = p.count("segments_u");
  int nv = p.count("segments_v");
  if (nv == 1 || nv == 2) {
    throw ConfigError("mesh_params.segments_v = " + number(nv) + " is out of range: must be 0 (auto) or >= 3");
  }
  if (nv == 0) {
    // Ring spacing 2 pi major / nu is the row height of equilateral triangles.
    nv = std::max(3, static_cast<int>(std::lround(nu * (std::sqrt(3.0) / 2.0) * minor / major)));
  }
  Soup soup;
  std::vector<AngularRing> rings;
  for (int k = 0; k < nu; ++k) {
    const double u = 2.0 * kPi * k / nu;
    rings.push_back(make_ring(soup, nv, 0.5 * (k % 2), [&](double v) {
      const double rho = major + minor * std::cos(v);
      return Vec3d(rho * std::cos(u), rho * std::sin(u), minor * std::sin(v));
    }));
  }
  for (int k = 0; k < nu; ++k) zip_rings(rings[k], rings[(k + 1) % nu], soup.tris);
  return to_mesh(soup, "builtin shape 'torus'");
}

//! A (n+1) x (n+1) grid over the square of side `size`, cells split along
//! alternating diagonals, lifted by z = height(x, y); faces point to +z.
template <class Height>
TriMesh grid(double size, int n, Height height, const std::string& shape) {
  Soup soup;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double x = size * (static_cast<double>(i) / n - 0.5);
      const double y = size * (static_cast<double>(j) / n - 0.5);
      soup.add(Vec3d(x, y, height(x, y)));
    }
  }
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0) {
        soup.tris.push_back({a, b, c});
        soup.tris.push_back({a, c, d});
      } else {
        soup.tris.push_back({a, b, d});
        soup.tris.push_back({b, c, d});
      }
    }
  }
  return to_mesh(soup, "builtin shape '" + shape + "'");
}

}  // namespace

std::map<std::string, double> resolve_shape_params(const std::vector<ShapeParam>& declared,
                                                   const std::map<std::string, double>& given,
                                                   const std::string& key_prefix, const std::string& owner) {
  std::vector<std::string> names;
  for (const auto& p : declared) names.push_back(p.name);
  for (const auto& [key, value] : given) {
    const std::string& wanted = key;  // clang 14 (the fuzz build) cannot capture a structured binding
    auto it = std::find_if(declared.begin(), declared.end(), [&](const ShapeParam& p) { return p.name == wanted; });
    if (it == declared.end()) {
      throw ConfigError(key_prefix + key + ": unknown parameter of " + owner +
                        (names.empty() ? std::string("; it has none") : "; valid: " + join(names)));
    }
    const ShapeParam& p = *it;
    const bool below = p.min_exclusive ? !(value > p.min_value) : !(value >= p.min_value);
    if (!std::isfinite(value) || below || value > p.max_value || (p.integer && value != std::floor(value)))
      throw ConfigError(key_prefix + key + " = " + number(value) + " is out of range: " + range_text(p, value));
  }
  std::map<std::string, double> values;
  for (const auto& p : declared) {
    auto it = given.find(p.name);
    values[p.name] = it == given.end() ? p.default_value : it->second;
  }
  return values;
}

const std::vector<std::string>& builtin_shape_names() {
  static const std::vector<std::string> names = {"sphere", "cylinder", "bent_cylinder",
                                                 "torus",  "saddle",   "flat_patch"};
  return names;
}

const std::vector<ShapeParam>& builtin_shape_params(const std::string& name) {
  const auto& table = param_table();
  auto it = table.find(name);
  if (it == table.end()) {
    throw ConfigError("mesh: unknown built-in shape '" + name + "'; valid: " + join(builtin_shape_names()));
  }
  return it->second;
}

TriMesh make_builtin_shape(const std::string& name, const std::map<std::string, double>& params) {
  const Params p(name, params);
  if (name == "sphere") return sphere(p);
  if (name == "cylinder") return cylinder(p);
  if (name == "bent_cylinder") return bent_cylinder(p);
  if (name == "torus") return torus(p);
  if (name == "saddle") {
    const double k = p.real("curvature");
    return grid(p.real("size"), p.count("resolution"), [k](double x, double y) { return k * (x * x - y * y); },
                name);
  }
  return grid(p.real("size"), p.count("resolution"), [](double, double) { return 0.0; }, name);
}

}  // namespace scales

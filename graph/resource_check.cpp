// The resource check of a run (see resource_check.h): gathers what the
// estimate reads, before the refinement, and refuses a run beyond the limit.

#include "graph/resource_check.h"
#include "graph/run_state.h"

#include "engine/core/errors.h"
#include "engine/mesh/surface_query.h"
#include "engine/proxies/proxy.h"
#include "engine/system/memory.h"
#include "stages/barrier/lateral_line.h"
#include "stages/barrier/proxy_choice.h"
#include "stages/barrier/sizing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace scales {
namespace {

double polyline_length(const std::vector<Vec3d>& points) {
  double length = 0;
  for (std::size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

std::int64_t proxy_faces(const ProxySpec& spec, double safety_height) {
  const Proxy proxy = make_spec_proxy(spec, safety_height);
  return static_cast<std::int64_t>(proxy.mesh.n_faces());
}

//! The sizing factor per input vertex, as the growth stage evaluates it
//! (graph/barrier_stages.cpp, input_sizing), except that the lines are traced
//! at a spacing of at least 1/2000 of the input's size: the trace at gamma/8
//! grows as 1/gamma, and the estimate must stay cheap for any gamma. Sets
//! `traced_length` to the traced lines' length. Empty when no line could be
//! placed (the sites stage says so).
std::vector<double> input_factor(const Config& config, const MeshData& input, const std::vector<char>& growth_faces,
                                 double* traced_length) {
  const SizingSpec& spec = config.sizing;
  const TriMesh& mesh = input.mesh;
  SizingInputs inputs;
  std::vector<double> values;
  std::vector<LateralLine> lines;
  if (spec.kind == SizingSpec::Kind::vertex_attribute) {
    values = read_sizing_attribute(input, spec, config.mesh.is_builtin() ? std::filesystem::path() : config.mesh.path);
    inputs.vertex_values = &values;
  } else {
    OpenMesh::Vec3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
    for (const auto v : mesh.vertices()) {
      lo.minimize(mesh.point(v));
      hi.maximize(mesh.point(v));
    }
    const double step = std::max(config.gamma / 8, (hi - lo).norm() / 2000);
    const SurfaceQuery query(mesh);
    for (std::size_t i = 0; i < config.lateral_lines.size(); ++i) {
      int dropped = 0;
      const std::vector<std::vector<Vec3d>> polylines = lateral_polylines(config, i, query, &dropped);
      for (const auto& polyline : polylines) {
        if (polyline.size() < 2) continue;
        lines.push_back(trace_lateral_line(query, polyline, step));
        if (lines.back().points.empty()) lines.pop_back();
      }
    }
    if (lines.empty()) return {};
    for (const LateralLine& line : lines) *traced_length += line.length();
    inputs.lines = &lines;
  }
  return build_sizing_field(mesh, growth_faces, spec, inputs).factor;
}

std::string count(double n) {
  char buf[32];
  if (n < 1e6) std::snprintf(buf, sizeof buf, "%.0f", n);
  else std::snprintf(buf, sizeof buf, "%.3g", n);
  return buf;
}

const Json* member(const Json& object, const std::string& key) {
  const auto* fields = std::get_if<Json::Object>(&object.raw());
  if (!fields) return nullptr;
  for (const auto& [name, value] : *fields)
    if (name == key) return &value;
  return nullptr;
}

//! The number at `section.key` of the report, or null.
Json actual(const Json& report, const char* section, const char* key) {
  const Json* s = member(report, section);
  const Json* v = s ? member(*s, key) : nullptr;
  if (v && std::holds_alternative<double>(v->raw())) return *v;
  return Json();
}

Json side_by_side(double estimated, Json actual_value) {
  return Json::object().set("estimated", std::round(estimated)).set("actual", std::move(actual_value));
}

}  // namespace

MemoryLimit memory_limit(const Config& config) {
  MemoryLimit limit;
  if (config.limits.max_memory > 0) {
    limit.bytes = static_cast<double>(config.limits.max_memory);
    limit.how = "limits.max_memory";
    return limit;
  }
  const std::uint64_t machine = machine_memory_bytes();
  limit.bytes = 0.75 * static_cast<double>(machine);
  limit.how = machine > 0 ? "75% of the machine's " + format_bytes(static_cast<double>(machine)) +
                                ", limits.max_memory unset"
                          : "the machine's memory is unknown";
  return limit;
}

ResourceInputs resource_inputs(const Config& config, const MeshData& input, const std::vector<char>& growth_faces) {
  ResourceInputs in;
  const TriMesh& mesh = input.mesh;
  in.input_faces = static_cast<std::int64_t>(mesh.n_faces());
  in.gamma = config.gamma;
  in.edge_length = config.cvt.edge_length;
  in.subdivision_levels = config.output.subdivision_levels;
  // A mix: the largest of its proxies bounds the scales of its role.
  auto mix_faces = [&](const ProxyMix& mix) {
    std::int64_t faces = 0;
    for (const ProxyChoice& choice : mix.choices)
      faces = std::max(faces, proxy_faces(choice.proxy, config.proxies.safety_height));
    return faces;
  };
  in.lateral_proxy_faces = mix_faces(config.proxies.lateral);
  in.other_proxy_faces = mix_faces(config.proxies.other);
  double traced_length = 0;
  std::vector<double> factor;
  if (config.sizing.active()) factor = input_factor(config, input, growth_faces, &traced_length);
  if (config.sizing.active() && !factor.empty()) {
    in.lateral_length = traced_length;
  } else {
    for (const LateralLineSpec& line : config.lateral_lines) {
      std::vector<Vec3d> points;
      if (line.kind == LateralLineSpec::Kind::polyline) {
        for (const auto& p : line.points) points.emplace_back(p[0], p[1], p[2]);
        in.lateral_length += polyline_length(points);
      } else if (line.kind == LateralLineSpec::Kind::obj_file) {
        for (const auto& polyline : read_obj_polylines(line.file)) in.lateral_length += polyline_length(polyline);
      }
    }
  }
  const bool graded = factor.size() == mesh.n_vertices();
  for (const auto f : mesh.faces()) {
    if (static_cast<std::size_t>(f.idx()) >= growth_faces.size() || !growth_faces[f.idx()]) continue;
    Vec3d p[3];
    double inv_f2 = 0, min_f = 1e300;
    int k = 0;
    for (const auto v : mesh.fv_range(f)) {
      if (k < 3) p[k] = mesh.point(v);
      ++k;
      if (graded) {
        const double value = std::clamp(factor[v.idx()], config.sizing.min, config.sizing.max);
        inv_f2 += 1 / (value * value) / 3;
        min_f = std::min(min_f, value);
      }
    }
    in.growth_face_area.push_back(0.5 * OpenMesh::cross(p[1] - p[0], p[2] - p[0]).norm());
    in.growth_face_edges.push_back({(p[1] - p[0]).norm(), (p[2] - p[1]).norm(), (p[0] - p[2]).norm()});
    if (graded) {
      in.growth_face_inv_f2.push_back(inv_f2);
      in.growth_face_min_f.push_back(min_f);
    }
  }
  return in;
}

ResourceEstimate check_resources(const Config& config, const MeshData& input, const std::vector<char>& growth_faces) {
  const ResourceInputs inputs = resource_inputs(config, input, growth_faces);
  const ResourceEstimate estimate = estimate_resources(inputs);
  const MemoryLimit limit = memory_limit(config);
  if (limit.bytes > 0 && estimate.peak_bytes > limit.bytes) {
    const std::string where = config.file.empty() ? "" : config.file.string() + ": ";
    const std::string key = dominant_key(inputs, estimate);
    throw ConfigError(where + "limits.max_memory: the run's estimated peak memory " + format_bytes(estimate.peak_bytes) +
                      " exceeds the limit " + format_bytes(limit.bytes) + " (" + limit.how + "): ~" +
                      count(estimate.sites) + " sites, ~" + count(estimate.refined_faces) + " refined faces, ~" +
                      count(estimate.output_faces) + " output faces; raise scales.gamma or cvt.edge_length, lower " +
                      "output.subdivision_levels, or raise limits.max_memory (" + key + " counts most here)");
  }
  return estimate;
}

std::string estimate_line(const ResourceEstimate& e, const MemoryLimit& limit) {
  std::string line = "~";
  line += count(e.sites) + " sites, ~" + count(e.refined_faces) + " refined faces, ~" + count(e.output_faces);
  line += " output faces, peak memory ~" + format_bytes(e.peak_bytes);
  if (limit.bytes > 0) line += " (limit " + format_bytes(limit.bytes) + ", " + limit.how + ")";
  return line;
}

Json estimate_json(const ResourceEstimate& e, const MemoryLimit& limit, const Json& report, long peak_memory_kb) {
  return Json::object()
      .set("sites", side_by_side(e.sites, actual(report, "sites", "total")))
      .set("refined_faces", side_by_side(e.refined_faces, actual(report, "growth", "refined_faces")))
      .set("output_faces", side_by_side(e.output_faces, actual(report, "output", "faces")))
      .set("peak_memory_kb", side_by_side(e.peak_bytes / 1024, Json(static_cast<std::int64_t>(peak_memory_kb))))
      .set("max_memory_bytes", limit.bytes)
      .set("max_memory_from", limit.how);
}

}  // namespace scales

// The checkpoint and part files of a sharded run: framed records
// (engine/io/job_records.h) and the report as a tagged tree.

#include "graph/checkpoint.h"

#include "engine/io/binary_io.h"
#include "engine/io/job_records.h"

#include <algorithm>
#include <cstdio>
#include <numeric>

namespace scales {
namespace {

constexpr char kCheckpointMagic[8] = {'S', 'C', 'A', 'L', 'E', 'C', 'K', 'P'};
constexpr char kPartMagic[8] = {'S', 'C', 'A', 'L', 'E', 'P', 'R', 'T'};
constexpr std::uint32_t kFormatVersion = 1;

// JSON as a tagged tree: 0 null, 1 bool, 2 number, 3 text, 4 array, 5 object.
void put(ByteWriter& w, const Json& json) {
  const auto& v = json.raw();
  w.pod<std::uint8_t>(static_cast<std::uint8_t>(v.index()));
  if (const bool* b = std::get_if<bool>(&v)) w.pod<std::uint8_t>(*b);
  else if (const double* d = std::get_if<double>(&v)) w.pod(*d);
  else if (const std::string* s = std::get_if<std::string>(&v)) w.text(*s);
  else if (const Json::Array* a = std::get_if<Json::Array>(&v)) {
    w.pod<std::uint64_t>(a->size());
    for (const Json& item : *a) put(w, item);
  } else if (const Json::Object* o = std::get_if<Json::Object>(&v)) {
    w.pod<std::uint64_t>(o->size());
    for (const auto& [key, item] : *o) {
      w.text(key);
      put(w, item);
    }
  }
}
Json get_json(ByteReader& r, int depth = 0) {
  if (depth > 64) throw InvalidInput(r.name() + ": damaged (a report nested more than 64 deep)");
  switch (r.pod<std::uint8_t>()) {
    case 0: return Json();
    case 1: return Json(r.pod<std::uint8_t>() != 0);
    case 2: return Json(r.pod<double>());
    case 3: return Json(r.text());
    case 4: {
      Json a = Json::array();
      const std::uint64_t n = r.length(1, "a report list");
      for (std::uint64_t i = 0; i < n; ++i) a.push(get_json(r, depth + 1));
      return a;
    }
    case 5: {
      Json o = Json::object();
      const std::uint64_t n = r.length(9, "a report object");
      for (std::uint64_t i = 0; i < n; ++i) {
        std::string key = r.text();
        o.set(key, get_json(r, depth + 1));
      }
      return o;
    }
    default: throw InvalidInput(r.name() + ": damaged (an unknown report value)");
  }
}

//! The file: magic, format version, payload, FNV-1a of all before it.
std::string framed(const char (&magic)[8], std::string payload) {
  ByteWriter head;
  head.pod(magic);
  head.pod(kFormatVersion);
  std::string out = head.take() + payload;
  ByteWriter tail;
  tail.pod(fnv1a64(out));
  return out + tail.bytes();
}

//! The payload of a framed file. \throw InvalidInput naming `what`.
std::string_view unframe(const std::string& bytes, const char (&magic)[8], const std::string& name, const char* what) {
  constexpr std::size_t head = sizeof(kCheckpointMagic) + sizeof(kFormatVersion), tail = sizeof(std::uint64_t);
  if (bytes.size() < head + tail || std::memcmp(bytes.data(), magic, 8) != 0)
    throw InvalidInput(name + ": not a scales " + what + " file");
  std::uint32_t version;
  std::memcpy(&version, bytes.data() + 8, sizeof(version));
  if (version != kFormatVersion)
    throw InvalidInput(name + ": a " + what + " of format " + std::to_string(version) + "; this scales reads format " +
                       std::to_string(kFormatVersion));
  std::uint64_t sum;
  std::memcpy(&sum, bytes.data() + bytes.size() - tail, tail);
  if (sum != fnv1a64(std::string_view(bytes.data(), bytes.size() - tail)))
    throw InvalidInput(name + ": damaged or truncated (its checksum does not match its bytes)");
  return std::string_view(bytes.data() + head, bytes.size() - head - tail);
}

//! 21 bits of each coordinate, interleaved (z y x, x lowest).
std::uint64_t morton(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  auto spread = [](std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
  };
  return spread(x) | spread(y) << 1 | spread(z) << 2;
}

}  // namespace

std::string hash_hex(std::uint64_t h) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(h));
  return text;
}

std::uint64_t job_hash(const std::string& program_version, const std::string& config_text,
                       const std::vector<std::string>& overrides, const std::vector<InputBytes>& inputs) {
  // Each piece with its length, so that no two jobs run together into the same bytes.
  ByteWriter w;
  w.text(program_version);
  w.text(config_text);
  w.pod<std::uint64_t>(overrides.size());
  for (const auto& o : overrides) w.text(o);
  std::uint64_t h = fnv1a64(w.bytes());
  for (const InputBytes& in : inputs) {
    ByteWriter name;
    name.text(in.role);
    name.text(in.path);
    name.pod<std::uint64_t>(in.bytes.size());
    h = fnv1a64(in.bytes, fnv1a64(name.bytes(), h));
  }
  return h;
}

std::string checkpoint_bytes(const Checkpoint& c) {
  ByteWriter w;
  w.text(c.program_version);
  w.text(c.config_name);
  w.text(c.config_base);
  w.text(c.config_text);
  w.pod<std::uint64_t>(c.overrides.size());
  for (const auto& o : c.overrides) w.text(o);
  w.pod<std::uint64_t>(c.inputs.size());
  for (const InputBytes& in : c.inputs) {
    w.text(in.role);
    w.text(in.path);
    w.text(in.bytes);
  }
  w.pod(c.content_hash);
  write(w, c.input_topology);
  w.pod<std::uint64_t>(c.proxies.size());
  for (const PreparedProxy& p : c.proxies) write(w, p);
  write(w, c.regions);
  put(w, c.report);
  put(w, c.timings);
  return framed(kCheckpointMagic, w.take());
}

Checkpoint parse_checkpoint(const std::string& bytes, const std::string& name) {
  ByteReader r(unframe(bytes, kCheckpointMagic, name, "checkpoint"), name);
  Checkpoint c;
  c.program_version = r.text();
  c.config_name = r.text();
  c.config_base = r.text();
  c.config_text = r.text();
  const std::uint64_t n_overrides = r.length(8, "the --set list");
  for (std::uint64_t i = 0; i < n_overrides; ++i) c.overrides.push_back(r.text());
  const std::uint64_t n_inputs = r.length(24, "the input list");
  for (std::uint64_t i = 0; i < n_inputs; ++i) {
    InputBytes in;
    in.role = r.text();
    in.path = r.text();
    in.bytes = r.text();
    c.inputs.push_back(std::move(in));
  }
  c.content_hash = r.pod<std::uint64_t>();
  // The hash before the heavy part: a checkpoint of another job or version
  // is refused without building its surface.
  const std::uint64_t expected = job_hash(SCALES_VERSION, c.config_text, c.overrides, c.inputs);
  if (c.content_hash != expected) {
    if (c.program_version != SCALES_VERSION)
      throw ConfigError(name + ": prepared by scales " + c.program_version + ", this is scales " + SCALES_VERSION +
                        "; run prepare again with this version");
    throw ConfigError(name + ": its content hash " + hash_hex(c.content_hash) + " does not match its config and inputs (" +
                      hash_hex(expected) + "); the checkpoint was altered: run prepare again");
  }
  c.input_topology = read_topology(r);
  const std::uint64_t n_proxies = r.length(8, "the proxy list");
  for (std::uint64_t i = 0; i < n_proxies; ++i) c.proxies.push_back(read_proxy(r));
  c.regions = read_regions(r);
  for (const Region& region : c.regions.list)
    if (region.proxy >= c.proxies.size())
      throw InvalidInput(name + ": damaged (region " + std::to_string(region.id) + " names proxy " +
                         std::to_string(region.proxy) + " of " + std::to_string(c.proxies.size()) + ")");
  c.report = get_json(r);
  c.timings = get_json(r);
  for (const Json* section : {&c.report, &c.timings})
    if (!std::holds_alternative<Json::Object>(section->raw()))
      throw InvalidInput(name + ": damaged (a report section is not an object)");
  if (r.left() != 0) throw InvalidInput(name + ": damaged (" + std::to_string(r.left()) + " bytes after its end)");
  return c;
}

Config checkpoint_config(const Checkpoint& c) {
  Config config = parse_config(c.config_text, c.config_base, c.overrides, c.config_name, /*check_inputs=*/false);
  config.file = c.config_name;
  return config;
}

std::vector<std::vector<int>> shard_plan(const Regions& regions, int count) {
  if (count < 1) throw UsageError("--shard: expected I/N with N >= 1, got N = " + std::to_string(count));
  const int n = static_cast<int>(regions.size());
  // The sites' box, 2^21 cells a side; ties in the code go by id.
  Vec3d lo(0, 0, 0), hi(0, 0, 0);
  for (int r = 0; r < n; ++r) {
    const Vec3d& p = regions[r].site.position;
    if (r == 0) lo = hi = p;
    lo.minimize(p);
    hi.maximize(p);
  }
  std::vector<std::pair<std::uint64_t, int>> order(n);
  for (int r = 0; r < n; ++r) {
    std::array<std::uint32_t, 3> cell{};
    for (int k = 0; k < 3; ++k) {
      const double extent = hi[k] - lo[k];
      const double t = extent > 0 ? (regions[r].site.position[k] - lo[k]) / extent : 0.0;
      cell[k] = static_cast<std::uint32_t>(std::clamp(t, 0.0, 1.0) * 2097151.0);
    }
    order[r] = {morton(cell[0], cell[1], cell[2]), r};
  }
  std::sort(order.begin(), order.end());
  std::vector<std::vector<int>> shards(count);
  for (int index = 0; index < count; ++index) {
    const auto begin = static_cast<std::size_t>(static_cast<std::int64_t>(n) * index / count);
    const auto end = static_cast<std::size_t>(static_cast<std::int64_t>(n) * (index + 1) / count);
    for (std::size_t i = begin; i < end; ++i) shards[index].push_back(order[i].second);
    std::sort(shards[index].begin(), shards[index].end());
  }
  return shards;
}

std::vector<int> shard_regions(const Regions& regions, int index, int count) {
  if (count < 1 || index < 0 || index >= count)
    throw UsageError("--shard " + std::to_string(index) + "/" + std::to_string(count) +
                     ": expected I/N with 0 <= I < N");
  return std::move(shard_plan(regions, count)[index]);
}

std::string part_bytes(const ShardPart& part) {
  ByteWriter w;
  w.pod(part.checkpoint_hash);
  w.pod<std::int32_t>(part.index);
  w.pod<std::int32_t>(part.count);
  w.pods(part.region_ids);
  w.pod<std::uint64_t>(part.scales.size());
  for (const ScalePatch& p : part.scales) write(w, p);
  w.pod<std::uint64_t>(part.failures.size());
  for (const RegionFailure& f : part.failures) write(w, f);
  w.pod(part.figures.step_seconds);
  w.pod<std::int32_t>(part.figures.fallback_flattenings);
  w.pod(part.figures.seconds);
  return framed(kPartMagic, w.take());
}

ShardPart parse_part(const std::string& bytes, const std::string& name) {
  ByteReader r(unframe(bytes, kPartMagic, name, "part"), name);
  ShardPart part;
  part.checkpoint_hash = r.pod<std::uint64_t>();
  part.index = r.pod<std::int32_t>();
  part.count = r.pod<std::int32_t>();
  part.region_ids = r.pods<int>();
  const std::uint64_t n_scales = r.length(64, "the scale list");
  for (std::uint64_t i = 0; i < n_scales; ++i) part.scales.push_back(read_patch(r));
  const std::uint64_t n_failures = r.length(20, "the failure list");
  for (std::uint64_t i = 0; i < n_failures; ++i) part.failures.push_back(read_failure(r));
  part.figures.step_seconds = r.pod<std::array<double, 5>>();
  part.figures.fallback_flattenings = r.pod<std::int32_t>();
  part.figures.seconds = r.pod<double>();
  if (r.left() != 0) throw InvalidInput(name + ": damaged (" + std::to_string(r.left()) + " bytes after its end)");
  return part;
}

}  // namespace scales

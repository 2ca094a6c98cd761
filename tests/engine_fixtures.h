#pragma once
//! Fixtures of the end-to-end engine tests (tests/test_engine_*.cpp): a small
//! JSON reader for the run report, an in-process run of the whole pipeline
//! into a scratch folder, the `scales` binary as a child process, and the
//! independent checks of a written mesh (read back, CGAL validation).

#include "engine/config/config.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/mesh/validation.h"
#include "graph/pipeline.h"
#include "helpers.h"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

namespace scales::test {

namespace fs = std::filesystem;

// ------------------------------------------------------------------ JSON

//! A parsed JSON value (just enough to read the run report).
struct JsonValue {
  using Object = std::map<std::string, JsonValue>;
  using Array = std::vector<JsonValue>;
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> value = nullptr;

  bool is_object() const { return std::holds_alternative<Object>(value); }
  bool is_number() const { return std::holds_alternative<double>(value); }
  bool has(const std::string& key) const { return is_object() && std::get<Object>(value).count(key) > 0; }
  //! The member `key`; throws when this is not an object or has no such key.
  const JsonValue& operator[](const std::string& key) const {
    const auto& object = std::get<Object>(value);
    const auto it = object.find(key);
    if (it == object.end()) throw std::runtime_error("report: no key '" + key + "'");
    return it->second;
  }
  const Array& array() const { return std::get<Array>(value); }
  double number() const { return std::get<double>(value); }
  int integer() const { return static_cast<int>(std::get<double>(value)); }
  bool boolean() const { return std::get<bool>(value); }
  const std::string& string() const { return std::get<std::string>(value); }
};

//! Parses JSON text. \throw std::runtime_error with the offset on a syntax error.
inline JsonValue parse_json(const std::string& text) {
  struct Parser {
    const std::string& s;
    size_t i = 0;
    [[noreturn]] void fail(const char* what) const {
      throw std::runtime_error(std::string("JSON: ") + what + " at offset " + std::to_string(i));
    }
    void skip() {
      while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    }
    bool eat(char c) {
      skip();
      if (i < s.size() && s[i] == c) {
        ++i;
        return true;
      }
      return false;
    }
    std::string string_token() {
      if (!eat('"')) fail("expected a string");
      std::string out;
      while (i < s.size() && s[i] != '"') {
        if (s[i] == '\\') {
          ++i;
          if (i >= s.size()) fail("bad escape");
          const char c = s[i++];
          switch (c) {
            case 'n': out += '\n'; break;
            case 't': out += '\t'; break;
            case 'r': out += '\r'; break;
            case 'b': out += '\b'; break;
            case 'f': out += '\f'; break;
            case 'u': {
              if (i + 4 > s.size()) fail("bad \\u escape");
              const int code = std::stoi(s.substr(i, 4), nullptr, 16);
              i += 4;
              out += code < 0x80 ? static_cast<char>(code) : '?';  // the report is ASCII
              break;
            }
            default: out += c;
          }
        } else {
          out += s[i++];
        }
      }
      if (!eat('"')) fail("unterminated string");
      return out;
    }
    JsonValue value() {
      skip();
      if (i >= s.size()) fail("unexpected end");
      JsonValue v;
      const char c = s[i];
      if (c == '{') {
        ++i;
        JsonValue::Object object;
        if (!eat('}')) {
          do {
            std::string key = string_token();
            if (!eat(':')) fail("expected ':'");
            object[key] = value();
          } while (eat(','));
          if (!eat('}')) fail("expected '}'");
        }
        v.value = std::move(object);
      } else if (c == '[') {
        ++i;
        JsonValue::Array array;
        if (!eat(']')) {
          do array.push_back(value());
          while (eat(','));
          if (!eat(']')) fail("expected ']'");
        }
        v.value = std::move(array);
      } else if (c == '"') {
        v.value = string_token();
      } else if (s.compare(i, 4, "true") == 0) {
        i += 4;
        v.value = true;
      } else if (s.compare(i, 5, "false") == 0) {
        i += 5;
        v.value = false;
      } else if (s.compare(i, 4, "null") == 0) {
        i += 4;
      } else {
        size_t used = 0;
        try {
          v.value = std::stod(s.substr(i, 40), &used);
        } catch (const std::exception&) {
          fail("bad value");
        }
        i += used;
      }
      return v;
    }
  };
  Parser parser{text};
  JsonValue v = parser.value();
  parser.skip();
  if (parser.i != text.size()) parser.fail("trailing characters");
  return v;
}

// ------------------------------------------------------------ in-process run

//! What one in-process run left behind.
struct EngineRun {
  fs::path output;                    //!< the mesh the run wrote (may not exist)
  JsonValue report;                   //!< the run report (its `input` section: the input's figures)
};

//! Builds a Config from YAML text; relative paths resolve against the source tree.
inline Config config_from_yaml(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  return parse_config(yaml, source_path("."), overrides, "<test config>");
}

//! Runs the whole pipeline in this process, writing `name`.ply and `name`.json into `dir`.
inline EngineRun run_engine(const Config& config, const TempDir& dir, const std::string& name, int threads = 2,
                            const PipelineHooks& hooks = {}, RunOptions options = {}) {
  EngineRun run;
  run.output = dir / (name + ".ply");
  options.output = run.output;
  options.threads = threads;
  options.report = dir / (name + ".json");
  options.progress = false;
  spdlog::set_level(spdlog::level::err);  // per-region fallbacks and defects are asserted, not read
  run_pipeline(config, options, hooks);
  run.report = parse_json(read_bytes(*options.report));
  return run;
}

//! The distinct scale ids (>= 0) of a mesh read back from a PLY.
inline std::set<int> scale_ids(const MeshData& data) {
  std::set<int> ids;
  const auto it = data.face_properties.find("scale_id");
  if (it == data.face_properties.end()) return ids;
  for (const double id : it->second)
    if (id >= 0) ids.insert(static_cast<int>(id));
  return ids;
}

//! The region ids that the report lists as failed.
inline std::set<int> failed_regions(const JsonValue& report) {
  std::set<int> ids;
  for (const JsonValue& f : report["scales"]["failures"].array()) ids.insert(f["region"].integer());
  return ids;
}

//! The checks of issue 5 on a written mesh, independent of the assembler: read
//! it back, validate it with CGAL, and compare with the input and the report.
//! `validate_mesh` is run without the (costly) self-intersection test: the
//! report carries that figure and the tests that need it check it there.
inline void expect_sound_output(const EngineRun& run, const Topology& input) {
  ASSERT_TRUE(fs::exists(run.output)) << run.output;
  const MeshData data = read_mesh(run.output);
  const MeshValidation v = validate_mesh(data.mesh, false);
  const Topology t = compute_topology(data.mesh);
  const JsonValue& scales = run.report["scales"];
  const int genus_added = scales["genus_added"].integer();
  EXPECT_EQ(v.closed, input.closed);
  EXPECT_TRUE(v.manifold);
  EXPECT_TRUE(t.manifold);
  EXPECT_EQ(v.components, input.components);
  EXPECT_EQ(v.euler, input.euler - 2 * genus_added);
  EXPECT_EQ(t.boundary_loops, input.boundary_loops);
  if (!input.closed) {
    EXPECT_GT(v.boundary_edges, 0);
  }
  // One scale per placed region, and the placed and failed add up to the regions.
  const std::set<int> ids = scale_ids(data);
  const int placed = scales["placed"].integer();
  EXPECT_EQ(static_cast<int>(ids.size()), placed);
  EXPECT_EQ(placed + scales["failed"].integer(), scales["regions"].integer());
  EXPECT_EQ(scales["regions"].integer(), run.report["regions"]["count"].integer());
  EXPECT_GT(placed, 0);
  // The failed regions carry no scale.
  for (const int id : failed_regions(run.report)) EXPECT_EQ(ids.count(id), 0u) << "failed region " << id;
  // The report's figures are this file's.
  EXPECT_EQ(run.report["output"]["faces"].integer(), static_cast<int>(data.mesh.n_faces()));
  EXPECT_EQ(run.report["output"]["vertices"].integer(), static_cast<int>(data.mesh.n_vertices()));
  EXPECT_EQ(run.report["validation"]["euler"].integer(), v.euler);
}

// ------------------------------------------------------------ the binary

//! A `scales` child process with stderr captured to a file.
struct ChildResult {
  int exit_code = -1;     //!< -1 when killed by a signal
  std::string stderr_text;
};

//! Starts build/scales with `args`; stdout goes to /dev/null, stderr to `stderr_file`.
inline pid_t start_scales(const std::vector<std::string>& args, const fs::path& stderr_file) {
  std::vector<std::string> argv_strings{SCALES_BINARY};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_WRONLY);
    const int err_fd = ::open(stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (null_fd >= 0) ::dup2(null_fd, STDOUT_FILENO);
    if (err_fd >= 0) ::dup2(err_fd, STDERR_FILENO);
    std::vector<char*> argv;
    for (auto& a : argv_strings) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

inline int wait_exit_code(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -2;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

//! Runs build/scales with `args` to the end.
inline ChildResult run_scales(const std::vector<std::string>& args, const TempDir& dir) {
  const fs::path err = dir / "stderr.txt";
  ChildResult result;
  result.exit_code = wait_exit_code(start_scales(args, err));
  result.stderr_text = read_bytes(err);
  return result;
}

//! The files in `dir` whose name contains `part`.
inline std::vector<std::string> files_containing(const fs::path& dir, const std::string& part) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(part) != std::string::npos) names.push_back(name);
  }
  return names;
}

}  // namespace scales::test

// The YAML run configuration (schema: configs/README.md). The parser reads the
// YAML tree with yaml-cpp, applies the command line's --set overrides to the
// tree, then validates section by section into the plain Config struct. Every
// error is one line naming where (file:line:column, or the --set that made the
// value), the key path, and what is wrong.

#include "engine/config/config.h"

#include "engine/config/expression.h"
#include "engine/config/schema.h"
#include "engine/core/errors.h"
#include "engine/io/input_files.h"
#include "engine/proxies/builtin_shapes.h"
#include "engine/proxies/proxy.h"
#include "engine/system/memory.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <tuple>
#include <utility>

namespace scales {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kBuiltinPrefix = "builtin:";

// Size limits of a config (configs/README.md, "Limits"): far above any real
// config, low enough that no input makes the loader recurse or allocate much.
constexpr std::size_t kMaxConfigBytes = 16u << 20;
constexpr int kMaxConfigNesting = 32;
constexpr std::size_t kMaxConfigListLength = 100000;

// The ranges of the keys, the maxima of the counts among them, are in the key
// table (engine/config/schema.cpp).
constexpr std::size_t kMaxProxies = 255;        // proxies of a run (proxy_id 255 is the kept surface)

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i + 1;
    for (std::size_t j = 0; j < b.size(); ++j) {
      const std::size_t above = row[j + 1];
      row[j + 1] = std::min({above + 1, row[j] + 1, diagonal + (a[i] != b[j] ? 1u : 0u)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

//! The closest candidate when it is close enough to be a likely typo, else "".
std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const auto& candidate : candidates) {
    const std::size_t d = edit_distance(word, candidate);
    if (d < best_distance) {
      best = candidate;
      best_distance = d;
    }
  }
  return best;
}

//! " (did you mean 'x'?)" or " (valid: a, b, c)".
//! A `kind` of a section with kind-specific keys: its name, its enumerator and
//! the keys it uses (growth_region, scales.sizing).
template <class Kind>
struct KindInfo {
  std::string name;
  Kind kind;
  std::vector<std::string> keys;
};

//! The kinds of a `kind` key in the key table (schema.h), paired with their
//! enumerators, which are listed in the table's order.
template <class Kind>
std::vector<KindInfo<Kind>> kinds_from_table(const std::string& path, const std::vector<Kind>& enumerators) {
  const std::vector<KindKeys>& table = config_key(path).kinds;
  if (table.size() != enumerators.size()) throw std::logic_error("config key table: kinds of " + path);
  std::vector<KindInfo<Kind>> kinds;
  for (std::size_t i = 0; i < table.size(); ++i) kinds.push_back({table[i].name, enumerators[i], table[i].keys});
  return kinds;
}

std::string suggestion(const std::string& word, const std::vector<std::string>& valid) {
  const std::string near = closest(word, valid);
  if (!near.empty()) return " (did you mean '" + near + "'?)";
  return " (valid: " + join(valid) + ")";
}

//! `text` as a message quotes it: long values cut to their start.
//! The shortest text that reads back as `value`.
std::string format_number(double value) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  return std::string(text, end);
}

std::string shortened(const std::string& text) {
  constexpr std::size_t kShown = 120;
  if (text.size() <= kShown) return text;
  return text.substr(0, kShown) + "... (" + std::to_string(text.size()) + " characters)";
}

std::string key_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}
std::string index_path(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

//! The key table's path (schema.h) of a config path: a lateral_lines entry
//! has the keys of lateral_line.
std::string table_path(const std::string& path) {
  static const std::string lines = "lateral_lines[";
  if (path.compare(0, lines.size(), lines) != 0) return path;
  const auto close = path.find(']');
  return "lateral_line" + (close == std::string::npos ? std::string() : path.substr(close + 1));
}

//! True when `path` is `prefix` or lies below it.
bool covers(const std::string& prefix, const std::string& path) {
  if (path.size() < prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
  return path.size() == prefix.size() || path[prefix.size()] == '.' || path[prefix.size()] == '[';
}

//! What a node holds, for "expected X (got Y)".
std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map: return "a map";
    default: return "nothing";
  }
}

bool parse_double(std::string_view text, double& value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size() && !text.empty();
}

template <typename Int>
bool parse_integer(std::string_view text, Int& value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 10);
  return ec == std::errc() && end == text.data() + text.size() && !text.empty();
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

//! A config error and where it sorts among several (Parser::position).
struct LocatedError : ConfigError {
  LocatedError(const std::string& message, std::pair<int, int> at) : ConfigError(message), place(at) {}
  std::pair<int, int> place;
};

//! One error the parse recorded and went on past.
struct Recorded {
  std::pair<int, int> place;  //!< line and column (Parser::position)
  std::size_t order;          //!< the order it was found in: ties keep it
  std::string message;
};

//! Parses one YAML document into Config. Holds what locates errors and the
//! errors recorded so far.
class Parser {
public:
  Parser(std::string display, fs::path base_dir, bool check_inputs)
      : display_(std::move(display)), base_dir_(std::move(base_dir)), check_inputs_(check_inputs) {}

  Config parse(const std::string& text, const std::vector<std::string>& overrides) {
    if (text.size() > kMaxConfigBytes)
      throw ConfigError(display_ + ": the config has " + std::to_string(text.size()) + " bytes, more than the " +
                        std::to_string(kMaxConfigBytes) + " a config may have");
    YAML::Node root = load_document(text);
    for (const auto& text_override : overrides) apply_override(root, text_override);
    check_shape(root);
    Config config;
    attempt([&] { parse_root(root, config); });
    throw_recorded();
    return config;
  }

private:
  // ---- locating and reporting errors -------------------------------------

  //! "file:line:col", or the --set that gave the value at `path`.
  std::string where(const YAML::Node& at, const std::string& path) const {
    for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it)
      if (covers(it->first, path)) return it->second;
    YAML::Mark mark = YAML::Mark::null_mark();
    try {
      if (at.IsDefined()) mark = at.Mark();
    } catch (const YAML::Exception&) {
    }
    if (!mark.is_null())
      return display_ + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
    // A map created by an override has no mark: name the override that made
    // it, found below the nearest enclosing path.
    for (std::string scope = path;;) {
      for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it)
        if (covers(scope, it->first)) return it->second;
      const auto cut = scope.find_last_of(".[");
      if (scope.empty() || cut == std::string::npos) break;
      scope.resize(cut);
    }
    return display_;
  }

  std::string message(const YAML::Node& at, const std::string& path, const std::string& what) const {
    return where(at, path) + ": " + (path.empty() ? "" : path + ": ") + what;
  }

  //! Where an error sorts among the others: the document's line and column;
  //! one a --set made sorts first (the command line comes before the file),
  //! one with no place last.
  std::pair<int, int> position(const YAML::Node& at, const std::string& path) const {
    for (const auto& [key, label] : overrides_)
      if (covers(key, path)) return {0, 0};
    try {
      if (at.IsDefined() && !at.Mark().is_null()) return {at.Mark().line + 1, at.Mark().column + 1};
    } catch (const YAML::Exception&) {
    }
    return {std::numeric_limits<int>::max(), 0};
  }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& path, const std::string& what) const {
    // An absent key is said at the map that lacks it; it sorts after the
    // errors of the keys that are there, the likelier first thing to fix.
    const bool absent = what.compare(0, 8, "required") == 0;
    throw LocatedError(message(at, path, what),
                       absent ? std::pair{std::numeric_limits<int>::max() - 1, 0} : position(at, path));
  }

  //! Runs `step`; a config error in it is recorded, and the parse goes on
  //! with what `step` left (its defaults), so that one run of the loader
  //! reports every independent error. Errors that make the rest meaningless
  //! (YAML syntax, the tree's shape, a --set that cannot apply, a missing
  //! file) are thrown outside any step, or are not ConfigErrors, and stop it.
  template <class Step>
  void attempt(Step&& step) const {
    try {
      step();
    } catch (const LocatedError& e) {
      errors_.push_back({e.place, errors_.size(), e.what()});
    }
  }

  //! Throws one ConfigError with every recorded error, one per line in
  //! document order (so the first line is the first error in the file).
  void throw_recorded() const {
    if (errors_.empty()) return;
    std::vector<Recorded> sorted = errors_;
    std::sort(sorted.begin(), sorted.end(),
              [](const Recorded& a, const Recorded& b) { return std::tie(a.place, a.order) < std::tie(b.place, b.order); });
    std::string text;
    for (const auto& error : sorted) text += (text.empty() ? "" : "\n") + error.message;
    throw ConfigError(text);
  }

  // ---- the document and the overrides -------------------------------------

  YAML::Node load_document(const std::string& text) const {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::DeepRecursion& e) {
      throw ConfigError(display_ + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                        ": nested more than " + std::to_string(kMaxConfigNesting) + " levels deep");
    } catch (const YAML::ParserException& e) {
      throw ConfigError(display_ + ":" + std::to_string(e.mark.line + 1) + ":" +
                        std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
    } catch (const YAML::Exception& e) {
      throw ConfigError(display_ + ": cannot parse YAML: " + e.what());
    }
    if (root.IsNull() || !root.IsDefined()) root.reset(YAML::Node(YAML::NodeType::Map));
    if (!root.IsMap()) fail(root, "", "the config must be a map of keys (got " + describe(root) + ")");
    return root;
  }

  //! Bounds the tree before anything walks it: nesting depth and list
  //! lengths (yaml-cpp itself stops at 2,000 levels, which is far past any
  //! meaningful config). Iterative, so no input can make it recurse deeply.
  void check_shape(const YAML::Node& root) const {
    struct Item {
      YAML::Node node;
      std::string path;
      int depth;
    };
    std::vector<Item> stack{{root, "", 0}};
    while (!stack.empty()) {
      Item item = std::move(stack.back());
      stack.pop_back();
      if (item.depth > kMaxConfigNesting)
        fail(item.node, item.path, "nested more than " + std::to_string(kMaxConfigNesting) + " levels deep");
      if (item.node.IsSequence()) {
        if (item.node.size() > kMaxConfigListLength)
          fail(item.node, item.path, "a list of " + std::to_string(item.node.size()) + " entries, more than the " +
                                         std::to_string(kMaxConfigListLength) + " allowed");
        for (std::size_t i = 0; i < item.node.size(); ++i)
          stack.push_back({item.node[i], index_path(item.path, i), item.depth + 1});
      } else if (item.node.IsMap()) {
        for (auto it = item.node.begin(); it != item.node.end(); ++it) {
          const YAML::Node key = it->first;
          const std::string name = key.IsScalar() ? key.Scalar() : "?";
          stack.push_back({it->second, key_path(item.path, name), item.depth + 1});
        }
      }
    }
  }

  //! Applies `key.sub=value` to the tree, creating the maps on the way.
  void apply_override(YAML::Node& root, const std::string& text) {
    const std::string label = "--set " + shortened(text);
    const auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError(label + ": expected key.sub=value");
    const std::string key = text.substr(0, eq);
    std::vector<std::string> parts;
    for (std::size_t start = 0;;) {
      const auto dot = key.find('.', start);
      parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
      if (parts.back().empty()) throw ConfigError(label + ": empty name in key '" + key + "'");
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    const std::string value_text = text.substr(eq + 1);
    if (std::all_of(value_text.begin(), value_text.end(), [](unsigned char c) { return std::isspace(c); }))
      throw ConfigError(label + ": no value after '=' (leave the --set out to keep the config's value or "
                                "the default)");
    const YAML::Node value = [&] {
      try {
        return YAML::Load(text.substr(eq + 1));
      } catch (const YAML::DeepRecursion&) {
        throw ConfigError(label + ": the value is nested more than " + std::to_string(kMaxConfigNesting) +
                          " levels deep");
      } catch (const YAML::Exception& e) {
        throw ConfigError(label + ": cannot parse the value as YAML: " + e.msg);
      }
    }();

    YAML::Node node = root;  // shares root's data; reset() moves it down the tree
    std::string shown;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const std::string& part = parts[i];
      const bool last = i + 1 == parts.size();
      if (node.IsSequence()) {
        std::size_t index = 0;
        if (!parse_integer(part, index) || index >= node.size())
          throw ConfigError(label + ": " + shown + " is a list of " + std::to_string(node.size()) + "; '" +
                            part + "' is not an index of it" +
                            (node.size() ? " (0.." + std::to_string(node.size() - 1) + ")" : std::string()));
        shown = index_path(shown, index);
        if (last) {
          node[index] = value;
          break;
        }
        YAML::Node next = node[index];
        if (!next.IsMap() && !next.IsSequence())
          throw ConfigError(label + ": " + shown + " holds a value, not a map");
        node.reset(next);
      } else {
        shown = key_path(shown, part);
        if (last) {
          node[part] = value;
          break;
        }
        YAML::Node next = node[part];
        if (!next.IsDefined() || next.IsNull()) {
          node[part] = YAML::Node(YAML::NodeType::Map);
          next.reset(node[part]);
        } else if (!next.IsMap() && !next.IsSequence()) {
          throw ConfigError(label + ": " + shown + " holds a value, not a map");
        }
        node.reset(next);
      }
    }
    overrides_.emplace_back(shown, label);
  }

  // ---- typed access ----------------------------------------------------------

  //! Fails on keys not in `allowed` (with a suggestion) and on duplicates.
  void check_keys(const YAML::Node& map, const std::string& path, const std::vector<std::string>& allowed) const {
    std::vector<std::pair<std::string, YAML::Mark>> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node key = it->first;  // a copy: the iterator hands out a temporary
      attempt([&] {
        if (!key.IsScalar()) fail(key, path, "keys must be plain names (got " + describe(key) + ")");
        const std::string& name = key.Scalar();
        if (std::find(allowed.begin(), allowed.end(), name) == allowed.end())
          fail(key, key_path(path, name), "unknown key" + suggestion(name, allowed));
        for (const auto& [other, mark] : seen)
          if (other == name)
            fail(key, key_path(path, name),
                 "duplicate key (first given at " + std::to_string(mark.line + 1) + ":" +
                     std::to_string(mark.column + 1) + ")");
        seen.emplace_back(name, key.Mark());
      });
    }
  }

  //! check_keys with the keys the table (schema.h) gives the section at `path`.
  void check_keys(const YAML::Node& map, const std::string& path) const {
    check_keys(map, path, config_child_keys(table_path(path)));
  }

  //! True when the table has `key` in the section at `path`.
  static bool is_key_of(const std::string& path, const std::string& key) {
    const auto keys = config_child_keys(table_path(path));
    return std::find(keys.begin(), keys.end(), key) != keys.end();
  }

  //! The value of `key` in `map`; nullopt when absent or null (`~`).
  static std::optional<YAML::Node> find(const YAML::Node& map, std::string_view key) {
    for (auto it = map.begin(); it != map.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == key) {
        if (it->second.IsNull()) return std::nullopt;
        return it->second;
      }
    return std::nullopt;
  }

  //! The key node itself (for errors about the key rather than its value).
  static YAML::Node key_node(const YAML::Node& map, std::string_view key) {
    for (auto it = map.begin(); it != map.end(); ++it)
      if (it->first.IsScalar() && it->first.Scalar() == key) return it->first;
    return map;
  }

  void expect_map(const YAML::Node& node, const std::string& path, const std::string& hint = "") const {
    if (!node.IsMap()) fail(node, path, "expected a map (got " + describe(node) + ")" + hint);
  }

  double number(const YAML::Node& node, const std::string& path) const {
    double value = 0;
    if (!node.IsScalar() || !parse_double(node.Scalar(), value))
      fail(node, path, "expected a number (got " + describe(node) + ")");
    if (!std::isfinite(value)) fail(node, path, "must be a finite number (got " + node.Scalar() + ")");
    return value;
  }

  int integer(const YAML::Node& node, const std::string& path) const {
    int value = 0;
    if (!node.IsScalar() || !parse_integer(node.Scalar(), value))
      fail(node, path, "expected an integer (got " + describe(node) + ")");
    return value;
  }

  std::string string(const YAML::Node& node, const std::string& path) const {
    if (!node.IsScalar()) fail(node, path, "expected a string (got " + describe(node) + ")");
    if (node.Scalar().empty()) fail(node, path, "must not be empty");
    return node.Scalar();
  }

  bool boolean(const YAML::Node& node, const std::string& path) const {
    bool value = false;
    if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value))
      fail(node, path, "expected true or false (got " + describe(node) + ")");
    return value;
  }

  std::vector<double> numbers(const YAML::Node& node, const std::string& path, std::size_t count) const {
    if (!node.IsSequence() || node.size() != count)
      fail(node, path, "expected a list of " + std::to_string(count) + " numbers (got " + describe(node) + ")");
    std::vector<double> out;
    std::size_t i = 0;
    for (auto it = node.begin(); it != node.end(); ++it, ++i) out.push_back(number(*it, index_path(path, i)));
    return out;
  }

  Vec3 vec3(const YAML::Node& node, const std::string& path) const {
    const auto v = numbers(node, path, 3);
    return {v[0], v[1], v[2]};
  }

  // Range checks: `node` holds the value, `what` says the range.
  void require(bool ok, const YAML::Node& node, const std::string& path, const std::string& what) const {
    if (!ok) fail(node, path, what + " (got " + (node.IsScalar() ? node.Scalar() : describe(node)) + ")");
  }

  double number_in(const YAML::Node& map, const std::string& parent, const char* key, double fallback,
                   bool (*ok)(double), const char* range) const {
    const auto node = find(map, key);
    if (!node) return fallback;
    const std::string path = key_path(parent, key);
    double value = fallback;  // kept when the key is wrong: the error is recorded
    attempt([&] {
      const double given = number(*node, path);
      require(ok(given), *node, path, range);
      value = given;
    });
    return value;
  }

  //! A number key with the range the key table gives it (schema.h).
  double number_in(const YAML::Node& map, const std::string& parent, const char* key, double fallback) const {
    const KeyInfo& info = config_key(table_path(key_path(parent, key)));
    const auto node = find(map, key);
    if (!node) return fallback;
    const std::string path = key_path(parent, key);
    double value = fallback;  // kept when the key is wrong: the error is recorded
    attempt([&] {
      const double given = number(*node, path);
      require(in_range(info, given), *node, path, range_phrase(info));
      value = given;
    });
    return value;
  }

  //! An integer key in the range the key table gives it (schema.h); the
  //! error names the range, also for a value beyond int.
  int integer_in(const YAML::Node& map, const std::string& parent, const char* key, int fallback) const {
    const KeyInfo& info = config_key(table_path(key_path(parent, key)));
    const long long lo = static_cast<long long>(info.minimum.value_or(std::numeric_limits<int>::min()));
    const long long hi = static_cast<long long>(info.maximum.value_or(std::numeric_limits<int>::max()));
    const auto node = find(map, key);
    if (!node) return fallback;
    const std::string path = key_path(parent, key);
    int result = fallback;  // kept when the key is wrong: the error is recorded
    attempt([&] {
      long long value = 0;
      if (!node->IsScalar() || !parse_integer(node->Scalar(), value)) {
        // A whole number too long for 64 bits is out of range too.
        const std::string text = node->IsScalar() ? node->Scalar() : "";
        const bool digits = !text.empty() && std::all_of(text.begin() + (text[0] == '-' || text[0] == '+'), text.end(),
                                                         [](unsigned char c) { return std::isdigit(c); });
        if (!digits) fail(*node, path, "expected an integer (got " + describe(*node) + ")");
        value = text[0] == '-' ? std::numeric_limits<long long>::min() : std::numeric_limits<long long>::max();
      }
      require(value >= lo && value <= hi, *node, path, range_phrase(info));
      result = static_cast<int>(value);
    });
    return result;
  }

  fs::path resolve(const std::string& text) const {
    const fs::path p(text);
    return (p.is_relative() ? base_dir_ / p : p).lexically_normal();
  }

  //! Resolves an input file and checks it exists (MissingFile otherwise).
  fs::path input_file(const YAML::Node& node, const std::string& path) const {
    const fs::path file = resolve(string(node, path));
    if (!check_inputs_) return file;
    std::error_code ec;
    const auto status = fs::status(file, ec);
    if (!fs::exists(status)) throw MissingFile(message(node, path, "file not found: " + file.string()));
    if (fs::is_directory(status)) throw MissingFile(message(node, path, "is a folder, not a file: " + file.string()));
    return file;
  }

  // ---- sections ---------------------------------------------------------------

  void parse_root(const YAML::Node& root, Config& config) const {
    check_keys(root, "");
    // Each section is a step of its own (attempt): an error in one does not
    // hide those of the next.
    attempt([&] { parse_mesh(root, config.mesh); });
    if (const auto node = find(root, "growth_region"))
      attempt([&] { parse_growth_region(*node, config.mesh, config.growth_region); });
    attempt([&] { parse_lateral_lines(root, config.lateral_lines); });
    if (const auto node = find(root, "scales")) attempt([&] {
      expect_map(*node, "scales");
      check_keys(*node, "scales");
      config.gamma = number_in(*node, "scales", "gamma", config.gamma);
      config.alpha = number_in(*node, "scales", "alpha", config.alpha);
      if (const auto sizing = find(*node, "sizing")) parse_sizing(*sizing, config.mesh, config.sizing);
    });
    if (const auto node = find(root, "proxies")) attempt([&] { parse_proxies(*node, config.proxies); });
    if (const auto node = find(root, "field")) attempt([&] {
      expect_map(*node, "field");
      check_keys(*node, "field");
      auto& f = config.field;
      f.site_iterations = integer_in(*node, "field", "site_iterations", f.site_iterations);
      f.surface_iterations =
          integer_in(*node, "field", "surface_iterations", f.surface_iterations);
      f.tolerance = number_in(*node, "field", "tolerance", f.tolerance);
    });
    if (const auto node = find(root, "cvt")) attempt([&] {
      expect_map(*node, "cvt");
      check_keys(*node, "cvt");
      auto& c = config.cvt;
      c.iterations = integer_in(*node, "cvt", "iterations", c.iterations);
      c.tolerance = number_in(*node, "cvt", "tolerance", c.tolerance);
      c.edge_length = number_in(*node, "cvt", "edge_length", c.edge_length);
    });
    if (const auto node = find(root, "resolve")) attempt([&] {
      expect_map(*node, "resolve");
      check_keys(*node, "resolve");
      auto& r = config.resolve;
      if (const auto enabled = find(*node, "enabled")) r.enabled = boolean(*enabled, "resolve.enabled");
      r.max_rounds = integer_in(*node, "resolve", "max_rounds", r.max_rounds);
      r.height_factor = number_in(*node, "resolve", "height_factor", r.height_factor);
      r.max_lift = number_in(*node, "resolve", "max_lift", r.max_lift);
      r.lift_factor = number_in(*node, "resolve", "lift_factor", r.lift_factor);
      r.shrink_rounds = integer_in(*node, "resolve", "shrink_rounds", r.shrink_rounds);
    });
    if (const auto node = find(root, "validation")) attempt([&] {
      expect_map(*node, "validation");
      check_keys(*node, "validation");
      if (const auto mode = find(*node, "self_intersections")) {
        using Mode = ValidationSpec::SelfIntersections;
        const std::string name = string(*mode, "validation.self_intersections");
        const std::vector<std::string>& names = config_key("validation.self_intersections").choices;
        const auto it = std::find(names.begin(), names.end(), name);
        if (it == names.end())
          fail(*mode, "validation.self_intersections", "unknown mode '" + name + "'" + suggestion(name, names));
        config.validation.self_intersections = static_cast<Mode>(it - names.begin());
      }
    });
    if (const auto node = find(root, "repair")) attempt([&] {
      expect_map(*node, "repair");
      check_keys(*node, "repair");
      // The choices in the enumerators' order (schema.cpp).
      auto choose = [&](const char* key) -> int {
        const auto value = find(*node, key);
        if (!value) return -1;
        const std::string path = std::string("repair.") + key;
        const std::vector<std::string>& names = config_key(path).choices;
        int chosen = -1;
        attempt([&] {
          const std::string name = string(*value, path);
          const auto it = std::find(names.begin(), names.end(), name);
          if (it == names.end()) fail(*value, path, "unknown choice '" + name + "'" + suggestion(name, names));
          chosen = static_cast<int>(it - names.begin());
        });
        return chosen;
      };
      if (const int c = choose("degenerate_faces"); c >= 0)
        config.repair.degenerate_faces = static_cast<RepairSpec::DegenerateFaces>(c);
      if (const int c = choose("inside_out"); c >= 0)
        config.repair.inside_out = static_cast<RepairSpec::InsideOut>(c);
    });
    if (const auto node = find(root, "limits")) attempt([&] {
      expect_map(*node, "limits");
      check_keys(*node, "limits");
      if (const auto bytes = find(*node, "max_memory")) {
        if (!bytes->IsScalar()) fail(*bytes, "limits.max_memory", "expected a size such as 8G (got " + describe(*bytes) + ")");
        const std::string error = parse_byte_size(bytes->Scalar(), config.limits.max_memory);
        require(error.empty(), *bytes, "limits.max_memory", error);
      }
    });
    if (const auto node = find(root, "output")) attempt([&] { parse_output(*node, config.output); });
    else config.output.path = resolve(config.output.path.string());
    config.max_failed_fraction = number_in(root, "", "max_failed_fraction", config.max_failed_fraction);
    config.threads = integer_in(root, "", "threads", config.threads);
    if (const auto node = find(root, "seed")) attempt([&] {
      std::uint64_t seed = 0;
      if (!node->IsScalar() || !parse_integer(node->Scalar(), seed))
        fail(*node, "seed", "expected an integer in 0..2^64-1 (got " + describe(*node) + ")");
      config.seed = seed;
    });
  }

  //! The entry of `kinds` that `path.kind` names (the first one when the key
  //! is absent); an unknown name fails with a suggestion.
  template <class Kind>
  const KindInfo<Kind>& select_kind(const YAML::Node& node, const std::string& path,
                                    const std::vector<KindInfo<Kind>>& kinds) const {
    const auto kind = find(node, "kind");
    if (!kind) return kinds.front();
    const std::string name = string(*kind, path + ".kind");
    const auto it = std::find_if(kinds.begin(), kinds.end(), [&](const KindInfo<Kind>& k) { return k.name == name; });
    if (it == kinds.end()) {
      std::vector<std::string> names;
      for (const auto& k : kinds) names.push_back(k.name);
      fail(*kind, path + ".kind", "unknown kind '" + name + "'" + suggestion(name, names));
    }
    return *it;
  }

  //! scales.sizing (paper section 6): kind-specific keys like growth_region.
  void parse_sizing(const YAML::Node& node, const MeshSpec& mesh, SizingSpec& sizing) const {
    using Kind = SizingSpec::Kind;
    const std::string path = "scales.sizing";
    expect_map(node, path);
    check_keys(node, path);
    static const std::vector<KindInfo<Kind>> kinds = kinds_from_table<Kind>(
        "scales.sizing.kind", {Kind::none, Kind::vertex_attribute, Kind::lateral_distance, Kind::expression});
    const KindInfo<Kind>* info = &select_kind(node, path, kinds);
    sizing.kind = info->kind;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (key == "kind" || key == "min" || key == "max" || it->second.IsNull() || !is_key_of(path, key)) continue;
      // Kind none switches a graded config off (--set scales.sizing.kind=none): the others' keys are ignored.
      if (info->kind != Kind::none && std::find(info->keys.begin(), info->keys.end(), key) == info->keys.end())
        attempt([&] { fail(it->first, key_path(path, key), "not used by kind " + info->name); });
    }
    auto required = [&](const char* key) {
      const auto value = find(node, key);
      if (!value) fail(node, key_path(path, key), std::string("required with kind ") + info->name);
      return *value;
    };
    sizing.min = number_in(node, path, "min", sizing.min);
    sizing.max = number_in(node, path, "max", sizing.max);
    if (sizing.min > sizing.max) {
      const auto hi = find(node, "max");
      const auto lo = find(node, "min");
      if (hi) require(false, *hi, path + ".max", "must be >= scales.sizing.min = " + (lo ? lo->Scalar() : "0.1"));
      require(false, *lo, path + ".min", "must be <= scales.sizing.max = 10");
    }
    switch (sizing.kind) {
      case Kind::none: break;
      case Kind::vertex_attribute: {
        if (const auto property = find(node, "property")) sizing.property = string(*property, path + ".property");
        if (const auto file = find(node, "file")) {
          sizing.file = input_file(*file, path + ".file");
        } else if (mesh.is_builtin()) {
          fail(node, path + ".file", "required with kind vertex_attribute and a built-in mesh");
        }
        const fs::path& source = sizing.file.empty() ? mesh.path : sizing.file;
        if (lower(source.extension().string()) != ".ply") {
          const auto file = find(node, "file");
          fail(file ? *file : node, path + ".file",
               "kind vertex_attribute needs a PLY file with vertex properties (got " + source.string() + ")");
        }
        break;
      }
      case Kind::lateral_distance: {
        const YAML::Node from = required("from"), to = required("to");
        sizing.from = number(from, path + ".from");
        require(sizing.from > 0, from, path + ".from", "must be > 0");
        sizing.to = number(to, path + ".to");
        require(sizing.to > 0, to, path + ".to", "must be > 0");
        break;
      }
      case Kind::expression: {
        const YAML::Node text = required("expression");
        sizing.expression = string(text, path + ".expression");
        try {
          Expression compiled(sizing.expression);
        } catch (const ExpressionError& e) {
          fail(text, path + ".expression", std::string(e.what()) + " in '" + shortened(sizing.expression) + "'");
        }
        break;
      }
    }
  }

  void parse_mesh(const YAML::Node& root, MeshSpec& mesh) const {
    const auto node = find(root, "mesh");
    if (!node) fail(root, "mesh", "required: a mesh file or builtin:NAME");
    mesh.source = string(*node, "mesh");
    if (mesh.source.starts_with(kBuiltinPrefix)) {
      mesh.builtin = mesh.source.substr(kBuiltinPrefix.size());
      const auto& names = builtin_shape_names();
      if (std::find(names.begin(), names.end(), mesh.builtin) == names.end())
        fail(*node, "mesh", "unknown built-in shape '" + mesh.builtin + "'" + suggestion(mesh.builtin, names));
    } else {
      mesh.path = input_file(*node, "mesh");
    }
    const auto params = find(root, "mesh_params");
    if (!params) return;
    if (!mesh.is_builtin())
      fail(key_node(root, "mesh_params"), "mesh_params", "only valid with a built-in mesh (mesh: builtin:NAME)");
    parse_shape_params(*params, "mesh_params", builtin_shape_params(mesh.builtin), "shape " + mesh.builtin,
                       mesh.params);
  }

  //! A map of a built-in's parameters (mesh_params, a proxy's params),
  //! checked against its table of names and ranges here, so that the error
  //! carries the line and column.
  void parse_shape_params(const YAML::Node& params, const std::string& where, const std::vector<ShapeParam>& decl,
                          const std::string& owner, std::map<std::string, double>& out) const {
    expect_map(params, where);
    for (auto it = params.begin(); it != params.end(); ++it) {
      if (!it->first.IsScalar()) fail(it->first, where, "keys must be plain names (got " + describe(it->first) + ")");
      const std::string name = it->first.Scalar();
      const std::string path = key_path(where, name);
      if (out.count(name)) fail(it->first, path, "duplicate key");
      const double value = number(it->second, path);
      const auto p = std::find_if(decl.begin(), decl.end(), [&](const ShapeParam& q) { return q.name == name; });
      if (p == decl.end()) {
        std::vector<std::string> names;
        for (const auto& q : decl) names.push_back(q.name);
        fail(it->first, path, "unknown parameter of " + owner + (names.empty() ? std::string(" (it has none)") : suggestion(name, names)));
      }
      const bool below = p->min_exclusive ? !(value > p->min_value) : !(value >= p->min_value);
      if (below || value > p->max_value || (p->integer && value != std::floor(value))) {
        constexpr double kUnbounded = 1e9;  // builtin_shapes' bound for "no limit"
        std::ostringstream range;
        range << "must be " << (p->integer ? "a whole number " : "");
        if (p->min_value > -kUnbounded) range << (p->min_exclusive ? "> " : ">= ") << p->min_value;
        // The upper bound is said where it is a real one, and always when the value is beyond it.
        if (p->max_value < kUnbounded || value > p->max_value)
          range << (p->min_value > -kUnbounded ? " and " : "") << "<= " << p->max_value;
        require(false, it->second, path, range.str());
      }
      out[name] = value;
    }
  }

  void parse_growth_region(const YAML::Node& node, const MeshSpec& mesh, GrowthRegionSpec& region) const {
    using Kind = GrowthRegionSpec::Kind;
    const std::string path = "growth_region";
    expect_map(node, path);
    check_keys(node, path);
    static const std::vector<KindInfo<Kind>> kinds = kinds_from_table<Kind>(
        "growth_region.kind", {Kind::all, Kind::vertex_color, Kind::vertex_mask, Kind::face_list, Kind::obj_group,
                               Kind::box, Kind::sphere, Kind::half_space});
    const KindInfo<Kind>* info = &select_kind(node, path, kinds);
    region.kind = info->kind;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (key == "kind" || key == "invert" || it->second.IsNull() || !is_key_of(path, key)) continue;
      if (std::find(info->keys.begin(), info->keys.end(), key) == info->keys.end())
        attempt([&] { fail(it->first, key_path(path, key), "not used by kind " + info->name); });
    }
    auto required = [&](const char* key) {
      const auto value = find(node, key);
      if (!value) fail(node, key_path(path, key), std::string("required with kind ") + info->name);
      return *value;
    };

    switch (region.kind) {
      case Kind::all: break;
      case Kind::vertex_color:
        if (const auto color = find(node, "color")) {
          const std::string p = path + ".color";
          if (!color->IsSequence() || color->size() != 3)
            fail(*color, p, "expected a list of 3 integers 0..255 (got " + describe(*color) + ")");
          for (std::size_t i = 0; i < 3; ++i) {
            const YAML::Node c = (*color)[i];
            const int value = integer(c, index_path(p, i));
            require(value >= 0 && value <= 255, c, index_path(p, i), "must be in 0..255");
            region.color[i] = value;
          }
        }
        region.color_tolerance = number_in(node, path, "tolerance", region.color_tolerance);
        break;
      case Kind::vertex_mask:
        if (const auto property = find(node, "property")) region.property = string(*property, path + ".property");
        region.threshold = number_in(node, path, "threshold", region.threshold);
        break;
      case Kind::face_list: break;
      case Kind::obj_group: {
        const YAML::Node groups = required("groups");
        const std::string p = path + ".groups";
        if (groups.IsScalar()) {
          region.groups.push_back(string(groups, p));
        } else if (groups.IsSequence() && groups.size() > 0) {
          for (std::size_t i = 0; i < groups.size(); ++i) region.groups.push_back(string(groups[i], index_path(p, i)));
        } else {
          fail(groups, p, "expected a group name or a non-empty list of names (got " + describe(groups) + ")");
        }
        break;
      }
      case Kind::box: {
        const YAML::Node lo = required("min"), hi = required("max");
        region.min = vec3(lo, path + ".min");
        region.max = vec3(hi, path + ".max");
        for (int i = 0; i < 3; ++i)
          if (!(region.min[i] < region.max[i]))
            fail(hi, path + ".max", "must be greater than min in every coordinate (" + std::string(1, "xyz"[i]) +
                                        ": " + hi[i].Scalar() + " <= " + lo[i].Scalar() + ")");
        break;
      }
      case Kind::sphere:
        attempt([&] { region.center = vec3(required("center"), path + ".center"); });
        region.radius = number(required("radius"), path + ".radius");
        require(region.radius > 0, required("radius"), path + ".radius", "must be > 0");
        break;
      case Kind::half_space: {
        region.point = vec3(required("point"), path + ".point");
        const YAML::Node normal = required("normal");
        region.normal = vec3(normal, path + ".normal");
        const auto& n = region.normal;
        if (!(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] > 0)) fail(normal, path + ".normal", "must not be the zero vector");
        break;
      }
    }

    const bool uses_file = region.kind == Kind::vertex_color || region.kind == Kind::vertex_mask ||
                           region.kind == Kind::face_list || region.kind == Kind::obj_group;
    if (uses_file) {
      if (const auto file = find(node, "file")) {
        region.file = input_file(*file, path + ".file");
      } else if (region.kind == Kind::face_list) {
        fail(node, path + ".file", "required with kind face_list");
      } else if (mesh.is_builtin()) {
        fail(node, path + ".file", "required with kind " + info->name + " and a built-in mesh");
      }
      const fs::path& source = region.file.empty() ? mesh.path : region.file;
      if (region.kind == Kind::obj_group && lower(source.extension().string()) != ".obj") {
        const auto file = find(node, "file");
        fail(file ? *file : node, path + ".file", "kind obj_group needs an OBJ file (got " + source.string() + ")");
      }
    }
    if (const auto invert = find(node, "invert")) region.invert = boolean(*invert, path + ".invert");
  }

  void parse_lateral_lines(const YAML::Node& root, std::vector<LateralLineSpec>& lines) const {
    const auto one = find(root, "lateral_line");
    const auto many = find(root, "lateral_lines");
    if (one && many)
      fail(key_node(root, "lateral_lines"), "lateral_lines", "give either lateral_line or lateral_lines, not both");
    if (!one && !many)
      fail(root, "lateral_line", "required: give lateral_line (a map) or lateral_lines (a list of maps)");
    if (one) {
      expect_map(*one, "lateral_line", "; for several lines use lateral_lines, a list of maps");
      lines.push_back(parse_lateral_line(*one, "lateral_line"));
      return;
    }
    if (!many->IsSequence() || many->size() == 0)
      fail(*many, "lateral_lines", "expected a non-empty list of maps (got " + describe(*many) + ")");
    for (std::size_t i = 0; i < many->size(); ++i) {
      const YAML::Node line = (*many)[i];
      const std::string path = index_path("lateral_lines", i);
      attempt([&] {
        expect_map(line, path);
        lines.push_back(parse_lateral_line(line, path));
      });
    }
  }

  LateralLineSpec parse_lateral_line(const YAML::Node& node, const std::string& path) const {
    check_keys(node, path);
    LateralLineSpec line;
    const auto polyline = find(node, "polyline"), file = find(node, "file"), stroke = find(node, "stroke");
    const auto camera = find(node, "camera");
    const int given = int(bool(polyline)) + int(bool(file)) + int(bool(stroke));
    if (given == 0) fail(node, path, "give one of polyline, file or stroke");
    if (given > 1) {
      const char* second = stroke ? "stroke" : "file";
      fail(key_node(node, second), key_path(path, second), "give only one of polyline, file or stroke");
    }
    if (camera && !stroke) fail(key_node(node, "camera"), path + ".camera", "only valid with stroke");

    if (polyline) {
      line.kind = LateralLineSpec::Kind::polyline;
      const std::string p = path + ".polyline";
      if (!polyline->IsSequence() || polyline->size() < 2)
        fail(*polyline, p, "expected a list of at least 2 points [x, y, z] (got " + describe(*polyline) + ")");
      for (std::size_t i = 0; i < polyline->size(); ++i) line.points.push_back(vec3((*polyline)[i], index_path(p, i)));
      const bool all_same = std::all_of(line.points.begin(), line.points.end(),
                                        [&](const Vec3& q) { return q == line.points.front(); });
      if (all_same) fail(*polyline, p, "has zero length (all points are the same)");
    } else if (file) {
      line.kind = LateralLineSpec::Kind::obj_file;
      line.file = input_file(*file, path + ".file");
    } else {
      line.kind = LateralLineSpec::Kind::stroke;
      if (!camera) fail(node, path + ".camera", "required with stroke");
      line.camera = parse_camera(*camera, path + ".camera");
      const std::string p = path + ".stroke";
      if (!stroke->IsSequence() || stroke->size() < 2)
        fail(*stroke, p, "expected a list of at least 2 pixels [u, v] (got " + describe(*stroke) + ")");
      for (std::size_t i = 0; i < stroke->size(); ++i) {
        const YAML::Node pixel = (*stroke)[i];
        const auto uv = numbers(pixel, index_path(p, i), 2);
        if (uv[0] < 0 || uv[0] > line.camera.width || uv[1] < 0 || uv[1] > line.camera.height)
          fail(pixel, index_path(p, i),
               "lies outside the " + std::to_string(line.camera.width) + "x" + std::to_string(line.camera.height) +
                   " image (got [" + pixel[0].Scalar() + ", " + pixel[1].Scalar() + "])");
        line.stroke.push_back({uv[0], uv[1]});
      }
    }
    return line;
  }

  CameraSpec parse_camera(const YAML::Node& node, const std::string& path) const {
    expect_map(node, path);
    check_keys(node, path);
    CameraSpec camera;
    const auto eye = find(node, "eye"), target = find(node, "target"), up = find(node, "up");
    if (!eye) fail(node, path + ".eye", "required");
    if (!target) fail(node, path + ".target", "required");
    camera.eye = vec3(*eye, path + ".eye");
    camera.target = vec3(*target, path + ".target");
    if (up) camera.up = vec3(*up, path + ".up");
    camera.fov_y_deg = number_in(node, path, "fov_y", camera.fov_y_deg);
    camera.width = integer_in(node, path, "width", camera.width);
    camera.height = integer_in(node, path, "height", camera.height);
    const Vec3 d{camera.target[0] - camera.eye[0], camera.target[1] - camera.eye[1], camera.target[2] - camera.eye[2]};
    const double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (!(dd > 0)) fail(*target, path + ".target", "must differ from eye");
    const Vec3& u = camera.up;
    const Vec3 c{d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]};
    const double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    if (!(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] > 1e-18 * dd * uu) || !(uu > 0))
      fail(up ? *up : node, path + ".up", "must not be zero or parallel to the view direction (target - eye)");
    return camera;
  }

  //! A proxy: builtin:NAME or a file, or a map: {builtin: NAME, params:
  //! {KEY: VALUE, ...}} or {file: PATH}, either with reach_above: H. The
  //! source names it in the report and the messages, with the parameters
  //! given (sorted by key).
  void parse_proxy(const YAML::Node& node, const std::string& path, ProxySpec& proxy) const {
    proxy.params.clear();
    proxy.reach_above.reset();
    if (!node.IsMap()) {
      parse_proxy_source(node, path, string(node, path), proxy);
      return;
    }
    check_keys(node, path, {"builtin", "file", "params", "reach_above"});
    const auto name = find(node, "builtin"), file = find(node, "file"), params = find(node, "params");
    if (!name == !file) fail(node, path, "give one of 'builtin' (a built-in's name) and 'file' (a proxy mesh)");
    if (file) {
      if (params) fail(*params, path + ".params", "only a built-in proxy takes parameters");
      parse_proxy_source(*file, path + ".file", string(*file, path + ".file"), proxy);
    } else {
      const std::string builtin = string(*name, path + ".builtin");
      parse_proxy_source(*name, path + ".builtin", std::string(kBuiltinPrefix) + builtin, proxy);
      if (params)
        parse_shape_params(*params, path + ".params", builtin_proxy_params(proxy.builtin),
                           "built-in proxy " + proxy.builtin, proxy.params);
      std::string list;
      for (const auto& [key, value] : proxy.params) list += (list.empty() ? "" : ", ") + key + "=" + format_number(value);
      if (!list.empty()) proxy.source += "(" + list + ")";
    }
    if (const auto reach = find(node, "reach_above")) {
      proxy.reach_above = number(*reach, path + ".reach_above");
      require(*proxy.reach_above > 0, *reach, path + ".reach_above", "must be > 0 (a height above the skirt)");
    }
  }

  //! builtin:NAME or a proxy file, from `text` (at `node` for messages).
  void parse_proxy_source(const YAML::Node& node, const std::string& path, const std::string& text,
                          ProxySpec& proxy) const {
    proxy.source = text;
    if (text.starts_with(kBuiltinPrefix)) {
      proxy.builtin = text.substr(kBuiltinPrefix.size());
      proxy.path.clear();
      check_builtin_proxy(node, path, proxy.builtin);
    } else {
      proxy.builtin.clear();
      proxy.path = input_file(node, path);
    }
  }

  void check_builtin_proxy(const YAML::Node& node, const std::string& path, const std::string& name) const {
    const auto& names = builtin_proxy_names();
    if (std::find(names.begin(), names.end(), name) == names.end())
      fail(node, path, "unknown built-in proxy '" + name + "'" + suggestion(name, names));
  }

  //! A role's proxies: a name, a weighted list, or a choice by attribute.
  void parse_proxy_mix(const YAML::Node& node, const std::string& path, ProxyMix& mix) const {
    mix = ProxyMix{};
    const bool proxy_map = node.IsMap() && (find(node, "builtin") || find(node, "file") || find(node, "params") ||
                                            find(node, "reach_above"));
    if (node.IsScalar() || proxy_map) {
      parse_proxy(node, path, mix.choices.front().proxy);
      return;
    }
    auto parse_entries = [&](const YAML::Node& list, const std::string& list_path, bool by_attribute) {
      if (!list.IsSequence() || list.size() == 0)
        fail(list, list_path, "expected a non-empty list of {proxy: ...} entries (got " + describe(list) + ")");
      mix.choices.clear();
      for (std::size_t i = 0; i < list.size(); ++i) {
        const YAML::Node entry = list[i];
        const std::string entry_path = index_path(list_path, i);
        expect_map(entry, entry_path);
        check_keys(entry, entry_path, by_attribute ? std::vector<std::string>{"proxy", "below"}
                                                   : std::vector<std::string>{"proxy", "weight"});
        ProxyChoice choice;
        const auto proxy = find(entry, "proxy");
        if (!proxy) fail(entry, entry_path + ".proxy", "required");
        parse_proxy(*proxy, entry_path + ".proxy", choice.proxy);
        if (by_attribute) {
          const bool last = i + 1 == list.size();
          const auto below = find(entry, "below");
          if (!last && !below) fail(entry, entry_path + ".below", "required on every entry but the last");
          if (last && below)
            fail(*below, entry_path + ".below", "the last entry takes every value above the others: leave 'below' out");
          if (below) {
            choice.below = number(*below, entry_path + ".below");
            if (!mix.choices.empty())
              require(choice.below > mix.choices.back().below, *below, entry_path + ".below",
                      "must be above the previous entry's (" + format_number(mix.choices.back().below) + ")");
          }
        } else {
          choice.weight = number_in(entry, entry_path, "weight", choice.weight, [](double v) { return v > 0; },
                                    "must be > 0");
        }
        mix.choices.push_back(std::move(choice));
      }
    };
    if (node.IsSequence()) {
      mix.kind = ProxyMix::Kind::weighted;
      parse_entries(node, path, false);
      return;
    }
    if (!node.IsMap())
      fail(node, path, "expected a proxy, a list of {proxy, weight} or {by_attribute, proxies} (got " + describe(node) + ")");
    check_keys(node, path, {"by_attribute", "proxies"});
    const auto attribute = find(node, "by_attribute");
    if (!attribute) fail(node, path + ".by_attribute", "required (the PLY vertex property that chooses the proxy)");
    const auto list = find(node, "proxies");
    if (!list) fail(node, path + ".proxies", "required");
    mix.kind = ProxyMix::Kind::by_attribute;
    mix.attribute = string(*attribute, path + ".by_attribute");
    parse_entries(*list, path + ".proxies", true);
  }

  void parse_variation(const YAML::Node& node, VariationSpec& variation) const {
    const std::string path = "proxies.variation";
    expect_map(node, path);
    check_keys(node, path);
    variation.height = number_in(node, path, "height", variation.height);
    variation.size = number_in(node, path, "size", variation.size);
    variation.rotation_deg = number_in(node, path, "rotation_deg", variation.rotation_deg);
    variation.tilt_deg = number_in(node, path, "tilt_deg", variation.tilt_deg);
  }

  void parse_proxies(const YAML::Node& node, ProxiesSpec& proxies) const {
    expect_map(node, "proxies");
    check_keys(node, "proxies");
    if (const auto lateral = find(node, "lateral"))
      attempt([&] { parse_proxy_mix(*lateral, "proxies.lateral", proxies.lateral); });
    if (const auto other = find(node, "other")) attempt([&] { parse_proxy_mix(*other, "proxies.other", proxies.other); });
    const std::size_t count = proxies.lateral.choices.size() + proxies.other.choices.size();
    if (count > kMaxProxies)
      fail(node, "proxies", std::to_string(count) + " proxies in all (lateral and other), more than the " +
                                std::to_string(kMaxProxies) + " a run may have");
    if (const auto variation = find(node, "variation")) attempt([&] { parse_variation(*variation, proxies.variation); });
    proxies.safety_height = number_in(node, "proxies", "safety_height", proxies.safety_height);
    proxies.fit_iterations =
        integer_in(node, "proxies", "fit_iterations", proxies.fit_iterations);
    proxies.stitch_shrink = number_in(node, "proxies", "stitch_shrink", proxies.stitch_shrink);
    proxies.rotate_deg = number_in(node, "proxies", "rotate_deg", proxies.rotate_deg);
  }

  void parse_output(const YAML::Node& node, OutputSpec& output) const {
    expect_map(node, "output");
    check_keys(node, "output");
    if (const auto path = find(node, "path")) {
      output.path = resolve(string(*path, "output.path"));
      const std::string ext = lower(output.path.extension().string());
      if (ext != ".ply" && ext != ".obj" && ext != ".off" && ext != ".glb" && ext != ".gltf")
        fail(*path, "output.path", "unsupported format '" + output.path.extension().string() +
                                       "' (use .ply, .obj, .off, .glb or .gltf)");
    } else {
      output.path = resolve(output.path.string());
    }
    output.subdivision_levels =
        integer_in(node, "output", "subdivision_levels", output.subdivision_levels);
    if (const auto instances = find(node, "instances")) {
      output.instances = resolve(string(*instances, "output.instances"));
      if (lower(output.instances.extension().string()) != ".ply")
        fail(*instances, "output.instances", "the instancing point set is a PLY file (got '" +
                                                 output.instances.extension().string() + "')");
    }
    if (const auto split = find(node, "gltf_split")) {
      const std::string name = string(*split, "output.gltf_split");
      const std::vector<std::string>& names = config_key("output.gltf_split").choices;
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) fail(*split, "output.gltf_split", "unknown choice '" + name + "'" + suggestion(name, names));
      output.gltf_split = static_cast<OutputSpec::GltfSplit>(it - names.begin());
    }
    output.crease_angle_deg = number_in(node, "output", "crease_angle_deg", output.crease_angle_deg);
    if (const auto precision = find(node, "precision")) {
      const std::string name = string(*precision, "output.precision");
      const std::vector<std::string>& names = config_key("output.precision").choices;
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end())
        fail(*precision, "output.precision", "unknown choice '" + name + "'" + suggestion(name, names));
      output.precision = static_cast<OutputSpec::Precision>(it - names.begin());
    }
  }

  std::string display_;
  fs::path base_dir_;
  bool check_inputs_ = true;
  std::vector<std::pair<std::string, std::string>> overrides_;  // (key path, "--set text")
  mutable std::vector<Recorded> errors_;                         // see attempt()
};

}  // namespace

Config parse_config(const std::string& yaml_text, const std::filesystem::path& base_dir,
                    const std::vector<std::string>& overrides, const std::string& display_name,
                    bool check_inputs) {
  Parser parser(display_name, base_dir, check_inputs);
  try {
    return parser.parse(yaml_text, overrides);
  } catch (const YAML::Exception& e) {
    // Only from a tree shape the checks above did not foresee.
    throw ConfigError(display_name + ": " + e.what());
  }
}

Config load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(status)) throw MissingFile("config file not found: " + file.string());
  if (std::filesystem::is_directory(status)) throw MissingFile("config is a folder, not a file: " + file.string());
  if (!std::filesystem::is_regular_file(status)) {
    // Checked before the open: a FIFO would block it.
    throw MissingFile("config " + file.string() + " is not a regular file (a FIFO or a device)");
  }
  std::string text;
  try {
    text = read_input_file(file);
  } catch (const MissingFile& e) {
    throw MissingFile("cannot read config file " + std::string(e.what()));
  }
  const auto base = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  Config config = parse_config(text, base, overrides, file.string());
  config.file = file;
  return config;
}

}  // namespace scales

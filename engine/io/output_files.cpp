#include "engine/io/output_files.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <string_view>
#include <system_error>

namespace scales {
namespace {

namespace fs = std::filesystem;

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return "localhost";
  std::string name = buf;
  for (char& c : name)
    if (c == '/' || c == '-') c = '_';  // '-' separates the name's fields
  return name;
}

const std::string& this_host() {
  static const std::string name = host_name();
  return name;
}

bool all_digits(std::string_view s) {
  if (s.empty() || s.size() > 9) return false;
  for (const char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

//! The host and pid of a temporary's name (`X.tmp-HOST-PID-N`, or an older
//! run's `X.tmp-PID`), or nothing when it is not one.
std::optional<std::pair<std::string, long>> temporary_owner(const std::string& name) {
  const auto mark = name.rfind(".tmp-");
  if (mark == std::string::npos || mark == 0) return std::nullopt;
  std::string_view rest = std::string_view(name).substr(mark + 5);
  if (all_digits(rest)) return std::make_pair(this_host(), std::stol(std::string(rest)));
  const auto last = rest.rfind('-');
  if (last == std::string_view::npos || !all_digits(rest.substr(last + 1))) return std::nullopt;
  rest = rest.substr(0, last);
  const auto pid_mark = rest.rfind('-');
  if (pid_mark == std::string_view::npos || pid_mark == 0 || !all_digits(rest.substr(pid_mark + 1)))
    return std::nullopt;
  return std::make_pair(std::string(rest.substr(0, pid_mark)), std::stol(std::string(rest.substr(pid_mark + 1))));
}

const char* file_kind(fs::file_type type) {
  switch (type) {
    case fs::file_type::directory: return "a folder";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::socket: return "a socket";
    case fs::file_type::block: return "a block device";
    case fs::file_type::character: return "a character device";
    default: return "not a regular file";
  }
}

//! True when `a` and `b` are one file: the same inode when both exist,
//! else the same resolved path.
bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  std::error_code ea, eb;
  const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}

}  // namespace

Temporary create_temporary(const fs::path& target) {
  const std::string stem = target.string() + ".tmp-" + this_host() + "-" + std::to_string(::getpid()) + "-";
  for (int n = 0; n < 100; ++n) {
    Temporary t;
    t.path = stem + std::to_string(n);
    t.fd = ::open(t.path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (t.fd >= 0) {
      remove_on_interrupt(t.path.string());
      return t;
    }
    if (errno != EEXIST) {
      throw CannotWrite(target.string() + ": cannot write the file: cannot create " + t.path.string() + ": " +
                        std::strerror(errno));
    }
  }
  throw CannotWrite(target.string() + ": cannot write the file: 100 temporaries named " + stem +
                    "N exist already");
}

int remove_stale_temporaries(const fs::path& folder) {
  std::error_code ec;
  fs::directory_iterator it(folder, ec), end;
  int removed = 0;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const auto owner = temporary_owner(name);
    if (!owner || owner->first != this_host()) continue;
    struct stat st {};
    if (::lstat(it->path().c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::getuid()) continue;
    // Our own pid is not running anything here yet: the run checks before it stages.
    const bool dead = owner->second == ::getpid() || (::kill(static_cast<pid_t>(owner->second), 0) != 0 && errno == ESRCH);
    if (dead && ::unlink(it->path().c_str()) == 0) ++removed;
  }
  return removed;
}

void OutputFiles::add(const std::string& role, const fs::path& path) {
  if (find(role)) throw InternalError("OutputFiles: " + role + " declared twice");
  outputs_.push_back(Output{role, path, {}, std::nullopt});
}

void OutputFiles::check(const std::vector<NamedInput>& inputs) {
  for (Output& out : outputs_) {
    const std::string name = where_ + out.role + ": ";
    const fs::path& path = out.requested;
    std::error_code ec;
    const fs::file_status link = fs::symlink_status(path, ec);
    const fs::file_status status = fs::status(path, ec);
    if (fs::is_symlink(link) && !fs::exists(status))
      throw ConfigError(name + path.string() + " is a link to " + fs::read_symlink(path, ec).string() +
                        ", which does not exist");
    if (fs::exists(status) && !fs::is_regular_file(status))
      throw ConfigError(name + path.string() + " is " + file_kind(status.type()) + ", not a regular file");
    if (path.filename().empty() || path.filename() == "." || path.filename() == "..")
      throw ConfigError(name + path.string() + " names a folder, not a file");
    // Follow the links: the file they reach is the one replaced.
    ec.clear();
    fs::path resolved = fs::exists(status) ? fs::canonical(path, ec) : path;
    if (ec) throw CannotWrite(name + "cannot resolve " + path.string() + ": " + ec.message());
    const fs::path folder = resolved.parent_path().empty() ? fs::path(".") : resolved.parent_path();
    if (!fs::is_directory(folder, ec))
      throw CannotWrite(name + "the folder " + folder.string() + " does not exist");
    if (::access(folder.c_str(), W_OK | X_OK) != 0)
      throw CannotWrite(name + "the folder " + folder.string() + " is not writable");
    out.resolved = fs::canonical(folder, ec) / resolved.filename();
    if (ec) throw CannotWrite(name + "cannot resolve the folder " + folder.string() + ": " + ec.message());

    for (const NamedInput& input : inputs)
      if (!input.path.empty() && same_file(out.resolved, input.path))
        throw ConfigError(name + "would overwrite " + input.role + " " + input.path.string());
    for (const Output& other : outputs_) {
      if (&other == &out) break;
      if (other.resolved == out.resolved || same_file(other.resolved, out.resolved))
        throw ConfigError(name + path.string() + " is also " + other.role + " (" + other.requested.string() +
                          "): each output needs its own file");
    }
  }
}

int OutputFiles::remove_stale_temporaries() const {
  std::vector<fs::path> folders;
  for (const Output& out : outputs_) {
    const fs::path folder = out.resolved.parent_path();
    if (std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
  }
  int removed = 0;
  for (const fs::path& folder : folders) removed += scales::remove_stale_temporaries(folder);
  return removed;
}

const OutputFiles::Output* OutputFiles::find(const std::string& role) const {
  for (const Output& out : outputs_)
    if (out.role == role) return &out;
  return nullptr;
}

OutputFiles::Output& OutputFiles::get(const std::string& role) {
  for (Output& out : outputs_)
    if (out.role == role) return out;
  throw InternalError("OutputFiles: no output " + role);
}

const fs::path& OutputFiles::target(const std::string& role) const {
  const Output* out = find(role);
  if (!out) throw InternalError("OutputFiles: no output " + role);
  return out->resolved.empty() ? out->requested : out->resolved;
}

void OutputFiles::stage(const std::string& role, StagedFile file) { get(role).staged.emplace(std::move(file)); }

std::vector<fs::path> OutputFiles::commit_all() {
  std::vector<fs::path> committed;
  for (Output& out : outputs_)
    if (out.staged) {
      out.staged->commit();
      out.staged.reset();
      committed.push_back(out.requested);
    }
  return committed;
}

void OutputFiles::commit(const std::string& role) {
  Output& out = get(role);
  if (!out.staged) return;
  out.staged->commit();
  out.staged.reset();
}

}  // namespace scales

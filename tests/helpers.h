#pragma once
//! Shared test fixtures: paths into the source tree and a scratch folder.
//! Keep this small; anything used by one test file belongs in that file.

#include <atomic>
#include <cstdlib>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <system_error>

#include <sys/wait.h>

#include <unistd.h>

namespace scales::test {

//! A path inside the source tree, e.g. source_path("configs/meshes/fish.obj").
inline std::filesystem::path source_path(const std::string& rel) {
  return std::filesystem::path(SCALES_SOURCE_DIR) / rel;
}

//! A fresh, empty folder under the system temporary folder, removed with
//! everything in it when the object goes out of scope.
class TempDir {
public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    const auto base = std::filesystem::temp_directory_path();
    for (int attempt = 0; attempt < 100; ++attempt) {
      auto candidate = base / ("scales-test-" + std::to_string(::getpid()) + "-" +
                               std::to_string(stamp) + "-" + std::to_string(counter++));
      std::error_code ec;
      if (std::filesystem::create_directory(candidate, ec)) {
        path_ = candidate;
        return;
      }
    }
    throw std::runtime_error("TempDir: cannot create a temporary folder under " + base.string());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  //! path() / name.
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

  //! Writes `content` (bytes as given) to path()/name and returns that path.
  std::filesystem::path write(const std::string& name, const std::string& content) const {
    const auto file = path_ / name;
    std::ofstream out(file, std::ios::binary);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    if (!out) throw std::runtime_error("TempDir: cannot write " + file.string());
    return file;
  }

private:
  std::filesystem::path path_;
};

//! The whole content of a file as bytes (empty if it cannot be read).
inline std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

//! `p` in single quotes, one word for the shell.
inline std::string quoted(const std::filesystem::path& p) {
  std::string text(1, '\'');
  text += p.string();
  text += '\'';
  return text;
}

//! What a run of the `scales` binary gave: its exit code (-1 when a signal
//! ended it), its stdout and stderr together, and its wall time.
struct CliResult {
  int code = -1;
  std::string output;
  double seconds = 0;
};

//! Runs build/scales (SCALES_BINARY) with `args` (shell-quoted where
//! needed) through the shell: `env` assignments before it, in `cwd` when given.
inline CliResult scales_cli(const std::string& args, const std::string& env = "",
                            const std::filesystem::path& cwd = {}) {
  TempDir dir;
  const std::filesystem::path capture = dir / "output.txt";
  std::string command = cwd.empty() ? "" : "cd " + quoted(cwd) + " && ";
  command += env;
  command += " '";
  command += SCALES_BINARY;
  command += "' " + args + " >" + quoted(capture) + " 2>&1";
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(command.c_str());
  CliResult result;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.output = read_bytes(capture);
  return result;
}

}  // namespace scales::test

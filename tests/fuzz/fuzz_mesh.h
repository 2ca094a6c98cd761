#pragma once
// The mesh readers take a file path (engine/io/mesh_io.h) and keep their
// parsers private, so every mesh fuzz target writes its input to one file with
// the format's extension in a private temporary folder and reads it back with
// the public read_mesh: the fuzzed path is exactly the one `scales run` takes.
// The folder is under $TMPDIR (tmpfs where there is one: /dev/shm is used
// when it exists) and is removed at exit.

#include "engine/core/errors.h"
#include "engine/io/mesh_io.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <unistd.h>

namespace scales::fuzz {

class InputFile {
public:
  explicit InputFile(const std::string& extension) {
    const char* base = std::getenv("TMPDIR");
    std::string root = base && *base ? base : (std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp");
    std::string pattern = root + "/scales-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    folder_ = pattern;
    path_ = folder_ / ("input" + extension);
  }
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove_all(folder_, ec);
  }
  const std::filesystem::path& write(const std::uint8_t* data, std::size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) std::abort();  // the temporary folder is full or gone: not a finding of the reader
    return path_;
  }

private:
  std::filesystem::path folder_, path_;
};

//! Reads `data` as a mesh file with `extension`. The documented errors of a bad
//! file (InvalidInput, MissingFile: every scales::Error) are expected; any
//! other exception escapes and libFuzzer reports it as a crash.
inline void read_as(const std::string& extension, const std::uint8_t* data, std::size_t size) {
  static InputFile file(extension);
  const std::filesystem::path& path = file.write(data, size);
  try {
    const MeshData mesh = read_mesh(path);
    (void)mesh;
  } catch (const Error&) {
  }
}

}  // namespace scales::fuzz

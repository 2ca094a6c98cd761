#include "engine/io/input_files.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"
#include "engine/system/memory.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace scales {
namespace {

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}

//! Closes the descriptor on every path out.
struct Descriptor {
  int fd;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string read_input_file(const std::filesystem::path& file) {
  const std::string name = file.string();
  // O_NONBLOCK: opening a FIFO does not wait for a writer; fstat then refuses it.
  Descriptor d{::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};
  if (d.fd < 0) throw MissingFile(name + ": cannot open the file: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(d.fd, &st) != 0) throw MissingFile(name + ": cannot open the file: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw MissingFile(name + ": cannot open the file: it is " + kind_of(st.st_mode) + ", not a regular file");
  const int flags = ::fcntl(d.fd, F_GETFL);
  if (flags >= 0) ::fcntl(d.fd, F_SETFL, flags & ~O_NONBLOCK);

  // One buffer of the size the file has (in huge pages where the kernel
  // allows), read in chunks so that a signal stops a long read; then
  // whatever a growing file has added since.
  std::string bytes;
  const auto size = static_cast<std::size_t>(std::max<off_t>(st.st_size, 0));
  bytes.reserve(size + 1);
  if (size > 0) advise_huge_pages(bytes.data(), bytes.capacity());
  bytes.resize(size + 1);  // one byte more: the read that finds the end needs no second buffer
  constexpr std::size_t kChunk = std::size_t(16) << 20;
  std::size_t used = 0;
  for (;;) {
    throw_if_interrupted("reading an input");
    if (used == bytes.size()) bytes.resize(2 * bytes.size());
    const ssize_t n = ::read(d.fd, bytes.data() + used, std::min(kChunk, bytes.size() - used));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw MissingFile(name + ": cannot read the file: " + std::strerror(errno));
    if (n == 0) break;
    used += static_cast<std::size_t>(n);
  }
  bytes.resize(used);
  return bytes;
}

}  // namespace scales

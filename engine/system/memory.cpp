#include "engine/system/memory.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace scales {

void advise_huge_pages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  if (bytes < 2 * kHuge) return;
  const auto at = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t begin = (at + kHuge - 1) & ~(kHuge - 1), end = (at + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data, (void)bytes;
#endif
}

namespace {

void reexec_with_huge_page_heap(char** argv) {
#if defined(__linux__) && defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 35))
  const char* current = std::getenv("GLIBC_TUNABLES");
  if (current && std::strstr(current, "glibc.malloc.hugetlb=")) return;  // set (by us or the user): keep it
  const std::string saved = current ? current : "";
  const std::string tunables = saved.empty() ? std::string(kHugePageTunable) : saved + ":" + kHugePageTunable;
  if (setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);  // returns only on failure
  if (current) setenv("GLIBC_TUNABLES", saved.c_str(), 1); else unsetenv("GLIBC_TUNABLES");
#else
  (void)argv;
#endif
}

}  // namespace


namespace {

//! The first number of a file (a cgroup limit, "max" = none), or 0.
std::uint64_t read_limit(const char* path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word)) return 0;
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
  return ec == std::errc() && end == word.data() + word.size() ? value : 0;
}

}  // namespace

std::uint64_t machine_memory_bytes() {
  std::uint64_t total = 0;
  std::ifstream meminfo("/proc/meminfo");
  for (std::string key; meminfo >> key;) {
    if (key == "MemTotal:") {
      std::uint64_t kb = 0;
      if (meminfo >> kb) total = kb * 1024;
      break;
    }
    meminfo.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  }
  // A cgroup limit below the machine's memory is what the run really has;
  // "no limit" reads as "max" (v2) or a huge number (v1).
  for (const char* path : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    const std::uint64_t limit = read_limit(path);
    if (limit > 0 && (total == 0 || limit < total)) total = limit;
  }
  return total;
}

std::string format_bytes(double bytes) {
  static const char* kUnits[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int unit = 0;
  while (bytes >= 1024 && unit < 6) {
    bytes /= 1024;
    ++unit;
  }
  char buf[64];
  if (unit == 0) std::snprintf(buf, sizeof buf, "%.0f B", bytes);
  else if (bytes >= 1e6) std::snprintf(buf, sizeof buf, "%.3g %s", bytes, kUnits[unit]);
  else std::snprintf(buf, sizeof buf, "%.*f %s", bytes < 10 ? 2 : bytes < 100 ? 1 : 0, bytes, kUnits[unit]);
  return buf;
}

std::string parse_byte_size(const std::string& text, std::uint64_t& bytes) {
  std::string_view s = text;
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  // The suffix: K, M, G or T, then optionally B or iB.
  double multiplier = 1;
  auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  if (!s.empty() && lower(s.back()) == 'b') {
    s.remove_suffix(1);
    if (!s.empty() && lower(s.back()) == 'i') s.remove_suffix(1);
  }
  if (!s.empty()) {
    const char c = lower(s.back());
    const char* units = "kmgt";
    for (int i = 0; i < 4; ++i)
      if (c == units[i]) {
        multiplier = std::pow(1024.0, i + 1);
        s.remove_suffix(1);
        break;
      }
  }
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(value))
    return "expected a size in bytes with an optional suffix K, M, G or T (e.g. 8G, 512M)";
  const double total = std::round(value * multiplier);
  if (!(total >= 1)) return "must be at least 1 byte";
  if (total >= 9.2e18) return "must be below 8 EiB";
  bytes = static_cast<std::uint64_t>(total);
  return "";
}

void release_free_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

void configure_allocator(char** argv) {
  reexec_with_huge_page_heap(argv);
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_TOP_PAD, 16 << 20);
  mallopt(M_MMAP_MAX, 0);
#endif
}

}  // namespace scales

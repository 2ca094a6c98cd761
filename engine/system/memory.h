#pragma once
//! Large fresh arrays on this engine's hot paths (a mesh of millions of
//! faces fills hundreds of MB): with 4 KiB pages their first-touch page
//! faults cost more than filling them (a few ms per MB on a virtual machine).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace scales {

//! The glibc tunable that has malloc advise all the heap memory it obtains
//! for transparent huge pages (glibc 2.35+).
inline constexpr const char* kHugePageTunable = "glibc.malloc.hugetlb=1";

//! The allocator set-up of the engine's programs (`scales`, the whole-run
//! benchmark); call first in main.
//!  - Huge pages for the heap: when GLIBC_TUNABLES lacks kHugePageTunable,
//!    adds it and re-executes the program in place (same pid, arguments and
//!    environment otherwise), since glibc reads tunables only at start-up.
//!    With THP in `madvise` mode (Debian's default) every first touch of the
//!    heap costs a fault per 4 KiB page, which on virtual machines costs more
//!    than the work on the memory: about a second of the whole fish run. When
//!    the tunable is already set (by the user too) or the re-execution fails,
//!    the run goes on as it is.
//!  - Freed memory stays in the process (mallopt): the region phase allocates
//!    and frees small per-region buffers thousands of times, and glibc would
//!    hand them back to the kernel after each region (a third of a region's
//!    time in profiles); big blocks come from the heap too instead of fresh
//!    mappings, so every big array of a stage (the assembled mesh, the output
//!    bytes) reuses the pages the previous stage freed instead of faulting
//!    them in again.
void configure_allocator(char** argv);

//! Returns the free memory of every malloc heap to the system
//! (malloc_trim): with the trim threshold configure_allocator sets, memory
//! freed in one thread's heap stays resident and is reused only by that
//! thread, so a stage that frees a lot before others allocate from other
//! threads calls this to keep the peak down. A no-op off glibc.
void release_free_memory();

//! The memory this process may use, in bytes: the least of /proc/meminfo's
//! MemTotal and the cgroup's limit (v2 /sys/fs/cgroup/memory.max, v1
//! /sys/fs/cgroup/memory/memory.limit_in_bytes); 0 when none can be read.
std::uint64_t machine_memory_bytes();

//! "1.5 GiB", "312 MiB", "12.0 KiB", "800 B".
std::string format_bytes(double bytes);

//! Parses a byte size: a whole or decimal number with an optional suffix K,
//! M, G or T (powers of 1024, case-insensitive, optionally followed by B or
//! iB): "8G", "512M", "1.5GiB", "1000000". Sets `bytes` and returns "" on
//! success, else says what is wrong.
std::string parse_byte_size(const std::string& text, std::uint64_t& bytes);

//! Asks the kernel to back the whole 2 MiB pages of [data, data + bytes) with
//! transparent huge pages, before they are first written. A hint only:
//! without THP in `madvise` or `always` mode (or off Linux) nothing changes.
void advise_huge_pages(const void* data, std::size_t bytes);

//! advise_huge_pages for the capacity of a vector (call after reserve).
template <class T>
void advise_huge_pages(const std::vector<T>& v) {
  advise_huge_pages(v.data(), v.capacity() * sizeof(T));
}

//! Sets `v` to `n` copies of `value` in fresh memory advised before it is filled.
template <class T>
void assign_huge(std::vector<T>& v, std::size_t n, const T& value = T()) {
  std::vector<T>().swap(v);
  v.reserve(n);
  advise_huge_pages(v);
  v.assign(n, value);
}

//! A vector of `n` copies of `value` whose memory was advised before it was filled.
template <class T>
std::vector<T> huge_vector(std::size_t n, const T& value = T()) {
  std::vector<T> v;
  assign_huge(v, n, value);
  return v;
}

}  // namespace scales

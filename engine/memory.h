#pragma once
//! Large fresh arrays on this engine's hot paths (a mesh of millions of
//! faces fills hundreds of MB): with 4 KiB pages their first-touch page
//! faults cost more than filling them (a few ms per MB on a virtual machine).

#include <cstddef>
#include <vector>

namespace scales {

//! The glibc tunable that has malloc advise all the heap memory it obtains
//! for transparent huge pages (glibc 2.35+).
inline constexpr const char* kHugePageTunable = "glibc.malloc.hugetlb=1";

//! Makes the process run with kHugePageTunable: when GLIBC_TUNABLES lacks it,
//! adds it and re-executes the program in place (same pid, arguments and
//! environment otherwise), since glibc reads tunables only at start-up.
//! Returns when the tunable is already set, or when the re-execution is not
//! possible (then the run goes on with 4 KiB pages). Call first in main.
//! Why: with THP in `madvise` mode (Debian's default) every first touch of
//! the heap costs a page fault per 4 KiB, which on virtual machines cost
//! more than the work on the memory; the whole fish run spends about a
//! second in them.
void reexec_with_huge_page_heap(char** argv);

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

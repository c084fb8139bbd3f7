// Large per-run buffers (a run's records, the scorer's samples) on 2 MB pages.
//
// Faulted in 4 kB at a time, a buffer of tens of MB costs thousands of page faults,
// dear on our virtual machines (about 5 µs each, measured by perf on a sweep: 2-4 % of
// its CPU time, paid again by every thread of a pool). Asking the kernel for 2 MB pages
// before the first touch cuts the faults 512-fold. Only advice: where the kernel
// refuses it (transparent huge pages "never"), the 4 kB pages stay.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace haptics::detail {

//! Advises 2 MB pages over the whole 2 MB blocks of [p, p + bytes).
inline void AdviseHugePages(void* p, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

//! v.reserve(n), advising huge pages over new storage before anything touches it.
template <class T>
void ReserveOnHugePages(std::vector<T>& v, std::size_t n) {
  const T* const before = v.data();
  v.reserve(n);
  if (v.data() != before) AdviseHugePages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace haptics::detail

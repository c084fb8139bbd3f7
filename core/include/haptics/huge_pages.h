// Large buffers on 2 MB pages, for the memory that hot loops walk through: a run's
// records and the scorer's samples (tens of MB), the server's telemetry rings (1.5 MB
// each, 400 MB at 256 experiments).
//
// On 4 kB pages such a buffer costs thousands of page faults, dear on our virtual
// machines (about 5 µs each, measured by perf on a sweep: 2-4 % of its CPU time, paid
// again by every thread of a pool), and stores that walk many of them miss the TLB
// (a two-level page walk here: the server's rings, server/README.md). Asking the kernel
// for 2 MB pages before the first touch takes 512 of them at a time. Only advice: where
// the kernel refuses it (transparent huge pages "never"), the 4 kB pages stay.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

namespace haptics {

inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;

//! Advises 2 MB pages over the whole 2 MB blocks of [p, p + bytes).
inline void AdviseHugePages(void* p, std::size_t bytes) {
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHugePageBytes - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

//! v.reserve(n), advising huge pages over new storage before anything touches it (the
//! blocks inside it: for storage that must stay a std::vector<T>).
template <class T>
void ReserveOnHugePages(std::vector<T>& v, std::size_t n) {
  const T* const before = v.data();
  v.reserve(n);
  if (v.data() != before) AdviseHugePages(v.data(), v.capacity() * sizeof(T));
}

//! An allocator that puts blocks of 1 MB or more on whole 2 MB pages (aligned, the size
//! rounded up), so that all of a block is on huge pages; smaller ones come from
//! operator new.
template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t kThreshold = std::size_t{1} << 20;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  //! What allocate(n) takes: n·sizeof(T), rounded up to whole 2 MB pages from 1 MB on.
  static constexpr std::size_t AllocatedBytes(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    return bytes < kThreshold ? bytes : (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
  }

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kThreshold) return static_cast<T*>(::operator new(bytes));
    const std::size_t rounded = AllocatedBytes(n);
    void* p = std::aligned_alloc(kHugePageBytes, rounded);
    if (p == nullptr) throw std::bad_alloc();
    AdviseHugePages(p, rounded);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < kThreshold) {
      ::operator delete(p);
    } else {
      std::free(p);
    }
  }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace haptics

// An allocator for the large per-experiment buffers the real-time and publisher threads
// walk through (the telemetry ring: 8192 records of 192 bytes, 1.5 MB): blocks of 1 MB
// or more are placed on whole 2 MB pages, advised MADV_HUGEPAGE, so that one TLB entry
// covers a ring where 4 kB pages took 384. With 256 experiments the rings are 400 MB,
// written one record at a time in turn: on 4 kB pages nearly every store missed the TLB
// (a two-level page walk on this virtual machine). Smaller blocks come from operator new.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>

namespace haptics::server {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t kHuge = std::size_t{2} << 20;
  static constexpr std::size_t kThreshold = std::size_t{1} << 20;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  //! What allocate(n) takes: n·sizeof(T), rounded up to whole 2 MB pages from 1 MB on.
  static constexpr std::size_t AllocatedBytes(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    return bytes < kThreshold ? bytes : (bytes + kHuge - 1) / kHuge * kHuge;
  }

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kThreshold) return static_cast<T*>(::operator new(bytes));
    const std::size_t rounded = AllocatedBytes(n);
    void* p = std::aligned_alloc(kHuge, rounded);
    if (p == nullptr) throw std::bad_alloc();
    madvise(p, rounded, MADV_HUGEPAGE);  // advice only: 4 kB pages where refused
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

}  // namespace haptics::server

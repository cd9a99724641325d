// An allocator for the large arrays of the solvers (HugeVector<T>): blocks
// of at least 4 MiB are mapped on their own and offered to the kernel's transparent huge pages
// (madvise(MADV_HUGEPAGE); a hint, honoured when THP is in "always" or "madvise" mode), smaller
// ones come from operator new. Why: first touch of fresh memory costs a page fault per 4 KiB, and
// on virtual machines a fault is expensive (PGP at 1M faces touches about 1.5 GB; with 2 MiB pages
// it faults 512 times less). The memory is zeroed by the kernel either way; values are the same.
#pragma once
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>
#include <sys/mman.h>

namespace qr {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t huge_page = std::size_t{2} << 20, threshold = std::size_t{4} << 20;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  static std::size_t mapped_bytes(std::size_t n) { return (n * sizeof(T) + huge_page - 1) / huge_page * huge_page; }

  T* allocate(std::size_t n) {
    if (n * sizeof(T) < threshold) return static_cast<T*>(::operator new(n * sizeof(T)));
    // Mapped one huge page longer, then trimmed to a 2 MiB-aligned start: only aligned 2 MiB ranges
    // can be huge pages.
    const std::size_t length = mapped_bytes(n);
    void* p = mmap(nullptr, length + huge_page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    char* const raw = static_cast<char*>(p);
    const std::size_t head = (huge_page - reinterpret_cast<std::uintptr_t>(raw) % huge_page) % huge_page;
    if (head) munmap(raw, head);
    if (huge_page - head) munmap(raw + head + length, huge_page - head);
#ifdef MADV_HUGEPAGE
    madvise(raw + head, length, MADV_HUGEPAGE);
#endif
    return reinterpret_cast<T*>(raw + head);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < threshold) ::operator delete(p);
    else munmap(p, mapped_bytes(n));
  }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const { return true; }
};

template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace qr

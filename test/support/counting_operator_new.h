// Replaces the global operator new / delete of the test executable whose one translation unit includes this header
// (the replacements are ordinary definitions: include it once per executable) by malloc-based versions that call
// count_allocation() first, from every thread. The includer defines count_allocation() before the #include. Not for
// AddressSanitizer builds, where the sanitizer owns operator new.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>

namespace drivable::test_support {

inline void* counted_allocation(std::size_t n, std::size_t align, void (*count)()) {
  count();
  void* p = nullptr;
  if (align <= alignof(std::max_align_t)) {
    p = std::malloc(n == 0 ? 1 : n);
  } else if (posix_memalign(&p, align, n == 0 ? align : n) != 0) {
    p = nullptr;
  }
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

}  // namespace drivable::test_support

void* operator new(std::size_t n) { return drivable::test_support::counted_allocation(n, 0, count_allocation); }
void* operator new[](std::size_t n) { return drivable::test_support::counted_allocation(n, 0, count_allocation); }
void* operator new(std::size_t n, std::align_val_t a) {
  return drivable::test_support::counted_allocation(n, static_cast<std::size_t>(a), count_allocation);
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return drivable::test_support::counted_allocation(n, static_cast<std::size_t>(a), count_allocation);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

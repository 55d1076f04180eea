// Counting every malloc of the test process (operator new and Eigen both end there), to
// show that right-hand sides and kernels do not allocate. glibc lets an executable
// define malloc; a sanitizer's runtime owns malloc itself, so under AddressSanitizer
// (or any sanitizer that intercepts allocation) the counting and the tests
// that need it are compiled out. Include this in one translation unit only.
#pragma once

#include <cstddef>

// __SANITIZE_ADDRESS__ is GCC's; clang has __has_feature. Test GCC's first: some
// libraries define __has_feature(x) as 0 for compilers without it.
#if defined(__SANITIZE_ADDRESS__)
#elif defined(__clang__) && defined(__has_feature)
#if !__has_feature(address_sanitizer) && !__has_feature(memory_sanitizer)
#define OSSICLE_COUNT_MALLOC 1
#endif
#else
#define OSSICLE_COUNT_MALLOC 1
#endif

#ifdef OSSICLE_COUNT_MALLOC
extern "C" void* __libc_malloc(std::size_t);
static long malloc_count = 0;
extern "C" void* malloc(std::size_t size) {
  ++malloc_count;
  return __libc_malloc(size);
}
#endif

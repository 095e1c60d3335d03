// SPDX-License-Identifier: Apache-2.0
// Large fresh arrays on transparent huge pages: advised before they are first
// touched, they fault in one page per 2 MiB instead of one per 4 KiB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace cpc {

// Advises the whole 2 MiB blocks of [p, p + bytes) for transparent huge pages, before they are
// first touched: a 655k mesh's buffers otherwise fault in some 45,000 small pages.
inline void advise_huge(void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
    constexpr std::uintptr_t kBlock = std::uintptr_t(2) << 20;
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + kBlock - 1) & ~(kBlock - 1);
    const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kBlock - 1);
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

// Room for n values, on huge pages (see advise_huge): a 655k texture's sums and ln Q otherwise
// fault in 2,560 small pages.
template <class T, class A>
inline void reserve_huge(std::vector<T, A>& v, std::size_t n) {
    v.reserve(n);
    if (v.empty()) advise_huge(v.data(), sizeof(T) * n);
}

// n values, value-initialised, on huge pages.
template <class T>
std::vector<T> huge_vector(std::size_t n) {
    std::vector<T> v;
    reserve_huge(v, n);
    v.resize(n);
    return v;
}

}  // namespace cpc

// SPDX-License-Identifier: Apache-2.0
// Large fresh arrays on transparent huge pages: advised before they are first
// touched, they fault in one page per 2 MiB instead of one per 4 KiB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#include "util/default_init.hpp"
#include <cstdlib>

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

// Storage from a 2 MiB boundary, advised for huge pages: whole huge pages from its first byte,
// and aligned to cache lines (which kernels read rows of data as).
template <class T>
struct HugeAllocator {
    static constexpr std::size_t kBlock = std::size_t(2) << 20;
    using value_type = T;
    HugeAllocator() = default;
    template <class U>
    HugeAllocator(const HugeAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        void* p = ::operator new(sizeof(T) * n, std::align_val_t(kBlock));
        advise_huge(p, sizeof(T) * n);
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t(kBlock)); }
    friend bool operator==(const HugeAllocator&, const HugeAllocator&) { return true; }
    friend bool operator!=(const HugeAllocator&, const HugeAllocator&) { return false; }
};

// A vector on huge pages (HugeAllocator) whose resize() leaves trivial elements unwritten.
template <class T>
using HugeUninitVector = std::vector<T, DefaultInitAllocator<T, HugeAllocator<T>>>;

// Room for n values, on huge pages (see advise_huge): a 655k texture's sums and ln Q otherwise
// fault in 2,560 small pages.
template <class T, class A>
inline void reserve_huge(std::vector<T, A>& v, std::size_t n) {
    v.reserve(n);
    if (v.empty()) advise_huge(v.data(), sizeof(T) * n);
}

// n values on huge pages, unwritten: for arrays written whole before they are read (a zero
// fill first would touch every page on one thread, only to be overwritten).
template <class T>
UninitVector<T> huge_unwritten(std::size_t n) {
    UninitVector<T> v;
    reserve_huge(v, n);
    v.resize(n);
    return v;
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

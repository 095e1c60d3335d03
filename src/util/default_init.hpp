// SPDX-License-Identifier: Apache-2.0
// Vectors whose elements are left uninitialised by resize: for large buffers that parallel
// code writes in full, so that no thread zero-fills them first (and takes every page fault).
#pragma once

#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace cpc {

template <class T, class A = std::allocator<T>>
class DefaultInitAllocator : public A {
    using Traits = std::allocator_traits<A>;

public:
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U, typename Traits::template rebind_alloc<U>>;
    };
    using A::A;

    template <class U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible<U>::value) {
        ::new (static_cast<void*>(p)) U;  // default-initialised: trivial types keep whatever is there
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        Traits::construct(static_cast<A&>(*this), p, std::forward<Args>(args)...);
    }
};

// resize() leaves new elements of trivial types unwritten.
template <class T>
using UninitVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace cpc

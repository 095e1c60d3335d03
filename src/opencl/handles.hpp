// SPDX-License-Identifier: Apache-2.0
// OpenCL objects owned by RAII handles, and the engine's memory: buffers made
// (out-of-memory statuses as CPC_ERROR_OUT_OF_MEMORY), read, and filled in
// place through a mapping.
#pragma once

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "opencl/runtime.hpp"
#include "util/error.hpp"
#include "util/huge_pages.hpp"

namespace cpc::ocl {

using cpc::advise_huge;

template <class T, cl_int (*Release)(T)>
class Handle {
public:
    Handle() = default;
    explicit Handle(T h) : h_(h) {}
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle(Handle&& o) noexcept : h_(o.h_) { o.h_ = nullptr; }
    Handle& operator=(Handle&& o) noexcept {
        std::swap(h_, o.h_);
        return *this;
    }
    ~Handle() {
        if (h_) Release(h_);
    }
    T get() const { return h_; }

private:
    T h_ = nullptr;
};
using Context = Handle<cl_context, clReleaseContext>;
using Queue = Handle<cl_command_queue, clReleaseCommandQueue>;
using Program = Handle<cl_program, clReleaseProgram>;
using Kernel = Handle<cl_kernel, clReleaseKernel>;
using Buffer = Handle<cl_mem, clReleaseMemObject>;

// The context and queue the engine's buffers belong to.
struct Memory {
    cl_context context = nullptr;
    cl_command_queue queue = nullptr;
    cl_mem_flags fill_flags = CL_MEM_READ_ONLY;  // the mesh's buffers (Filling)
    // Oclgrind's uninitialized-value check (21.10) keeps a buffer's shadow at the extent of the
    // last host store into its slot, even one the buffer's predecessor there made: there, every
    // buffer is written whole by the host once, and zeroed by writes of whole buffers, not fills.
    bool whole_host_writes = false;

    Buffer buffer(cl_mem_flags flags, size_t size, void* host) const;
    // Zeros `size` bytes of b from `offset` (clEnqueueFillBuffer, or a host write where
    // whole_host_writes is set).
    void zero(const Buffer& b, size_t offset, size_t size) const;
    void read(const Buffer& b, void* dst, size_t size) const;
    // A new read-write buffer of `size` bytes for the kernels' own use, on huge pages where
    // buffers live in host memory (fill_flags): advised before anything touches it, it faults in
    // a 2 MiB page at a time (a 655k mesh's dense workers took 5,200 small-page faults on their
    // first fronts).  `huge`: the parts to advise, those the kernels touch whole (none given: all
    // of it); the rest faults in only where it is touched.
    struct Span {
        size_t offset, size;
    };
    Buffer scratch(size_t size, const std::vector<Span>& huge = {}) const;
    // The first `size` bytes of host memory of b, a CL_MEM_USE_HOST_PTR buffer, up to date with
    // the device's writes: a map and unmap, which copy nothing where the device works on that memory.
    void sync_to_host(const Buffer& b, size_t size) const;
};

// Maps the first `size` bytes of b (blocking); out of memory where a driver allocates lazily.
void* map_buffer(cl_command_queue queue, cl_mem b, cl_map_flags flags, size_t size);

// A new read-only buffer of `count` T, written in place through a mapping: on a CPU device
// that is the buffer's own memory, so the mesh is not staged in host vectors and copied
// (which faulted in twice the memory: most of the upload time at 10M vertices).
template <class T>
class Filling {
public:
    Filling(const Memory& memory, size_t count)
        : queue_(memory.queue), buffer_(memory.buffer(memory.fill_flags, sizeof(T) * count, nullptr)) {
        data_ = static_cast<T*>(map_buffer(queue_, buffer_.get(), CL_MAP_WRITE_INVALIDATE_REGION,
                                           std::max<size_t>(sizeof(T) * count, 4)));
        if (memory.fill_flags & CL_MEM_ALLOC_HOST_PTR) advise_huge(data_, sizeof(T) * count);  // the buffer's own memory
    }
    Filling(const Filling&) = delete;
    Filling& operator=(const Filling&) = delete;
    ~Filling() {
        if (data_) clEnqueueUnmapMemObject(queue_, buffer_.get(), data_, 0, nullptr, nullptr);
    }
    T* data() { return data_; }
    T& operator[](size_t i) { return data_[i]; }
    // The filled buffer, unmapped (kernels enqueued after it see the data).
    Buffer done() {
        T* p = data_;
        data_ = nullptr;
        check(clEnqueueUnmapMemObject(queue_, buffer_.get(), p, 0, nullptr, nullptr), "clEnqueueUnmapMemObject");
        return std::move(buffer_);
    }

private:
    cl_command_queue queue_;
    Buffer buffer_;
    T* data_ = nullptr;
};

}  // namespace cpc::ocl

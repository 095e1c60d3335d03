// SPDX-License-Identifier: Apache-2.0
#include "opencl/handles.hpp"

#include <vector>

namespace cpc::ocl {

void* map_buffer(cl_command_queue queue, cl_mem b, cl_map_flags flags, size_t size) {
    cl_int status = CL_SUCCESS;
    void* p = clEnqueueMapBuffer(queue, b, CL_TRUE, flags, 0, size, 0, nullptr, nullptr, &status);
    // Where a driver allocates lazily, this is where memory runs out.
    if (status == CL_MEM_OBJECT_ALLOCATION_FAILURE || status == CL_OUT_OF_HOST_MEMORY || status == CL_MAP_FAILURE)
        cpc::fail(CPC_ERROR_OUT_OF_MEMORY,
                  "mapping an OpenCL buffer of " + std::to_string(size) + " bytes: " + ocl::status_name(status));
    check(status, "clEnqueueMapBuffer");
    return p;
}

Buffer Memory::buffer(cl_mem_flags flags, size_t size, void* host) const {
    cl_int status = CL_SUCCESS;
    Buffer b(clCreateBuffer(context, flags, std::max<size_t>(size, 4), size ? host : nullptr, &status));
    if (status == CL_MEM_OBJECT_ALLOCATION_FAILURE || status == CL_OUT_OF_HOST_MEMORY ||
        status == CL_INVALID_BUFFER_SIZE)
        cpc::fail(CPC_ERROR_OUT_OF_MEMORY, "OpenCL buffer of " + std::to_string(size) + " bytes: " + ocl::status_name(status));
    check(status, "clCreateBuffer");
    if (whole_host_writes && !(size && host)) zero(b, 0, std::max<size_t>(size, 4));
    return b;
}

void Memory::zero(const Buffer& b, size_t offset, size_t size) const {
    if (size == 0) return;
    if (whole_host_writes) {
        const std::vector<unsigned char> zeros(size);
        check(clEnqueueWriteBuffer(queue, b.get(), CL_TRUE, offset, size, zeros.data(), 0, nullptr, nullptr),
              "clEnqueueWriteBuffer");
        return;
    }
    const cl_uint zero = 0;
    check(clEnqueueFillBuffer(queue, b.get(), &zero, sizeof zero, offset, size, 0, nullptr, nullptr),
          "clEnqueueFillBuffer");
}

Buffer Memory::scratch(size_t size, const std::vector<Span>& huge) const {
    if (!(fill_flags & CL_MEM_ALLOC_HOST_PTR) || whole_host_writes || size == 0)
        return buffer(CL_MEM_READ_WRITE, size, nullptr);
    Buffer b = buffer(CL_MEM_READ_WRITE | CL_MEM_ALLOC_HOST_PTR, size, nullptr);
    void* p = map_buffer(queue, b.get(), CL_MAP_WRITE_INVALIDATE_REGION, size);
    // The buffer's own memory, not yet touched.
    if (huge.empty()) advise_huge(p, size);
    for (const Span& span : huge) advise_huge(static_cast<char*>(p) + span.offset, span.size);
    check(clEnqueueUnmapMemObject(queue, b.get(), p, 0, nullptr, nullptr), "clEnqueueUnmapMemObject");
    return b;
}

void Memory::sync_to_host(const Buffer& b, size_t size) const {
    if (size == 0) return;
    void* p = map_buffer(queue, b.get(), CL_MAP_READ, size);
    check(clEnqueueUnmapMemObject(queue, b.get(), p, 0, nullptr, nullptr), "clEnqueueUnmapMemObject");
    check(clFinish(queue), "clFinish");
}

void Memory::read(const Buffer& b, void* dst, size_t size) const {
    if (size == 0) return;
    check(clEnqueueReadBuffer(queue, b.get(), CL_TRUE, 0, size, dst, 0, nullptr, nullptr),
          "clEnqueueReadBuffer");
}

}  // namespace cpc::ocl

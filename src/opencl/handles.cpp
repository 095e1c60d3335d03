// SPDX-License-Identifier: Apache-2.0
#include "opencl/handles.hpp"

#include <vector>

namespace cpc::ocl {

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

void Memory::read(const Buffer& b, void* dst, size_t size) const {
    if (size == 0) return;
    check(clEnqueueReadBuffer(queue, b.get(), CL_TRUE, 0, size, dst, 0, nullptr, nullptr),
          "clEnqueueReadBuffer");
}

}  // namespace cpc::ocl

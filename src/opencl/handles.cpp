// SPDX-License-Identifier: Apache-2.0
#include "opencl/handles.hpp"

namespace cpc::ocl {

Buffer Memory::buffer(cl_mem_flags flags, size_t size, void* host) const {
    cl_int status = CL_SUCCESS;
    Buffer b(clCreateBuffer(context, flags, std::max<size_t>(size, 4), size ? host : nullptr, &status));
    if (status == CL_MEM_OBJECT_ALLOCATION_FAILURE || status == CL_OUT_OF_HOST_MEMORY ||
        status == CL_INVALID_BUFFER_SIZE)
        cpc::fail(CPC_ERROR_OUT_OF_MEMORY, "OpenCL buffer of " + std::to_string(size) + " bytes: " + ocl::status_name(status));
    check(status, "clCreateBuffer");
    return b;
}

void Memory::read(const Buffer& b, void* dst, size_t size) const {
    if (size == 0) return;
    check(clEnqueueReadBuffer(queue, b.get(), CL_TRUE, 0, size, dst, 0, nullptr, nullptr),
          "clEnqueueReadBuffer");
}

}  // namespace cpc::ocl

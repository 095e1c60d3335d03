// SPDX-License-Identifier: Apache-2.0
#include "opencl/runtime.hpp"

#include "util/error.hpp"

namespace cpc::ocl {
namespace {

// An OpenCL info string: query(size, buffer, &size) is clGet*Info bound to an object and a name.
template <class Query>
std::string info_string(Query query) {
    size_t size = 0;
    if (query(0, nullptr, &size) != CL_SUCCESS || size == 0) return "";
    std::string s(size, '\0');
    query(size, s.data(), nullptr);
    s.resize(size - 1);
    return s;
}

std::string platform_string(cl_platform_id p, cl_platform_info what) {
    return info_string([&](size_t n, void* v, size_t* r) { return clGetPlatformInfo(p, what, n, v, r); });
}

std::string device_string(cl_device_id d, cl_device_info what) {
    return info_string([&](size_t n, void* v, size_t* r) { return clGetDeviceInfo(d, what, n, v, r); });
}

}  // namespace

const char* status_name(cl_int status) {
    switch (status) {
        case CL_SUCCESS: return "CL_SUCCESS";
        case CL_DEVICE_NOT_FOUND: return "CL_DEVICE_NOT_FOUND";
        case CL_DEVICE_NOT_AVAILABLE: return "CL_DEVICE_NOT_AVAILABLE";
        case CL_COMPILER_NOT_AVAILABLE: return "CL_COMPILER_NOT_AVAILABLE";
        case CL_MEM_OBJECT_ALLOCATION_FAILURE: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
        case CL_OUT_OF_RESOURCES: return "CL_OUT_OF_RESOURCES";
        case CL_OUT_OF_HOST_MEMORY: return "CL_OUT_OF_HOST_MEMORY";
        case CL_BUILD_PROGRAM_FAILURE: return "CL_BUILD_PROGRAM_FAILURE";
        case CL_INVALID_VALUE: return "CL_INVALID_VALUE";
        case CL_INVALID_DEVICE: return "CL_INVALID_DEVICE";
        case CL_INVALID_BINARY: return "CL_INVALID_BINARY";
        case CL_INVALID_BUILD_OPTIONS: return "CL_INVALID_BUILD_OPTIONS";
        case CL_INVALID_PROGRAM_EXECUTABLE: return "CL_INVALID_PROGRAM_EXECUTABLE";
        case CL_INVALID_KERNEL_NAME: return "CL_INVALID_KERNEL_NAME";
        case CL_INVALID_KERNEL_ARGS: return "CL_INVALID_KERNEL_ARGS";
        case CL_INVALID_ARG_INDEX: return "CL_INVALID_ARG_INDEX";
        case CL_INVALID_ARG_SIZE: return "CL_INVALID_ARG_SIZE";
        case CL_INVALID_WORK_GROUP_SIZE: return "CL_INVALID_WORK_GROUP_SIZE";
        case CL_INVALID_GLOBAL_WORK_SIZE: return "CL_INVALID_GLOBAL_WORK_SIZE";
        case CL_INVALID_BUFFER_SIZE: return "CL_INVALID_BUFFER_SIZE";
        case CL_INVALID_MEM_OBJECT: return "CL_INVALID_MEM_OBJECT";
        case CL_INVALID_COMMAND_QUEUE: return "CL_INVALID_COMMAND_QUEUE";
        case CL_INVALID_CONTEXT: return "CL_INVALID_CONTEXT";
        case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
        default: return "CL_ERROR_UNKNOWN";
    }
}

void check(cl_int status, const char* call) {
    if (status == CL_SUCCESS) return;
    const cpc_result code = (status == CL_OUT_OF_HOST_MEMORY) ? CPC_ERROR_OUT_OF_MEMORY : CPC_ERROR_DEVICE;
    fail(code, std::string(call) + " failed: " + status_name(status) + " (" + std::to_string(status) + ")");
}

std::vector<DeviceEntry> list_devices() {
    std::vector<DeviceEntry> out;
    cl_uint platforms = 0;
    if (clGetPlatformIDs(0, nullptr, &platforms) != CL_SUCCESS || platforms == 0) return out;
    std::vector<cl_platform_id> ids(platforms);
    if (clGetPlatformIDs(platforms, ids.data(), nullptr) != CL_SUCCESS) return out;
    for (cl_platform_id p : ids) {
        cl_uint devices = 0;
        if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &devices) != CL_SUCCESS || devices == 0) continue;
        std::vector<cl_device_id> dids(devices);
        if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, devices, dids.data(), nullptr) != CL_SUCCESS) continue;
        for (cl_device_id d : dids) {
            DeviceEntry e;
            e.platform = p;
            e.device = d;
            e.name = device_string(d, CL_DEVICE_NAME);
            e.vendor = device_string(d, CL_DEVICE_VENDOR);
            e.driver_version = device_string(d, CL_DRIVER_VERSION);
            e.platform_name = platform_string(p, CL_PLATFORM_NAME);
            e.platform_version = platform_string(p, CL_PLATFORM_VERSION);
            cl_device_type type = 0;
            clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof type, &type, nullptr);
            e.gpu = (type & CL_DEVICE_TYPE_GPU) != 0;
            const std::string ext = " " + device_string(d, CL_DEVICE_EXTENSIONS) + " ";
            auto has = [&](const char* name) { return ext.find(std::string(" ") + name + " ") != std::string::npos; };
            // 64-bit atomics are a feature the kernels use where present; doubles they need.
            e.int64_atomics = has("cl_khr_int64_base_atomics");
            cl_bool little = CL_TRUE;
            clGetDeviceInfo(d, CL_DEVICE_ENDIAN_LITTLE, sizeof little, &little, nullptr);
            e.little_endian = little != CL_FALSE;
            if (!has("cl_khr_fp64")) e.missing = "cl_khr_fp64";
            e.supported = e.missing.empty();
            out.push_back(e);
        }
    }
    return out;
}

void require_device(const std::vector<DeviceEntry>& devices, int index) {
    if (index < 0 || size_t(index) < devices.size()) return;
    fail(CPC_ERROR_NO_DEVICE, "OpenCL device " + std::to_string(index) + " does not exist (" +
                                  (devices.empty() ? std::string("none found: no OpenCL platform or device")
                                                   : std::to_string(devices.size()) + " found, numbered from 0") +
                                  ")");
}

DeviceEntry choose_device(int index) {
    const std::vector<DeviceEntry> devices = list_devices();
    require_device(devices, index);
    if (devices.empty()) fail(CPC_ERROR_NO_DEVICE, "no OpenCL platform or device found");
    if (index >= 0) {
        const DeviceEntry& e = devices[size_t(index)];
        if (!e.supported)
            fail(CPC_ERROR_UNSUPPORTED, "OpenCL device " + std::to_string(index) + " (" + e.name + ") lacks " + e.missing);
        return e;
    }
    for (const DeviceEntry& e : devices)
        if (e.gpu && e.supported) return e;
    for (const DeviceEntry& e : devices)
        if (e.supported) return e;
    fail(CPC_ERROR_NO_DEVICE, "no OpenCL device supports cl_khr_fp64");
}

}  // namespace cpc::ocl

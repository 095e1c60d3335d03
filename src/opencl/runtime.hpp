// SPDX-License-Identifier: Apache-2.0
// OpenCL platforms and devices: enumeration, the choice of a device, and the
// error convention (every failing call becomes cpc::Error(CPC_ERROR_DEVICE)
// naming the call and the OpenCL status).
#pragma once

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <string>
#include <vector>

namespace cpc::ocl {

struct DeviceEntry {
    cl_platform_id platform = nullptr;
    cl_device_id device = nullptr;
    std::string name, vendor, platform_name, platform_version, driver_version;
    bool gpu = false;
    bool supported = false;  // fp64
    std::string missing;     // why not supported
    bool int64_atomics = false;  // cl_khr_int64_base_atomics (else the kernels add in 32-bit halves)
    bool little_endian = true;
};

// Every device of every platform, in platform order; empty when there is no
// platform (no ICD installed) or the loader fails.
std::vector<DeviceEntry> list_devices();

// NO_DEVICE, naming the index and how many there are, when index >= 0 names no entry of devices.
void require_device(const std::vector<DeviceEntry>& devices, int index);

// index >= 0: that entry (NO_DEVICE if absent, UNSUPPORTED if it lacks what
// the kernels need); index < 0: the first supported GPU, else the first
// supported device.  Throws NO_DEVICE when there is none.
DeviceEntry choose_device(int index);

const char* status_name(cl_int status);
void check(cl_int status, const char* call);

}  // namespace cpc::ocl

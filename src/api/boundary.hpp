// SPDX-License-Identifier: Apache-2.0
// The C boundary: every exported function body sits between CPC_BEGIN and
// CPC_END, which turn cpc::Error, std::bad_alloc and anything else into a
// result code and a recorded message.  Nothing thrown crosses into C.
#pragma once

#include <cstring>
#include <new>
#include <string>

#include "api/handles.hpp"
#include "util/error.hpp"

namespace cpc::api {

// Records the failure for cpc_context_last_error and the callback; returns code.
cpc_result record_failure(cpc_context context, cpc_result code, const char* message);

// A caller struct of size `size` copied over defaults, reading no further
// than the caller's size; rejects sizes that cannot be a version of T.
template <class T>
T read_struct(const T* in, const T& defaults, const char* what) {
    if (!in) fail(CPC_ERROR_NULL_ARGUMENT, std::string(what) + " is NULL");
    if (in->size < sizeof(size_t) || in->size > 65536)
        fail(CPC_ERROR_STRUCT_SIZE, std::string(what) + "->size is " + std::to_string(in->size) +
                                        "; set it with the matching _init function");
    T out = defaults;
    std::memcpy(static_cast<void*>(&out), in, in->size < sizeof(T) ? in->size : sizeof(T));
    out.size = sizeof(T);
    return out;
}

// Writes `value` into the caller's struct as far as its size reaches.
template <class T>
void write_struct(T* out, const T& value, const char* what) {
    if (!out) fail(CPC_ERROR_NULL_ARGUMENT, std::string(what) + " is NULL");
    const size_t size = out->size;
    if (size < sizeof(size_t) || size > 65536)
        fail(CPC_ERROR_STRUCT_SIZE, std::string(what) + "->size is " + std::to_string(size) +
                                        "; set it with the matching _init function");
    std::memcpy(static_cast<void*>(out), &value, size < sizeof(T) ? size : sizeof(T));
    out->size = size;
}

// A yes/no option: anything but 0 or 1 is more likely a misplaced value than a choice.
inline void require_flag(int32_t value, const char* what) {
    if (value != 0 && value != 1)
        fail(CPC_ERROR_INVALID_PARAMETER, std::string(what) + " must be 0 or 1, not " + std::to_string(value));
}

template <class T>
void require_handle(const T* handle, const char* what) {
    if (!handle) fail(CPC_ERROR_NULL_ARGUMENT, std::string(what) + " is NULL");
}

// Copies count scalars value(i) into the caller's dst as float or double
// (cpc_scalar_type), after checking the type and that capacity holds them;
// `unit` and `owner` name them in the message ("values", "the field").
template <class Value>
void write_scalars(int32_t type, void* dst, size_t capacity, size_t count, const char* unit, const char* owner,
                   Value&& value) {
    if (type != CPC_SCALAR_FLOAT32 && type != CPC_SCALAR_FLOAT64)
        fail(CPC_ERROR_INVALID_PARAMETER, "type must be CPC_SCALAR_FLOAT32 or CPC_SCALAR_FLOAT64");
    if (capacity < count)
        fail(CPC_ERROR_BUFFER_TOO_SMALL, "buffer holds " + std::to_string(capacity) + " " + unit + ", " + owner +
                                             " has " + std::to_string(count));
    for (size_t i = 0; i < count; ++i) {
        const double x = value(i);
        if (type == CPC_SCALAR_FLOAT32)
            static_cast<float*>(dst)[i] = float(x);
        else
            static_cast<double*>(dst)[i] = x;
    }
}

// A size-first struct with every field zero and its size set: where every _init's
// defaults and every _get_info's answer start.
template <class T>
T sized() {
    T s{};
    s.size = sizeof(T);
    return s;
}

template <class T>
void destroy_handle(T** handle, const char* what) {
    require_handle(handle, what);
    delete *handle;
    *handle = nullptr;
}

}  // namespace cpc::api

#define CPC_BEGIN try {
#define CPC_END(context)                                                                 \
    }                                                                                    \
    catch (const cpc::Error& e) {                                                        \
        return cpc::api::record_failure(context, e.code(), e.what());                    \
    }                                                                                    \
    catch (const std::bad_alloc&) {                                                      \
        return cpc::api::record_failure(context, CPC_ERROR_OUT_OF_MEMORY, "out of memory"); \
    }                                                                                    \
    catch (const std::exception& e) {                                                    \
        return cpc::api::record_failure(context, CPC_ERROR_INTERNAL, e.what());          \
    }                                                                                    \
    catch (...) {                                                                        \
        return cpc::api::record_failure(context, CPC_ERROR_INTERNAL, "unknown internal error"); \
    }                                                                                    \
    return CPC_SUCCESS;

namespace cpc::api {

// The whole body of an _init function: *out = defaults (made from sized<T>()).  The
// library's own code, compiled with this header, always has the full size.
template <class T>
cpc_result init_struct(T* out, const T& defaults, const char* what) {
    CPC_BEGIN
    require_handle(out, what);
    *out = defaults;
    CPC_END(nullptr)
}

// The whole body of a _get_info-style function on a handle: the answer `make()` builds,
// written as far as the caller's size reaches.
template <class Handle, class T, class Make>
cpc_result get_struct(const Handle* handle, const char* handle_name, T* out, const char* what, Make&& make) {
    CPC_BEGIN
    require_handle(handle, handle_name);
    write_struct(out, make(), what);
    CPC_END(nullptr)
}

}  // namespace cpc::api

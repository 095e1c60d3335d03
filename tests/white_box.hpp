// SPDX-License-Identifier: Apache-2.0
// Helpers of the white-box tests only, which link the modules they test: the
// black-box tests see the library through cpc.h alone.
#pragma once

#include <functional>

#include "cpc.h"
#include "util/error.hpp"

namespace cpc_test {

// The result code f throws as cpc::Error, or CPC_SUCCESS.
inline cpc_result code_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const cpc::Error& e) {
        return e.code();
    }
    return CPC_SUCCESS;
}

}  // namespace cpc_test

// SPDX-License-Identifier: Apache-2.0
// The one exception type inner modules throw: a public result code and a
// message naming the problem.  Only src/api turns it into a cpc_result.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "cpc.h"

namespace cpc {

class Error : public std::runtime_error {
public:
    Error(cpc_result code, const std::string& message) : std::runtime_error(message), code_(code) {}
    cpc_result code() const noexcept { return code_; }

private:
    cpc_result code_;
};

[[noreturn]] inline void fail(cpc_result code, const std::string& message) { throw Error(code, message); }

}  // namespace cpc

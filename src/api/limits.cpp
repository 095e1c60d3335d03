// SPDX-License-Identifier: Apache-2.0
#include "api/limits.hpp"

#include <cstdio>

#include "util/error.hpp"

namespace cpc::api {

namespace {

std::string mebibytes(double bytes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.0f MiB", bytes / 1048576.0);
    return text;
}

}  // namespace

void require_memory(double bytes, uint64_t limit, const std::string& what, const char* field) {
    if (bytes <= double(limit)) return;
    cpc::fail(CPC_ERROR_TOO_MUCH_WORK, what + " needs about " + mebibytes(bytes) + " of memory, above the limit of " +
                                           mebibytes(double(limit)) + " (lower the size, or raise " + field + ")");
}

}  // namespace cpc::api

// SPDX-License-Identifier: Apache-2.0
// The tools' JSON as text, indented by two.  A path need not be UTF-8 (a Latin-1 name from an
// archive): its bad bytes become U+FFFD, where dump's default threw after the outputs were
// written, and printed no JSON.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace json_text {

inline std::string dump(const nlohmann::json& j) {
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace json_text

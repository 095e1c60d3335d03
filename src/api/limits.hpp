// SPDX-License-Identifier: Apache-2.0
// Memory the image calls will take, estimated from their sizes before any
// work, and refused above the caller's limit (CPC_ERROR_TOO_MUCH_WORK).
#pragma once

#include <cstdint>
#include <string>

namespace cpc::api {

// Bytes per texel of an atlas with one image baked on it and written as EXR: the texel map
// (owner 4, barycentrics 8, inside 1, texel lists 4), the baked ln Q and state (5) and the
// EXR's rows; peak RSS measured 29 (README, "Limits").
constexpr double kAtlasBytesPerTexel = 32.0;
// Bytes per preview pixel: the RGB image (3) and the PNG encoder's rows; measured 3.1 to 3.9.
constexpr double kPreviewBytesPerPixel = 5.0;
// Bytes of a preview whatever its size: the renderer's threads and the encoder's state; a run of
// the reference engine measured 2 to 3 MiB above the pixels' part at 256^2 to 1024^2.
constexpr double kPreviewFixedBytes = 4.0 * 1048576;

constexpr uint64_t kDefaultMaxMemory = uint64_t(1) << 32;

// Throws TOO_MUCH_WORK naming what needs the memory, the estimate and the limit's field.
void require_memory(double bytes, uint64_t limit, const std::string& what, const char* field);

}  // namespace cpc::api

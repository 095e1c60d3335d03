// SPDX-License-Identifier: Apache-2.0
// 8-bit RGB PNG through libpng, written atomically (io/atomic_file.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cpc {

// rgb: 3 bytes per pixel, rows top to bottom.  Throws cpc::Error(NULL_ARGUMENT)
// without pixels, (INVALID_PARAMETER) on a size that is not positive, and
// (FILE_WRITE) naming the path and the problem when writing fails; the target
// is then untouched.
void write_png(const std::string& path, const uint8_t* rgb, int width, int height);

// As above, with the pixels made while earlier rows are compressed: ready(y) returns once row y
// and those above it hold their pixels.  ready must not throw.
void write_png(const std::string& path, const uint8_t* rgb, int width, int height,
               const std::function<void(int row)>& ready);

// The PNG file's bytes of 1 (grey) or 3 (RGB) channels of 8 or 16 bits (16: uint16_t samples in
// the machine's order), rows top to bottom; `what` names it in errors, which are as above.
std::vector<uint8_t> encode_png(const uint8_t* pixels, int width, int height, int channels, int depth,
                                const std::string& what);

}  // namespace cpc

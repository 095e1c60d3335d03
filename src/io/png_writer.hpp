// SPDX-License-Identifier: Apache-2.0
// 8-bit RGB PNG through libpng, written atomically (io/atomic_file.hpp); the image data
// deflated in bands of rows on all threads, the same bytes on any thread count.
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

// Row y's bytes into `row` (a row's worth); called for any row, from several threads at once.
using PngRows = std::function<void(int y, uint8_t* row)>;

// As write_png, with the rows made as they are compressed (each once, the row above a band's
// first twice): no image of them is held.
void write_png_rows(const std::string& path, const PngRows& rgb_rows, int width, int height);

// The PNG file's bytes of 1 (grey) or 3 (RGB) channels of 8 or 16 bits (16: uint16_t samples in
// the machine's order), rows top to bottom; `what` names it in errors, which are as above.
std::vector<uint8_t> encode_png(const uint8_t* pixels, int width, int height, int channels, int depth,
                                const std::string& what);

}  // namespace cpc

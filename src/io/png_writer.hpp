// SPDX-License-Identifier: Apache-2.0
// 8-bit RGB PNG through libpng, written atomically (io/atomic_file.hpp).
#pragma once

#include <cstdint>
#include <string>

namespace cpc {

// rgb: 3 bytes per pixel, rows top to bottom.  Throws cpc::Error(NULL_ARGUMENT)
// without pixels, (INVALID_PARAMETER) on a size that is not positive, and
// (FILE_WRITE) naming the path and the problem when writing fails; the target
// is then untouched.
void write_png(const std::string& path, const uint8_t* rgb, int width, int height);

}  // namespace cpc

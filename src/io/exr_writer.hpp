// SPDX-License-Identifier: Apache-2.0
// EXR atlases through OpenEXR's core library: named float channels, float32 or half, ZIP
// compressed (by libdeflate, on `threads` threads; 0: all) or not at all, written atomically
// (io/atomic_file.hpp).  The bytes do not depend on the thread count.
#pragma once

#include <string>
#include <vector>

namespace cpc {

enum class ExrCompression {
    kNone,  // scanlines as they are: one a chunk
    kZip    // OpenEXR's ZIP: blocks of 16 scanlines, deflated
};

struct ExrChannel {
    std::string name;    // "Y", "lnq", "R", "G", "B", ...
    const float* data;   // width * height values, rows top to bottom
    // The file holds float(exp(data)) (Q from ln Q), made row by row as the chunks are packed:
    // no image of Q is held.
    bool exp = false;
};

// Channels are stored in OpenEXR's order (sorted by name).  Throws
// cpc::Error(INVALID_PARAMETER) on a size that is not positive, no channels, a
// channel without name or data or a name given twice, and
// cpc::Error(FILE_WRITE) naming the path and the problem when writing fails;
// the target is then untouched.
void write_exr(const std::string& path, int width, int height, const std::vector<ExrChannel>& channels,
               bool half_float, int threads = 0, ExrCompression compression = ExrCompression::kZip);

}  // namespace cpc

// SPDX-License-Identifier: Apache-2.0
// Shared helpers of the tests: where the real scans are, a suite of meshes
// with known defects, and PLY files read back (through the library's reader) to check what we write.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cpc.h"

namespace cpc_test {

// ../shared/meshes/<name>, or "" when the folder is absent (the test then skips).
std::string shared_mesh(const std::string& name);

// A test that cannot run its subject (no shared mesh, no OpenCL device) says why and returns;
// where CPC_REQUIRE_ALL is set (as .ci/run sets it) that is a failure instead, so a run that
// lacks what the suite needs is never green.
void cannot_run(const std::string& reason);

// Makes writes past `bytes` fail (EFBIG rather than a signal) while in scope,
// as a full disk would, so a writer meets a failure halfway through its file.
class FileSizeLimit {
public:
    explicit FileSizeLimit(unsigned long bytes);
    ~FileSizeLimit();
    FileSizeLimit(const FileSizeLimit&) = delete;
    FileSizeLimit& operator=(const FileSizeLimit&) = delete;

private:
    unsigned long saved_cur_ = 0;
    void (*previous_)(int) = nullptr;
};

// A context on the reference engine (threads 0: all), for tests that need no device;
// cpc_context_destroy it.
cpc_context reference_context(int threads = 0);

// A fresh empty folder under the system temp directory.
std::string temp_dir(const std::string& tag);

void write_text(const std::string& path, const std::string& text);

struct Ply {
    bool binary = false;
    std::vector<std::string> vertex_properties;  // in order
    std::size_t vertices = 0, faces = 0;
    std::vector<std::vector<double>> vertex_values;  // per vertex, per property
    std::vector<std::vector<int64_t>> face_indices;
};

// A PLY file as laid out (format, vertex scalars in order, faces as listed), read by the
// library's own PLY reader (support_ply.cpp).  Throws std::runtime_error on anything malformed.
Ply read_ply(const std::string& path);

// A box [0, sx] x [0, sy] x [0, sz], two outward-facing triangles per side:
// positions (xyz per vertex) and triangles (three indices each).
struct BoxMesh {
    std::vector<double> positions;
    std::vector<uint32_t> triangles;
};
BoxMesh box_mesh(double sx, double sy, double sz);

}  // namespace cpc_test

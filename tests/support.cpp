// SPDX-License-Identifier: Apache-2.0
#include "support.hpp"

#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <csignal>

#include <sys/resource.h>
#include <unistd.h>

namespace cpc_test {

FileSizeLimit::FileSizeLimit(unsigned long bytes) {
    rlimit limit{};
    ::getrlimit(RLIMIT_FSIZE, &limit);
    saved_cur_ = limit.rlim_cur;
    previous_ = std::signal(SIGXFSZ, SIG_IGN);
    limit.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &limit);
}

FileSizeLimit::~FileSizeLimit() {
    rlimit limit{};
    ::getrlimit(RLIMIT_FSIZE, &limit);
    limit.rlim_cur = saved_cur_;
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::signal(SIGXFSZ, previous_);
}

std::string shared_mesh(const std::string& name) {
    const std::filesystem::path p = std::filesystem::path(CPC_SHARED_MESHES) / name;
    return std::filesystem::exists(p) ? p.string() : std::string();
}

void cannot_run(const std::string& reason) {
    const char* required = std::getenv("CPC_REQUIRE_ALL");
    if (required && *required && std::strcmp(required, "0") != 0) FAIL("cannot run: " << reason);
    WARN("skipped: " << reason);
}

std::string temp_dir(const std::string& tag) {
    static std::atomic<int> counter{0};
    const auto p = std::filesystem::temp_directory_path() /
                   ("cpc-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p.string();
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + path);
}

cpc_context reference_context(int threads) {
    cpc_context_options o;
    cpc_context_options_init(&o);
    o.engine = CPC_ENGINE_REFERENCE;
    o.threads = threads;
    cpc_context ctx = nullptr;
    if (cpc_context_create(&o, &ctx) != CPC_SUCCESS) throw std::runtime_error(cpc_last_error());
    return ctx;
}

BoxMesh box_mesh(double sx, double sy, double sz) {
    BoxMesh b;
    for (int i = 0; i < 8; ++i) b.positions.insert(b.positions.end(), {sx * (i & 1), sy * ((i >> 1) & 1), sz * ((i >> 2) & 1)});
    b.triangles = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                   2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
    return b;
}

}  // namespace cpc_test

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

namespace {
std::size_t size_of(const std::string& type) {
    if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
    if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
    if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" ||
        type == "float32")
        return 4;
    if (type == "double" || type == "float64") return 8;
    throw std::runtime_error("unknown PLY type " + type);
}

double read_binary(std::istream& in, const std::string& type) {
    unsigned char b[8];
    const std::size_t n = size_of(type);
    in.read(reinterpret_cast<char*>(b), std::streamsize(n));
    if (!in) throw std::runtime_error("PLY body truncated");
    if (type == "uchar" || type == "uint8") return b[0];
    if (type == "char" || type == "int8") return int8_t(b[0]);
    if (type == "int" || type == "int32") { int32_t v; std::memcpy(&v, b, 4); return v; }
    if (type == "uint" || type == "uint32") { uint32_t v; std::memcpy(&v, b, 4); return v; }
    if (type == "float" || type == "float32") { float v; std::memcpy(&v, b, 4); return v; }
    if (type == "double" || type == "float64") { double v; std::memcpy(&v, b, 8); return v; }
    throw std::runtime_error("unsupported PLY type " + type);
}
}  // namespace

Ply read_ply(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + path);
    Ply ply;
    std::string line, element, count_type, index_type;
    std::vector<std::string> types;
    std::getline(in, line);
    if (line != "ply") throw std::runtime_error("not a PLY file");
    while (std::getline(in, line)) {
        std::istringstream s(line);
        std::string word;
        s >> word;
        if (word == "format") {
            std::string f;
            s >> f;
            ply.binary = f == "binary_little_endian";
            if (!ply.binary && f != "ascii") throw std::runtime_error("unsupported format " + f);
        } else if (word == "element") {
            std::size_t n;
            s >> element >> n;
            (element == "vertex" ? ply.vertices : ply.faces) = n;
        } else if (word == "property") {
            std::string type, name;
            s >> type;
            if (type == "list") {
                s >> count_type >> index_type >> name;
            } else {
                s >> name;
                if (element == "vertex") ply.vertex_properties.push_back(name), types.push_back(type);
            }
        } else if (word == "end_header") {
            break;
        }
    }
    for (std::size_t v = 0; v < ply.vertices; ++v) {
        std::vector<double> row(types.size());
        for (std::size_t k = 0; k < types.size(); ++k) {
            if (ply.binary)
                row[k] = read_binary(in, types[k]);
            else if (!(in >> row[k]))
                throw std::runtime_error("PLY vertex data truncated");
        }
        ply.vertex_values.push_back(std::move(row));
    }
    for (std::size_t f = 0; f < ply.faces; ++f) {
        double count = 0;
        if (ply.binary)
            count = read_binary(in, count_type);
        else if (!(in >> count))
            throw std::runtime_error("PLY face data truncated");
        std::vector<int64_t> idx(static_cast<std::size_t>(count));
        for (auto& i : idx) {
            double x = 0;
            if (ply.binary)
                x = read_binary(in, index_type);
            else if (!(in >> x))
                throw std::runtime_error("PLY face data truncated");
            i = int64_t(x);
        }
        ply.face_indices.push_back(std::move(idx));
    }
    return ply;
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

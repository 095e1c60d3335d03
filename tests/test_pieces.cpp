// SPDX-License-Identifier: Apache-2.0
// One texture made in pieces, as several devices, processes or machines make
// it: shares of the multipliers and blocks of the mesh whose fixed-point sums
// add up, bit for bit, to the texture of one cpc_field_synthesize.
#include <catch2/catch.hpp>

#include <cpc.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <iterator>
#include <string>
#include <vector>

#include "support.hpp"

namespace {

struct Owned {
    cpc_context ctx = nullptr;
    cpc_mesh mesh = nullptr;
    explicit Owned(int32_t engine = CPC_ENGINE_REFERENCE) {
        cpc_context_options o;
        cpc_context_options_init(&o);
        o.engine = engine;
        REQUIRE(cpc_context_create(&o, &ctx) == CPC_SUCCESS);
        REQUIRE(cpc_mesh_create_torus(ctx, 1.0, 0.4, 96, 40, &mesh) == CPC_SUCCESS);
    }
    ~Owned() {
        cpc_mesh_destroy(&mesh);
        cpc_context_destroy(&ctx);
    }
};

size_t vertex_count(cpc_mesh mesh) {
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
    return info.vertex_count;
}

std::vector<double> log_q(cpc_field field) {
    size_t n = 0;
    REQUIRE(cpc_field_get_vertex_count(field, &n) == CPC_SUCCESS);
    std::vector<double> out(n);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, out.data(), n) == CPC_SUCCESS);
    return out;
}

// ln Q of one cpc_field_synthesize.
std::vector<double> whole_texture(cpc_context ctx, cpc_mesh mesh, const cpc_params& p) {
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS);
    std::vector<double> out = log_q(field);
    cpc_field_destroy(&field);
    return out;
}

// ln Q from sums, through cpc_field_create_from_sums.
std::vector<double> texture_of(cpc_mesh mesh, const cpc_params& p, const std::vector<int64_t>& sums) {
    cpc_field field = nullptr;
    REQUIRE(cpc_field_create_from_sums(mesh, &p, sums.data(), sums.size(), &field) == CPC_SUCCESS);
    std::vector<double> out = log_q(field);
    cpc_field_destroy(&field);
    return out;
}

cpc_params small_params() {
    cpc_params p;
    cpc_params_init(&p);
    p.L = 0.08;  // of the bounding box diagonal: blocks with their halos stay well below the whole
    return p;
}

// Every block's sums added into the whole mesh's vertices.
std::vector<int64_t> sums_of_blocks(cpc_context ctx, cpc_mesh whole, const cpc_params& p, uint32_t count,
                                    double halo, const std::vector<double>* whole_c_map = nullptr) {
    std::vector<int64_t> total(vertex_count(whole), 0);
    std::vector<uint32_t> owned_times(total.size(), 0);
    for (uint32_t b = 0; b < count; ++b) {
        cpc_block_desc d;
        REQUIRE(cpc_block_desc_init(&d) == CPC_SUCCESS);
        d.index = b;
        d.count = count;
        d.halo = halo;
        cpc_mesh block = nullptr;
        REQUIRE(cpc_mesh_create_block(whole, &d, &block) == CPC_SUCCESS);
        const size_t n = vertex_count(block);
        std::vector<uint32_t> index(n), owner(n);
        REQUIRE(cpc_mesh_get_block_vertices(block, index.data(), owner.data(), n) == CPC_SUCCESS);
        cpc_params mine = p;
        std::vector<double> c_map;
        if (whole_c_map) {  // a map of the whole mesh, read at the block's vertices
            for (uint32_t v : index) c_map.push_back((*whole_c_map)[v]);
            mine.c_map = c_map.data();
            mine.map_length = n;
        }
        std::vector<int64_t> sums(n, 0);
        REQUIRE(cpc_field_synthesize_share(ctx, block, &mine, 0, 1, sums.data(), n, nullptr) == CPC_SUCCESS);
        for (size_t v = 0; v < n; ++v) {
            total[index[v]] += sums[v];
            owned_times[index[v]] += owner[v] == b;
        }
        cpc_mesh_destroy(&block);
    }
    CHECK(std::all_of(owned_times.begin(), owned_times.end(), [](uint32_t k) { return k == 1; }));
    return total;
}

// A factor of c from 0.5 to 2 along x.
std::vector<double> c_map_along_x(cpc_mesh mesh) {
    std::vector<double> map(vertex_count(mesh));
    cpc_map_desc md;
    cpc_map_desc_init(&md);
    md.axis = 0;
    md.low = 0.5;
    md.high = 2.0;
    REQUIRE(cpc_mesh_make_map(mesh, &md, map.data(), map.size()) == CPC_SUCCESS);
    return map;
}

double reach(cpc_mesh mesh, const cpc_params& p) {
    double r = 0;
    REQUIRE(cpc_params_get_reach(&p, mesh, &r) == CPC_SUCCESS);
    return r;
}

// check(owned, params, texture of one cpc_field_synthesize) for each metric and kind of centres,
// on each of the engines this machine has.
template <class Check>
void over_workloads(std::initializer_list<int32_t> engines, std::initializer_list<int32_t> metrics, Check&& check) {
    for (const int32_t engine : engines) {
        cpc_context probe = nullptr;
        cpc_context_options po;
        cpc_context_options_init(&po);
        po.engine = engine;
        if (cpc_context_create(&po, &probe) != CPC_SUCCESS) {
            cpc_test::cannot_run("no OpenCL device for engine " + std::to_string(engine));
            continue;
        }
        cpc_context_destroy(&probe);
        const Owned o(engine);
        for (const int32_t metric : metrics)
            for (const int32_t centres : {CPC_CENTRES_VERTEX, CPC_CENTRES_SURFACE}) {
                cpc_params p = small_params();
                p.metric = metric;
                p.centres = centres;
                INFO("engine " << engine << ", metric " << metric << ", centres " << centres);
                check(o, p, whole_texture(o.ctx, o.mesh, p));
            }
    }
}

}  // namespace

TEST_CASE("shares of the multipliers add up to the texture bit for bit", "[api][pieces]") {
    over_workloads({CPC_ENGINE_REFERENCE, CPC_ENGINE_AUTO}, {CPC_METRIC_GRAPH, CPC_METRIC_FMM},
                   [](const Owned& o, const cpc_params& p, const std::vector<double>& want) {
                       for (const uint32_t count : {1u, 2u, 3u, 7u}) {
                           INFO(count << " shares");
                           std::vector<int64_t> sums(want.size(), 0);
                           for (uint32_t s = 0; s < count; ++s)  // accumulated in one buffer, in any order
                               REQUIRE(cpc_field_synthesize_share(o.ctx, o.mesh, &p, count - 1 - s, count, sums.data(),
                                                            sums.size(), nullptr) == CPC_SUCCESS);
                           CHECK(texture_of(o.mesh, p, sums) == want);
                       }
                   });
}

TEST_CASE("each share holds its part of the work", "[api][pieces]") {
    Owned o;
    const cpc_params p = small_params();
    const size_t n = vertex_count(o.mesh);
    std::vector<int64_t> one(n, 0), two(n, 0);
    cpc_field_report first, second, whole;
    cpc_field_report_init(&first);
    cpc_field_report_init(&second);
    cpc_field_report_init(&whole);
    REQUIRE(cpc_field_synthesize_share(o.ctx, o.mesh, &p, 0, 2, one.data(), n, &first) == CPC_SUCCESS);
    REQUIRE(cpc_field_synthesize_share(o.ctx, o.mesh, &p, 1, 2, two.data(), n, &second) == CPC_SUCCESS);
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(o.ctx, o.mesh, &p, &field) == CPC_SUCCESS);
    REQUIRE(cpc_field_get_report(field, &whole) == CPC_SUCCESS);
    cpc_field_destroy(&field);
    // The reports count each share's work, which adds up to the whole's, in about equal halves.
    CHECK(first.multipliers + second.multipliers == whole.multipliers);
    CHECK(first.vertex_updates + second.vertex_updates == whole.vertex_updates);
    CHECK(double(first.vertex_updates) == Approx(double(whole.vertex_updates) / 2).epsilon(0.15));
    CHECK(first.K == whole.K);
    CHECK(std::string(first.engine) == std::string(whole.engine));
    cpc_field_report unsized;
    unsized.size = 0;
    CHECK(cpc_field_synthesize_share(o.ctx, o.mesh, &p, 0, 2, one.data(), n, &unsized) == CPC_ERROR_STRUCT_SIZE);
    // Shares are runs of centres: each half of the torus is mostly one share's.
    const auto touched = [](const std::vector<int64_t>& s) {
        return double(std::count_if(s.begin(), s.end(), [](int64_t x) { return x != 0; })) / double(s.size());
    };
    CHECK(touched(one) > 0.3);
    CHECK(touched(two) > 0.3);
    CHECK(touched(one) < 0.8);
    CHECK(touched(two) < 0.8);
}

TEST_CASE("blocks of the mesh with halos as wide as the reach give the whole texture", "[api][pieces][blocks]") {
    // AUTO runs graph fronts on the OpenCL kernels where there is a device, OPENCL all metrics.
    over_workloads({CPC_ENGINE_REFERENCE, CPC_ENGINE_AUTO, CPC_ENGINE_OPENCL},
                   {CPC_METRIC_GRAPH, CPC_METRIC_FMM, CPC_METRIC_EUCLIDEAN},
                   [](const Owned& o, const cpc_params& p, const std::vector<double>& want) {
                       for (const uint32_t count : {1u, 2u, 3u, 4u}) {
                           INFO(count << " blocks");
                           CHECK(texture_of(o.mesh, p, sums_of_blocks(o.ctx, o.mesh, p, count, reach(o.mesh, p))) ==
                                 want);
                       }
                   });
}

TEST_CASE("maps, oriented patterns and the curvature-adapted density split into shares and blocks",
          "[api][pieces][blocks]") {
    Owned o;
    const size_t n = vertex_count(o.mesh);
    cpc_params p = small_params();
    std::vector<double> cmap = c_map_along_x(o.mesh);
    const std::vector<double>* block_map = nullptr;  // blocks read the whole mesh's map at their vertices
    SECTION("maps") {
        p.c_map = cmap.data();
        p.map_length = n;
        block_map = &cmap;
    }
    SECTION("orientation") {
        p.anisotropy = 2.5;
        cpc_params round = p;
        round.anisotropy = 1.0;
        CHECK(reach(o.mesh, p) == Approx(std::sqrt(2.5) * reach(o.mesh, round)));
    }
    SECTION("curvature-adapted density") {
        p.curvature_density = 1;  // curvature of a block's owned vertices is the whole mesh's
    }
    const std::vector<double> want = whole_texture(o.ctx, o.mesh, p);
    std::vector<int64_t> sums(n, 0);
    for (uint32_t s = 0; s < 3; ++s)
        REQUIRE(cpc_field_synthesize_share(o.ctx, o.mesh, &p, s, 3, sums.data(), n, nullptr) == CPC_SUCCESS);
    CHECK(texture_of(o.mesh, p, sums) == want);
    CHECK(texture_of(o.mesh, p, sums_of_blocks(o.ctx, o.mesh, p, 3, reach(o.mesh, p), block_map)) == want);
}

TEST_CASE("a halo narrower than the reach is refused, naming both", "[api][pieces][blocks][misuse]") {
    Owned o;
    const cpc_params p = small_params();
    cpc_block_desc d;
    cpc_block_desc_init(&d);
    d.index = 1;
    d.count = 2;
    d.halo = 0.9 * reach(o.mesh, p);
    cpc_mesh block = nullptr;
    REQUIRE(cpc_mesh_create_block(o.mesh, &d, &block) == CPC_SUCCESS);
    const size_t n = vertex_count(block);
    std::vector<int64_t> sums(n, 0);
    CHECK(cpc_field_synthesize_share(o.ctx, block, &p, 0, 1, sums.data(), n, nullptr) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_context_last_error(o.ctx)), Catch::Contains("halo") && Catch::Contains("reach"));
    CHECK(std::all_of(sums.begin(), sums.end(), [](int64_t x) { return x == 0; }));
    cpc_field field = nullptr;
    CHECK(cpc_field_synthesize(o.ctx, block, &p, &field) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(field == nullptr);
    // A block is not cut again, and the desc is checked.
    cpc_mesh again = nullptr;
    CHECK(cpc_mesh_create_block(block, &d, &again) == CPC_ERROR_INVALID_PARAMETER);
    cpc_mesh_destroy(&block);
    d.index = 2;
    CHECK(cpc_mesh_create_block(o.mesh, &d, &block) == CPC_ERROR_INVALID_PARAMETER);
    d.index = 0;
    d.count = 0;
    CHECK(cpc_mesh_create_block(o.mesh, &d, &block) == CPC_ERROR_INVALID_PARAMETER);
    d.count = 2;
    d.halo = std::nan("");
    CHECK(cpc_mesh_create_block(o.mesh, &d, &block) == CPC_ERROR_INVALID_PARAMETER);
    d.halo = -1;
    CHECK(cpc_mesh_create_block(o.mesh, &d, &block) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(block == nullptr);
}

TEST_CASE("blocks own every vertex once, balanced by area, and hold their halo", "[api][blocks]") {
    Owned o;
    // A regular grid: equal areas per vertex but along the border, so equal areas are equal counts.
    cpc_mesh_destroy(&o.mesh);
    REQUIRE(cpc_mesh_create_grid(o.ctx, 3.0, 2.0, 120, 80, 0.0, 0, 1, &o.mesh) == CPC_SUCCESS);
    const size_t whole = vertex_count(o.mesh);
    cpc_block_info info;
    REQUIRE(cpc_block_info_init(&info) == CPC_SUCCESS);
    REQUIRE(cpc_mesh_get_block_info(o.mesh, &info) == CPC_SUCCESS);
    CHECK(info.is_block == 0);
    CHECK(info.count == 1);
    CHECK(info.owned_vertex_count == whole);
    for (const uint32_t count : {2u, 3u, 4u}) {
        size_t owned = 0;
        for (uint32_t b = 0; b < count; ++b) {
            cpc_block_desc d;
            cpc_block_desc_init(&d);
            d.index = b;
            d.count = count;
            d.halo = 0.1;
            cpc_mesh block = nullptr;
            REQUIRE(cpc_mesh_create_block(o.mesh, &d, &block) == CPC_SUCCESS);
            REQUIRE(cpc_mesh_get_block_info(block, &info) == CPC_SUCCESS);
            CHECK(info.is_block == 1);
            CHECK(info.index == b);
            CHECK(info.count == count);
            CHECK(info.halo == 0.1);
            CHECK(info.whole_vertex_count == whole);
            CHECK(info.owned_vertex_count + info.halo_vertex_count == vertex_count(block));
            CHECK(info.halo_vertex_count > 0);
            CHECK(double(info.owned_vertex_count) == Approx(double(whole) / count).epsilon(0.03));
            owned += info.owned_vertex_count;
            std::vector<uint32_t> index(vertex_count(block));
            CHECK(cpc_mesh_get_block_vertices(block, index.data(), nullptr, index.size() - 1) ==
                  CPC_ERROR_BUFFER_TOO_SMALL);
            REQUIRE(cpc_mesh_get_block_vertices(block, index.data(), nullptr, index.size()) == CPC_SUCCESS);
            CHECK(std::is_sorted(index.begin(), index.end()));  // the whole mesh's order
            cpc_mesh_destroy(&block);
        }
        CHECK(owned == whole);
    }
}

TEST_CASE("shares and sums refuse what does not fit", "[api][pieces][misuse]") {
    Owned o;
    const cpc_params p = small_params();
    const size_t n = vertex_count(o.mesh);
    std::vector<int64_t> sums(n, 0);
    CHECK(cpc_field_synthesize_share(o.ctx, o.mesh, &p, 2, 2, sums.data(), n, nullptr) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(cpc_field_synthesize_share(o.ctx, o.mesh, &p, 0, 0, sums.data(), n, nullptr) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(cpc_field_synthesize_share(o.ctx, o.mesh, &p, 0, 1, sums.data(), n - 1, nullptr) == CPC_ERROR_BUFFER_TOO_SMALL);
    CHECK(cpc_field_synthesize_share(o.ctx, o.mesh, &p, 0, 1, nullptr, n, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    cpc_field field = nullptr;
    CHECK(cpc_field_create_from_sums(o.mesh, &p, sums.data(), n + 1, &field) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(field == nullptr);
    cpc_params bad = p;
    bad.l = std::nan("");
    CHECK(cpc_field_create_from_sums(o.mesh, &bad, sums.data(), n, &field) == CPC_ERROR_INVALID_PARAMETER);
    // Zero sums: the texture is -K everywhere, as with no multiplier at all.
    REQUIRE(cpc_field_create_from_sums(o.mesh, &p, sums.data(), n, &field) == CPC_SUCCESS);
    cpc_field_report rep;
    cpc_field_report_init(&rep);
    REQUIRE(cpc_field_get_report(field, &rep) == CPC_SUCCESS);
    const std::vector<double> values = log_q(field);
    CHECK(std::all_of(values.begin(), values.end(), [&](double x) { return x == -rep.K; }));
    cpc_field_destroy(&field);
}

TEST_CASE("a context over several devices gives one device's texture", "[api][pieces][opencl]") {
    size_t devices = 0;
    REQUIRE(cpc_device_get_count(&devices) == CPC_SUCCESS);
    cpc_context_options o;
    cpc_context_options_init(&o);
    CHECK(o.devices == nullptr);
    CHECK(o.device_count == 0);
    const int32_t twice[] = {0, 0};
    o.devices = twice;
    o.device_count = 2;
    cpc_context ctx = nullptr;
    CHECK(cpc_context_create(&o, &ctx) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(std::string(cpc_last_error()), Catch::Contains("twice"));
    o.devices = nullptr;
    CHECK(cpc_context_create(&o, &ctx) == CPC_ERROR_NULL_ARGUMENT);
    std::vector<int32_t> all;
    for (size_t i = 0; i < devices; ++i) {
        cpc_device_info info;
        cpc_device_info_init(&info);
        REQUIRE(cpc_device_get_info(i, &info) == CPC_SUCCESS);
        if (info.supported) all.push_back(int32_t(i));
    }
    if (all.empty()) {
        cpc_test::cannot_run("no supported OpenCL device: only the misuse is checked");
        return;
    }
    // One process may see one device (then the split is of one); the multi-device ctest entry
    // runs this case with PoCL showing two.
    o.engine = CPC_ENGINE_OPENCL;
    o.devices = all.data();
    o.device_count = all.size();
    REQUIRE(cpc_context_create(&o, &ctx) == CPC_SUCCESS);
    const char* text = nullptr;
    REQUIRE(cpc_context_describe(ctx, &text) == CPC_SUCCESS);
    if (all.size() > 1) CHECK_THAT(std::string(text), Catch::Contains(std::to_string(all.size()) + " devices"));
    const char* wanted = std::getenv("CPC_TEST_DEVICES");
    if (wanted) CHECK(all.size() == size_t(std::atoi(wanted)));
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_torus(ctx, 1.0, 0.4, 96, 40, &mesh) == CPC_SUCCESS);
    Owned single;
    for (const int32_t metric : {CPC_METRIC_GRAPH, CPC_METRIC_FMM}) {
        cpc_params p = small_params();
        p.metric = metric;
        p.centres = CPC_CENTRES_SURFACE;
        INFO("metric " << metric);
        CHECK(whole_texture(ctx, mesh, p) == whole_texture(single.ctx, single.mesh, p));
    }
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

TEST_CASE("a packed mesh or block unpacks into one that gives the same texture", "[api][pieces][pack]") {
    Owned o;
    const cpc_params p = small_params();
    cpc_block_desc d;
    cpc_block_desc_init(&d);
    d.index = 1;
    d.count = 3;
    d.halo = reach(o.mesh, p);
    cpc_mesh block = nullptr;
    REQUIRE(cpc_mesh_create_block(o.mesh, &d, &block) == CPC_SUCCESS);
    for (cpc_mesh original : {o.mesh, block}) {
        size_t size = 0;
        REQUIRE(cpc_mesh_pack(original, nullptr, 0, &size) == CPC_SUCCESS);
        std::vector<unsigned char> bytes(size);
        CHECK(cpc_mesh_pack(original, bytes.data(), size - 1, &size) == CPC_ERROR_BUFFER_TOO_SMALL);
        REQUIRE(cpc_mesh_pack(original, bytes.data(), bytes.size(), &size) == CPC_SUCCESS);
        cpc_mesh copy = nullptr;
        REQUIRE(cpc_mesh_unpack(o.ctx, bytes.data(), bytes.size(), &copy) == CPC_SUCCESS);
        const size_t n = vertex_count(original);
        REQUIRE(vertex_count(copy) == n);
        cpc_block_info a, b;
        cpc_block_info_init(&a);
        cpc_block_info_init(&b);
        REQUIRE(cpc_mesh_get_block_info(original, &a) == CPC_SUCCESS);
        REQUIRE(cpc_mesh_get_block_info(copy, &b) == CPC_SUCCESS);
        CHECK(a.is_block == b.is_block);
        CHECK(a.owned_vertex_count == b.owned_vertex_count);
        CHECK(a.whole_vertex_count == b.whole_vertex_count);
        std::vector<int64_t> want(n, 0), got(n, 0);
        REQUIRE(cpc_field_synthesize_share(o.ctx, original, &p, 0, 1, want.data(), n, nullptr) == CPC_SUCCESS);
        REQUIRE(cpc_field_synthesize_share(o.ctx, copy, &p, 0, 1, got.data(), n, nullptr) == CPC_SUCCESS);
        CHECK(got == want);
        cpc_mesh_destroy(&copy);

        // Every truncation, and damage to the magic or to a count, is refused by name.
        for (size_t cut = 0; cut < bytes.size(); cut += 1 + cut / 4) {
            INFO("truncated to " << cut << " of " << bytes.size() << " bytes");
            CHECK(cpc_mesh_unpack(o.ctx, bytes.data(), cut, &copy) == CPC_ERROR_FILE_FORMAT);
            CHECK(copy == nullptr);
        }
        std::vector<unsigned char> damaged = bytes;
        damaged[0] ^= 1;
        CHECK(cpc_mesh_unpack(o.ctx, damaged.data(), damaged.size(), &copy) == CPC_ERROR_FILE_FORMAT);
        CHECK_THAT(std::string(cpc_context_last_error(o.ctx)), Catch::Contains("cpc_mesh_pack"));
        damaged = bytes;
        damaged[8 + 7] = 0x7f;  // the position count: far beyond the bytes
        CHECK(cpc_mesh_unpack(o.ctx, damaged.data(), damaged.size(), &copy) == CPC_ERROR_FILE_FORMAT);
        damaged = bytes;
        damaged.push_back(0);
        CHECK(cpc_mesh_unpack(o.ctx, damaged.data(), damaged.size(), &copy) == CPC_ERROR_FILE_FORMAT);
        CHECK(copy == nullptr);
    }
    cpc_mesh_destroy(&block);
}

TEST_CASE("every single-byte change of a packed mesh or block is refused as corrupted", "[api][pieces][pack]") {
    Owned o;
    cpc_mesh small = nullptr;
    REQUIRE(cpc_mesh_create_torus(o.ctx, 1.0, 0.4, 6, 4, &small) == CPC_SUCCESS);
    cpc_block_desc d;
    cpc_block_desc_init(&d);
    d.index = 0;
    d.count = 2;
    d.halo = 0.5;
    cpc_mesh block = nullptr;
    REQUIRE(cpc_mesh_create_block(small, &d, &block) == CPC_SUCCESS);
    for (cpc_mesh original : {small, block}) {
        size_t size = 0;
        REQUIRE(cpc_mesh_pack(original, nullptr, 0, &size) == CPC_SUCCESS);
        std::vector<unsigned char> bytes(size);
        REQUIRE(cpc_mesh_pack(original, bytes.data(), bytes.size(), &size) == CPC_SUCCESS);
        cpc_mesh copy = nullptr;
        REQUIRE(cpc_mesh_unpack(o.ctx, bytes.data(), bytes.size(), &copy) == CPC_SUCCESS);
        cpc_mesh_destroy(&copy);
        // Each byte with each of its bits flipped, and all of them: the magic refused as not a
        // packed mesh, everything after it by the checksum, before any count in it is believed.
        const uint8_t changes[] = {1, 2, 4, 8, 16, 32, 64, 128, 255};
        std::size_t refused = 0, named = 0;
        for (std::size_t at = 0; at < bytes.size(); ++at)
            for (const uint8_t change : changes) {
                std::vector<unsigned char> damaged = bytes;
                damaged[at] ^= change;
                refused += cpc_mesh_unpack(o.ctx, damaged.data(), damaged.size(), &copy) == CPC_ERROR_FILE_FORMAT &&
                           copy == nullptr;
                const std::string why = cpc_context_last_error(o.ctx);
                named += why.find(at < 8 ? "cpc_mesh_pack" : "checksum mismatch") != std::string::npos;
                cpc_mesh_destroy(&copy);
            }
        INFO(bytes.size() << " bytes");
        CHECK(refused == std::size(changes) * bytes.size());
        CHECK(named == std::size(changes) * bytes.size());
    }
    // A packing of the earlier format (no checksum) is told apart from garbage.
    size_t size = 0;
    REQUIRE(cpc_mesh_pack(small, nullptr, 0, &size) == CPC_SUCCESS);
    std::vector<unsigned char> bytes(size);
    REQUIRE(cpc_mesh_pack(small, bytes.data(), bytes.size(), &size) == CPC_SUCCESS);
    bytes[7] = '1';
    cpc_mesh copy = nullptr;
    CHECK(cpc_mesh_unpack(o.ctx, bytes.data(), bytes.size(), &copy) == CPC_ERROR_FILE_FORMAT);
    CHECK_THAT(std::string(cpc_context_last_error(o.ctx)), Catch::Contains("another packed format version"));
    cpc_mesh_destroy(&block);
    cpc_mesh_destroy(&small);
}

// SPDX-License-Identifier: Apache-2.0
// The reference engine: what it accumulates, that the result does not
// depend on threads or runs, and that cancelling stops it cleanly.
#include <catch2/catch.hpp>

#include "engine/engine.hpp"
#include "support.hpp"
#include "geodesic/bounded_dijkstra.hpp"
#include "mesh/generators.hpp"
#include "util/error.hpp"

namespace {

cpc::Cascade small_cascade(const cpc::MeshData& m, cpc::PatternKind pattern, uint64_t seed) {
    cpc::Cascade c;
    c.l = 2 * m.report.mean_edge_length;
    c.L = 0.2 * m.report.bbox_diagonal;
    c.pattern = pattern;
    c.law.kind = cpc::LawKind::Gamma;
    c.law.gamma_k = 2.0;
    c.seed = seed;
    return c;
}

}  // namespace

TEST_CASE("the engine sums ln W f(d/r) over every multiplier's ball", "[engine]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 4);
    for (cpc::PatternKind p : {cpc::PatternKind::Disk, cpc::PatternKind::Cone, cpc::PatternKind::Gaussian}) {
        const cpc::Cascade c = small_cascade(m, p, 3);
        const cpc::FieldData f = cpc::make_reference_engine(2)->synthesise(m, c, nullptr);
        // Direct double-precision sum, multiplier by multiplier.
        std::vector<double> expect(m.vertex_count(), -c.normalisation());
        cpc::BoundedDijkstra solver({m.row_offsets.data(), m.neighbours.data(), m.edge_lengths.data(), m.vertex_count()});
        uint64_t count = 0, updates = 0;
        for (uint32_t k = 0; k < m.vertex_count(); ++k) {
            const uint32_t nk = c.count_at(k, m.vertex_areas[k]);
            count += nk;
            for (uint32_t j = 0; j < nk; ++j) {
                const cpc::Multiplier mu = c.multiplier(k, j);
                updates += solver.run(k, mu.radius, [&](uint32_t v, float d) {
                    expect[v] += double(mu.log_w) * cpc::pattern_value(p, d * (1.0f / mu.radius));
                });
            }
        }
        REQUIRE(count > 100);
        CHECK(f.multipliers == count);
        CHECK(f.vertex_updates == updates);
        double worst = 0;
        for (std::size_t v = 0; v < expect.size(); ++v) worst = std::max(worst, std::fabs(f.log_q[v] - expect[v]));
        CHECK(worst < 1e-6);  // float products and 2^-32 fixed-point rounding
    }
}

TEST_CASE("the texture is bit-identical for any thread count and across runs", "[engine][determinism]") {
    const cpc::MeshData m = cpc::make_torus(1.0, 0.4, 64, 32);
    const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Smooth, 77);
    const cpc::FieldData one = cpc::make_reference_engine(1)->synthesise(m, c, nullptr);
    for (int threads : {1, 2, 3, 8}) {
        INFO(threads << " threads");
        const cpc::FieldData again = cpc::make_reference_engine(threads)->synthesise(m, c, nullptr);
        CHECK(again.log_q == one.log_q);
        CHECK(again.vertex_updates == one.vertex_updates);
    }
    cpc::Cascade other = c;
    other.seed = 78;
    CHECK(cpc::make_reference_engine(2)->synthesise(m, other, nullptr).log_q != one.log_q);
}

TEST_CASE("progress runs from 0 to 1 and a cancel stops the synthesis", "[engine]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 4);
    const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Disk, 1);
    std::vector<double> seen;
    cpc::make_reference_engine(2)->synthesise(m, c, [&](double f) {
        seen.push_back(f);
        return false;
    });
    REQUIRE(!seen.empty());
    CHECK(std::is_sorted(seen.begin(), seen.end()));
    CHECK(seen.front() >= 0.0);
    CHECK(seen.back() == 1.0);
    CHECK(std::count(seen.begin(), seen.end(), 1.0) == 1);
    int calls = 0;
    try {
        cpc::make_reference_engine(2)->synthesise(m, c, [&](double) { return ++calls >= 2; });
        FAIL("no cancellation");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_CANCELLED);
    }
    CHECK(calls == 2);
}

TEST_CASE("engines side by side, each on a share, give one engine's texture", "[engine][multi]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 4);
    const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Cone, 5);
    const cpc::FieldData want = cpc::make_reference_engine(2)->synthesise(m, c, nullptr);
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    engines.push_back(cpc::make_reference_engine(1));
    engines.push_back(cpc::make_reference_engine(1));
    engines.push_back(cpc::make_reference_engine(2));
    try {
        engines.push_back(cpc::make_opencl_engine(-1));  // a device beside CPU threads, where there is one
    } catch (const cpc::Error& e) {
        cpc_test::cannot_run(std::string("the OpenCL engine beside CPU threads: ") + e.what());
    }
    const std::unique_ptr<cpc::Engine> multi = cpc::make_multi_engine(std::move(engines));
    const cpc::FieldData got = multi->synthesise(m, c, nullptr);
    CHECK(got.sums == want.sums);
    CHECK(got.log_q == want.log_q);
    CHECK(got.multipliers == want.multipliers);
    CHECK(got.vertex_updates == want.vertex_updates);
    CHECK_THAT(multi->description(), Catch::Contains("devices"));
    // A share of the whole is cut again among the engines, and the shares still tile the work.
    cpc::FieldData halves[2] = {multi->synthesise(m, c, nullptr, {0, 2}), multi->synthesise(m, c, nullptr, {1, 2})};
    for (std::size_t v = 0; v < want.sums.size(); ++v) CHECK(halves[0].sums[v] + halves[1].sums[v] == want.sums[v]);
    CHECK(halves[0].multipliers + halves[1].multipliers == want.multipliers);
    // A cancel heard by the first engine stops them all.
    int calls = 0;
    try {
        multi->synthesise(m, c, [&](double) { return ++calls >= 2; });
        FAIL("no cancellation");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_CANCELLED);
    }
}

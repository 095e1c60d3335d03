// SPDX-License-Identifier: Apache-2.0
// The reference engine: what it accumulates, that the result does not
// depend on threads or runs, and that cancelling stops it cleanly; the
// synthesis entry point's routing, and auto's choice by measured speed.
#include <catch2/catch.hpp>

#include <cmath>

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

// ---- the synthesis entry point: preparation and routing ------------------------

#include "engine/synthesis.hpp"
#include "mesh/curve.hpp"

namespace {

// An engine that runs the reference's code but says what it supports and counts its calls,
// so the entry point's routing shows.
class Supporting final : public cpc::Engine {
public:
    explicit Supporting(cpc::EngineSupport support) : support_(support), inner_(cpc::make_reference_engine(2)) {}
    const char* name() const override { return "supporting"; }
    std::string description() const override { return "test engine"; }
    cpc::EngineSupport supports(const cpc::Cascade&) const override { return support_; }
    cpc::FieldData synthesise(const cpc::MeshData& mesh, const cpc::Cascade& cascade, const cpc::ProgressFn& progress,
                              const cpc::WorkShare& share) override {
        ++calls;
        cpc::FieldData f = inner_->synthesise(mesh, cascade, progress, share);
        f.engine = name();
        return f;
    }
    cpc::FieldData synthesise_oriented(const cpc::MeshData& mesh, const cpc::Cascade& cascade,
                                       const cpc::Orientation& orientation, const cpc::ProgressFn& progress,
                                       const cpc::WorkShare& share) override {
        ++calls;
        cpc::FieldData f = inner_->synthesise_oriented(mesh, cascade, orientation, progress, share);
        f.engine = name();
        return f;
    }
    int calls = 0;

private:
    cpc::EngineSupport support_;
    std::unique_ptr<cpc::Engine> inner_;
};

// The three features beyond a plain cascade, one job each.
struct FeatureJobs {
    std::vector<double> c_map, vectors;
    cpc::SynthesisInputs maps, curvature, oriented;
};

FeatureJobs feature_inputs(const cpc::MeshData& m) {
    FeatureJobs j;
    for (uint32_t v = 0; v < m.vertex_count(); ++v) j.c_map.push_back(1.0 + 0.5 * std::tanh(m.positions[3 * v]));
    j.maps.map_length = m.vertex_count();
    j.maps.c_map = j.c_map.data();
    j.curvature.curvature_density = 1;
    j.oriented.anisotropy = 4.0;
    j.oriented.axis = {{0.0, 1.0, 0.0}};
    return j;
}

}  // namespace

TEST_CASE("the entry point runs maps, curvature density and orientation on an engine that supports them, "
          "else on the reference, with the same texture",
          "[engine][entry]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    cpc::Cascade c = small_cascade(m, cpc::PatternKind::Smooth, 9);
    c.surface_centres = true;
    const FeatureJobs inputs = feature_inputs(m);
    const std::pair<const char*, const cpc::SynthesisInputs*> features[] = {
        {"maps", &inputs.maps}, {"curvature", &inputs.curvature}, {"orientation", &inputs.oriented}};
    const auto reference = cpc::make_reference_engine(1);
    for (const auto& feature : features) {
        INFO(feature.first);
        const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, *feature.second, 1.0);
        const cpc::FieldData want = cpc::run_synthesis(*reference, 1, m, job, job.cascade, nullptr);
        CHECK(want.multipliers > 0);

        Supporting none(cpc::EngineSupport{});
        CHECK_FALSE(cpc::engine_supports(none, job));
        const cpc::FieldData routed = cpc::run_synthesis(none, 2, m, job, job.cascade, nullptr);
        CHECK(none.calls == 0);
        CHECK(routed.engine == std::string(want.engine));  // the reference's paths
        CHECK(routed.sums == want.sums);
        CHECK(routed.log_q == want.log_q);

        Supporting all(cpc::EngineSupport{true, true, true});
        CHECK(cpc::engine_supports(all, job));
        const cpc::FieldData own = cpc::run_synthesis(all, 2, m, job, job.cascade, nullptr);
        CHECK(all.calls == 1);
        CHECK(own.engine == std::string("supporting"));
        CHECK(own.log_q == want.log_q);
    }
    // A plain job runs on any engine.
    const cpc::SynthesisJob plain = cpc::prepare_synthesis(m, c, cpc::SynthesisInputs(), 1.0);
    Supporting none(cpc::EngineSupport{});
    CHECK(cpc::engine_supports(none, plain));
    CHECK(cpc::run_synthesis(none, 2, m, plain, plain.cascade, nullptr).log_q ==
          reference->synthesise(m, plain.cascade, nullptr).log_q);
    CHECK(none.calls == 1);
}

namespace {

// An engine that notes what the mesh still keeps of its build when a synthesis reaches it.
class KeptProbe final : public cpc::Engine {
public:
    const char* name() const override { return "kept probe"; }
    std::string description() const override { return "test engine"; }
    cpc::FieldData synthesise(const cpc::MeshData& mesh, const cpc::Cascade&, const cpc::ProgressFn&,
                              const cpc::WorkShare&) override {
        kept_then = cpc::build_pages_kept(mesh);
        cpc::FieldData f;
        f.engine = name();
        f.sums.resize(mesh.vertex_count());
        f.log_q.resize(mesh.vertex_count());
        return f;
    }
    std::size_t kept_then = 1;
};

}  // namespace

TEST_CASE("a mesh keeps its build's large temporaries for its first synthesis, which frees them before it runs",
          "[engine][entry]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 7);  // 164k vertices: temporaries of whole huge pages
    const std::size_t kept = cpc::build_pages_kept(m);
    // At least the sides (4 bytes each, 3 a triangle) and the edges (12 bytes each), both above 2 MiB here.
    CHECK(kept >= 12 * (m.triangles.size() / 3) + 12 * m.report.edges);
    const cpc::MeshData copy = m;  // shares what the mesh keeps
    CHECK(cpc::build_pages_kept(copy) == kept);
    const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Smooth, 9);
    const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, cpc::SynthesisInputs(), 1.0);
    KeptProbe probe;
    cpc::run_synthesis(probe, 1, copy, job, job.cascade, nullptr);
    CHECK(probe.kept_then == 0);  // freed before the engine made its buffers
    CHECK(cpc::build_pages_kept(m) == 0);
    // Below a huge page a temporary is freed as before.
    CHECK(cpc::build_pages_kept(cpc::make_icosphere(1.0, 3)) == 0);
}

TEST_CASE("engines side by side support what all of them do, and share oriented patterns exactly", "[engine][entry][multi]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    engines.push_back(cpc::make_reference_engine(1));
    engines.push_back(std::make_unique<Supporting>(cpc::EngineSupport{true, false, true}));
    const std::unique_ptr<cpc::Engine> multi = cpc::make_multi_engine(std::move(engines));
    const cpc::EngineSupport s = multi->supports(cpc::Cascade());
    CHECK(s.maps);
    CHECK_FALSE(s.curvature);
    CHECK(s.orientation);
    const FeatureJobs inputs = feature_inputs(m);
    const cpc::SynthesisJob job =
        cpc::prepare_synthesis(m, small_cascade(m, cpc::PatternKind::Disk, 4), inputs.oriented, 1.0);
    const cpc::FieldData want = cpc::make_reference_engine(2)->synthesise_oriented(m, job.cascade, *job.orientation,
                                                                                    nullptr);
    const cpc::FieldData got = cpc::run_synthesis(*multi, 2, m, job, job.cascade, nullptr);
    CHECK(got.sums == want.sums);
    CHECK(got.multipliers == want.multipliers);
}

TEST_CASE("the entry point refuses bad inputs with the parameter named", "[engine][entry]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 2);
    const cpc::Cascade c = small_cascade(m, cpc::PatternKind::Disk, 1);
    const auto code = [&](const cpc::SynthesisInputs& in, const char* words) {
        try {
            cpc::prepare_synthesis(m, c, in, 1.0);
        } catch (const cpc::Error& e) {
            CHECK_THAT(e.what(), Catch::Contains(words));
            return e.code();
        }
        return CPC_SUCCESS;
    };
    std::vector<double> short_map(m.vertex_count() - 1, 1.0);
    cpc::SynthesisInputs in;
    in.c_map = short_map.data();
    in.map_length = short_map.size();
    CHECK(code(in, "map_length") == CPC_ERROR_INVALID_PARAMETER);
    in = cpc::SynthesisInputs();
    in.curvature_density = 2;
    CHECK(code(in, "curvature_density") == CPC_ERROR_INVALID_PARAMETER);
    in = cpc::SynthesisInputs();
    in.max_multipliers = 1;
    CHECK(code(in, "max_multipliers") == CPC_ERROR_TOO_MUCH_WORK);
    in = cpc::SynthesisInputs();
    in.max_vertex_updates = 1;
    CHECK(code(in, "max_vertex_updates") == CPC_ERROR_TOO_MUCH_WORK);
}

// ---- auto: the engine the measured figures say is faster ------------------------

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "opencl/auto_engine.hpp"
#include "opencl/runtime.hpp"
#include "support.hpp"

namespace {

// `job` through `engine` runs once on `on` and not on `off`, with the reference's texture.
void check_runs_on(cpc::Engine& engine, const cpc::MeshData& m, const cpc::SynthesisJob& job, const Supporting& on,
                   const Supporting& off) {
    const int before_on = on.calls, before_off = off.calls;
    const cpc::FieldData got = cpc::run_synthesis(engine, 1, m, job, job.cascade, nullptr);
    CHECK(got.log_q == cpc::run_synthesis(*cpc::make_reference_engine(1), 1, m, job, job.cascade, nullptr).log_q);
    CHECK(on.calls - before_on == 1);
    CHECK(off.calls - before_off == 0);
}

}  // namespace

TEST_CASE("auto runs each synthesis on the engine whose measured line is lower for its metric and size, "
          "maps and curvature density too where the device supports them, with the same texture",
          "[engine][auto]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    cpc::SpeedFigures f;
    f.source = "given";
    // graph: the device always faster; fmm: always slower; euclidean: faster only on large work.
    f.device[0] = {0.0, 1e-9}, f.reference[0] = {0.001, 1e-7};
    f.device[1] = {0.001, 1e-6}, f.reference[1] = {0.0, 1e-7};
    f.device[2] = {1.0, 1e-9}, f.reference[2] = {0.0, 1e-7};
    auto device = std::make_unique<Supporting>(cpc::EngineSupport{});
    auto reference = std::make_unique<Supporting>(cpc::EngineSupport{true, true, true});
    Supporting* d = device.get();
    Supporting* r = reference.get();
    const auto engine = cpc::make_auto_engine(std::move(device), std::move(reference), f);
    const auto want = cpc::make_reference_engine(1);
    for (int metric : {0, 1, 2}) {
        INFO("metric " << metric);
        cpc::Cascade c = small_cascade(m, cpc::PatternKind::Disk, 3);
        c.metric = metric;
        const int before_d = d->calls, before_r = r->calls;
        const cpc::FieldData got = engine->synthesise(m, c, nullptr);
        CHECK(got.log_q == want->synthesise(m, c, nullptr).log_q);
        CHECK(d->calls - before_d == (metric == 0 ? 1 : 0));
        CHECK(r->calls - before_r == (metric == 0 ? 0 : 1));
    }
    // Maps the device lacks go to the reference whatever the figures.
    FeatureJobs inputs = feature_inputs(m);
    const cpc::SynthesisJob job = cpc::prepare_synthesis(m, small_cascade(m, cpc::PatternKind::Disk, 3), inputs.maps, 1.0);
    const int before_d = d->calls;
    cpc::run_synthesis(*engine, 1, m, job, job.cascade, nullptr);
    CHECK(d->calls == before_d);
    // Maps and the curvature density a device supports go by the figures, as plain cascades do.
    {
        auto supporting = std::make_unique<Supporting>(cpc::EngineSupport{true, true, false});
        auto other = std::make_unique<Supporting>(cpc::EngineSupport{true, true, true});
        Supporting* sd = supporting.get();
        Supporting* sr = other.get();
        const auto by_figures = cpc::make_auto_engine(std::move(supporting), std::move(other), f);
        for (int metric : {0, 1})
            for (const cpc::SynthesisInputs* in : {&inputs.maps, &inputs.curvature}) {
                INFO("metric " << metric << (in == &inputs.maps ? ", maps" : ", curvature"));
                cpc::Cascade c = small_cascade(m, cpc::PatternKind::Disk, 3);
                c.metric = metric;
                const cpc::SynthesisJob varied = cpc::prepare_synthesis(m, c, *in, 1.0);
                check_runs_on(*by_figures, m, varied, metric == 0 ? *sd : *sr, metric == 0 ? *sr : *sd);
            }
    }
    // The description says why: the figures and the choice per metric.
    const std::string text = engine->description();
    CHECK_THAT(text, Catch::Contains("auto, by speed given"));
    CHECK_THAT(text, Catch::Contains("graph on OpenCL"));
    CHECK_THAT(text, Catch::Contains("fmm on the reference"));
    CHECK_THAT(text, Catch::Contains("euclidean on OpenCL from 1.01e+07 vertex updates"));
    CHECK_THAT(text, Catch::Contains("per million updates"));
}

TEST_CASE("auto runs oriented patterns on the engine whose measured oriented line is lower, not by the round "
          "line, and by the round line where none was measured",
          "[engine][auto][orientation]") {
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    cpc::SpeedFigures f;
    f.source = "given";
    // Round: the device faster on every metric.  Oriented: graph faster on the reference, fmm on
    // the device, euclidean not measured.
    for (int metric = 0; metric < 3; ++metric) f.device[metric] = {0.0, 1e-9}, f.reference[metric] = {0.0, 1e-7};
    f.device[cpc::kOrientedLines + 0] = {0.0, 1e-6}, f.reference[cpc::kOrientedLines + 0] = {0.0, 1e-7};
    f.device[cpc::kOrientedLines + 1] = {0.0, 1e-9}, f.reference[cpc::kOrientedLines + 1] = {0.0, 1e-7};
    auto device = std::make_unique<Supporting>(cpc::EngineSupport{true, true, true});
    auto reference = std::make_unique<Supporting>(cpc::EngineSupport{true, true, true});
    Supporting* d = device.get();
    Supporting* r = reference.get();
    const auto engine = cpc::make_auto_engine(std::move(device), std::move(reference), f);
    const FeatureJobs inputs = feature_inputs(m);
    for (int metric : {0, 1, 2}) {
        INFO("metric " << metric);
        cpc::Cascade c = small_cascade(m, cpc::PatternKind::Smooth, 5);
        c.metric = metric;
        const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, inputs.oriented, 1.0);
        REQUIRE(job.orientation);
        check_runs_on(*engine, m, job, metric == 0 ? *r : *d, metric == 0 ? *d : *r);
    }
    const std::string text = engine->description();
    CHECK_THAT(text, Catch::Contains("oriented-graph on the reference"));
    CHECK_THAT(text, Catch::Contains("oriented-fmm on OpenCL"));
    CHECK_THAT(text, Catch::Contains("oriented-euclidean by the round line (not measured)"));
}

TEST_CASE("auto's figures are measured once and kept in the cache folder, an oriented line at its first job",
          "[engine][auto][orientation]") {
    const std::string dir = cpc_test::temp_dir("auto-speed");
    setenv("CPC_CACHE_DIR", dir.c_str(), 1);
    auto device = std::make_unique<Supporting>(cpc::EngineSupport{true, true, true});
    auto reference = std::make_unique<Supporting>(cpc::EngineSupport{true, true, true});
    Supporting* d = device.get();
    Supporting* r = reference.get();
    const auto engine = cpc::make_measuring_auto_engine(std::move(device), std::move(reference));
    const int probes = d->calls + r->calls;
    CHECK(d->calls > 0);
    CHECK(r->calls > 0);
    const auto file_lines = [&dir]() {  // one file of figures, named by the pair, starting with its key
        std::vector<std::string> lines;
        int files = 0;
        for (const auto& entry : std::filesystem::directory_iterator(dir)) {
            CHECK_THAT(entry.path().filename().string(), Catch::StartsWith("auto-speed-"));
            std::ifstream in(entry.path());
            for (std::string line; std::getline(in, line);) lines.push_back(line);
            ++files;
        }
        CHECK(files == 1);
        return lines;
    };
    std::vector<std::string> lines = file_lines();
    REQUIRE(lines.size() == 7);
    CHECK_THAT(lines[0], Catch::StartsWith("key test engine | test engine | "));
    CHECK_THAT(lines[5], Catch::Equals("oriented-fmm 0 0 0 0"));  // not measured with the round lines
    CHECK_THAT(engine->description(), Catch::Contains("oriented-fmm not measured yet"));

    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    const FeatureJobs inputs = feature_inputs(m);
    cpc::Cascade c = small_cascade(m, cpc::PatternKind::Smooth, 5);
    c.metric = 0;
    engine->synthesise(m, c, nullptr);
    CHECK(d->calls + r->calls == probes + 1);  // a round job probes nothing
    c.metric = 1;
    const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, inputs.oriented, 1.0);
    REQUIRE(job.orientation);
    cpc::run_synthesis(*engine, 1, m, job, job.cascade, nullptr);
    const int after_oriented = d->calls + r->calls;
    CHECK(after_oriented > probes + 2);  // the oriented fmm line probed on both engines
    lines = file_lines();
    REQUIRE(lines.size() == 7);
    CHECK_THAT(lines[5], !Catch::Equals("oriented-fmm 0 0 0 0"));
    CHECK_THAT(lines[4], Catch::Equals("oriented-graph 0 0 0 0"));  // still not asked for
    CHECK_THAT(engine->description(), !Catch::Contains("oriented-fmm not measured yet"));
    cpc::run_synthesis(*engine, 1, m, job, job.cascade, nullptr);
    CHECK(d->calls + r->calls == after_oriented + 1);  // measured once

    // A second context of the pair reads them all back: no probe, the oriented line included.
    Supporting again_d(cpc::EngineSupport{true, true, true}), again_r(cpc::EngineSupport{true, true, true});
    const cpc::SpeedFigures first = cpc::cached_speed(again_d, again_r);
    CHECK(again_d.calls + again_r.calls == 0);
    CHECK(first.device[cpc::kOrientedLines + 1].per_update > 0);
    CHECK(first.reference[cpc::kOrientedLines + 1].per_update > 0);
    for (int metric = 0; metric < 3; ++metric) {
        CHECK(first.device[metric].per_update > 0);
        CHECK(first.reference[metric].per_update > 0);
    }
    unsetenv("CPC_CACHE_DIR");
}

TEST_CASE("the OpenCL engine runs maps and the curvature density of every metric bit-equal to the reference, on "
          "the table path and on the dense kernel",
          "[engine][entry][opencl]") {
    cpc::OpenCLTuning tables;
    tables.force_tables = true;  // the kernels a GPU runs, on any device
    std::unique_ptr<cpc::Engine> device, dense;
    try {
        device = cpc::make_opencl_engine(-1, tables);
        dense = cpc::make_opencl_engine(-1);  // on a CPU device, the dense kernel
    } catch (const cpc::Error& e) {
        cpc_test::cannot_run(std::string("the OpenCL engine: ") + e.what());
        return;
    }
    const bool dense_kernel = !cpc::ocl::choose_device(-1).gpu;  // GPUs run the table kernels only
    const cpc::MeshData m = cpc::make_torus(1.0, 0.4, 48, 24);  // positive and negative curvature
    const FeatureJobs inputs = feature_inputs(m);
    const auto reference = cpc::make_reference_engine(2);
    for (int metric = 0; metric < 3; ++metric)
        for (bool surface : {false, true}) {
            for (const cpc::SynthesisInputs* in : {&inputs.maps, &inputs.curvature}) {
                INFO("metric " << metric << (surface ? ", surface centres, " : ", vertex centres, ")
                               << (in == &inputs.maps ? "maps" : "curvature"));
                cpc::Cascade c = small_cascade(m, cpc::PatternKind::Smooth, 21 + metric);
                c.surface_centres = surface;
                c.metric = metric;
                const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, *in, 1.0);
                const cpc::FieldData want = cpc::run_synthesis(*reference, 2, m, job, job.cascade, nullptr);
                REQUIRE(want.multipliers > 50);
                std::vector<cpc::Engine*> engines;
                engines.push_back(device.get());
                if (dense_kernel) engines.push_back(dense.get());
                for (cpc::Engine* e : engines) {
                    INFO((e == device.get() ? "table path" : "dense kernel"));
                    REQUIRE(cpc::engine_supports(*e, job));
                    const cpc::FieldData got = cpc::run_synthesis(*e, 2, m, job, job.cascade, nullptr);
                    CHECK(got.engine == std::string("opencl"));
                    CHECK(got.multipliers == want.multipliers);
                    CHECK(got.vertex_updates == want.vertex_updates);
                    CHECK(got.sums == want.sums);
                    CHECK(got.log_q == want.log_q);
                    // Shares tile the work on the device too.
                    const cpc::FieldData a = cpc::run_synthesis(*e, 2, m, job, job.cascade, nullptr, {0, 2});
                    const cpc::FieldData b = cpc::run_synthesis(*e, 2, m, job, job.cascade, nullptr, {1, 2});
                    bool tiled = true;
                    for (std::size_t v = 0; v < want.sums.size(); ++v) tiled &= a.sums[v] + b.sums[v] == want.sums[v];
                    CHECK(tiled);
                }
            }
        }
    // Oriented patterns of the graph metric: the dense kernel has them, and the table path's
    // workers (the graph tables have no oriented version).
    const cpc::SynthesisJob oriented =
        cpc::prepare_synthesis(m, small_cascade(m, cpc::PatternKind::Disk, 2), inputs.oriented, 1.0);
    REQUIRE(oriented.cascade.metric == 0);
    CHECK(cpc::engine_supports(*device, oriented));
    CHECK(cpc::engine_supports(*dense, oriented));
}

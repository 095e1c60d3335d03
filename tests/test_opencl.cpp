// SPDX-License-Identifier: Apache-2.0
// The OpenCL engine against the reference: the same texture bit for bit (both
// sum the same fixed point of the same multipliers), whatever the kernel,
// work-group size, launch split or run; and its failures reported clearly.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <random>
#include <thread>

#include "engine/engine.hpp"
#include "engine/synthesis.hpp"
#include "mesh/blocks.hpp"
#include "mesh/curve.hpp"
#include "mesh/generators.hpp"
#include "mesh/loader.hpp"
#include "opencl/device_mesh.hpp"
#include "opencl/program.hpp"
#include "opencl/runtime.hpp"
#include "support.hpp"
#include "util/error.hpp"

namespace {

bool have_device() {
    for (const auto& d : cpc::ocl::list_devices())
        if (d.supported) return true;
    return false;
}

#define REQUIRE_DEVICE()                                              \
    if (!have_device()) {                                             \
        cpc_test::cannot_run("no OpenCL device with fp64");           \
        return;                                                       \
    }

cpc::Cascade cascade_for(const cpc::MeshData& m, cpc::LawKind law, cpc::PatternKind pattern, uint64_t seed) {
    cpc::Cascade c;
    c.l = 2 * m.report.mean_edge_length;
    c.L = 0.25 * m.report.bbox_diagonal;
    c.law.kind = law;
    c.pattern = pattern;
    c.seed = seed;
    return c;
}

// Fans side by side: hubs of 8, 9 and 24 neighbours (more than a row of the dense kernel's
// adjacency holds), each in rings of slightly jittered vertices; `copies` such rows of three,
// 17 a line.
cpc::MeshData fans(uint32_t copies = 1) {
    std::vector<double> p;
    std::vector<uint32_t> t;
    const uint32_t segments[] = {8, 9, 24}, rings = 6;
    for (uint32_t copy = 0; copy < copies; ++copy)
        for (int f = 0; f < 3; ++f) {
            const uint32_t s = segments[f], hub = uint32_t(p.size() / 3);
            const double x0 = 15.0 * f + 45.0 * (copy % 17), y0 = 15.0 * (copy / 17);
            p.insert(p.end(), {x0, y0, 0});
            for (uint32_t i = 1; i <= rings; ++i)
                for (uint32_t j = 0; j < s; ++j) {
                    const double a = 6.283185307179586 * (j + 0.13 * (i % 3)) / s, rad = i * (1 + 0.05 * ((i * j) % 3));
                    p.insert(p.end(), {x0 + rad * std::cos(a), y0 + rad * std::sin(a), 0.1 * ((i + j) % 2)});
                }
            auto at = [&](uint32_t i, uint32_t j) { return hub + 1 + (i - 1) * s + j % s; };
            for (uint32_t j = 0; j < s; ++j) t.insert(t.end(), {hub, at(1, j), at(1, j + 1)});
            for (uint32_t i = 1; i < rings; ++i)
                for (uint32_t j = 0; j < s; ++j)
                    t.insert(t.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    return cpc::build_mesh_data(p, t, {});
}

// A grid of side x side vertices crowded towards x = 0: much denser in one region than on
// average, so fronts there outgrow the tables sized from the mean and are rerun.
cpc::MeshData lopsided_grid(uint32_t side) {
    cpc::MeshData g = cpc::make_grid(1.0, 1.0, side, side, 0.0, false, 1);
    std::vector<double> p = g.positions;
    for (size_t v = 0; v < p.size() / 3; ++v) p[3 * v] = p[3 * v] * p[3 * v] * p[3 * v];  // crowd x near 0
    return cpc::build_mesh_data(p, g.triangles, {});
}

std::vector<cpc::MeshData> suite() {
    std::vector<cpc::MeshData> s;
    s.push_back(cpc::make_icosphere(1.0, 4));
    s.push_back(cpc::make_torus(1.0, 0.3, 97, 41));
    s.push_back(cpc::make_grid(2.0, 1.0, 73, 37, 0.3, true, 9));
    s.push_back(fans());
    // Non-manifold fin, an isolated vertex and a second component.
    s.push_back(cpc::build_mesh_data({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 0.5, 1, 5, 5, 0, 6, 5, 0, 5, 6, 0, 9, 9, 9},
                                     {0, 1, 2, 0, 2, 3, 0, 2, 4, 5, 6, 7}, {}));
    const std::string camel = cpc_test::shared_mesh("camelhead.obj");
    if (!camel.empty()) s.push_back(cpc::load_mesh_file(camel));
    return s;
}

// A context on the default device, for building programs directly, with the program cache off
// while it lives.
struct BuildContext {
    cpc::ocl::DeviceEntry device = cpc::ocl::choose_device(-1);
    cl_context context = nullptr;
    BuildContext() {
        cl_int status = CL_SUCCESS;
        context = clCreateContext(nullptr, 1, &device.device, nullptr, nullptr, &status);
        REQUIRE(status == CL_SUCCESS);
        setenv("CPC_CACHE_DIR", "off", 1);
    }
    BuildContext(const BuildContext&) = delete;
    BuildContext& operator=(const BuildContext&) = delete;
    ~BuildContext() {
        unsetenv("CPC_CACHE_DIR");
        clReleaseContext(context);
    }
};

}  // namespace

TEST_CASE("OpenCL gives the reference texture bit for bit over meshes, laws and patterns", "[opencl]") {
    REQUIRE_DEVICE();
    const auto reference = cpc::make_reference_engine(2);
    const auto dense = cpc::make_opencl_engine(-1);
    cpc::OpenCLTuning tables;
    tables.force_tables = true;
    const auto table = cpc::make_opencl_engine(-1, tables);
    // Every front one per work-group: tables of up to 2^8 entries in local memory, larger ones in
    // global scratch.
    cpc::OpenCLTuning groups = tables;
    groups.group_from_log = 6;
    groups.local_log = 8;
    const auto group = cpc::make_opencl_engine(-1, groups);
    const cpc::LawKind laws[] = {cpc::LawKind::LogNormal, cpc::LawKind::LogPoisson, cpc::LawKind::Gamma,
                                 cpc::LawKind::Uniform, cpc::LawKind::TwoPoint};
    const cpc::PatternKind patterns[] = {cpc::PatternKind::Disk, cpc::PatternKind::Cone, cpc::PatternKind::Smooth,
                                         cpc::PatternKind::Gaussian};
    int run = 0;
    for (const cpc::MeshData& m : suite()) {
        for (int i = 0; i < 5; ++i, ++run) {
            cpc::Cascade c = cascade_for(m, laws[run % 5], patterns[run % 4], 100 + run);
            c.metric = run % 3;             // graph, fmm, euclidean
            c.surface_centres = run % 2 == 0;  // centres on triangles or at vertices
            INFO("mesh of " << m.vertex_count() << " vertices, law " << c.law.name() << ", pattern "
                            << cpc::pattern_name(c.pattern) << ", metric " << c.metric << ", surface centres " << c.surface_centres);
            const cpc::FieldData want = reference->synthesise(m, c, nullptr);
            const cpc::FieldData got = dense->synthesise(m, c, nullptr);
            const cpc::FieldData got_tables = table->synthesise(m, c, nullptr);
            const cpc::FieldData got_groups = group->synthesise(m, c, nullptr);
            CHECK(got.multipliers == want.multipliers);
            CHECK(got.vertex_updates == want.vertex_updates);
            CHECK(got.log_q == want.log_q);
            CHECK(got_tables.vertex_updates == want.vertex_updates);
            CHECK(got_tables.log_q == want.log_q);
            CHECK(got_groups.vertex_updates == want.vertex_updates);
            CHECK(got_groups.log_q == want.log_q);
            // Every metric runs on the table path's kernels, none on the reference engine.
            CHECK(std::string(got_tables.engine) == "opencl");
            CHECK(std::string(got_groups.engine) == "opencl");
        }
    }
}

namespace {

// Maps of every parameter (c, l and L by position; sigma too under the log-normal law), the
// curvature-adapted density, and both at once, as the entry point takes them.
struct VaryingInputs {
    std::vector<double> c, sigma, l, L;
    cpc::SynthesisInputs maps, curvature, both;
    explicit VaryingInputs(const cpc::MeshData& m, bool log_normal) {
        for (uint32_t v = 0; v < m.vertex_count(); ++v) {
            const double* p = &m.positions[3 * size_t(v)];
            c.push_back(1.0 + 0.5 * std::tanh(2 * p[0]));
            sigma.push_back(0.6 + 0.4 * std::cos(3 * p[1]) * std::cos(3 * p[1]));
            l.push_back(0.8 + 0.4 * (p[2] > 0));
            L.push_back(0.7 + 0.3 * std::sin(2 * p[0] + p[1]) * std::sin(2 * p[0] + p[1]));
        }
        maps.map_length = m.vertex_count();
        maps.c_map = c.data();
        maps.sigma_map = log_normal ? sigma.data() : nullptr;
        maps.l_map = l.data();
        maps.L_map = L.data();
        curvature.curvature_density = 1;
        both = maps;
        both.curvature_density = 1;
    }
};

// Every engine gives the reference's multipliers, vertex updates and texture for `job`, whole
// and (the first two engines) in two shares that tile it.
void check_job_like_reference(cpc::Engine& reference, const std::vector<std::unique_ptr<cpc::Engine>>& engines,
                              const cpc::MeshData& m, const cpc::SynthesisJob& job, uint64_t least_multipliers) {
    const cpc::FieldData want = cpc::run_synthesis(reference, 2, m, job, job.cascade, nullptr);
    REQUIRE(want.multipliers > least_multipliers);
    for (size_t e = 0; e < engines.size(); ++e) {
        INFO("engine " << e);
        CHECK(cpc::engine_supports(*engines[e], job));
        const cpc::FieldData got = cpc::run_synthesis(*engines[e], 2, m, job, job.cascade, nullptr);
        CHECK(std::string(got.engine) == "opencl");
        CHECK(got.multipliers == want.multipliers);
        CHECK(got.vertex_updates == want.vertex_updates);
        CHECK(got.sums == want.sums);
        CHECK(got.log_q == want.log_q);
    }
    const cpc::FieldData a = cpc::run_synthesis(*engines[0], 2, m, job, job.cascade, nullptr, {0, 2});
    const cpc::FieldData b = cpc::run_synthesis(*engines[1], 2, m, job, job.cascade, nullptr, {1, 2});
    bool tiled = true;
    for (std::size_t v = 0; v < want.sums.size(); ++v) tiled &= a.sums[v] + b.sums[v] == want.sums[v];
    CHECK(tiled);
    CHECK(a.multipliers + b.multipliers == want.multipliers);
}

}  // namespace

TEST_CASE("the OpenCL workers draw maps and the curvature density on every metric, bit-equal to the reference, "
          "for any kernel, workers, launches and shares",
          "[opencl][maps]") {
    REQUIRE_DEVICE();
    const auto reference = cpc::make_reference_engine(2);
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    engines.push_back(cpc::make_opencl_engine(-1));  // the dense kernel on a CPU device
    cpc::OpenCLTuning split;
    split.dense_workers = 3;
    split.launches = 7;
    engines.push_back(cpc::make_opencl_engine(-1, split));
    cpc::OpenCLTuning tables;  // a GPU's kernels: graph fronts on tables, the others on fronts_item_metric
    tables.force_tables = true;
    tables.launches = 3;
    tables.work_group = 7;
    engines.push_back(cpc::make_opencl_engine(-1, tables));
    const cpc::LawKind laws[] = {cpc::LawKind::LogNormal, cpc::LawKind::Gamma, cpc::LawKind::LogPoisson};
    const cpc::PatternKind patterns[] = {cpc::PatternKind::Smooth, cpc::PatternKind::Disk, cpc::PatternKind::Gaussian,
                                         cpc::PatternKind::Cone};
    std::vector<cpc::MeshData> meshes;
    meshes.push_back(cpc::make_torus(1.0, 0.3, 97, 41));  // curvature of both signs
    meshes.push_back(cpc::make_icosphere(1.0, 3));
    // A block of a larger mesh: its own keys, and only what it owns draws multipliers.
    const cpc::MeshData whole = cpc::make_torus(1.0, 0.3, 97, 41);
    meshes.push_back(cpc::extract_block(whole, cpc::assign_blocks(whole, 3), 3, 1, 1.0));
    int run = 0;
    for (const cpc::MeshData& m : meshes)
        for (int metric = 0; metric < 3; ++metric)
            for (int surface = 0; surface < 2; ++surface) {
                const cpc::LawKind law = laws[run % 3];
                const VaryingInputs inputs(m, law == cpc::LawKind::LogNormal);
                for (const cpc::SynthesisInputs* in : {&inputs.maps, &inputs.curvature, &inputs.both}) {
                    cpc::Cascade c = cascade_for(m, law, patterns[run % 4], 500 + run);
                    ++run;
                    c.metric = metric;
                    c.surface_centres = surface == 1;
                    const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, *in, 1.0);
                    const char* what = in == &inputs.maps ? "maps" : in == &inputs.curvature ? "curvature" : "both";
                    INFO("mesh of " << m.vertex_count() << " vertices, metric " << metric << ", surface centres "
                                    << surface << ", " << what << ", law " << c.law.name() << ", pattern "
                                    << cpc::pattern_name(c.pattern));
                    check_job_like_reference(*reference, engines, m, job, 30);
                }
            }
}

namespace {

// Oriented patterns of `metrics` on `engines` (two at least: the first two run the shares), along
// an axis and along a field of their own with maps and the curvature density, vertex and surface
// centres, a torus, an icosphere and a block: the reference's texture bit for bit, whole and in
// two shares.
void check_oriented_like_reference(const std::vector<std::unique_ptr<cpc::Engine>>& engines,
                                   std::initializer_list<int> metrics) {
    const auto reference = cpc::make_reference_engine(2);
    std::vector<cpc::MeshData> meshes;
    meshes.push_back(cpc::make_torus(1.0, 0.3, 61, 27));
    meshes.push_back(cpc::make_icosphere(1.0, 3));
    const cpc::MeshData whole = cpc::make_torus(1.0, 0.3, 97, 41);  // a block: its own keys and owned items
    meshes.push_back(cpc::extract_block(whole, cpc::assign_blocks(whole, 3), 3, 2, 1.2));
    const cpc::PatternKind patterns[] = {cpc::PatternKind::Smooth, cpc::PatternKind::Cone, cpc::PatternKind::Gaussian};
    int run = 0;
    for (const cpc::MeshData& m : meshes)
        for (int metric : metrics)
            for (int surface = 0; surface < 2; ++surface, ++run) {
                VaryingInputs inputs(m, true);
                std::vector<double> field;  // a field of its own, turning with position
                for (uint32_t v = 0; v < m.vertex_count(); ++v)
                    field.insert(field.end(), {std::cos(3 * m.positions[3 * v + 2]), std::sin(3 * m.positions[3 * v + 2]), 0.3});
                cpc::SynthesisInputs oriented, everything = inputs.both;
                oriented.anisotropy = 4.0;
                oriented.axis = {{0.0, 1.0, 0.0}};
                everything.anisotropy = 2.5;
                everything.orientation = field.data();
                for (const cpc::SynthesisInputs* in : {&oriented, &everything}) {
                    cpc::Cascade c = cascade_for(m, cpc::LawKind::LogNormal, patterns[run % 3], 700 + run);
                    c.L = 0.15 * m.report.bbox_diagonal;
                    c.metric = metric;
                    c.surface_centres = surface == 1;
                    const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, *in, 1.0);
                    INFO("mesh of " << m.vertex_count() << " vertices, metric " << metric << ", surface centres "
                                    << surface << (in == &oriented ? ", axis" : ", field, maps and curvature"));
                    REQUIRE(job.orientation);
                    check_job_like_reference(*reference, engines, m, job, 20);
                }
            }
}

// The dense kernel as its oriented tests run it: its default workers; 3 workers over 5 launches
// with stamps that run out every 4 fronts; the mesh copied along the curve.  Empty where the
// default device has no dense kernel.
std::vector<std::unique_ptr<cpc::Engine>> dense_engines() {
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    if (cpc::ocl::choose_device(-1).gpu) {  // the dense kernel runs on CPU devices
        cpc_test::cannot_run("the default device is a GPU: no dense kernel");
        return engines;
    }
    engines.push_back(cpc::make_opencl_engine(-1));
    cpc::OpenCLTuning split;
    split.dense_workers = 3;
    split.launches = 5;
    split.stamp_limit = 4;  // the front stamps, and with them the processed marks, start again
    engines.push_back(cpc::make_opencl_engine(-1, split));
    cpc::OpenCLTuning morton;
    morton.morton_copy = true;  // the mesh renumbered: ties still broken by input index
    engines.push_back(cpc::make_opencl_engine(-1, morton));
    return engines;
}

}  // namespace

TEST_CASE("the dense kernel runs oriented patterns of the fmm and euclidean metrics bit-equal to the reference, "
          "with maps and the curvature density, for any workers, launches, stamps and shares",
          "[opencl][orientation]") {
    REQUIRE_DEVICE();
    const auto engines = dense_engines();
    if (!engines.empty()) check_oriented_like_reference(engines, {1, 2});
}

TEST_CASE("the table path's workers run oriented patterns of the graph, fmm and euclidean metrics bit-equal to "
          "the reference, with maps and the curvature density, for any work-group, launches and shares",
          "[opencl][orientation]") {
    REQUIRE_DEVICE();
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    cpc::OpenCLTuning tables;  // a GPU's kernels, on any device: fronts_item_metric
    tables.force_tables = true;
    engines.push_back(cpc::make_opencl_engine(-1, tables));
    tables.work_group = 7;
    tables.launches = 3;
    tables.morton_copy = true;  // the mesh renumbered: ties still broken by input index
    engines.push_back(cpc::make_opencl_engine(-1, tables));
    // The graph tables have no oriented version: those jobs run on the workers, not the reference.
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    cpc::SynthesisInputs oriented;
    oriented.anisotropy = 3.0;
    const cpc::SynthesisJob job =
        cpc::prepare_synthesis(m, cascade_for(m, cpc::LawKind::LogNormal, cpc::PatternKind::Disk, 9), oriented, 1.0);
    REQUIRE(job.cascade.metric == 0);
    for (const auto& e : engines) CHECK(cpc::engine_supports(*e, job));
    check_oriented_like_reference(engines, {0, 1, 2});
}

TEST_CASE("the dense kernel runs oriented patterns of the graph metric bit-equal to the reference, "
          "with maps and the curvature density, for any workers, launches, stamps and shares",
          "[opencl][orientation]") {
    REQUIRE_DEVICE();
    const auto engines = dense_engines();
    if (engines.empty()) return;
    check_oriented_like_reference(engines, {0});
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    cpc::Cascade graph = cascade_for(m, cpc::LawKind::LogNormal, cpc::PatternKind::Disk, 9);
    cpc::SynthesisInputs oriented;
    oriented.anisotropy = 3.0;
    const cpc::SynthesisJob job = cpc::prepare_synthesis(m, graph, oriented, 1.0);
    CHECK(cpc::engine_supports(*cpc::make_opencl_engine(-1), job));
}

TEST_CASE("OpenCL gives the reference texture from meshes read in place, in input order or copied along the curve", "[opencl]") {
    REQUIRE_DEVICE();
    const auto reference = cpc::make_reference_engine(2);
    cpc::OpenCLTuning morton, tables, tables_morton;
    morton.morton_copy = true;
    tables.force_tables = true;
    tables_morton = tables;
    tables_morton.morton_copy = true;
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    engines.push_back(cpc::make_opencl_engine(-1));
    engines.push_back(cpc::make_opencl_engine(-1, morton));
    engines.push_back(cpc::make_opencl_engine(-1, tables));
    engines.push_back(cpc::make_opencl_engine(-1, tables_morton));
    // Meshes, and a block of a larger mesh (its own keys); each synthesised twice, so the second
    // runs on the device mesh the first left (its arrays in place made again).
    std::vector<cpc::MeshData> meshes;
    meshes.push_back(cpc::make_icosphere(1.0, 4));
    meshes.push_back(fans());
    const cpc::MeshData torus = cpc::make_torus(1.0, 0.3, 97, 41);
    meshes.push_back(cpc::extract_block(torus, cpc::assign_blocks(torus, 3), 3, 1, 0.2));
    int run = 0;
    for (const cpc::MeshData& mesh : meshes)
        for (int metric = 0; metric < 3; ++metric)
            for (int surface = 0; surface < 2; ++surface, ++run) {
                const cpc::MeshData* m = &mesh;
                cpc::Cascade c = cascade_for(*m, cpc::LawKind::LogNormal,
                                             run % 2 ? cpc::PatternKind::Smooth : cpc::PatternKind::Disk, 300 + run);
                c.metric = metric;
                c.surface_centres = surface == 1;
                const cpc::FieldData want = reference->synthesise(*m, c, nullptr);
                for (size_t e = 0; e < engines.size(); ++e) {
                    INFO("mesh of " << m->vertex_count() << " vertices, metric " << metric << ", surface centres "
                                    << surface << ", engine " << e);
                    for (int again = 0; again < 2; ++again) {
                        const cpc::FieldData got = engines[e]->synthesise(*m, c, nullptr);
                        CHECK(got.vertex_updates == want.vertex_updates);
                        CHECK(got.sums == want.sums);
                        CHECK(got.log_q == want.log_q);
                    }
                }
            }
}

// The field's sums are not zeroed before the engine writes them, so it must write every one.
TEST_CASE("OpenCL writes every vertex's sum: on memory that freed arrays left dirty it gives the reference's", "[opencl]") {
    REQUIRE_DEVICE();
    const auto reference = cpc::make_reference_engine(1);
    cpc::OpenCLTuning morton, tables;
    morton.morton_copy = true;
    tables.force_tables = true;
    std::vector<std::unique_ptr<cpc::Engine>> engines;
    engines.push_back(cpc::make_opencl_engine(-1));  // dense workers, sums straight into the field
    engines.push_back(cpc::make_opencl_engine(-1, morton));
    engines.push_back(cpc::make_opencl_engine(-1, tables));
    const cpc::MeshData m = cpc::make_icosphere(1.0, 3);
    for (int metric = 0; metric < 2; ++metric) {
        cpc::Cascade c = cascade_for(m, cpc::LawKind::LogNormal, cpc::PatternKind::Disk, 70 + metric);
        c.metric = metric;
        const cpc::FieldData want = reference->synthesise(m, c, nullptr);
        for (size_t e = 0; e < engines.size(); ++e)
            for (int again = 0; again < 2; ++again) {
                INFO("metric " << metric << ", engine " << e << ", run " << again);
                // Arrays of the sums' size, freed: the next ones of that size are likely on their memory.
                std::vector<std::vector<int64_t>> dirty(8, std::vector<int64_t>(m.vertex_count(), 0x5a5a5a5a5a5a5a5all));
                dirty.clear();
                const cpc::FieldData got = engines[e]->synthesise(m, c, nullptr);
                CHECK(got.sums == want.sums);
                CHECK(got.log_q == want.log_q);
            }
    }
}

TEST_CASE("the kernels' scratch lives in host memory where buffers do, and a buffer on a host array reads back in it", "[opencl]") {
    REQUIRE_DEVICE();
    BuildContext b;
    cl_int status = CL_SUCCESS;
    cl_command_queue queue = clCreateCommandQueue(b.context, b.device.device, 0, &status);
    REQUIRE(status == CL_SUCCESS);
    {
        const cpc::ocl::Memory host{b.context, queue, CL_MEM_READ_ONLY | CL_MEM_ALLOC_HOST_PTR, false};
        const cpc::ocl::Memory device{b.context, queue, CL_MEM_READ_ONLY, false};
        auto flags = [](const cpc::ocl::Buffer& buffer) {
            cl_mem_flags f = 0;
            REQUIRE(clGetMemObjectInfo(buffer.get(), CL_MEM_FLAGS, sizeof f, &f, nullptr) == CL_SUCCESS);
            return f;
        };
        const size_t size = size_t(5) << 20;  // past a huge page, advised in part and whole
        for (const cpc::ocl::Memory* memory : {&host, &device})
            for (const bool part : {true, false}) {
                const cpc::ocl::Buffer scratch =
                    part ? memory->scratch(size, {{size_t(1) << 20, size_t(3) << 20}}) : memory->scratch(size);
                CHECK((flags(scratch) & CL_MEM_READ_WRITE));
                CHECK(bool(flags(scratch) & CL_MEM_ALLOC_HOST_PTR) == (memory == &host));
                memory->zero(scratch, 0, size);
                std::vector<unsigned char> back(size, 1);
                memory->read(scratch, back.data(), size);
                CHECK(std::count(back.begin(), back.end(), 0) == std::ptrdiff_t(size));
            }
        // What the device writes into a buffer on a host array (the field's sums) is in the array.
        std::vector<int64_t> field(100000, -1);
        const cpc::ocl::Buffer on_field =
            host.buffer(CL_MEM_READ_WRITE | CL_MEM_USE_HOST_PTR, sizeof(int64_t) * field.size(), field.data());
        const cl_long pattern = 0x0123456789abcdefll;
        REQUIRE(clEnqueueFillBuffer(queue, on_field.get(), &pattern, sizeof pattern, 0, sizeof(int64_t) * field.size(), 0,
                                    nullptr, nullptr) == CL_SUCCESS);
        host.sync_to_host(on_field, sizeof(int64_t) * field.size());
        CHECK(std::count(field.begin(), field.end(), int64_t(pattern)) == std::ptrdiff_t(field.size()));
    }
    clReleaseCommandQueue(queue);
}

TEST_CASE("where buffers live in host memory the mesh's arrays are the device's, for one synthesis at a time", "[opencl]") {
    REQUIRE_DEVICE();
    BuildContext b;
    cl_int status = CL_SUCCESS;
    cl_command_queue queue = clCreateCommandQueue(b.context, b.device.device, 0, &status);
    REQUIRE(status == CL_SUCCESS);
    {
        const cpc::ocl::Memory memory{b.context, queue, CL_MEM_READ_ONLY | CL_MEM_ALLOC_HOST_PTR, false};
        auto host_ptr = [](const cpc::ocl::Buffer& buffer) {
            void* p = nullptr;
            REQUIRE(clGetMemObjectInfo(buffer.get(), CL_MEM_HOST_PTR, sizeof p, &p, nullptr) == CL_SUCCESS);
            return p;
        };
        auto upload = [&](const cpc::MeshData& m, cpc::ocl::Storage storage) {
            cpc::ocl::DeviceMesh dm = cpc::ocl::upload_mesh(memory, m, 16, storage);
            cpc::ocl::upload_positions(memory, m, dm);
            cpc::ocl::upload_corners(memory, m, dm);
            cpc::ocl::upload_triangles(memory, m, dm);
            return dm;
        };
        const cpc::MeshData mesh = cpc::make_icosphere(1.0, 3);
        const uint32_t n = uint32_t(mesh.vertex_count());
        const cpc::ocl::DeviceMesh in_place = upload(mesh, cpc::ocl::Storage::InputOrder);
        CHECK(in_place.in_place);
        CHECK(host_ptr(in_place.positions) == mesh.positions.data());
        CHECK(host_ptr(in_place.areas) == mesh.vertex_areas.data());
        CHECK(host_ptr(in_place.corner_angles) == mesh.corner_angles.data());
        CHECK(host_ptr(in_place.triangles) == mesh.triangles.data());
        // Dropped when the synthesis ends, made again (on the same arrays) for the next.
        cpc::ocl::release_in_place(in_place);
        CHECK(!in_place.positions.get());
        CHECK(!in_place.corner_angles.get());
        CHECK(in_place.triangle_keys.get());  // built for the mesh: kept
        cpc::ocl::attach_in_place(memory, mesh, in_place);
        CHECK(host_ptr(in_place.positions) == mesh.positions.data());
        CHECK(host_ptr(in_place.corner_pairs) == mesh.corner_pairs.data());
        // Fronts still go along the curve: every vertex once, consecutive ones close together.
        const std::vector<uint32_t>& along = in_place.curve->vertices;
        std::vector<uint32_t> sorted = along;
        std::sort(sorted.begin(), sorted.end());
        std::vector<uint32_t> all(n);
        std::iota(all.begin(), all.end(), 0u);
        CHECK(sorted == all);
        auto mean_step = [&](const std::vector<uint32_t>& order) {
            double sum = 0;
            for (uint32_t k = 1; k < n; ++k) {
                const double* p = &mesh.positions[3 * size_t(order[k - 1])];
                const double* q = &mesh.positions[3 * size_t(order[k])];
                sum += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
            }
            return sum / (n - 1);
        };
        std::vector<uint32_t> shuffled = all;
        std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(7));
        INFO("mean step along the curve " << mean_step(along) << ", in input order " << mean_step(all) << ", shuffled "
                                          << mean_step(shuffled));
        CHECK(mean_step(along) < 0.25 * mean_step(shuffled));
        // Along the curve, and where buffers do not live in host memory (a GPU), everything is a copy.
        const cpc::ocl::DeviceMesh morton = upload(mesh, cpc::ocl::Storage::Morton);
        CHECK(!morton.in_place);
        CHECK(!morton.input_order);
        CHECK(host_ptr(morton.positions) == nullptr);
        const cpc::ocl::Memory device_memory{b.context, queue, CL_MEM_READ_ONLY, false};
        const cpc::ocl::DeviceMesh on_device = cpc::ocl::upload_mesh(device_memory, mesh, 16, cpc::ocl::Storage::InputOrder);
        CHECK(!on_device.in_place);
        CHECK(host_ptr(on_device.areas) == nullptr);
    }
    clReleaseCommandQueue(queue);
}

TEST_CASE("the mesh keeps its curve: made once, shared by its copies and every upload, and in Morton order", "[opencl]") {
    REQUIRE_DEVICE();
    const cpc::MeshData mesh = cpc::make_icosphere(1.0, 7);
    const size_t n = mesh.vertex_count(), t = mesh.triangles.size() / 3;
    const std::shared_ptr<const cpc::VertexCurve> curve = cpc::vertex_curve(mesh);
    CHECK(cpc::vertex_curve(mesh) == curve);
    const cpc::MeshData copy = mesh;
    CHECK(cpc::vertex_curve(copy) == curve);
    CHECK(cpc::triangle_curve(copy) == cpc::triangle_curve(mesh));
    // The vertices by the Morton code of their cell, input order within a cell; place inverts it.
    const cpc::MeshReport& r = mesh.report;
    const double scale = 1.0 / std::max({r.bbox_max[0] - r.bbox_min[0], r.bbox_max[1] - r.bbox_min[1],
                                         r.bbox_max[2] - r.bbox_min[2]});
    auto code = [&](uint32_t v) {
        uint64_t c = 0;
        for (int k = 0; k < 3; ++k) {
            const uint32_t q = uint32_t(std::clamp((mesh.positions[3 * v + k] - r.bbox_min[k]) * scale, 0.0, 1.0) * 1023.0);
            for (int b = 0; b < 10; ++b) c |= uint64_t((q >> b) & 1u) << (3 * b + k);
        }
        return c;
    };
    REQUIRE(curve->vertices.size() == n);
    size_t out_of_order = 0, misplaced = 0;
    for (size_t k = 0; k < n; ++k) {
        misplaced += curve->place[curve->vertices[k]] != k;
        if (k == 0) continue;
        const uint32_t a = curve->vertices[k - 1], b = curve->vertices[k];
        out_of_order += code(a) > code(b) || (code(a) == code(b) && a > b);
    }
    CHECK(misplaced == 0);
    CHECK(out_of_order == 0);
    // The triangles by their first corner's place, input order among equals.
    const std::vector<uint32_t>& triangles = *cpc::triangle_curve(mesh);
    REQUIRE(triangles.size() == t);
    out_of_order = 0;
    for (size_t k = 1; k < t; ++k) {
        const uint32_t pa = curve->place[mesh.triangles[3 * size_t(triangles[k - 1])]];
        const uint32_t pb = curve->place[mesh.triangles[3 * size_t(triangles[k])]];
        out_of_order += pa > pb || (pa == pb && triangles[k - 1] > triangles[k]);
    }
    CHECK(out_of_order == 0);
    // Uploads in either storage, in any context, take the mesh's curve: none is sorted again.
    BuildContext b;
    cl_int status = CL_SUCCESS;
    cl_command_queue queue = clCreateCommandQueue(b.context, b.device.device, 0, &status);
    REQUIRE(status == CL_SUCCESS);
    {
        const cpc::ocl::Memory memory{b.context, queue, CL_MEM_READ_ONLY | CL_MEM_ALLOC_HOST_PTR, false};
        for (const cpc::ocl::Storage storage : {cpc::ocl::Storage::InputOrder, cpc::ocl::Storage::Morton}) {
            const cpc::ocl::DeviceMesh dm = cpc::ocl::upload_mesh(memory, copy, 16, storage);
            cpc::ocl::upload_triangles(memory, copy, dm);
            CHECK(dm.curve == curve);
            CHECK(dm.triangle_order.of == cpc::triangle_curve(mesh));
            void* host = nullptr;  // the curve's own memory, where the device reads host memory
            REQUIRE(clGetMemObjectInfo(dm.triangle_order_buffer.get(), CL_MEM_HOST_PTR, sizeof host, &host, nullptr) ==
                    CL_SUCCESS);
            CHECK(host == triangles.data());
        }
    }
    clReleaseCommandQueue(queue);
}

TEST_CASE("the mesh keeps its dense rows where the device reads host memory: built once, the words of a fresh build",
          "[opencl]") {
    REQUIRE_DEVICE();
    BuildContext b;
    cl_int status = CL_SUCCESS;
    cl_command_queue queue = clCreateCommandQueue(b.context, b.device.device, 0, &status);
    REQUIRE(status == CL_SUCCESS);
    auto words_of = [&](const cpc::ocl::Buffer& buffer) {
        size_t bytes = 0;
        REQUIRE(clGetMemObjectInfo(buffer.get(), CL_MEM_SIZE, sizeof bytes, &bytes, nullptr) == CL_SUCCESS);
        std::vector<uint32_t> words(bytes / sizeof(uint32_t));
        REQUIRE(clEnqueueReadBuffer(queue, buffer.get(), CL_TRUE, 0, bytes, words.data(), 0, nullptr, nullptr) ==
                CL_SUCCESS);
        return words;
    };
    {
        const cpc::ocl::Memory host{b.context, queue, CL_MEM_READ_ONLY | CL_MEM_ALLOC_HOST_PTR, false};
        const cpc::ocl::Memory device{b.context, queue, CL_MEM_READ_ONLY, false};
        for (const cpc::MeshData& mesh : {fans(), cpc::make_icosphere(1.0, 5)}) {
            INFO(mesh.vertex_count() << " vertices");
            cpc::MeshData uncached = mesh;  // a copy without the cache: its rows built into the buffer
            uncached.cache = nullptr;
            const cpc::ocl::DeviceMesh fresh = cpc::ocl::upload_mesh(host, uncached, 16, cpc::ocl::Storage::Morton);
            cpc::ocl::upload_rows(host, uncached, fresh);
            CHECK(!fresh.kept_rows);
            const std::vector<uint32_t> want = words_of(fresh.rows);
            // The first upload that needs them builds the mesh's; every later one, in any context
            // or copy of the mesh, takes them: the buffer is on their memory, nothing built.
            const cpc::MeshData copy = mesh;
            std::shared_ptr<const cpc::HugeUninitVector<uint32_t>> kept;
            for (const cpc::MeshData* m : {&mesh, &copy, &mesh}) {
                const cpc::ocl::DeviceMesh dm = cpc::ocl::upload_mesh(host, *m, 16, cpc::ocl::Storage::Morton);
                cpc::ocl::upload_rows(host, *m, dm);
                REQUIRE(dm.kept_rows);
                if (!kept) kept = dm.kept_rows;
                CHECK(dm.kept_rows == kept);
                void* at = nullptr;
                REQUIRE(clGetMemObjectInfo(dm.rows.get(), CL_MEM_HOST_PTR, sizeof at, &at, nullptr) == CL_SUCCESS);
                CHECK(at == kept->data());
                CHECK(reinterpret_cast<std::uintptr_t>(at) % 64 == 0);  // rows are read as cache lines
                CHECK(words_of(dm.rows) == want);
            }
            CHECK(std::vector<uint32_t>(kept->begin(), kept->end()) == want);
            // A device with memory of its own gets a copy; the mesh's rows stay as they were.
            const cpc::ocl::DeviceMesh on_device = cpc::ocl::upload_mesh(device, mesh, 16, cpc::ocl::Storage::Morton);
            cpc::ocl::upload_rows(device, mesh, on_device);
            CHECK(!on_device.kept_rows);
            CHECK(words_of(on_device.rows) == want);
        }
    }
    clReleaseCommandQueue(queue);
    // Engines on one mesh, the second on the first's rows: the reference texture from both.
    const cpc::MeshData mesh = fans();
    cpc::Cascade c = cascade_for(mesh, cpc::LawKind::LogNormal, cpc::PatternKind::Disk, 77);
    c.metric = 0;
    const cpc::FieldData want = cpc::make_reference_engine(2)->synthesise(mesh, c, nullptr);
    for (int e = 0; e < 2; ++e) {
        INFO("engine " << e);
        const cpc::FieldData got = cpc::make_opencl_engine(-1)->synthesise(mesh, c, nullptr);
        CHECK(got.sums == want.sums);
        CHECK(got.log_q == want.log_q);
    }
    // Two engines in two threads on a mesh with no rows yet: one builds them, both get its texture.
    const cpc::MeshData fresh = fans();
    std::vector<cpc::FieldData> got(2);
    std::vector<std::thread> threads;
    for (int e = 0; e < 2; ++e)
        threads.emplace_back([&, e] { got[e] = cpc::make_opencl_engine(-1)->synthesise(fresh, c, nullptr); });
    for (std::thread& t : threads) t.join();
    for (const cpc::FieldData& g : got) CHECK(g.sums == want.sums);
}

TEST_CASE("OpenCL gives the reference texture on large meshes with long adjacency rows", "[opencl]") {
    REQUIRE_DEVICE();
    const auto reference = cpc::make_reference_engine(2);
    const auto engine = cpc::make_opencl_engine(-1);
    // Some 70,000 vertices with hubs of 24 neighbours throughout, and a 164k sphere.
    const cpc::MeshData hubs = fans(280);
    const cpc::MeshData sphere = cpc::make_icosphere(1.0, 7);
    REQUIRE(hubs.vertex_count() > 65536);
    int run = 0;
    for (const cpc::MeshData* m : {&hubs, &sphere})
        for (int metric : {0, 1})
            for (int surface = 0; surface < 2; ++surface, ++run) {
                cpc::Cascade c = cascade_for(*m, cpc::LawKind::LogNormal, cpc::PatternKind::Disk, 900 + run);
                c.L = 4 * c.l;
                c.metric = metric;
                c.surface_centres = surface == 1;
                INFO("mesh of " << m->vertex_count() << " vertices, metric " << metric << ", surface centres " << surface);
                const cpc::FieldData want = reference->synthesise(*m, c, nullptr);
                const cpc::FieldData got = engine->synthesise(*m, c, nullptr);
                CHECK(got.vertex_updates == want.vertex_updates);
                CHECK(got.sums == want.sums);
                CHECK(got.log_q == want.log_q);
            }
}

TEST_CASE("OpenCL is deterministic across runs, work-group sizes, launch splits, bucket widths and table overflows", "[opencl]") {
    REQUIRE_DEVICE();
    const cpc::MeshData m = cpc::make_icosphere(1.0, 5);
    const cpc::Cascade c = cascade_for(m, cpc::LawKind::LogNormal, cpc::PatternKind::Smooth, 5);
    const cpc::FieldData want = cpc::make_reference_engine(1)->synthesise(m, c, nullptr);
    const auto engine = cpc::make_opencl_engine(-1);
    CHECK(engine->synthesise(m, c, nullptr).log_q == want.log_q);
    CHECK(engine->synthesise(m, c, nullptr).log_q == want.log_q);  // mesh already resident
    for (unsigned launches : {1u, 7u, 50u}) {
        cpc::OpenCLTuning t;
        t.launches = launches;
        t.dense_workers = launches % 3 + 1;
        INFO(launches << " launches, " << t.dense_workers << " workers");
        CHECK(cpc::make_opencl_engine(-1, t)->synthesise(m, c, nullptr).log_q == want.log_q);
    }
    // Bucket widths from below float resolution (1e-60 rounds to 0: every distance its own
    // bucket) and a quarter of a mean edge (many buckets, heavy edges) to wider than the mesh (one
    // FIFO bucket): the same texture on the sphere, twice (the second from the state the first
    // left), and on hubs with more neighbours than a row holds.
    const cpc::MeshData hubs = fans();
    const cpc::Cascade hc = cascade_for(hubs, cpc::LawKind::LogNormal, cpc::PatternKind::Cone, 6);
    const cpc::FieldData hubs_want = cpc::make_reference_engine(1)->synthesise(hubs, hc, nullptr);
    for (double delta : {1e-60, 1e-9, 0.25, 1.0, 16.0, 1e6}) {
        cpc::OpenCLTuning t;
        t.delta_edges = delta;
        t.launches = 3;
        INFO("bucket width " << delta << " mean edges");
        const auto tuned = cpc::make_opencl_engine(-1, t);
        const cpc::FieldData got = tuned->synthesise(m, c, nullptr);
        CHECK(got.log_q == want.log_q);
        CHECK(got.vertex_updates == want.vertex_updates);
        CHECK(got.multipliers == want.multipliers);
        CHECK(tuned->synthesise(m, c, nullptr).log_q == want.log_q);
        const cpc::FieldData got_hubs = tuned->synthesise(hubs, hc, nullptr);
        CHECK(got_hubs.log_q == hubs_want.log_q);
        CHECK(got_hubs.vertex_updates == hubs_want.vertex_updates);
    }
    {
        cpc::Cascade fmm = c;
        fmm.metric = 1;
        fmm.surface_centres = true;
        cpc::OpenCLTuning t;
        t.stamp_limit = 4;
        INFO("fmm fronts with stamps that run out");
        const cpc::FieldData fmm_want = cpc::make_reference_engine(2)->synthesise(m, fmm, nullptr);
        CHECK(cpc::make_opencl_engine(-1, t)->synthesise(m, fmm, nullptr).log_q == fmm_want.log_q);
        // The table path's fmm workers: one (a scratch budget below a worker's state) to many,
        // over several launches.
        for (const uint64_t budget : {uint64_t(1), uint64_t(1) << 26}) {
            cpc::OpenCLTuning tables;
            tables.force_tables = true;
            tables.work_group = 7;
            tables.launches = 5;
            tables.scratch_budget = budget;
            INFO("fmm fronts on the table path, scratch budget " << budget);
            const auto engine_tables = cpc::make_opencl_engine(-1, tables);
            const cpc::FieldData got = engine_tables->synthesise(m, fmm, nullptr);
            CHECK(std::string(got.engine) == "opencl");
            CHECK(got.log_q == fmm_want.log_q);
            CHECK(got.vertex_updates == fmm_want.vertex_updates);
            CHECK(got.multipliers == fmm_want.multipliers);
            CHECK(engine_tables->description().find("reference") == std::string::npos);
        }
    }
    for (unsigned wg : {1u, 16u, 128u}) {
        cpc::OpenCLTuning t;
        t.force_tables = true;
        t.work_group = wg;
        t.scratch_budget = uint64_t(1) << 20;  // many launches per class
        INFO("table kernel, work-group " << wg);
        CHECK(cpc::make_opencl_engine(-1, t)->synthesise(m, c, nullptr).log_q == want.log_q);
    }
    // Work-group fronts: group sizes from one work-item (every round serial) to more work-items
    // than most buckets hold, and bucket widths from below float resolution to wider than the
    // mesh (one bucket: the rounds are plain Bellman-Ford), on the sphere and the hubs.
    for (unsigned wg : {1u, 7u, 16u, 128u})
        for (double delta : {1e-60, 0.25, 4.0, 1e6}) {
            cpc::OpenCLTuning t;
            t.force_tables = true;
            t.group_from_log = 6;  // tables up to 2^10 entries local, larger ones global
            t.work_group = wg;
            t.delta_edges = delta;
            t.scratch_budget = uint64_t(1) << 18;  // several launches of global tables
            INFO("work-group fronts, " << wg << " work-items, bucket width " << delta << " mean edges");
            const auto tuned = cpc::make_opencl_engine(-1, t);
            const cpc::FieldData got = tuned->synthesise(m, c, nullptr);
            CHECK(got.log_q == want.log_q);
            CHECK(got.vertex_updates == want.vertex_updates);
            const cpc::FieldData got_hubs = tuned->synthesise(hubs, hc, nullptr);
            CHECK(got_hubs.log_q == hubs_want.log_q);
            CHECK(got_hubs.vertex_updates == hubs_want.vertex_updates);
        }
    // A mesh much denser in one region than on average overflows the first tables; reruns fix it.
    const cpc::MeshData lopsided = lopsided_grid(120);
    const cpc::Cascade lc = cascade_for(lopsided, cpc::LawKind::Gamma, cpc::PatternKind::Disk, 8);
    const cpc::FieldData lopsided_want = cpc::make_reference_engine(2)->synthesise(lopsided, lc, nullptr);
    // Overflows from every kind of table: private, per-item global, local and global work-group ones.
    for (int kind = 0; kind < 3; ++kind) {
        cpc::OpenCLTuning t;
        t.force_tables = true;
        if (kind == 1) t.private_log = 9;
        if (kind == 2) t.group_from_log = 6, t.local_log = 8;
        INFO("table overflows, tuning " << kind);
        CHECK(cpc::make_opencl_engine(-1, t)->synthesise(lopsided, lc, nullptr).log_q == lopsided_want.log_q);
    }
}

TEST_CASE("OpenCL synthesis can be cancelled and then run again", "[opencl]") {
    REQUIRE_DEVICE();
    const cpc::MeshData m = cpc::make_icosphere(1.0, 5);
    cpc::Cascade c = cascade_for(m, cpc::LawKind::LogNormal, cpc::PatternKind::Disk, 2);
    cpc::OpenCLTuning t;
    t.launches = 8;
    const auto engine = cpc::make_opencl_engine(-1, t);
    int calls = 0;
    try {
        engine->synthesise(m, c, [&](double) { return ++calls >= 2; });
        FAIL("not cancelled");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_CANCELLED);
    }
    CHECK(calls == 2);
    // The cancelled run leaves no partial sums behind.
    CHECK(engine->synthesise(m, c, nullptr).log_q == cpc::make_reference_engine(2)->synthesise(m, c, nullptr).log_q);
}

TEST_CASE("a kernel that does not compile is reported with its build log", "[opencl]") {
    REQUIRE_DEVICE();
    const BuildContext b;
    try {
        cpc::ocl::build_program(b.context, b.device, "__kernel void broken(__global int* x) { x[0] = undeclared_name; }\n", "", "");
        FAIL("the build succeeded");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_DEVICE);
        CHECK_THAT(std::string(e.what()), Catch::Contains("build failed") && Catch::Contains("undeclared_name"));
    }
}

TEST_CASE("each kernel file builds on its own with the files it includes", "[opencl]") {
    REQUIRE_DEVICE();
    const BuildContext b;
    // Relative to the kernels' folder, so a path with spaces needs no quoting in the options.
    const struct InKernels {
        std::filesystem::path here = std::filesystem::current_path();
        InKernels() { std::filesystem::current_path(CPC_KERNELS_DIR); }
        ~InKernels() { std::filesystem::current_path(here); }
    } in_kernels;
    const std::pair<const char*, const char*> builds[] = {
        {"cascade.cl", ""}, {"metric.cl", ""}, {"orientation.cl", ""}, {"fronts.cl", ""}, {"fronts.cl", "#define CPC_DENSE_FRONTS\n"},
        {"fronts.cl", "#define CPC_DENSE_FRONTS\n#define CPC_PREFETCH\n#define CPC_INT64_ATOMICS\n"},
        {"fronts.cl", "#define CPC_DENSE_FRONTS\n#define CPC_BIG_ENDIAN\n"}, {"item.cl", ""},
        {"item.cl", "#define CPC_ITEM_PRIVATE\n"}, {"group.cl", ""}, {"group.cl", "#define CPC_GROUP_LOCAL\n"}};
    for (const auto& [file, defines] : builds) {
        INFO(file << " " << defines);
        std::ifstream in(file);
        REQUIRE(in);
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        try {
            const cpc::ocl::BuildResult built = cpc::ocl::build_program(b.context, b.device, text, defines,
                                                                           "-cl-std=CL1.2 -I .");
            CHECK(built.program != nullptr);
            clReleaseProgram(built.program);
        } catch (const cpc::Error& e) {
            FAIL(e.what());
        }
    }
}

TEST_CASE("built programs are cached on disk and reused", "[opencl]") {
    REQUIRE_DEVICE();
    const std::string dir = cpc_test::temp_dir("clcache");
    setenv("CPC_CACHE_DIR", dir.c_str(), 1);
    const auto first = cpc::make_opencl_engine(-1);
    CHECK_THAT(first->description(), !Catch::Contains("from cache"));
    size_t files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.path().extension() == ".bin";
    CHECK(files == 1);
    const auto second = cpc::make_opencl_engine(-1);
    CHECK_THAT(second->description(), Catch::Contains("from cache"));
    const cpc::MeshData m = cpc::make_torus(1.0, 0.4, 60, 30);
    const cpc::Cascade c = cascade_for(m, cpc::LawKind::TwoPoint, cpc::PatternKind::Cone, 4);
    CHECK(second->synthesise(m, c, nullptr).log_q == first->synthesise(m, c, nullptr).log_q);
    unsetenv("CPC_CACHE_DIR");
    std::filesystem::remove_all(dir);
}

TEST_CASE("device choice: a missing index is NO_DEVICE", "[opencl]") {
    try {
        cpc::make_opencl_engine(1000);
        FAIL("device 1000 exists");
    } catch (const cpc::Error& e) {
        CHECK(e.code() == CPC_ERROR_NO_DEVICE);
        CHECK_THAT(std::string(e.what()), Catch::Contains("1000"));
    }
}

TEST_CASE("a kernel the driver refuses is reported with its log and another kernel serves", "[opencl]") {
    REQUIRE_DEVICE();
    const cpc::MeshData m = cpc::make_icosphere(1.0, 4);
    const cpc::Cascade c = cascade_for(m, cpc::LawKind::LogNormal, cpc::PatternKind::Smooth, 21);
    const cpc::FieldData want = cpc::make_reference_engine(2)->synthesise(m, c, nullptr);
    // A kernel renamed by a #define is not in the program: clCreateKernel refuses its name, as a
    // driver refuses a kernel it cannot compile.
    const struct {
        const char* renamed;
        bool tables;
        const char* instead;
    } cases[] = {{"fronts_dense", false, "fronts on the table kernels"},
                 {"merge_sums", false, "fronts on the table kernels"},
                 {"fronts_item_private", true, ""},
                 {"fronts_item_global", true, ""},
                 {"fronts_group_local", true, ""},
                 {"fronts_group_global", true, ""},
                 {"fronts_item_metric", true, "fmm and euclidean fronts on the reference engine, oriented graph ones too"}};
    for (const auto& k : cases) {
        cpc::OpenCLTuning t;
        t.force_tables = k.tables;
        t.group_from_log = 8;  // every kind of table kernel has fronts to run
        t.local_log = 9;
        t.kernel_defines = std::string("#define ") + k.renamed + " " + k.renamed + "_elsewhere\n";
        INFO(k.renamed << " refused");
        const auto engine = cpc::make_opencl_engine(-1, t);
        const std::string description = engine->description();
        CHECK_THAT(description, Catch::Contains(std::string(k.renamed) + " refused by the driver (CL_INVALID_KERNEL_NAME)") &&
                                    Catch::Contains(k.instead));
        const cpc::FieldData got = engine->synthesise(m, c, nullptr);
        CHECK(got.log_q == want.log_q);
        CHECK(got.vertex_updates == want.vertex_updates);
        if (std::string(k.renamed) == "fronts_item_metric") {  // the fmm fronts go to the reference engine
            cpc::Cascade fmm = c;
            fmm.metric = 1;
            const cpc::FieldData got_fmm = engine->synthesise(m, fmm, nullptr);
            CHECK(std::string(got_fmm.engine) == "reference");
            CHECK(got_fmm.log_q == cpc::make_reference_engine(2)->synthesise(m, fmm, nullptr).log_q);
            // Oriented graph jobs too: the graph tables have no oriented version.
            cpc::SynthesisInputs oriented;
            oriented.anisotropy = 3.0;
            const cpc::SynthesisJob job = cpc::prepare_synthesis(m, c, oriented, 1.0);
            REQUIRE(job.cascade.metric == 0);
            CHECK_FALSE(cpc::engine_supports(*engine, job));
            const cpc::FieldData got_oriented = cpc::run_synthesis(*engine, 2, m, job, job.cascade, nullptr);
            CHECK(std::string(got_oriented.engine) != "opencl");  // the reference's oriented fronts
            CHECK(got_oriented.log_q ==
                  cpc::run_synthesis(*cpc::make_reference_engine(2), 2, m, job, job.cascade, nullptr).log_q);
        }
    }
    // Without any kernel for global tables, or without the counts, there is no OpenCL engine.
    const std::pair<const char*, const char*> fatal[] = {
        {"#define count_multipliers count_elsewhere\n", "count_multipliers refused by the driver"},
        {"#define fronts_item_global item_gone\n#define fronts_group_global group_gone\n", "no table kernel with global tables"}};
    for (const auto& [defines, message] : fatal) {
        cpc::OpenCLTuning t;
        t.force_tables = true;
        t.kernel_defines = defines;
        INFO(defines);
        try {
            cpc::make_opencl_engine(-1, t);
            FAIL("an engine was made");
        } catch (const cpc::Error& e) {
            CHECK(e.code() == CPC_ERROR_DEVICE);
            CHECK_THAT(std::string(e.what()), Catch::Contains(message));
        }
    }
}

TEST_CASE("without 64-bit atomics the sums are added in 32-bit halves and the texture is the same", "[opencl]") {
    REQUIRE_DEVICE();
    const auto reference = cpc::make_reference_engine(2);
    for (const bool tables : {false, true}) {
        cpc::OpenCLTuning t;
        t.force_tables = tables;
        t.group_from_log = 8;  // work-group fronts too
        t.kernel_defines = "#undef CPC_INT64_ATOMICS\n";
        const auto engine = cpc::make_opencl_engine(-1, t);
        for (const cpc::MeshData& m : {cpc::make_icosphere(1.0, 4), fans()}) {
            // Log-normal and gamma weights: sums of both signs, so carries and borrows cross the halves.
            for (const cpc::LawKind law : {cpc::LawKind::LogNormal, cpc::LawKind::Gamma}) {
                const cpc::Cascade c = cascade_for(m, law, cpc::PatternKind::Smooth, 31);
                INFO((tables ? "table kernels" : "dense fronts") << ", " << m.vertex_count() << " vertices, law " << c.law.name());
                const cpc::FieldData want = reference->synthesise(m, c, nullptr);
                const cpc::FieldData got = engine->synthesise(m, c, nullptr);
                CHECK(got.log_q == want.log_q);
                CHECK(got.vertex_updates == want.vertex_updates);
                CHECK(got.multipliers == want.multipliers);
            }
        }
    }
}

// The table kernels on Oclgrind, a simulator that checks what PoCL's work-groups (their items run
// one after another) cannot: races between work-items (--data-races), reads of uninitialized
// memory (--uninitialized) and accesses out of bounds.  tests/oclgrind.sh runs these under it and
// fails on any report; here each texture must be the reference engine's, bit for bit.  Tiny
// meshes: the simulator interprets every instruction.
namespace {

bool on_oclgrind() {
    for (const auto& d : cpc::ocl::list_devices())
        if (d.platform_name.find("Oclgrind") != std::string::npos) return true;
    return false;
}

// The part of a mesh nearest its vertex 0: `count` vertices and the triangles among them.
cpc::MeshData slice(const cpc::MeshData& m, size_t count) {
    const size_t n = m.vertex_count();
    std::vector<std::pair<double, uint32_t>> by_distance(n);
    for (uint32_t v = 0; v < n; ++v) {
        double d = 0;
        for (int k = 0; k < 3; ++k) d += std::pow(m.positions[3 * v + k] - m.positions[k], 2);
        by_distance[v] = {d, v};
    }
    std::sort(by_distance.begin(), by_distance.end());
    std::vector<uint32_t> index(n, UINT32_MAX);
    std::vector<double> p;
    for (size_t i = 0; i < std::min(count, n); ++i) {
        const uint32_t v = by_distance[i].second;
        index[v] = uint32_t(i);
        p.insert(p.end(), m.positions.begin() + 3 * v, m.positions.begin() + 3 * v + 3);
    }
    std::vector<uint32_t> t;
    for (size_t f = 0; f + 2 < m.triangles.size(); f += 3)
        if (index[m.triangles[f]] != UINT32_MAX && index[m.triangles[f + 1]] != UINT32_MAX &&
            index[m.triangles[f + 2]] != UINT32_MAX)
            t.insert(t.end(), {index[m.triangles[f]], index[m.triangles[f + 1]], index[m.triangles[f + 2]]});
    return cpc::build_mesh_data(p, t, {});
}

// A wheel: a hub of `spokes` neighbours in `rings` rings of slightly jittered vertices, so a front
// through the hub queues its whole first ring at once and every work-item relaxing that ring
// offers distances to the hub and to the same neighbours in the same round.
cpc::MeshData wheel(uint32_t spokes, uint32_t rings) {
    std::vector<double> p = {0, 0, 0};
    std::vector<uint32_t> t;
    for (uint32_t i = 1; i <= rings; ++i)
        for (uint32_t j = 0; j < spokes; ++j) {
            const double a = 6.283185307179586 * (j + 0.2 * (i % 2)) / spokes, rad = i * (1 + 0.03 * ((i + j) % 3));
            p.insert(p.end(), {rad * std::cos(a), rad * std::sin(a), 0.05 * ((i * j) % 4)});
        }
    auto at = [&](uint32_t i, uint32_t j) { return 1 + (i - 1) * spokes + j % spokes; };
    for (uint32_t j = 0; j < spokes; ++j) t.insert(t.end(), {0, at(1, j), at(1, j + 1)});
    for (uint32_t i = 1; i < rings; ++i)
        for (uint32_t j = 0; j < spokes; ++j)
            t.insert(t.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    return cpc::build_mesh_data(p, t, {});
}

// The tier's engines build the kernels in CPC_TEST_KERNEL_DIR where it is set: the mutants of
// tools/oclgrind-mutations.sh.
void use_test_kernels(cpc::OpenCLTuning& t) {
    if (const char* dir = std::getenv("CPC_TEST_KERNEL_DIR"); dir && *dir) t.kernel_dir = dir;
}

// The engine's texture against the reference's, bit for bit, with its counts.
void check_like_reference(cpc::Engine& reference, cpc::Engine& engine, const cpc::MeshData& m, const cpc::Cascade& c) {
    const cpc::FieldData want = reference.synthesise(m, c, nullptr);
    const cpc::FieldData got = engine.synthesise(m, c, nullptr);
    CHECK(std::string(got.engine) == "opencl");
    CHECK(got.multipliers == want.multipliers);
    CHECK(got.vertex_updates == want.vertex_updates);
    CHECK(got.log_q == want.log_q);
}

// Every table kernel with work-groups of `wg` items: the default classes (private, per-item
// global, work-group tables from 2^10 entries), every front one per work-group (local tables up
// to 2^8 entries, then global), and large private tables with the sums in 32-bit halves, the
// last two with first tables a quarter of their size, so most fronts overflow and are rerun at
// every level; on icospheres 2 and 3, the hub fans, a lopsided grid (crowded in one corner) and a
// slice of the bunny.
void oclgrind_tier(unsigned wg) {
    if (!on_oclgrind()) {
        cpc_test::cannot_run("not under oclgrind (tests/oclgrind.sh runs this tier)");
        return;
    }
    std::vector<cpc::MeshData> meshes;
    meshes.push_back(cpc::make_icosphere(1.0, 2));
    meshes.push_back(cpc::make_icosphere(1.0, 3));
    meshes.push_back(fans());
    meshes.push_back(lopsided_grid(24));
    const std::string bunny = cpc_test::shared_mesh("bunny.obj");
    if (bunny.empty()) {
        cpc_test::cannot_run("no ../shared/meshes/bunny.obj");
        return;
    }
    meshes.push_back(slice(cpc::load_mesh_file(bunny), 400));
    std::vector<cpc::OpenCLTuning> tunings(3);
    for (cpc::OpenCLTuning& t : tunings) t.force_tables = true, t.work_group = wg, use_test_kernels(t);
    tunings[1].group_from_log = 6;
    tunings[1].local_log = 8;
    tunings[2].private_log = 8;
    for (size_t k = 1; k < tunings.size(); ++k) tunings[k].table_shrink = 2;  // tables forced to overflow
    tunings[2].kernel_defines = "#undef CPC_INT64_ATOMICS\n";  // sums added in 32-bit halves
    const auto reference = cpc::make_reference_engine(1);
    for (size_t k = 0; k < tunings.size(); ++k) {
        const auto engine = cpc::make_opencl_engine(-1, tunings[k]);
        for (size_t i = 0; i < meshes.size(); ++i) {
            const cpc::MeshData& m = meshes[i];
            cpc::Cascade c = cascade_for(m, cpc::LawKind::LogNormal, cpc::PatternKind::Cone, 40 + i);
            c.surface_centres = (i + k) % 2 == 1;
            INFO("tuning " << k << ", mesh " << i << " of " << m.vertex_count() << " vertices, work-group " << wg);
            check_like_reference(*reference, *engine, m, c);
        }
    }
}

// The fmm or euclidean fronts of the table path (fronts_item_metric: a worker per work-item,
// work-groups of 7) on the hub fans and 300 vertices of the shared bunny, centres on the surface
// and at vertices, plain, with maps and the curvature density (each item's own draw), and
// oriented (the exponential map's state per worker); for the graph metric (0) the oriented
// fronts are fronts_item_metric's, the others the graph tables'.
void oclgrind_metric(int metric) {
    if (!on_oclgrind()) {
        cpc_test::cannot_run("not under oclgrind (tests/oclgrind.sh runs this tier)");
        return;
    }
    const std::string bunny = cpc_test::shared_mesh("bunny.obj");
    if (bunny.empty()) {
        cpc_test::cannot_run("no ../shared/meshes/bunny.obj");
        return;
    }
    const cpc::MeshData meshes[] = {fans(), slice(cpc::load_mesh_file(bunny), 300)};
    cpc::OpenCLTuning t;
    t.force_tables = true;
    t.work_group = 7;
    use_test_kernels(t);
    const auto engine = cpc::make_opencl_engine(-1, t);
    const auto reference = cpc::make_reference_engine(1);
    for (size_t i = 0; i < 2; ++i)
        for (const bool surface : {true, false}) {
            cpc::Cascade c = cascade_for(meshes[i], cpc::LawKind::Gamma, cpc::PatternKind::Smooth, 60 + i + metric);
            c.metric = metric;
            c.surface_centres = surface;
            INFO("metric " << metric << ", mesh " << i << ", surface centres " << surface);
            check_like_reference(*reference, *engine, meshes[i], c);
            VaryingInputs inputs(meshes[i], false);
            cpc::SynthesisInputs oriented;
            oriented.anisotropy = 2.0;
            oriented.axis = {{0.0, 1.0, 0.0}};
            for (const cpc::SynthesisInputs* in : {&inputs.both, &oriented}) {
                const cpc::SynthesisJob job = cpc::prepare_synthesis(meshes[i], c, *in, 1.0);
                const cpc::FieldData want = cpc::run_synthesis(*reference, 1, meshes[i], job, job.cascade, nullptr);
                const cpc::FieldData got = cpc::run_synthesis(*engine, 1, meshes[i], job, job.cascade, nullptr);
                CHECK(std::string(got.engine) == "opencl");
                CHECK(got.multipliers == want.multipliers);
                CHECK(got.vertex_updates == want.vertex_updates);
                CHECK(got.log_q == want.log_q);
            }
        }
}

// Contention for the work-group fronts, which their atomics must resolve: every front one per
// work-group of 32 items, its table a quarter of its usual size (so probes collide and tables
// overflow), in local memory and in global scratch; on a wheel of 48 spokes, whose first ring is
// relaxed all in one round, every item offering distances to the hub and to shared neighbours,
// and on icosphere 3.
void oclgrind_contention() {
    if (!on_oclgrind()) {
        cpc_test::cannot_run("not under oclgrind (tests/oclgrind.sh runs this tier)");
        return;
    }
    const cpc::MeshData meshes[] = {wheel(48, 5), cpc::make_icosphere(1.0, 3)};
    const auto reference = cpc::make_reference_engine(1);
    for (const unsigned local_log : {8u, 1u}) {  // 1: below the least local table, so none
        cpc::OpenCLTuning t;
        t.force_tables = true;
        t.work_group = 32;
        t.group_from_log = 6;
        t.local_log = local_log;
        t.table_shrink = 2;
        use_test_kernels(t);
        const auto engine = cpc::make_opencl_engine(-1, t);
        for (size_t i = 0; i < 2; ++i) {
            cpc::Cascade c = cascade_for(meshes[i], cpc::LawKind::LogNormal, cpc::PatternKind::Cone, 70 + i);
            c.surface_centres = i == 1;
            INFO((local_log > 1 ? "local" : "global") << " tables, mesh " << i);
            check_like_reference(*reference, *engine, meshes[i], c);
        }
    }
}

}  // namespace

TEST_CASE("the table kernels under oclgrind with work-groups of 1 give the reference texture", "[.][oclgrind]") {
    oclgrind_tier(1);
}
TEST_CASE("the table kernels under oclgrind with work-groups of 7 give the reference texture", "[.][oclgrind]") {
    oclgrind_tier(7);
}
TEST_CASE("the table kernels under oclgrind with work-groups of 32 give the reference texture", "[.][oclgrind]") {
    oclgrind_tier(32);
}
TEST_CASE("the table kernels under oclgrind with work-groups of 64 give the reference texture", "[.][oclgrind]") {
    oclgrind_tier(64);
}
TEST_CASE("the table kernels under oclgrind contend for slots and distances and give the reference texture",
          "[.][oclgrind]") {
    oclgrind_contention();
}
TEST_CASE("the fmm fronts of the table path under oclgrind give the reference texture", "[.][oclgrind]") {
    oclgrind_metric(1);
}
TEST_CASE("the euclidean fronts of the table path under oclgrind give the reference texture", "[.][oclgrind]") {
    oclgrind_metric(2);
}
TEST_CASE("the oriented graph fronts of the table path under oclgrind give the reference texture", "[.][oclgrind]") {
    oclgrind_metric(0);
}

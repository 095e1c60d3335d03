// SPDX-License-Identifier: Apache-2.0
// The OpenCL engine's scheduler: the mesh's CSR adjacency and areas live on the device
// (uploaded once per mesh, in a locality-friendly vertex order); multipliers
// are counted and drawn on the device with the reference's own process code
// (kernels/cascade.cl); fronts run in classes of table capacity sized from
// each multiplier's expected ball, many multipliers per launch; the fixed
// point sums come back and are put in the input's vertex order.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <list>
#include <numeric>

#include "engine/engine.hpp"
#include "engine/multipliers.hpp"
#include "engine/orientation.hpp"
#include "geodesic/bounded_front.hpp"
#include "opencl/device_mesh.hpp"
#include "opencl/kernel_sources.hpp"
#include "opencl/program.hpp"
#include "util/error.hpp"
#include "util/timing.hpp"

namespace cpc {
namespace {


using ocl::check;

using ocl::Buffer;
using ocl::Context;
using ocl::DeviceMesh;
using ocl::Kernel;
using ocl::Program;
using ocl::Queue;
using ocl::reserve_huge;

class OpenCLEngine final : public Engine {
public:
    OpenCLEngine(int device_index, const OpenCLTuning& tuning)
        : device_(ocl::choose_device(device_index)), tuning_(tuning) {
        if (tuning_.work_group == 0) tuning_.work_group = 64;
        if (!(tuning_.delta_edges > 0)) tuning_.delta_edges = OpenCLTuning().delta_edges;
        cl_int status = CL_SUCCESS;
        context_ = Context(clCreateContext(nullptr, 1, &device_.device, nullptr, nullptr, &status));
        check(status, "clCreateContext");
        queue_ = Queue(clCreateCommandQueue(context_.get(), device_.device, 0, &status));
        check(status, "clCreateCommandQueue");
        cl_device_type type = 0;
        clGetDeviceInfo(device_.device, CL_DEVICE_TYPE, sizeof type, &type, nullptr);
        cl_uint units = 1;
        clGetDeviceInfo(device_.device, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof units, &units, nullptr);
        size_t max_group = 0;  // the kernels require their work-group size: no more than the device takes
        clGetDeviceInfo(device_.device, CL_DEVICE_MAX_WORK_GROUP_SIZE, sizeof max_group, &max_group, nullptr);
        if (max_group > 0) tuning_.work_group = std::min<unsigned>(tuning_.work_group, unsigned(max_group));
        // Few large cores: dense per-worker state beats hashing; many small ones: tables per front.
        dense_workers_ = ((type & CL_DEVICE_TYPE_GPU) || tuning_.force_tables) ? 0 : std::max<cl_uint>(1, units);
        if (tuning_.dense_workers && dense_workers_) dense_workers_ = tuning_.dense_workers;
        // A CPU's buffers live in host memory: allocated there, they are mapped without copies.
        if (type & CL_DEVICE_TYPE_CPU) fill_flags_ |= CL_MEM_ALLOC_HOST_PTR;
        whole_host_writes_ = device_.name == "Oclgrind Simulator";  // ocl::Memory::whole_host_writes
        // Work-group fronts keep their tables in local memory up to what 32 KiB of it holds (8
        // uints an entry), less the group's counters.
        cl_ulong local_memory = 0;
        clGetDeviceInfo(device_.device, CL_DEVICE_LOCAL_MEM_SIZE, sizeof local_memory, &local_memory, nullptr);
        const cl_ulong local_table = std::min<cl_ulong>(local_memory > 256 ? local_memory - 256 : 0, 32 << 10);
        local_log_ = 0;
        while (local_log_ < 24 && (cl_ulong(32) << (local_log_ + 1)) <= local_table) ++local_log_;
        if (tuning_.local_log) local_log_ = std::min(local_log_, tuning_.local_log);
        if (local_log_ < 6) local_log_ = 0;  // no local tables
        group_from_log_ = tuning_.group_from_log ? tuning_.group_from_log : 10;
        private_log_ = std::clamp(tuning_.private_log ? tuning_.private_log : 6u, 6u, 10u);
        cpu_ = (type & CL_DEVICE_TYPE_CPU) != 0;
        build_kernels(dense_workers_ == 0);
        if (dense_workers_ > 0 && !fronts_dense_.get()) {
            dense_workers_ = 0;  // the driver refused the dense fronts: the table kernels serve
            build_kernels(true);
            refused_ += "; fronts on the table kernels";
        }
        cl_ulong max_alloc = 0;
        clGetDeviceInfo(device_.device, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof max_alloc, &max_alloc, nullptr);
        scratch_budget_ = std::min<cl_ulong>(max_alloc / 2, cl_ulong(256) << 20);
        metric_budget_ = std::min<cl_ulong>(max_alloc, cl_ulong(4) << 30);
        units_ = units;
    }

    const char* name() const override { return "opencl"; }
    // fmm and euclidean: on the dense kernel or fronts_item_metric, unless asked otherwise (or refused).
    bool metrics_on_reference() const {
        return tuning_.reference_for_metrics || (dense_workers_ == 0 && !fronts_item_metric_.get());
    }
    std::string description() const override {
        // Without fronts_item_metric the table path has no oriented graph fronts either.
        const bool refused = dense_workers_ == 0 && !fronts_item_metric_.get();
        const char* on_reference = !metrics_on_reference() ? ""
                                   : refused ? "; fmm and euclidean fronts on the reference engine, oriented graph ones too"
                                             : "; fmm and euclidean fronts on the reference engine";
        return "OpenCL: " + device_.name + " (" + device_.platform_name + ")" +
               (program_from_cache_ ? ", program from cache" : "") + on_reference + refused_;
    }

    FieldData synthesise(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress,
                         const WorkShare& share) override {
        if (cascade.metric != 0 && metrics_on_reference()) {
            // Where the driver refused the kernels of the other metrics (and when asked, see
            // OpenCLTuning), they run on the reference engine.
            if (!reference_) reference_ = make_reference_engine(0);
            return reference_->synthesise(mesh, cascade, progress, share);
        }
        return run(mesh, cascade, progress, share, nullptr);
    }

    // Oriented patterns on the workers (cpc_oriented_add): the dense kernel's or
    // fronts_item_metric's, every metric; anisotropy 1 is the round texture.
    FieldData synthesise_oriented(const MeshData& mesh, const Cascade& cascade, const Orientation& orientation,
                                  const ProgressFn& progress, const WorkShare& share) override {
        if (orientation.anisotropy == 1.0) return synthesise(mesh, cascade, progress, share);
        if (cascade.metric != 0 && metrics_on_reference()) {
            if (!reference_) reference_ = make_reference_engine(0);
            return reference_->synthesise_oriented(mesh, cascade, orientation, progress, share);
        }
        if (!supports(cascade).orientation) return Engine::synthesise_oriented(mesh, cascade, orientation, progress, share);
        return run(mesh, cascade, progress, share, &orientation);
    }

private:
    FieldData run(const MeshData& mesh, const Cascade& cascade, const ProgressFn& progress, const WorkShare& share,
                  const Orientation* orientation) {
        const auto t0 = Clock::now();
        FieldData out;
        out.engine = "opencl";
        out.threads = 0;
        const DeviceMesh& dm = upload(mesh, cascade);
        const InPlace in_place(dm, queue_.get());
        prepare(mesh, cascade, dm, orientation != nullptr);
        out.seconds_upload = seconds_since(t0);

        // Counts, per vertex or per triangle.
        const auto t1 = Clock::now();
        const uint32_t items = cascade.surface_centres ? dm.t : dm.n;
        DeviceMesh::Outputs& outputs = output_buffers(dm, items);
        // The graph tables have no room for the map: oriented graph fronts run on the workers too.
        const bool workers = dense_workers_ > 0 || cascade.metric != 0 || orientation;
        const bool varied = cascade.maps || cascade.curvature;
        Job job = count_items(mesh, cascade, share, dm, items, outputs.counts, workers && varied);
        if (orientation) orient(*orientation, dm, job);
        if (workers) {
            // Workers draw each item's multipliers as they take it: no per-multiplier buffers.
            out.seconds_sampling = seconds_since(t1);
            const auto t2 = Clock::now();
            if (dense_workers_ > 0) {
                const Buffer in_field = sums_in_field(dm, out);
                const Buffer& sums = in_field.get() ? in_field : outputs.sums_buffer(memory(), dm.n);
                run_dense(dm, cascade, job, items, outputs.counts, sums, progress);
                out.seconds_fronts = seconds_since(t2);
                finish(out, dm, cascade, sums, job.totals, in_field.get() ? SumsAt::Field : SumsAt::InputOrder, t0,
                       progress);
                return out;
            }
            run_item_metric(dm, cascade, job, items, outputs.counts, outputs.sums_buffer(memory(), dm.n), progress);
            out.seconds_fronts = seconds_since(t2);
            finish(out, dm, cascade, outputs.sums, job.totals, SumsAt::Internal, t0, progress);
            return out;
        }

        // Per-front tables: the multipliers drawn first, laid out along the Morton curve
        // (triangles by their first corner), so consecutive fronts share cached data.
        TableDraws d = draw_for_tables(mesh, cascade, share, dm, job, outputs.counts);
        out.multipliers = d.count;
        memory().zero(outputs.sums_buffer(memory(), dm.n), 0, sizeof(cl_long) * dm.n);
        Classes classes = table_classes(dm, d);
        out.seconds_sampling = seconds_since(t1);
        const auto t2 = Clock::now();
        run_tables(dm, cascade, d, classes, outputs.sums, job.totals, progress);
        out.seconds_fronts = seconds_since(t2);
        finish(out, dm, cascade, outputs.sums, job.totals, SumsAt::Internal, t0, progress);
        return out;
    }

public:
    // Maps and the curvature density, every metric: the workers (the dense kernel, the table
    // path's fmm and euclidean fronts) draw each item's multipliers from its own parameters;
    // for the graph table kernels they are drawn on the host; the reference runs what the
    // driver refused.  Oriented patterns, every metric: the dense kernel's fronts, or on the
    // table path fronts_item_metric's (the graph ones there unless the driver refused it).
    EngineSupport supports(const Cascade& cascade) const override {
        const bool oriented = dense_workers_ > 0 || cascade.metric != 0 || fronts_item_metric_.get();
        return {true, true, oriented};
    }

private:
    // Multipliers in the table kernels' layout: three seeds (internal vertices) each, then r, 1/r, ln W.
    struct HostDraws {
        std::vector<uint32_t> seed_vertex;
        std::vector<float> seed_dist, radius, inv_radius, log_w;
    };

    // The share's multipliers as the reference enumerates them (visit_multipliers), items along
    // the Morton curve as the device draws them.
    static HostDraws draw_on_host(const MeshData& mesh, const Cascade& cascade, const DeviceMesh& dm,
                                  const WorkShare& share) {
        HostDraws d;
        std::vector<uint32_t> internal(dm.n);
        for (uint32_t v = 0; v < dm.n; ++v) internal[dm.input_vertex(v)] = v;
        const bool surface = cascade.surface_centres;
        const std::pair<std::size_t, std::size_t> range = share_items(mesh, cascade, share);
        const uint32_t items = surface ? dm.t : dm.n;
        for (uint32_t k = 0; k < items; ++k) {
            const uint32_t item = surface ? dm.triangle_order[k] : dm.input_vertex(dm.curve_vertex(k));
            if (item < range.first || item >= range.second) continue;
            visit_multipliers(mesh, cascade, item, [&](const kc::cpc_seeds& s, const Multiplier& m) {
                for (uint32_t i = 0; i < 3; ++i) {
                    d.seed_vertex.push_back(i < s.count ? internal[s.vertex[i]] : 0xffffffffu);  // CPC_EMPTY
                    d.seed_dist.push_back(i < s.count ? s.dist[i] : 0.0f);
                }
                d.radius.push_back(m.radius);
                d.inv_radius.push_back(m.inv_radius);
                d.log_w.push_back(m.log_w);
            });
        }
        if (d.radius.size() >= (std::size_t(1) << 31)) fail(CPC_ERROR_TOO_MUCH_WORK, "more than 2^31 multipliers drawn");
        return d;
    }

    // What the multipliers are drawn from, as the kernels take it.
    struct Draws {
        cl_int surface;
        cl_ulong seed;
        double inv_l2, span;
        cl_int law;
    };

    // What this synthesis's fronts read of the mesh on the device: rows for the dense graph
    // fronts (and the table path's oriented ones), CSR for the table kernels and euclidean
    // fronts, corners for fmm fronts, the triangles for centres on the surface.
    void prepare(const MeshData& mesh, const Cascade& cascade, const DeviceMesh& dm, bool oriented) {
        ocl::attach_in_place(memory(), mesh, dm);
        const bool graph = cascade.metric == int(MetricKind::Graph);
        const bool dense_graph = dense_workers_ > 0 && graph;
        if (!(dense_graph && !cascade.surface_centres && !oriented) && !dm.positions.get())
            ocl::upload_positions(memory(), mesh, dm);
        if ((dense_graph || (graph && oriented)) && !dm.rows.get()) ocl::upload_rows(memory(), mesh, dm);
        if ((dense_workers_ == 0 || cascade.metric == int(MetricKind::Euclidean) || oriented) && !dm.row_offsets.get())
            ocl::upload_csr(memory(), mesh, dm);
        if (cascade.metric == int(MetricKind::Fmm) && !dm.corner_offsets.get()) ocl::upload_corners(memory(), mesh, dm);
        if (cascade.surface_centres && !dm.triangle_keys.get()) ocl::upload_triangles(memory(), mesh, dm);
    }

    // The buffers on the mesh's own arrays, dropped when a synthesis ends (the mesh may not
    // outlive it), once the device is done with them.
    struct InPlace {
        const DeviceMesh& dm;
        cl_command_queue queue;
        InPlace(const DeviceMesh& d, cl_command_queue q) : dm(d), queue(q) {}
        InPlace(const InPlace&) = delete;
        InPlace& operator=(const InPlace&) = delete;
        ~InPlace() {
            clFinish(queue);
            ocl::release_in_place(dm);
        }
    };

    // What a synthesis's fronts draw from and add to.
    struct Job {
        Draws draws{};
        Buffer law_p, totals;            // the law's parameters; vertex updates and multipliers
        Buffer item_params, item_rows;   // the items' own draws and each item's row (maps, curvature)
        cl_int curved = 0;               // candidates thinned to the curvature-adapted density
        bool oriented = false;           // the dense kernel's oriented patterns, with these:
        Buffer directions, normals;
        double anisotropy = 1;
        std::vector<uint32_t> count_host;  // the counts, where they were read back (else empty)
    };

    // Each item's count and, where it has multipliers, its own draw (a row of CPC_ITEM_WORDS in
    // fronts.cl, item_rows[k] the row of item k) where maps or the curvature density vary the
    // process, as Cascade's count, multiplier and keeps compute them, so the workers draw and
    // keep the reference's multipliers.  Nine items in ten have none, which the count's first
    // uniform says whatever the density factor (at most 4): only the others pay for the factor's
    // bound, and only they have rows.
    void own_draws(const MeshData& mesh, const Cascade& cascade, const WorkShare& share, const DeviceMesh& dm,
                   uint32_t items, const Buffer& counts, Job& job) {
        constexpr std::size_t words = 6, chunk = 16384;
        const std::size_t chunks = (items + chunk - 1) / chunk;
        std::vector<uint32_t> count(items, 0), row(items, 0);
        std::vector<std::vector<double>> rows(chunks);  // each chunk's, in item order
        const bool surface = cascade.surface_centres;
        const CurvatureDensity* curvature = cascade.curvature.get();
        const std::pair<std::size_t, std::size_t> range = share_items(mesh, cascade, share);
        const uint32_t purpose = surface ? CPC_STREAM_TRIANGLE_COUNT : CPC_STREAM_COUNT;
        run_chunks(chunks, 0, nullptr, [&]() {
            return [&](std::size_t c) {
                const uint32_t end = uint32_t(std::min<std::size_t>(items, (c + 1) * chunk));
                for (uint32_t k = uint32_t(c * chunk); k < end; ++k) {
                    const uint32_t item = surface ? k : dm.input_vertex(k);
                    const double area = item_area(mesh, cascade, item);
                    if (item < range.first || item >= range.second || !(area > 0)) continue;
                    const double density = !cascade.maps ? cascade.density()
                                           : surface      ? cascade.in_triangle(item).density()
                                                          : cascade.at_vertex(item).density();
                    const double upper = density * (curvature ? 4.0 : 1.0) * area;
                    const uint32_t key = surface ? mesh.triangle_key(item) : mesh.vertex_key(item);
                    kc::cpc_stream stream;
                    kc::cpc_stream_init(&stream, cascade.seed, key, 0u, purpose);
                    if (kc::cpc_uniform(&stream) <= 1.0 - upper) continue;  // cpc_poisson_inversion's zero
                    count[k] = surface ? cascade.count_in_triangle(item, area, key) : cascade.count_at(item, area, key);
                    if (count[k] == 0) continue;
                    const LocalParameters p = surface ? cascade.in_triangle(item) : cascade.at_vertex(item);
                    const kc::cpc_law_desc law = p.law.descriptor();
                    const double K = !curvature ? 0.0 : surface ? curvature->triangle[item] : curvature->vertex[item];
                    const double bound = curvature ? Cascade::curvature_bound(K, p.l, p.L) : 1.0;
                    row[k] = uint32_t(rows[c].size() / words);
                    rows[c].insert(rows[c].end(), {1.0 / (p.l * p.l), 1.0 / (p.l * p.l) - 1.0 / (p.L * p.L), law.p[0],
                                                   law.p[1], K, bound});
                }
            };
        });
        std::vector<std::size_t> base(chunks + 1, 0);  // the chunks' rows one after another
        for (std::size_t c = 0; c < chunks; ++c) base[c + 1] = base[c] + rows[c].size() / words;
        ocl::Filling<double> params(memory(), std::max<std::size_t>(1, words * base[chunks]));
        for (std::size_t c = 0; c < chunks; ++c) {
            std::copy(rows[c].begin(), rows[c].end(), params.data() + words * base[c]);
            const uint32_t end = uint32_t(std::min<std::size_t>(items, (c + 1) * chunk));
            for (uint32_t k = uint32_t(c * chunk); k < end; ++k) row[k] += uint32_t(base[c]);
        }
        check(clEnqueueWriteBuffer(queue_.get(), counts.get(), CL_TRUE, 0, sizeof(uint32_t) * items, count.data(), 0,
                                   nullptr, nullptr),
              "clEnqueueWriteBuffer");
        job.item_params = params.done();
        job.item_rows = buffer(CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(uint32_t) * items, row.data());
        job.curved = cascade.curvature != nullptr;
    }

    // Counts each item's multipliers (of a share or a block, only its own items'), on the
    // device, or with `varied` on the host with each item's own draw, and sets up what the
    // fronts draw from.
    Job count_items(const MeshData& mesh, const Cascade& cascade, const WorkShare& share, const DeviceMesh& dm,
                    uint32_t items, const Buffer& counts, bool varied) {
        Job job;
        const bool surface = cascade.surface_centres;
        const cl_ulong seed = cascade.seed;
        const cl_int surface_flag = surface;
        if (varied && items > 0) {
            own_draws(mesh, cascade, share, dm, items, counts, job);
        } else {
            count_on_device(mesh, cascade, share, dm, items, counts, job);
        }
        const kc::cpc_law_desc law = cascade.law.descriptor();
        job.law_p = buffer(CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof law.p, (void*)law.p);
        const double inv_l2 = 1.0 / (cascade.l * cascade.l);
        job.draws = Draws{surface_flag, seed, inv_l2, inv_l2 - 1.0 / (cascade.L * cascade.L), cl_int(law.kind)};
        const cl_ulong zeros[2] = {0, 0};
        job.totals = buffer(CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof zeros, (void*)zeros);
        return job;
    }

    // The counts of a process that is one over the surface, on the device.
    void count_on_device(const MeshData& mesh, const Cascade& cascade, const WorkShare& share, const DeviceMesh& dm,
                         uint32_t items, const Buffer& counts, Job& job) {
        const bool surface = cascade.surface_centres;
        const cl_ulong seed = cascade.seed;
        const cl_int surface_flag = surface;
        set_args(count_, items, surface_flag, seed, cascade.density(), (surface ? dm.triangle_areas : dm.areas).get(),
                 (surface ? dm.triangle_keys : dm.vertex_keys).get(), counts.get());
        launch(count_, (items + 7) / 8);  // CPC_COUNT_LANES items per work-item
        if (share.count > 1 || mesh.block) {
            // Only the share's items, and of a block only what it owns, draw multipliers here.
            job.count_host.resize(items);
            read(counts, job.count_host.data(), sizeof(uint32_t) * items);
            const auto [first, last] = share_items(mesh, cascade, share);
            for (uint32_t k = 0; k < items; ++k) {
                const uint32_t item = surface ? k : dm.input_vertex(k);
                if (item < first || item >= last || !(surface ? mesh.owns_triangle(item) : mesh.owns_vertex(item)))
                    job.count_host[k] = 0;
            }
            check(clEnqueueWriteBuffer(queue_.get(), counts.get(), CL_TRUE, 0, sizeof(uint32_t) * items,
                                       job.count_host.data(), 0, nullptr, nullptr),
                  "clEnqueueWriteBuffer");
        }
    }

    // The orientation's directions and normals in the device's vertex order.
    void orient(const Orientation& orientation, const DeviceMesh& dm, Job& job) {
        ocl::Filling<double> directions(memory(), 3 * size_t(dm.n)), normals(memory(), 3 * size_t(dm.n));
        for (uint32_t v = 0; v < dm.n; ++v)
            for (uint32_t i = 0; i < 3; ++i) {
                directions[3 * size_t(v) + i] = orientation.directions[3 * size_t(dm.input_vertex(v)) + i];
                normals[3 * size_t(v) + i] = orientation.normals[3 * size_t(dm.input_vertex(v)) + i];
            }
        job.directions = directions.done();
        job.normals = normals.done();
        job.anisotropy = orientation.anisotropy;
        job.oriented = true;
    }

    // The table kernels' multipliers: three seeds (internal vertices) each, then r, 1/r, ln W.
    struct TableDraws {
        uint32_t count = 0;
        std::vector<float> radius_host;  // to size the tables
        Buffer seed_vertex, seed_dist, radius, inv_radius, log_w;
    };

    // The multipliers for the table kernels, in the order of the items along the curve: maps and
    // the curvature density drawn on the host by the reference's own enumeration, plain
    // cascades on the device.
    TableDraws draw_for_tables(const MeshData& mesh, const Cascade& cascade, const WorkShare& share,
                               const DeviceMesh& dm, Job& job, const Buffer& counts) {
        TableDraws t;
        const bool surface = cascade.surface_centres;
        const uint32_t items = surface ? dm.t : dm.n;
        if (cascade.maps || cascade.curvature) {
            HostDraws d = draw_on_host(mesh, cascade, dm, share);
            t.count = uint32_t(d.radius.size());
            t.radius_host = d.radius;
            if (t.count > 0) {
                const cl_mem_flags in = CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR;
                t.seed_vertex = buffer(in, sizeof(uint32_t) * d.seed_vertex.size(), d.seed_vertex.data());
                t.seed_dist = buffer(in, sizeof(float) * d.seed_dist.size(), d.seed_dist.data());
                t.radius = buffer(in, sizeof(float) * t.count, d.radius.data());
                t.inv_radius = buffer(in, sizeof(float) * t.count, d.inv_radius.data());
                t.log_w = buffer(in, sizeof(float) * t.count, d.log_w.data());
            }
            return t;
        }
        std::vector<uint32_t>& count_host = job.count_host;
        if (count_host.empty()) {
            count_host.resize(items);
            read(counts, count_host.data(), sizeof(uint32_t) * items);
        }
        std::vector<uint32_t> offsets(items);
        uint64_t total = 0;
        for (uint32_t k = 0; k < items; ++k) {
            const uint32_t item = surface ? dm.triangle_order[k] : dm.curve_vertex(k);
            offsets[item] = uint32_t(total);
            total += count_host[item];
        }
        if (total >= (uint64_t(1) << 31)) fail(CPC_ERROR_TOO_MUCH_WORK, "more than 2^31 multipliers drawn");
        const uint32_t M = uint32_t(total);
        t.count = M;
        t.radius_host.resize(M);
        if (M == 0) return t;
        Buffer offsets_buffer = buffer(CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(uint32_t) * items, offsets.data());
        t.seed_vertex = buffer(CL_MEM_READ_WRITE, sizeof(uint32_t) * 3 * size_t(M), nullptr);
        t.seed_dist = buffer(CL_MEM_READ_WRITE, sizeof(float) * 3 * size_t(M), nullptr);
        t.radius = buffer(CL_MEM_READ_WRITE, sizeof(float) * M, nullptr);
        t.inv_radius = buffer(CL_MEM_READ_WRITE, sizeof(float) * M, nullptr);
        t.log_w = buffer(CL_MEM_READ_WRITE, sizeof(float) * M, nullptr);
        const Draws& draws = job.draws;
        set_args(draw_, items, draws.surface, draws.seed, draws.inv_l2, draws.span, draws.law, job.law_p.get(),
                 dm.positions.get(), dm.triangles.get(), (surface ? dm.triangle_keys : dm.vertex_keys).get(),
                 counts.get(), offsets_buffer.get(), t.seed_vertex.get(), t.seed_dist.get(), t.radius.get(),
                 t.inv_radius.get(), t.log_w.get());
        launch(draw_, items);
        read(t.radius, t.radius_host.data(), sizeof(float) * M);
        return t;
    }

    // The expected ball of a front of radius r, in vertices.
    static double expected_ball(const DeviceMesh& dm, float r) {
        return 3.14159265358979 * double(r) * r / dm.area_per_vertex;
    }

    // Multipliers by table capacity: about twice the expected ball, a power of two.  The largest
    // holds the whole mesh with room to spare for a work-group's reservations in flight.
    struct Classes {
        uint32_t max_log = 6;
        std::vector<std::vector<uint32_t>> work;  // by log2 of the capacity
        double total_work = 0;                   // expected vertex updates, for progress
    };
    Classes table_classes(const DeviceMesh& dm, const TableDraws& d) const {
        Classes c;
        const double most = double(dm.n) + double(tuning_.work_group);
        c.max_log = std::max<uint32_t>(6, uint32_t(std::ceil(std::log2(most / 0.75 + 1))) + 1);
        c.work.resize(c.max_log + 1);
        for (uint32_t i = 0; i < d.count; ++i) {
            const double ball = expected_ball(dm, d.radius_host[i]);
            uint32_t lg = 6;
            while (lg < c.max_log && double(1u << lg) < 2.0 * ball + 16.0) ++lg;
            c.work[std::max(6u, lg - std::min(lg, tuning_.table_shrink))].push_back(i);
            c.total_work += ball + 1;
        }
        return c;
    }

    // Fronts, class by class, in launches bounded by the scratch budget: small ones one per
    // work-item (the smallest with their tables in private memory), from group_from_log_ one
    // per work-group, its table in local memory while it fits (every octave of scale costs
    // the same work, and a single work-item walking a large ball would hold up its launch).
    // A front that outgrows its table is rerun in the next class.
    void run_tables(const DeviceMesh& dm, const Cascade& cascade, const TableDraws& d, Classes& classes,
                    const Buffer& sums, const Buffer& totals, const ProgressFn& progress) {
        double done_work = 0;
        const cl_int pattern = cl_int(cascade.pattern);
        const uint32_t max_log = classes.max_log;
        for (uint32_t lg = 6; lg <= max_log; ++lg) {
            std::vector<uint32_t>& work = classes.work[lg];
            bool group = false, local = false;
            const Kernel& kernel = table_kernel(lg, group, local);
            const uint64_t per_item = local ? 0 : uint64_t(group ? 32 : 24) << lg;  // scratch bytes per front
            const uint64_t wg = tuning_.work_group;
            const uint64_t budget = tuning_.scratch_budget ? tuning_.scratch_budget : scratch_budget_;
            const uint64_t fronts = local ? 65536 : budget / per_item;  // per launch
            const uint64_t chunk = group ? std::max<uint64_t>(1, fronts) : std::max<uint64_t>(wg, fronts / wg * wg);
            for (size_t begin = 0; begin < work.size(); begin += chunk) {
                const uint32_t count = uint32_t(std::min<uint64_t>(chunk, work.size() - begin));
                Buffer work_buffer =
                    buffer(CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof(uint32_t) * count, work.data() + begin);
                Buffer scratch;
                if (per_item) scratch = buffer(CL_MEM_READ_WRITE, per_item * count, nullptr);
                Buffer overflow = buffer(CL_MEM_READ_WRITE, sizeof(uint32_t) * count, nullptr);
                const cl_uint log_capacity = lg;
                set_args(kernel, count, work_buffer.get(), log_capacity, dm.row_offsets.get(), dm.adjacency.get(),
                         group ? dm.near_far_delta : dm.table_inv_delta, pattern, d.seed_vertex.get(),
                         d.seed_dist.get(), d.radius.get(), d.inv_radius.get(), d.log_w.get(), scratch.get(),
                         overflow.get(), sums.get(), totals.get());
                launch(kernel, group ? count * wg : count);
                std::vector<uint32_t> flags(count);
                read(overflow, flags.data(), sizeof(uint32_t) * count);
                for (uint32_t i = 0; i < count; ++i) {
                    const uint32_t m = work[begin + i];
                    if (!flags[i]) {
                        done_work += expected_ball(dm, d.radius_host[m]) + 1;
                    } else if (lg < max_log) {
                        classes.work[lg + 1].push_back(m);  // rerun with a table twice as large
                    } else {
                        fail(CPC_ERROR_INTERNAL, "a front outgrew a table larger than the mesh");
                    }
                }
                if (progress && progress(std::min(0.999, done_work / std::max(1.0, classes.total_work))))
                    fail(CPC_ERROR_CANCELLED, "synthesis cancelled by the progress callback");
            }
            std::vector<uint32_t>().swap(work);
        }
    }

    // Where a synthesis's sums are: in a buffer in the input's order or the internal one, or
    // in the field's own memory already (sums_in_field).
    enum class SumsAt { InputOrder, Internal, Field };

    // The field's own sums as the buffer merge_sums writes them to (it writes every vertex's, in
    // the input's order), where the device reads host memory: no device copy to fault in on a
    // first call and nothing to read back and copy on any.  Else none.
    Buffer sums_in_field(const DeviceMesh& dm, FieldData& out) {
        if (!dm.host_reads || dm.n == 0) return Buffer();
        out.sums = huge_unwritten<int64_t>(dm.n);  // merge_sums writes every one
        return buffer(CL_MEM_READ_WRITE | CL_MEM_USE_HOST_PTR, sizeof(cl_long) * dm.n, out.sums.data());
    }

    // The sums and the totals: vertex updates, then multipliers where the device counted them.
    void finish(FieldData& out, const DeviceMesh& dm, const Cascade& cascade, const Buffer& sums, const Buffer& totals,
                SumsAt at, Clock::time_point t0, const ProgressFn& progress) {
        const uint32_t n = dm.n;
        const auto t3 = Clock::now();
        reserve_huge(out.log_q, n);
        if (at != SumsAt::Field) out.sums = huge_unwritten<int64_t>(n);  // each one read back below
        if (at == SumsAt::Field) {
            memory().sync_to_host(sums, sizeof(cl_long) * n);
        } else if (at == SumsAt::InputOrder) {
            read(sums, out.sums.data(), sizeof(cl_long) * n);
        } else {
            std::vector<cl_long> sums_host(n);
            read(sums, sums_host.data(), sizeof(cl_long) * n);
            for (uint32_t v = 0; v < n; ++v) out.sums[dm.input_vertex(v)] = sums_host[v];
        }
        cl_ulong totals_host[2] = {0, 0};
        read(totals, totals_host, sizeof totals_host);
        out.vertex_updates = totals_host[0];
        if (totals_host[1]) out.multipliers = totals_host[1];  // where the fronts drew them
        set_log_q(out, cascade);
        out.seconds_readback = seconds_since(t3);
        out.seconds_synthesis = seconds_since(t0);
        if (progress && progress(1.0)) fail(CPC_ERROR_CANCELLED, "synthesis cancelled by the progress callback");
    }

    DeviceMesh::Outputs& output_buffers(const DeviceMesh& dm, uint32_t items) {
        DeviceMesh::Outputs& o = dm.outputs;
        if (!o.counts.get() || o.items < items) {
            o.counts = Buffer();
            o.counts = memory().scratch(sizeof(uint32_t) * items);
            o.items = items;
        }
        return o;
    }

    void run_dense(const DeviceMesh& dm, const Cascade& cascade, const Job& job, uint32_t items, const Buffer& counts,
                   const Buffer& sums, const ProgressFn& progress) {
        const uint32_t n = dm.n;
        const bool graph = cascade.metric == 0;
        // cpc_dense_words / cpc_metric_words in fronts.cl
        size_t queue = 1;  // cpc_dense_queue
        while (queue <= n) queue <<= 1;
        // cpc_oriented_words for 2, cpc_graph_oriented_words for 3: the map's 18n from map_at
        const int layout = graph ? (job.oriented ? 3 : 0) : job.oriented ? 2 : 1;
        const size_t dense_words = ((6 * size_t(n) + queue + 2) & ~size_t(1)) + 2;
        const size_t map_at = graph ? dense_words - 2 : 32 * size_t(n);
        const size_t words = graph ? dense_words + (job.oriented ? 18 * size_t(n) : 0)
                                   : job.oriented ? 50 * size_t(n) + 2 : (30 * size_t(n) + 5) & ~size_t(1);
        // Memory stays bounded on many-core hosts: fewer workers rather than more than 4 GiB.
        const size_t per_worker = words * sizeof(uint32_t);
        const cl_uint workers = cl_uint(std::clamp<size_t>((size_t(4) << 30) / per_worker, 1, dense_workers_));
        const size_t bytes = size_t(workers) * per_worker;
        // Kept for the next synthesis of the same shape only: another n (even of the same size in
        // bytes), worker count or layout puts state, queues and sums elsewhere.
        if (!dense_scratch_.get() || dense_scratch_n_ != n || dense_scratch_workers_ != workers ||
            dense_layout_ != layout) {
            // Zero each worker's stamps and (graph) the flag that the state is set up, and (else)
            // its sums; the kernels keep them so from then on.  A graph worker zeroes its own sums
            // with its state, in parallel: one fill here took a 655k mesh's first fronts 2,600
            // page faults on one thread.  The rest is written before it is read, so its pages are
            // only touched as far as the fronts reach (most of the queues never are).
            dense_scratch_ = Buffer();
            // A graph worker touches its sums and state whole, its queues only as far as its fronts reach.
            std::vector<ocl::Memory::Span> huge;
            for (cl_uint w = 0; graph && w < workers; ++w) huge.push_back({size_t(w) * per_worker, 4 * sizeof(uint32_t) * n});
            dense_scratch_ = memory().scratch(bytes, huge);
            auto clear = [&](size_t offset, size_t size) {  // where whole_host_writes_, buffer() zeroed it all
                if (!whole_host_writes_) memory().zero(dense_scratch_, offset, size);
            };
            for (cl_uint w = 0; w < workers; ++w) {
                const size_t mine = size_t(w) * per_worker;
                if (!graph) clear(mine, sizeof(cl_long) * n);                           // sums
                if (!graph) clear(mine + 10 * sizeof(uint32_t) * n, sizeof(uint32_t) * n);  // stamps
                if (job.oriented)  // processed marks
                    clear(mine + (map_at + 17 * size_t(n)) * sizeof(uint32_t), sizeof(uint32_t) * n);
                clear(mine + per_worker - 2 * sizeof(uint32_t), 2 * sizeof(uint32_t));  // flag or last stamp
            }
            dense_scratch_n_ = n;
            dense_scratch_workers_ = workers;
            dense_layout_ = layout;
        }
        // Few launches (launch_count), so few barriers where a worker waits for the other's last
        // front (one launch for the standard 655k workload).
        const uint32_t launches = launch_count(dm, cascade, items);
        try {
            run_launches(dm, cascade, job, items, counts, sums, progress, workers, words, launches);
        } catch (const Error& e) {
            // A failed launch may leave fronts half done: the next synthesis starts from zeros.
            // A cancel comes between launches, with the sums merged (and so zeroed).
            if (e.code() != CPC_ERROR_CANCELLED) dense_scratch_ = Buffer();
            throw;
        } catch (...) {
            dense_scratch_ = Buffer();
            throw;
        }
    }

    // Launches of about 8M expected vertex updates (n pi c ln(L/l) on a plane), so progress is
    // reported and a cancel is heard every 0.1 s or so; an fmm update costs some 20 graph ones, so
    // its launches hold a thirty-second of that.  The texture is the same for any number of launches.
    uint32_t launch_count(const DeviceMesh& dm, const Cascade& cascade, uint32_t items) const {
        const double expected =
            double(dm.n) * 3.14159265358979 * cascade.c * std::log(std::max(cascade.L / cascade.l, 1.0));
        const double per_launch = cascade.metric == int(MetricKind::Fmm) ? 2.5e5 : 8e6;
        return std::min(std::max<uint32_t>(items, 1), tuning_.launches ? tuning_.launches
                                                                       : uint32_t(std::clamp(expected / per_launch, 1.0, 64.0)));
    }

    // fmm and euclidean fronts, and oriented graph ones, on the table path (fronts_item_metric):
    // workers with a whole mesh's state each, as many as the scratch budget holds, up to a
    // work-group per compute unit.
    void run_item_metric(const DeviceMesh& dm, const Cascade& cascade, const Job& job, uint32_t items,
                         const Buffer& counts, const Buffer& sums, const ProgressFn& progress) {
        const uint32_t n = dm.n;
        const Draws& draws = job.draws;
        memory().zero(sums, 0, sizeof(cl_long) * n);
        // cpc_item_metric_words, or cpc_item_oriented_words, in item.cl
        const size_t words = job.oriented ? 48 * size_t(n) : (28 * size_t(n) + 3) & ~size_t(1);
        const size_t per_worker = words * sizeof(uint32_t);
        const uint64_t budget = tuning_.scratch_budget ? tuning_.scratch_budget : metric_budget_;
        const cl_uint workers =
            cl_uint(std::clamp<uint64_t>(budget / per_worker, 1, uint64_t(units_) * tuning_.work_group));
        Buffer scratch = buffer(CL_MEM_READ_WRITE, per_worker * workers, nullptr);  // the first launch sets it up
        const uint32_t launches = launch_count(dm, cascade, items);
        for (uint32_t k = 0; k < launches; ++k) {
            const cl_uint first = cl_uint(uint64_t(items) * k / launches);
            const cl_uint last = cl_uint(uint64_t(items) * (k + 1) / launches);
            // The items' counter, written from the host: Oclgrind counts a filled buffer as unwritten.
            cl_uint zero = 0;
            Buffer next = buffer(CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof zero, &zero);
            set_args(fronts_item_metric_, workers, cl_int(k == 0), first, last, next.get(), cl_int(cascade.metric), n, draws.surface,
                     draws.seed, draws.inv_l2, draws.span, draws.law, job.law_p.get(),
                     dm.item_order(draws.surface), counts.get(),
                     (draws.surface ? dm.triangle_keys : dm.vertex_keys).get(), dm.positions.get(), dm.triangles.get(),
                     dm.row_offsets.get(), dm.adjacency.get(), dm.rows.get(), dm.corner_offsets.get(),
                     dm.corner_pairs.get(), dm.corner_angles.get(),
                     cascade.metric == 0 ? dm.near_far_delta : dm.fmm_delta, cl_int(cascade.pattern), job.item_params.get(),
                     job.item_rows.get(), job.curved, dm.input_index_buffer.get(), job.directions.get(),
                     job.normals.get(), job.anisotropy, std::sqrt(job.anisotropy), scratch.get(), sums.get(),
                     job.totals.get());
            launch(fronts_item_metric_, workers);
            if (progress && progress(std::min(0.999, double(k + 1) / launches)))
                fail(CPC_ERROR_CANCELLED, "synthesis cancelled by the progress callback");
        }
    }

    void run_launches(const DeviceMesh& dm, const Cascade& cascade, const Job& job, uint32_t items,
                      const Buffer& counts, const Buffer& sums, const ProgressFn& progress, cl_uint workers,
                      size_t words, uint32_t launches) {
        const uint32_t n = dm.n;
        const Draws& draws = job.draws;
        const cl_uint zero = 0;
        Buffer next = buffer(CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof(cl_uint), (void*)&zero);
        const cl_int pattern = cl_int(cascade.pattern);
        const cl_uint stamp_limit = tuning_.stamp_limit ? tuning_.stamp_limit : 0xffffffffu;  // fmm, euclidean
        // Items are taken along the Morton curve (vertices are stored in its order; triangles
        // by their first corner): consecutive fronts overlap in memory, so most of what one
        // front reads is still in cache for the next.
        for (uint32_t k = 0; k < launches; ++k) {
            const cl_uint first = cl_uint(uint64_t(items) * k / launches);
            const cl_uint last = cl_uint(uint64_t(items) * (k + 1) / launches);
            memory().zero(next, 0, sizeof zero);
            set_args(fronts_dense_, first, last, next.get(), stamp_limit, cl_int(cascade.metric), n, draws.surface,
                     draws.seed, draws.inv_l2, draws.span, draws.law, job.law_p.get(),
                     dm.item_order(draws.surface), counts.get(),
                     (draws.surface ? dm.triangle_keys : dm.vertex_keys).get(), dm.positions.get(), dm.triangles.get(),
                     dm.row_offsets.get(), dm.adjacency.get(), dm.rows.get(), cascade.metric == 0 ? dm.near_far_delta : dm.fmm_delta,
                     dm.corner_offsets.get(), dm.corner_pairs.get(), dm.corner_angles.get(), pattern,
                     job.item_params.get(), job.item_rows.get(), job.curved, dm.input_index_buffer.get(),
                     job.directions.get(), job.normals.get(), job.anisotropy, std::sqrt(job.anisotropy),
                     dense_scratch_.get(), job.totals.get());
            const size_t global = workers, local = 1;
            check(clEnqueueNDRangeKernel(queue_.get(), fronts_dense_.get(), 1, nullptr, &global, &local, 0, nullptr,
                                         nullptr),
                  "clEnqueueNDRangeKernel");
            check(clFinish(queue_.get()), "clFinish");
            if (progress && progress(std::min(0.999, double(k + 1) / launches))) {
                merge(dm, workers, words, sums);  // leaves the workers' sums zeroed for the next synthesis
                fail(CPC_ERROR_CANCELLED, "synthesis cancelled by the progress callback");
            }
        }
        merge(dm, workers, words, sums);
    }

    void merge(const DeviceMesh& dm, cl_uint workers, size_t words, const Buffer& sums) {
        set_args(merge_sums_, cl_uint(dm.n), workers, cl_ulong(words), dm.input_index_buffer.get(),
                 dense_scratch_.get(), sums.get());
        launch(merge_sums_, dm.n);
    }

    // A kernel's source: the embedded copy, or (mutation checks) the file of that name in
    // tuning_.kernel_dir.
    std::string kernel_text(const KernelSource& k) const {
        if (tuning_.kernel_dir.empty()) return k.text;
        std::ifstream in(tuning_.kernel_dir + "/" + k.name, std::ios::binary);
        if (!in) fail(CPC_ERROR_FILE_READ, "cannot read " + tuning_.kernel_dir + "/" + k.name);
        return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }

    // The program of the kernels this device runs (the dense fronts on CPUs, the table kernels
    // elsewhere: PoCL compiles those for seconds), its device features as generated #defines.
    void build_kernels(bool tables) {
        std::string source;
        for (const KernelSource& k : kernel_sources()) {
            const std::string name = k.name, text = "#line 1 \"" + name + "\"\n" + kernel_text(k);
            // The table kernels twice: their fronts' tables in private or local memory first, then
            // in global scratch.
            const std::string first = name == "item.cl" ? "CPC_ITEM_PRIVATE" : name == "group.cl" ? "CPC_GROUP_LOCAL" : "";
            if (!first.empty() && !tables) continue;
            if (!first.empty()) source += "#define " + first + "\n" + text + "#undef " + first + "\n";
            source += text;
        }
        const std::string defines = "#define CPC_WORK_GROUP " + std::to_string(tuning_.work_group) + "\n" +
                                    "#define CPC_PRIVATE_CAPACITY " + std::to_string(1u << private_log_) + "\n" +
                                    "#define CPC_LOCAL_CAPACITY " + std::to_string(1u << std::max(local_log_, 6u)) + "\n" +
                                    (tables ? "" : cpu_ ? "#define CPC_DENSE_FRONTS\n#define CPC_PREFETCH\n" : "#define CPC_DENSE_FRONTS\n") +
                                    (device_.int64_atomics ? "#define CPC_INT64_ATOMICS\n" : "") +
                                    (device_.little_endian ? "" : "#define CPC_BIG_ENDIAN\n") + tuning_.kernel_defines;
        const ocl::BuildResult built = ocl::build_program(context_.get(), device_, source, defines, "-cl-std=CL1.2");
        program_ = Program(built.program);
        program_from_cache_ = built.from_cache;
        count_ = make_kernel("count_multipliers", true);
        draw_ = make_kernel("draw_multipliers", true);
        if (!tables) {
            fronts_dense_ = make_kernel("fronts_dense", false);
            merge_sums_ = make_kernel("merge_sums", false);
            if (!merge_sums_.get()) fronts_dense_ = Kernel();  // one without the other is no use
            return;
        }
        fronts_item_private_ = make_kernel("fronts_item_private", false);
        fronts_item_global_ = make_kernel("fronts_item_global", false);
        fronts_group_local_ = make_kernel("fronts_group_local", false);
        fronts_group_global_ = make_kernel("fronts_group_global", false);
        fronts_item_metric_ = make_kernel("fronts_item_metric", false);
        if (!fronts_item_global_.get() && !fronts_group_global_.get())
            fail(CPC_ERROR_DEVICE, "no table kernel with global tables on " + device_.name + refused_);
    }

    // A kernel of the program.  One the driver refuses is noted once, with the build log, for
    // the description; `required` ones fail the engine instead.
    Kernel make_kernel(const char* name, bool required) {
        cl_int status = CL_SUCCESS;
        Kernel k(clCreateKernel(program_.get(), name, &status));
        if (status == CL_SUCCESS) return k;
        const std::string log = ocl::build_log(program_.get(), device_.device);
        const std::string what = std::string("; ") + name + " refused by the driver (" + ocl::status_name(status) +
                                 ")" + (log.empty() ? "" : ", build log: " + log);
        if (required) fail(CPC_ERROR_DEVICE, "clCreateKernel failed on " + device_.name + what);
        refused_ += what;
        return Kernel();
    }

    // The kernel for fronts of 2^lg-entry tables: one per work-group from group_from_log_, in
    // local (or private) memory while it fits; where the driver refused that one, the nearest
    // it took (the other memory, then the other kind).
    const Kernel& table_kernel(uint32_t lg, bool& group, bool& local) const {
        const bool by_size = lg >= group_from_log_;
        for (int k = 0; k < 4; ++k) {
            group = (k < 2) == by_size;
            local = k % 2 == 0 && lg <= (group ? local_log_ : private_log_);
            const Kernel& kernel = group ? (local ? fronts_group_local_ : fronts_group_global_)
                                         : (local ? fronts_item_private_ : fronts_item_global_);
            if (kernel.get()) return kernel;
        }
        fail(CPC_ERROR_INTERNAL, "no table kernel");  // build_kernels keeps a global one
    }

    ocl::Memory memory() const { return {context_.get(), queue_.get(), fill_flags_, whole_host_writes_}; }
    Buffer buffer(cl_mem_flags flags, size_t size, void* host) { return memory().buffer(flags, size, host); }
    void read(const Buffer& b, void* dst, size_t size) { memory().read(b, dst, size); }

    template <class T>
    static void set_arg(cl_kernel k, cl_uint i, const T& value) {
        check(clSetKernelArg(k, i, sizeof(T), &value), "clSetKernelArg");
    }
    template <class... Args>
    static void set_args(const Kernel& k, const Args&... args) {
        cl_uint i = 0;
        (set_arg(k.get(), i++, args), ...);
    }

    void launch(const Kernel& k, size_t items) {
        if (items == 0) return;
        const size_t local = tuning_.work_group;
        const size_t global = (items + local - 1) / local * local;
        check(clEnqueueNDRangeKernel(queue_.get(), k.get(), 1, nullptr, &global, &local, 0, nullptr, nullptr),
              "clEnqueueNDRangeKernel");
        check(clFinish(queue_.get()), "clFinish");
    }

    // The mesh as stored for this synthesis's fronts.  Where buffers live in host memory, fmm
    // and euclidean fronts read the mesh's own arrays in place (input order); graph fronts,
    // which wait on memory more than any, read copies renumbered along the curve (at 655k
    // their warm fronts 10% to 20% faster), as every front does on other devices, which need
    // copies anyway.
    const DeviceMesh& upload(const MeshData& mesh, const Cascade& cascade) {
        const bool host_memory = (fill_flags_ & CL_MEM_ALLOC_HOST_PTR) && !tuning_.morton_copy;
        const bool input_order = host_memory && cascade.metric != int(MetricKind::Graph);
        for (auto it = uploads_.begin(); it != uploads_.end(); ++it)
            if (it->mesh_id == mesh.id && it->input_order == input_order) {
                uploads_.splice(uploads_.begin(), uploads_, it);  // most recently used first
                return uploads_.front();
            }
        uploads_.push_front(ocl::upload_mesh(memory(), mesh, tuning_.delta_edges,
                                             input_order ? ocl::Storage::InputOrder : ocl::Storage::Morton));
        while (uploads_.size() > 2) uploads_.pop_back();  // a sweep over one or two meshes stays resident
        return uploads_.front();
    }

    ocl::DeviceEntry device_;
    OpenCLTuning tuning_;
    Context context_;
    Queue queue_;
    Program program_;
    bool program_from_cache_ = false;
    bool cpu_ = false;
    std::string refused_;  // "; <kernel> refused by the driver (...)" for each kernel left out
    Kernel count_, draw_, fronts_item_private_, fronts_item_global_, fronts_group_local_, fronts_group_global_,
        fronts_dense_, merge_sums_, fronts_item_metric_;
    cl_mem_flags fill_flags_ = CL_MEM_READ_ONLY;  // the mesh's buffers (Filling)
    bool whole_host_writes_ = false;
    int dense_layout_ = -1;          // 0: graph state, 1: fmm/euclidean state, 2: oriented
    cl_uint dense_workers_ = 0;      // > 0: run fronts_dense with this many work-items
    Buffer dense_scratch_;
    uint32_t dense_scratch_n_ = 0;
    cl_uint dense_scratch_workers_ = 0;
    cl_ulong scratch_budget_ = 0;
    cl_ulong metric_budget_ = 0;  // bytes of fronts_item_metric's scratch: workers with a whole mesh's state each
    cl_uint units_ = 1;
    unsigned private_log_ = 6;      // table classes up to 2^this entries keep their tables in private memory;
    unsigned group_from_log_ = 10;  // from 2^this entries they run one front per work-group,
    unsigned local_log_ = 0;        // in local memory up to 2^this entries (0: never)
    std::list<DeviceMesh> uploads_;
    std::unique_ptr<Engine> reference_;  // for metrics the kernels do not have
};

}  // namespace

std::unique_ptr<Engine> make_opencl_engine(int device_index, const OpenCLTuning& tuning) {
    return std::make_unique<OpenCLEngine>(device_index, tuning);
}

}  // namespace cpc

// SPDX-License-Identifier: Apache-2.0
#include "bake_mpi.hpp"
#include "model_flags.hpp"

// The C API of MPI only (no C++ bindings to link).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

namespace cpc_mpi {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double peak_rss_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

// Every rank learns the worst result of all (codes are small non-negative integers).
cpc_result agree(cpc_result mine, Report& report, const char* what) {
    int worst = 0, rank = 0;
    MPI_Allreduce(&mine, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (worst != CPC_SUCCESS && mine == CPC_SUCCESS)
        report.failure = std::string(what) + " failed on another rank (" + cpc_result_name(worst) + ")";
    else if (mine != CPC_SUCCESS)
        report.failure = std::string(what) + " on rank " + std::to_string(rank) + ": " + cpc_last_error();
    return worst;
}

template <class T>
void max_over_ranks(T& value, MPI_Datatype type) {
    T out = value;
    MPI_Allreduce(&value, &out, 1, type, MPI_MAX, MPI_COMM_WORLD);
    value = out;
}

// A per-vertex array of the whole mesh read at a block's vertices (width values each).
std::vector<double> at_block(const double* whole, const std::vector<uint32_t>& index, int width) {
    std::vector<double> out;
    if (!whole) return out;
    out.reserve(index.size() * size_t(width));
    for (uint32_t v : index)
        for (int k = 0; k < width; ++k) out.push_back(whole[size_t(v) * width + k]);
    return out;
}

// Messages of any size: MPI counts are ints, so large buffers go in pieces.
constexpr size_t kPiece = size_t(1) << 30;

void send_bytes(const void* data, size_t size, int to) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t at = 0; at < size; at += kPiece)
        MPI_Send(p + at, int(std::min(kPiece, size - at)), MPI_BYTE, to, 1, MPI_COMM_WORLD);
}

void receive_bytes(void* data, size_t size, int from) {
    auto* p = static_cast<uint8_t*>(data);
    for (size_t at = 0; at < size; at += kPiece)
        MPI_Recv(p + at, int(std::min(kPiece, size - at)), MPI_BYTE, from, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}

}  // namespace

Session::Session(int* argc, char*** argv) {
    MPI_Init(argc, argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() { MPI_Finalize(); }

namespace {

// The whole mesh on every rank; rank k draws share k of the multipliers, summed on rank 0 into `total`.
cpc_result synthesize_whole(cpc_context context, cpc_mesh mesh, const cpc_params* params, size_t n,
                            std::vector<int64_t>& total, Report& report, cpc_field_report& share_report) {
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    std::vector<int64_t> sums(n, 0);
    const auto t0 = Clock::now();
    cpc_result r =
        cpc_field_synthesize_share(context, mesh, params, uint32_t(rank), uint32_t(ranks), sums.data(), n, &share_report);
    report.seconds_synthesis_max = seconds_since(t0);
    report.held_vertices_max = report.owned_vertices_max = n;
    if ((r = agree(r, report, "synthesis")) != CPC_SUCCESS) return r;
    const auto t1 = Clock::now();
    MPI_Reduce(sums.data(), total.data(), int(n), MPI_INT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
    report.seconds_exchange = seconds_since(t1);
    report.bytes_sent_max = rank == 0 ? 0 : 8 * uint64_t(n);
    return CPC_SUCCESS;
}

// A rank's block of the mesh, with the parameter maps read at its vertices.
struct Block {
    cpc_mesh mesh = nullptr;
    std::vector<double> maps;  // this block's c, sigma, l, L maps and orientation, those given
    uint32_t map_mask = 0;     // which of the five it holds
};

// Rank 0 cuts block k of `mesh` (r: the failure so far, which it passes on); packed into
// `bytes` for another rank.
cpc_result cut_block(cpc_mesh mesh, const cpc_params* params, int k, int ranks, double halo, cpc_result r,
                     std::vector<uint8_t>& bytes, Block& piece) {
    const double* const whole_maps[5] = {params->c_map, params->sigma_map, params->l_map, params->L_map,
                                         params->orientation};
    cpc_block_desc desc;
    cpc_block_desc_init(&desc);
    desc.index = uint32_t(k);
    desc.count = uint32_t(ranks);
    desc.halo = halo;
    cpc_result pr = r == CPC_SUCCESS ? cpc_mesh_create_block(mesh, &desc, &piece.mesh) : r;
    if (pr == CPC_SUCCESS) {
        size_t size = 0, m = 0;
        cpc_mesh_pack(piece.mesh, nullptr, 0, &size);
        if (k > 0) {
            bytes.resize(size);
            pr = cpc_mesh_pack(piece.mesh, bytes.data(), size, &size);
        }
        cpc_mesh_info pinfo;
        cpc_mesh_info_init(&pinfo);
        cpc_mesh_get_info(piece.mesh, &pinfo);
        m = pinfo.vertex_count;
        std::vector<uint32_t> index(m);
        cpc_mesh_get_block_vertices(piece.mesh, index.data(), nullptr, m);
        for (int a = 0; a < 5; ++a)
            if (whole_maps[a]) {
                piece.map_mask |= 1u << a;
                const std::vector<double> values = at_block(whole_maps[a], index, a == 4 ? 3 : 1);
                piece.maps.insert(piece.maps.end(), values.begin(), values.end());
            }
    }
    return pr;
}

// Rank 0 cuts the blocks and sends each its own; the others receive theirs.  This rank's block.
cpc_result deal_blocks(cpc_context context, cpc_mesh mesh, const cpc_params* params, double halo, cpc_result r,
                       Block& block, Report& report) {
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    if (rank != 0) {
        uint64_t header[4];
        MPI_Recv(header, 4, MPI_UINT64_T, 0, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        std::vector<uint8_t> bytes(header[1]);
        block.maps.resize(header[3]);
        receive_bytes(bytes.data(), bytes.size(), 0);
        receive_bytes(block.maps.data(), sizeof(double) * block.maps.size(), 0);
        block.map_mask = uint32_t(header[2]);
        return header[0] != CPC_SUCCESS ? cpc_result(header[0])
                                        : cpc_mesh_unpack(context, bytes.data(), bytes.size(), &block.mesh);
    }
    for (int k = ranks - 1; k >= 0; --k) {  // its own block last, so one block is cut at a time
        std::vector<uint8_t> bytes;
        Block piece;
        const cpc_result pr = cut_block(mesh, params, k, ranks, halo, r, bytes, piece);
        if (pr != CPC_SUCCESS) r = pr;
        if (k == 0) {
            block = std::move(piece);
            break;
        }
        cpc_mesh_destroy(&piece.mesh);
        const uint64_t header[4] = {uint64_t(pr), bytes.size(), piece.map_mask, piece.maps.size()};
        MPI_Send(header, 4, MPI_UINT64_T, k, 0, MPI_COMM_WORLD);
        send_bytes(bytes.data(), bytes.size(), k);
        send_bytes(piece.maps.data(), sizeof(double) * piece.maps.size(), k);
        report.bytes_sent_max += bytes.size() + sizeof(double) * piece.maps.size();
    }
    return r;
}

// The parameters with their maps pointing at the block's values (m vertices).
cpc_params block_params(const cpc_params* params, const Block& block, size_t m) {
    cpc_params mine = *params;
    const double** targets[5] = {&mine.c_map, &mine.sigma_map, &mine.l_map, &mine.L_map, &mine.orientation};
    for (size_t a = 0, at = 0; a < 5; ++a) {
        *targets[a] = nullptr;
        if (block.map_mask & (1u << a)) {
            *targets[a] = block.maps.data() + at;
            at += (a == 4 ? 3 : 1) * m;
        }
    }
    mine.map_length = block.map_mask ? m : 0;
    return mine;
}

// Each halo vertex's sum added to its owner's, in one all-to-all; the vertices this rank sent.
size_t exchange_halo(const std::vector<uint32_t>& index, const std::vector<uint32_t>& owner,
                     std::vector<int64_t>& sums) {
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    const size_t m = index.size(), k_ranks = size_t(ranks);
    std::vector<int> send_counts(k_ranks, 0), recv_counts(k_ranks, 0), send_at(k_ranks, 0), recv_at(k_ranks, 0);
    for (size_t v = 0; v < m; ++v)
        if (int(owner[v]) != rank) ++send_counts[owner[v]];
    MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    for (int k = 1; k < ranks; ++k) {
        send_at[size_t(k)] = send_at[size_t(k) - 1] + send_counts[size_t(k) - 1];
        recv_at[size_t(k)] = recv_at[size_t(k) - 1] + recv_counts[size_t(k) - 1];
    }
    const size_t sending = size_t(send_at.back() + send_counts.back());
    const size_t receiving = size_t(recv_at.back() + recv_counts.back());
    std::vector<uint32_t> out_index(sending), in_index(receiving);
    std::vector<int64_t> out_sums(sending), in_sums(receiving);
    {
        std::vector<int> fill = send_at;
        for (size_t v = 0; v < m; ++v)
            if (int(owner[v]) != rank) {
                const int at = fill[owner[v]]++;
                out_index[size_t(at)] = index[v];
                out_sums[size_t(at)] = sums[v];
            }
    }
    MPI_Alltoallv(out_index.data(), send_counts.data(), send_at.data(), MPI_UINT32_T, in_index.data(),
                  recv_counts.data(), recv_at.data(), MPI_UINT32_T, MPI_COMM_WORLD);
    MPI_Alltoallv(out_sums.data(), send_counts.data(), send_at.data(), MPI_INT64_T, in_sums.data(),
                  recv_counts.data(), recv_at.data(), MPI_INT64_T, MPI_COMM_WORLD);
    // The block's vertices are in the whole mesh's order: a received index is found by bisection.
    for (size_t i = 0; i < receiving; ++i) {
        const auto it = std::lower_bound(index.begin(), index.end(), in_index[i]);
        sums[size_t(it - index.begin())] += in_sums[i];
    }
    return sending;
}

// The owned vertices' sums gathered on rank 0 into `total`; the vertices this rank owns.
size_t gather_owned(const std::vector<uint32_t>& index, const std::vector<uint32_t>& owner,
                    const std::vector<int64_t>& sums, std::vector<int64_t>& total) {
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    std::vector<uint32_t> owned_index;
    std::vector<int64_t> owned_sums;
    for (size_t v = 0; v < index.size(); ++v)
        if (int(owner[v]) == rank) {
            owned_index.push_back(index[v]);
            owned_sums.push_back(sums[v]);
        }
    const int owned = int(owned_index.size());
    std::vector<int> counts(rank == 0 ? size_t(ranks) : 0), at(rank == 0 ? size_t(ranks) : 0);
    MPI_Gather(&owned, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    size_t gathered = 0;
    if (rank == 0)
        for (int k = 0; k < ranks; ++k) at[size_t(k)] = int(gathered), gathered += size_t(counts[size_t(k)]);
    std::vector<uint32_t> all_index(gathered);
    std::vector<int64_t> all_sums(gathered);
    MPI_Gatherv(owned_index.data(), owned, MPI_UINT32_T, all_index.data(), counts.data(), at.data(), MPI_UINT32_T,
                0, MPI_COMM_WORLD);
    MPI_Gatherv(owned_sums.data(), owned, MPI_INT64_T, all_sums.data(), counts.data(), at.data(), MPI_INT64_T, 0,
                MPI_COMM_WORLD);
    for (size_t i = 0; i < gathered; ++i) total[all_index[i]] = all_sums[i];
    return owned_index.size();
}

// Rank k holds block k: it draws the multipliers centred in what it owns, then sends
// each halo vertex's sum to the vertex's owner and its owned sums to rank 0.  Rank 0
// alone holds the whole mesh: it cuts the blocks and sends each its own, with the
// parameter maps read at its vertices.
cpc_result synthesize_blocks(cpc_context context, cpc_mesh mesh, const cpc_params* params, const Options& options,
                             std::vector<int64_t>& total, Report& report, cpc_field_report& share_report) {
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    cpc_result r = CPC_SUCCESS;
    double halo = options.halo;
    if (rank == 0 && halo <= 0) r = cpc_params_get_reach(params, mesh, &halo);
    if ((r = agree(r, report, "the patterns' reach")) != CPC_SUCCESS) return r;
    MPI_Bcast(&halo, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    report.halo = halo;
    Block block;
    r = deal_blocks(context, mesh, params, halo, r, block, report);
    if ((r = agree(r, report, "cutting the mesh into blocks")) != CPC_SUCCESS) {
        cpc_mesh_destroy(&block.mesh);
        return r;
    }
    cpc_mesh_info binfo;
    cpc_mesh_info_init(&binfo);
    cpc_mesh_get_info(block.mesh, &binfo);
    const size_t m = binfo.vertex_count;
    std::vector<uint32_t> index(m), owner(m);
    cpc_mesh_get_block_vertices(block.mesh, index.data(), owner.data(), m);
    const cpc_params mine = block_params(params, block, m);
    std::vector<int64_t> sums(m, 0);
    const auto t0 = Clock::now();
    r = cpc_field_synthesize_share(context, block.mesh, &mine, 0, 1, sums.data(), m, &share_report);
    report.seconds_synthesis_max = seconds_since(t0);
    cpc_mesh_destroy(&block.mesh);
    report.held_vertices_max = m;
    if ((r = agree(r, report, "synthesis")) != CPC_SUCCESS) return r;

    const auto t1 = Clock::now();
    const size_t sending = exchange_halo(index, owner, sums);
    const size_t owned = gather_owned(index, owner, sums, total);
    report.owned_vertices_max = owned;
    report.seconds_exchange = seconds_since(t1);
    report.bytes_sent_max += 12 * uint64_t(sending) + (rank == 0 ? 0 : 12 * uint64_t(owned));
    return CPC_SUCCESS;
}

// The work summed and the sizes maxed over the ranks.
void total_report(Report& report, const cpc_field_report& share_report, int rank) {
    report.engine = share_report.engine ? share_report.engine : "";
    uint64_t counts[2] = {share_report.multipliers, share_report.vertex_updates}, all[2] = {0, 0};
    MPI_Allreduce(counts, all, 2, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
    report.multipliers = all[0];
    report.vertex_updates = all[1];
    max_over_ranks(report.held_vertices_max, MPI_UNSIGNED_LONG);
    max_over_ranks(report.owned_vertices_max, MPI_UNSIGNED_LONG);
    max_over_ranks(report.bytes_sent_max, MPI_UINT64_T);
    max_over_ranks(report.seconds_synthesis_max, MPI_DOUBLE);
    report.peak_rss_root_mib = peak_rss_mib();
    report.peak_rss_others_mib = rank == 0 ? 0.0 : report.peak_rss_root_mib;
    MPI_Bcast(&report.peak_rss_root_mib, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    max_over_ranks(report.peak_rss_others_mib, MPI_DOUBLE);
}

}  // namespace

cpc_result synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, const Options& options,
                      cpc_field* field, Report* report_out) {
    Report report;
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    report.ranks = ranks;
    report.blocks = options.blocks;
    *field = nullptr;
    // With blocks only rank 0 holds the whole mesh; every rank learns its size.
    uint64_t whole_vertices = 0;
    if (mesh) {
        cpc_mesh_info info;
        cpc_mesh_info_init(&info);
        cpc_mesh_get_info(mesh, &info);
        whole_vertices = info.vertex_count;
    }
    MPI_Bcast(&whole_vertices, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    const size_t n = whole_vertices;
    std::vector<int64_t> total(rank == 0 ? n : 0, 0);
    cpc_field_report share_report;
    cpc_field_report_init(&share_report);
    cpc_result r = options.blocks ? synthesize_blocks(context, mesh, params, options, total, report, share_report)
                                  : synthesize_whole(context, mesh, params, n, total, report, share_report);
    if (r == CPC_SUCCESS) {
        total_report(report, share_report, rank);
        if (rank == 0) r = cpc_field_create_from_sums(mesh, params, total.data(), n, field);
        r = agree(r, report, "the texture from the sums");
    }
    if (report_out) *report_out = report;
    return r;
}

nlohmann::json report_json(const Report& report) {
    return {{"ranks", report.ranks},
            {"blocks", report.blocks},
            {"halo", report.halo},
            {"held_vertices_max", report.held_vertices_max},
            {"owned_vertices_max", report.owned_vertices_max},
            {"bytes_sent_max", report.bytes_sent_max},
            {"seconds_synthesis_max", report.seconds_synthesis_max},
            {"seconds_exchange", report.seconds_exchange},
            {"peak_rss_root_mib", report.peak_rss_root_mib},
            {"peak_rss_others_mib", report.peak_rss_others_mib}};
}

std::string report_line(const Report& report) {
    char line[512];
    std::snprintf(line, sizeof line, "mpi         %d ranks%s: synthesis %.3f s (slowest rank), exchange %.3f s, a rank holds at most "
                        "%zu vertices and sends %.1f MiB, peak memory %.0f MiB on rank 0, %.0f MiB on the others",
                        report.ranks, report.blocks ? (", blocks with halo " + std::to_string(report.halo)).c_str() : "",
                        report.seconds_synthesis_max, report.seconds_exchange, report.held_vertices_max,
                        double(report.bytes_sent_max) / 1048576.0, report.peak_rss_root_mib,
                        report.peak_rss_others_mib);
    return line;
}

void Synthesis::add_flags(CLI::App& app) {
    app.add_flag("--blocks", options_.blocks,
                 "Cut the mesh into one spatial block per rank (with a halo as wide as the patterns reach): "
                 "each rank synthesises on its block only")
        ->group("MPI");
    app.add_option("--halo", options_.halo, "Width of the blocks' halo in mesh units (default: the patterns' "
                                            "reach; narrower is refused)")
        ->check(model_flags::kNonNegative)
        ->group("MPI");
}

std::string Synthesis::refusal(int channels) const {
    return channels != 1 ? "--channels 3 is not shared out among ranks; run cpc-bake" : "";
}

cpc_result Synthesis::synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, int /*channels*/,
                                 double /*correlation*/, cpc_field fields[3], std::string& failure) {
    const cpc_result r = cpc_mpi::synthesize(context, mesh, params, options_, &fields[0], &report_);
    if (r != CPC_SUCCESS) failure = report_.failure;
    return r;
}

void Synthesis::amend(cpc_field_report& rep) const {
    // The field was made from the ranks' sums: the work is theirs.
    rep.engine = report_.engine;
    rep.multipliers = report_.multipliers;
    rep.vertex_updates = report_.vertex_updates;
    rep.seconds_synthesis = report_.seconds_synthesis_max + report_.seconds_exchange;
}

void Synthesis::describe(bake_report::Facts& facts) const {
    facts.mpi = report_json(report_);
    facts.mpi_line = report_line(report_);
}

}  // namespace cpc_mpi

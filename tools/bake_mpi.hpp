// SPDX-License-Identifier: Apache-2.0
// cpc-bake-mpi: one texture over the ranks of an MPI job.  Each rank draws
// its share of the multipliers (or those centred in its block of the mesh)
// and the 64-bit fixed-point sums are added exactly, so the texture is the
// one a single process gives, bit for bit, for any number of ranks.
#pragma once

#include <cpc.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "bake_run.hpp"

namespace cpc_mpi {

// MPI_Init on construction, MPI_Finalize on destruction.
class Session {
public:
    Session(int* argc, char*** argv);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;
    int rank() const { return rank_; }
    int size() const { return size_; }

private:
    int rank_ = 0, size_ = 1;
};

struct Options {
    bool blocks = false;  // cut the mesh into one block per rank (else every rank holds it all)
    double halo = 0;      // the blocks' halo in mesh units; 0: the patterns' reach
};

// What the ranks did, the largest over them where it says so.
struct Report {
    int ranks = 1;
    bool blocks = false;
    double halo = 0;
    std::size_t held_vertices_max = 0;   // vertices a rank synthesises on (its block and halo)
    std::size_t owned_vertices_max = 0;
    uint64_t bytes_sent_max = 0;         // sums (and their indices) a rank sends
    const char* engine = "";             // rank 0's engine (a static string of the library)
    uint64_t multipliers = 0;            // over all ranks
    uint64_t vertex_updates = 0;
    double seconds_synthesis_max = 0;
    double seconds_exchange = 0;         // reductions and exchanges, on rank 0
    double peak_rss_root_mib = 0;        // peak resident memory of rank 0 (which holds the whole mesh)
    double peak_rss_others_mib = 0;      // the largest of the other ranks' (0 with one rank)
    std::string failure;                 // what failed, on the rank that failed or "rank K failed"
};

// The texture of `params` on `mesh`: the whole mesh on every rank, or with
// blocks on rank 0 only (NULL elsewhere; rank 0's parameter maps are read at
// each block's vertices and sent with it).  Every rank calls it; on rank 0 *field receives the texture (the caller owns it),
// elsewhere NULL.  A failure on any rank is every rank's result: the ranks
// agree before exchanging anything, so none waits forever.
cpc_result synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, const Options& options,
                      cpc_field* field, Report* report);

// The report's lines in cpc-bake-mpi's summary: its "mpi" object and its text line.
nlohmann::json report_json(const Report& report);
std::string report_line(const Report& report);

// cpc-bake-mpi's synthesis: its flags, and the texture summed over the ranks.
class Synthesis : public bake_run::SynthesisStrategy {
public:
    explicit Synthesis(const Session& session) : session_(session) {}
    const char* program() const override { return "cpc-bake-mpi"; }
    bool root() const override { return session_.rank() == 0; }
    void add_flags(CLI::App& app) override;
    std::string refusal(int channels) const override;
    // With blocks, rank 0 alone reads the mesh and sends each rank its block.
    bool holds_mesh() const override { return root() || !options_.blocks; }
    cpc_result synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params, int channels,
                          double correlation, cpc_field fields[3], std::string& failure) override;
    void amend(cpc_field_report& rep) const override;
    void describe(bake_report::Facts& facts) const override;

private:
    const Session& session_;
    Options options_;
    Report report_;
};

}  // namespace cpc_mpi

// SPDX-License-Identifier: Apache-2.0
// cpc-bake-mpi: cpc-bake with the texture synthesised over the ranks of an MPI job.
#include "bake_mpi.hpp"
#include "bake_run.hpp"

int main(int argc, char** argv) {
    const cpc_mpi::Session session(&argc, &argv);
    cpc_mpi::Synthesis synthesis(session);
    return bake_run::run(argc, argv, synthesis);
}

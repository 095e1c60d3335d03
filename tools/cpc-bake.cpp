// SPDX-License-Identifier: Apache-2.0
// cpc-bake: paints a compound Poisson cascade texture on a mesh (see bake_run.hpp).
#include "bake_run.hpp"

int main(int argc, char** argv) {
    bake_run::LocalSynthesis synthesis;
    return bake_run::run(argc, argv, synthesis);
}

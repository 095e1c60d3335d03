// SPDX-License-Identifier: Apache-2.0
// The C API's mesh handles on the internals they hold.
#include <catch2/catch.hpp>

#include "api/handles.hpp"
#include "cpc.h"
#include "mesh/curve.hpp"


TEST_CASE("a mesh cut into blocks frees its build's temporaries: it is not synthesised whole", "[api][entry]") {
    cpc_context ctx = nullptr;
    cpc_context_options co;
    cpc_context_options_init(&co);
    co.engine = CPC_ENGINE_REFERENCE;
    REQUIRE(cpc_context_create(&co, &ctx) == CPC_SUCCESS);
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 7, &mesh) == CPC_SUCCESS);  // 164k vertices: whole huge pages
    CHECK(cpc::build_pages_kept(*mesh->data) > 0);
    cpc_block_desc desc;
    cpc_block_desc_init(&desc);
    desc.count = 2;
    cpc_mesh block = nullptr;
    REQUIRE(cpc_mesh_create_block(mesh, &desc, &block) == CPC_SUCCESS);
    CHECK(cpc::build_pages_kept(*mesh->data) == 0);
    cpc_mesh_destroy(&block);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

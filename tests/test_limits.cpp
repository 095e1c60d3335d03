// SPDX-License-Identifier: Apache-2.0
// The memory limits of the image calls: an atlas or a preview whose estimate
// exceeds options.max_memory is refused before any work, with the numbers.
#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

#include "cpc.h"
#include "support.hpp"

namespace {

struct Scene {
    cpc_context ctx = cpc_test::reference_context();
    cpc_mesh mesh = nullptr;
    Scene() { REQUIRE(cpc_mesh_create_icosphere(ctx, 1, 2, &mesh) == CPC_SUCCESS); }
    ~Scene() {
        cpc_mesh_destroy(&mesh);
        cpc_context_destroy(&ctx);
    }
};

int count_calls(void* user, double) {
    ++*static_cast<int*>(user);
    return 0;
}

}  // namespace

TEST_CASE("an atlas whose estimated memory exceeds options.max_memory is refused before any work", "[api][limits]") {
    Scene s;
    cpc_atlas_options o;
    cpc_atlas_options_init(&o);
    CHECK(o.max_memory == uint64_t(1) << 32);  // the documented default, 4 GiB
    int calls = 0;
    o.progress = count_calls;
    o.progress_user = &calls;
    o.resolution = 16384;  // 16384^2 texels at 32 bytes: 8 GiB
    cpc_atlas atlas = nullptr;
    CHECK(cpc_atlas_create(s.ctx, s.mesh, &o, &atlas) == CPC_ERROR_TOO_MUCH_WORK);
    CHECK_THAT(cpc_context_last_error(s.ctx), Catch::Contains("16384 x 16384") && Catch::Contains("8192 MiB") &&
                                                  Catch::Contains("4096 MiB") && Catch::Contains("max_memory"));
    CHECK(atlas == nullptr);
    CHECK(calls == 0);
    o.resolution = 256;  // 2 MiB
    o.max_memory = uint64_t(1) << 20;
    CHECK(cpc_atlas_create(s.ctx, s.mesh, &o, &atlas) == CPC_ERROR_TOO_MUCH_WORK);
    CHECK_THAT(cpc_context_last_error(s.ctx), Catch::Contains("2 MiB") && Catch::Contains("1 MiB"));
    CHECK(calls == 0);
    o.max_memory = uint64_t(2) << 20;  // raised to the estimate: allowed
    CHECK(cpc_atlas_create(s.ctx, s.mesh, &o, &atlas) == CPC_SUCCESS);
    CHECK(calls > 0);
    cpc_atlas_destroy(&atlas);
}

TEST_CASE("a preview whose estimated memory exceeds options.max_memory is refused before rendering", "[api][limits]") {
    Scene s;
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 64;
    cpc_atlas atlas = nullptr;
    REQUIRE(cpc_atlas_create(s.ctx, s.mesh, &ao, &atlas) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.l = 0.2, p.l_unit = CPC_UNIT_ABSOLUTE;
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(s.ctx, s.mesh, &p, &field) == CPC_SUCCESS);
    cpc_image image = nullptr;
    REQUIRE(cpc_image_bake(s.ctx, field, atlas, nullptr, &image) == CPC_SUCCESS);
    const std::string dir = cpc_test::temp_dir("limits-preview");
    const std::string png = dir + "/p.png";
    cpc_preview_options o;
    cpc_preview_options_init(&o);
    CHECK(o.max_memory == uint64_t(1) << 32);
    o.max_memory = uint64_t(5) << 20;
    o.view_size = 512, o.views = 1;  // 512^2 pixels at 5 bytes and 4 MiB: 5.25 MiB
    CHECK(cpc_image_write_preview(image, atlas, png.c_str(), &o) == CPC_ERROR_TOO_MUCH_WORK);
    CHECK_THAT(cpc_last_error(), Catch::Contains("1 views of 512 x 512") && Catch::Contains("MiB") &&
                                                    Catch::Contains("max_memory"));
    CHECK(!std::filesystem::exists(png));
    o.view_size = 256, o.views = 3;  // 4.94 MiB: within
    CHECK(cpc_image_write_preview(image, atlas, png.c_str(), &o) == CPC_SUCCESS);
    CHECK(std::filesystem::exists(png));
    std::filesystem::remove_all(dir);
    cpc_image_destroy(&image);
    cpc_field_destroy(&field);
    cpc_atlas_destroy(&atlas);
}

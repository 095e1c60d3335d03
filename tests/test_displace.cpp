// SPDX-License-Identifier: Apache-2.0
// Displacement: the texture as relief along the vertex normals, exactly as
// documented, written as valid PLY and OBJ, and refused where it cannot hold.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cpc.h"
#include "mesh/differential.hpp"
#include "mesh/mesh_data.hpp"
#include "support.hpp"

namespace {

// The field's mesh as the public API gives it: positions and triangles.
struct Surface {
    std::vector<double> positions;
    std::vector<uint32_t> triangles;
};

Surface surface_of(cpc_field field) {
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_field_get_mesh(field, &mesh) == CPC_SUCCESS);
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    REQUIRE(cpc_mesh_get_info(mesh, &info) == CPC_SUCCESS);
    Surface s{std::vector<double>(3 * info.vertex_count), std::vector<uint32_t>(3 * info.triangle_count)};
    REQUIRE(cpc_mesh_get_positions(mesh, CPC_SCALAR_FLOAT64, s.positions.data(), s.positions.size()) == CPC_SUCCESS);
    REQUIRE(cpc_mesh_get_triangles(mesh, s.triangles.data(), s.triangles.size()) == CPC_SUCCESS);
    cpc_mesh_destroy(&mesh);
    return s;
}

// ln Q (or Q) normalised to [0, 1] over the vertices, as the documentation says.
std::vector<double> heights(cpc_field field, bool q) {
    size_t n = 0;
    REQUIRE(cpc_field_get_vertex_count(field, &n) == CPC_SUCCESS);
    std::vector<double> x(n);
    REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, x.data(), x.size()) == CPC_SUCCESS);
    if (q)
        for (double& y : x) y = std::exp(y);
    double lo = INFINITY, hi = -INFINITY;
    for (double y : x) lo = std::min(lo, y), hi = std::max(hi, y);
    for (double& y : x) y = (y - lo) / (hi - lo);
    return x;
}

}  // namespace

TEST_CASE("displacement: every vertex moves by amount * t along its normal, written as valid PLY and OBJ",
          "[displace]") {
    cpc_context ctx = cpc_test::reference_context();
    cpc_mesh mesh = nullptr;
    REQUIRE(cpc_mesh_create_icosphere(ctx, 1.0, 3, &mesh) == CPC_SUCCESS);
    cpc_params p;
    cpc_params_init(&p);
    p.seed = 5;
    cpc_field field = nullptr;
    REQUIRE(cpc_field_synthesize(ctx, mesh, &p, &field) == CPC_SUCCESS);
    const Surface original = surface_of(field);
    const std::vector<double>& before = original.positions;
    const std::vector<double> normals =
        cpc::vertex_normals(cpc::build_mesh_data(original.positions, original.triangles, {}));
    const double amount = 0.1;
    for (bool q : {false, true}) {
        INFO((q ? "Q" : "ln Q"));
        cpc_displace_options d;
        cpc_displace_options_init(&d);
        d.amount = amount;
        d.quantity = q ? CPC_QUANTITY_Q : CPC_QUANTITY_LNQ;
        cpc_field moved = nullptr;
        REQUIRE(cpc_field_displace(field, &d, &moved) == CPC_SUCCESS);
        const std::vector<double> t = heights(field, q);
        const Surface relief = surface_of(moved);
        const std::vector<double>& after = relief.positions;
        REQUIRE(after.size() == before.size());
        for (size_t v : {size_t(0), size_t(17), size_t(100), size_t(641)})
            for (int k = 0; k < 3; ++k)
                CHECK(after[3 * v + k] == before[3 * v + k] + amount * t[v] * normals[3 * v + k]);
        double top = 0, bottom = INFINITY;
        for (size_t v = 0; v < t.size(); ++v) {
            const double step = std::hypot(after[3 * v] - before[3 * v], after[3 * v + 1] - before[3 * v + 1],
                                           after[3 * v + 2] - before[3 * v + 2]);
            top = std::max(top, step), bottom = std::min(bottom, step);
        }
        CHECK(top == Approx(amount).epsilon(1e-12));  // the highest vertex moves by the whole amount
        CHECK(bottom == 0.0);                         // the lowest stays
        // The values are the field's; the mesh keeps its triangles.
        std::vector<double> a(t.size()), b(t.size());
        REQUIRE(cpc_field_get(field, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, a.data(), a.size()) == CPC_SUCCESS);
        REQUIRE(cpc_field_get(moved, CPC_QUANTITY_LNQ, CPC_SCALAR_FLOAT64, b.data(), b.size()) == CPC_SUCCESS);
        CHECK(a == b);
        CHECK(relief.triangles == original.triangles);
        cpc_field_destroy(&moved);
    }

    // Files: the PLY and the OBJ hold the displaced vertices and read back as a closed mesh.
    cpc_displace_options d;
    cpc_displace_options_init(&d);
    d.amount = amount;
    cpc_field moved = nullptr;
    REQUIRE(cpc_field_displace(field, &d, &moved) == CPC_SUCCESS);
    const std::string dir = cpc_test::temp_dir("displace");
    REQUIRE(cpc_field_write_ply(moved, (dir + "/m.ply").c_str(), nullptr) == CPC_SUCCESS);
    const cpc_test::Ply ply = cpc_test::read_ply(dir + "/m.ply");
    const std::vector<double> after = surface_of(moved).positions;
    REQUIRE(ply.vertices == after.size() / 3);
    for (size_t v = 0; v < ply.vertices; ++v)
        for (int k = 0; k < 3; ++k) REQUIRE(ply.vertex_values[v][size_t(k)] == double(float(after[3 * v + k])));
    cpc_mesh reread = nullptr;
    REQUIRE(cpc_mesh_load(ctx, (dir + "/m.ply").c_str(), &reread) == CPC_SUCCESS);
    cpc_mesh_info info;
    cpc_mesh_info_init(&info);
    REQUIRE(cpc_mesh_get_info(reread, &info) == CPC_SUCCESS);
    CHECK(info.triangle_count == 1280);
    CHECK(info.boundary_edge_count == 0);
    CHECK(info.nonmanifold_edge_count == 0);
    CHECK(info.degenerate_triangle_count == 0);
    CHECK(info.component_count == 1);
    cpc_mesh_destroy(&reread);
    cpc_mesh relief = nullptr;
    REQUIRE(cpc_field_get_mesh(moved, &relief) == CPC_SUCCESS);
    cpc_atlas atlas = nullptr;
    cpc_atlas_options ao;
    cpc_atlas_options_init(&ao);
    ao.resolution = 128;
    REQUIRE(cpc_atlas_create(ctx, relief, &ao, &atlas) == CPC_SUCCESS);
    REQUIRE(cpc_atlas_write_obj(atlas, (dir + "/m.obj").c_str(), nullptr) == CPC_SUCCESS);
    std::ifstream obj(dir + "/m.obj");
    std::string line;
    size_t v = 0;
    while (std::getline(obj, line))
        if (line.rfind("v ", 0) == 0) {
            std::istringstream s(line.substr(2));
            double x[3];
            s >> x[0] >> x[1] >> x[2];
            for (int k = 0; k < 3; ++k) REQUIRE(x[k] == Approx(after[3 * v + k]).margin(1e-9));
            ++v;
        }
    CHECK(v == after.size() / 3);
    // Vertex bakes of the relief work; texel bakes would evaluate fronts off the surface.
    cpc_image image = nullptr;
    CHECK(cpc_image_bake(ctx, moved, atlas, nullptr, &image) == CPC_SUCCESS);
    cpc_image_destroy(&image);
    cpc_bake_options bo;
    cpc_bake_options_init(&bo);
    bo.mode = CPC_BAKE_TEXEL;
    CHECK(cpc_image_bake(ctx, moved, atlas, &bo, &image) == CPC_ERROR_INVALID_PARAMETER);
    CHECK_THAT(cpc_last_error(), Catch::Contains("displaced"));
    cpc_atlas_destroy(&atlas);
    cpc_mesh_destroy(&relief);
    cpc_field_destroy(&moved);
    std::filesystem::remove_all(dir);

    // Bad input.
    for (double bad : {double(NAN), double(INFINITY), 1e9}) {
        d.amount = bad;
        CHECK(cpc_field_displace(field, &d, &moved) == CPC_ERROR_INVALID_PARAMETER);
        CHECK_THAT(cpc_last_error(), Catch::Contains("amount"));
    }
    d.amount = amount;
    d.quantity = 7;
    CHECK(cpc_field_displace(field, &d, &moved) == CPC_ERROR_INVALID_PARAMETER);
    CHECK(cpc_field_displace(field, &d, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_field_displace(nullptr, &d, &moved) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(cpc_field_get_mesh(field, nullptr) == CPC_ERROR_NULL_ARGUMENT);
    CHECK(moved == nullptr);
    cpc_field_destroy(&field);
    cpc_mesh_destroy(&mesh);
    cpc_context_destroy(&ctx);
}

// SPDX-License-Identifier: Apache-2.0
// cpc_mesh_*: meshes from caller arrays, files and generators.
#include <algorithm>
#include <cmath>
#include <limits>

#include "api/boundary.hpp"
#include "geodesic/bounded_front.hpp"
#include "mesh/blocks.hpp"
#include "mesh/curve.hpp"
#include "mesh/differential.hpp"
#include "mesh/generators.hpp"
#include "mesh/input_files.hpp"
#include "mesh/loader.hpp"
#include "mesh/pack.hpp"
#include "mesh/maps.hpp"

namespace {

cpc_block_desc default_block_desc() {
    cpc_block_desc d = cpc::api::sized<cpc_block_desc>();
    d.count = 1;
    return d;
}

cpc_map_desc default_map_desc() {
    cpc_map_desc d = cpc::api::sized<cpc_map_desc>();
    d.source = CPC_MAP_HEIGHT;
    d.axis = 1;
    d.low = d.high = 1.0;
    return d;
}

cpc_mesh_desc default_desc() {
    cpc_mesh_desc d = cpc::api::sized<cpc_mesh_desc>();
    d.position_type = CPC_SCALAR_FLOAT32;
    d.uv_type = CPC_SCALAR_FLOAT32;
    d.corner_uv_type = CPC_SCALAR_FLOAT32;
    return d;
}

// Copies `count` tuples of `width` scalars of `type` read with `stride` bytes apart.
std::vector<double> copy_tuples(const void* base, int32_t type, size_t stride, size_t count, size_t width,
                                const char* what) {
    if (type != CPC_SCALAR_FLOAT32 && type != CPC_SCALAR_FLOAT64)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, std::string(what) + " type must be CPC_SCALAR_FLOAT32 or _FLOAT64");
    const size_t scalar = type == CPC_SCALAR_FLOAT32 ? sizeof(float) : sizeof(double);
    const size_t packed = scalar * width;
    if (stride == 0) stride = packed;
    if (stride < packed)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, std::string(what) + " stride " + std::to_string(stride) +
                                                   " is smaller than one element (" + std::to_string(packed) +
                                                   " bytes)");
    if (count > SIZE_MAX / stride) cpc::fail(CPC_ERROR_INVALID_PARAMETER, std::string(what) + " count is absurd");
    std::vector<double> out(count * width);
    const unsigned char* p = static_cast<const unsigned char*>(base);
    for (size_t i = 0; i < count; ++i, p += stride)
        for (size_t k = 0; k < width; ++k) {
            if (type == CPC_SCALAR_FLOAT32) {
                float v;
                std::memcpy(&v, p + k * scalar, sizeof v);
                out[i * width + k] = v;
            } else {
                double v;
                std::memcpy(&v, p + k * scalar, sizeof v);
                out[i * width + k] = v;
            }
        }
    return out;
}

cpc_result wrap(cpc::MeshData&& data, cpc_mesh* mesh) {
    auto m = std::make_unique<cpc_mesh_s>();
    m->data = std::make_shared<const cpc::MeshData>(std::move(data));
    *mesh = m.release();
    return CPC_SUCCESS;
}

}  // namespace

extern "C" {

cpc_result cpc_mesh_desc_init(cpc_mesh_desc* desc) {
    return cpc::api::init_struct(desc, default_desc(), "desc");
}

cpc_result cpc_mesh_create(cpc_context context, const cpc_mesh_desc* desc, cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    const cpc_mesh_desc d = cpc::api::read_struct(desc, default_desc(), "desc");
    if (d.vertex_count == 0) cpc::fail(CPC_ERROR_EMPTY_MESH, "desc->vertex_count is 0");
    if (d.triangle_count == 0) cpc::fail(CPC_ERROR_EMPTY_MESH, "desc->triangle_count is 0");
    if (!d.positions) cpc::fail(CPC_ERROR_NULL_ARGUMENT, "desc->positions is NULL");
    if (!d.triangles) cpc::fail(CPC_ERROR_NULL_ARGUMENT, "desc->triangles is NULL");
    if (d.triangle_count > SIZE_MAX / 12) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "desc->triangle_count is absurd");
    // Indices are 32-bit: more vertices or triangles could not be named, so refuse before allocating.
    if (d.vertex_count > UINT32_MAX)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "desc->vertex_count is " + std::to_string(d.vertex_count) +
                                                   ", above the 4294967295 that 32-bit indices can name");
    if (d.triangle_count > UINT32_MAX)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "desc->triangle_count is " + std::to_string(d.triangle_count) +
                                                   ", above 4294967295");
    std::vector<double> positions =
        copy_tuples(d.positions, d.position_type, d.position_stride, d.vertex_count, 3, "position");
    std::vector<double> uvs;
    if (d.uvs) uvs = copy_tuples(d.uvs, d.uv_type, d.uv_stride, d.vertex_count, 2, "uv");
    std::vector<double> corner_uvs;
    if (d.corner_uvs) corner_uvs = copy_tuples(d.corner_uvs, d.corner_uv_type, 0, 3 * d.triangle_count, 2, "corner uv");
    std::vector<uint32_t> triangles(d.triangles, d.triangles + 3 * d.triangle_count);
    return wrap(cpc::build_mesh_data(std::move(positions), std::move(triangles), std::move(uvs), std::move(corner_uvs)),
                mesh);
    CPC_END(context)
}

cpc_result cpc_mesh_load(cpc_context context, const char* path, cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(path, "path");
    cpc::api::require_handle(mesh, "mesh");
    cpc::MeshData data = cpc::load_mesh_file(path, context->options.threads);
    data.input_files = cpc::mesh_input_files(path);
    return wrap(std::move(data), mesh);
    CPC_END(context)
}

cpc_result cpc_mesh_create_icosphere(cpc_context context, double radius, uint32_t subdivisions, cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    return wrap(cpc::make_icosphere(radius, subdivisions), mesh);
    CPC_END(context)
}

cpc_result cpc_mesh_create_torus(cpc_context context, double major_radius, double minor_radius,
                                 uint32_t segments_u, uint32_t segments_v, cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    return wrap(cpc::make_torus(major_radius, minor_radius, segments_u, segments_v), mesh);
    CPC_END(context)
}

cpc_result cpc_mesh_create_grid(cpc_context context, double width, double height, uint32_t nx, uint32_t ny,
                                double jitter, int32_t random_diagonals, uint64_t seed, cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(mesh, "mesh");
    return wrap(cpc::make_grid(width, height, nx, ny, jitter, random_diagonals != 0, seed), mesh);
    CPC_END(context)
}

cpc_result cpc_mesh_get_distances(cpc_mesh mesh, uint32_t source, double radius, int32_t metric, float* dst,
                              size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(dst, "dst");
    const cpc::MeshData& m = *mesh->data;
    if (source >= m.vertex_count())
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "source vertex " + std::to_string(source) + " does not exist");
    if (!(radius > 0) || std::isnan(radius)) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "radius must be > 0");
    if (metric < CPC_METRIC_GRAPH || metric > CPC_METRIC_EUCLIDEAN)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "metric " + std::to_string(metric) + " is unknown");
    if (capacity < m.vertex_count())
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "buffer holds " + std::to_string(capacity) + " values, the mesh has " +
                                                  std::to_string(m.vertex_count()) + " vertices");
    std::fill(dst, dst + m.vertex_count(), std::numeric_limits<float>::infinity());
    const float r = radius >= double(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::max() : float(radius);
    cpc::BoundedFront front(m, cpc::MetricKind(metric));
    front.run(source, r, [&](uint32_t v, float d) { dst[v] = d; });
    CPC_END(nullptr)
}

cpc_result cpc_mesh_destroy(cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    delete *mesh;
    *mesh = nullptr;
    CPC_END(nullptr)
}

cpc_result cpc_block_desc_init(cpc_block_desc* desc) {
    return cpc::api::init_struct(desc, default_block_desc(), "desc");
}

cpc_result cpc_mesh_create_block(cpc_mesh mesh, const cpc_block_desc* desc, cpc_mesh* block) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(block, "block");
    const cpc_block_desc d = cpc::api::read_struct(desc, default_block_desc(), "desc");
    if (d.count == 0) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "desc.count must be at least 1");
    const cpc::MeshData& whole = *mesh->data;
    if (whole.block) cpc::fail(CPC_ERROR_INVALID_PARAMETER, "the mesh is a block already; cut the whole mesh");
    cpc::release_build_pages(whole);  // a mesh cut into blocks is not synthesised whole
    std::shared_ptr<const std::vector<uint32_t>> owner;
    {
        std::lock_guard<std::mutex> lock(mesh->blocks_mutex);
        if (mesh->blocks_count != d.count || !mesh->blocks_owner) {
            mesh->blocks_owner = std::make_shared<const std::vector<uint32_t>>(cpc::assign_blocks(whole, d.count));
            mesh->blocks_count = d.count;
        }
        owner = mesh->blocks_owner;
    }
    cpc::MeshData data = cpc::extract_block(whole, *owner, d.count, d.index, d.halo);
    wrap(std::move(data), block);
    CPC_END(nullptr)
}

cpc_result cpc_mesh_pack(cpc_mesh mesh, void* dst, size_t capacity, size_t* size) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(size, "size");
    const std::vector<uint8_t> bytes = cpc::pack_mesh(*mesh->data);
    *size = bytes.size();
    if (dst) {
        if (capacity < bytes.size())
            cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "the packed mesh takes " + std::to_string(bytes.size()) +
                                                      " bytes; capacity is " + std::to_string(capacity));
        std::memcpy(dst, bytes.data(), bytes.size());
    }
    CPC_END(nullptr)
}

cpc_result cpc_mesh_unpack(cpc_context context, const void* src, size_t size, cpc_mesh* mesh) {
    CPC_BEGIN
    cpc::api::require_handle(context, "context");
    cpc::api::require_handle(src, "src");
    cpc::api::require_handle(mesh, "mesh");
    *mesh = nullptr;
    wrap(cpc::unpack_mesh(static_cast<const uint8_t*>(src), size), mesh);
    CPC_END(context)
}

cpc_result cpc_block_info_init(cpc_block_info* info) {
    return cpc::api::init_struct(info, cpc::api::sized<cpc_block_info>(), "info");
}

cpc_result cpc_mesh_get_block_info(cpc_mesh mesh, cpc_block_info* info) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    const cpc::MeshData& data = *mesh->data;
    cpc_block_info out = cpc::api::sized<cpc_block_info>();
    out.count = 1;
    out.whole_vertex_count = out.owned_vertex_count = data.vertex_count();
    out.whole_triangle_count = data.triangles.size() / 3;
    if (const cpc::BlockOrigin* b = data.block.get()) {
        out.is_block = 1;
        out.index = b->index;
        out.count = b->count;
        out.halo = b->halo;
        out.whole_vertex_count = b->whole.vertices;
        out.whole_triangle_count = b->whole.triangles;
        out.owned_vertex_count = size_t(std::count(b->owner.begin(), b->owner.end(), b->index));
    }
    out.halo_vertex_count = data.vertex_count() - out.owned_vertex_count;
    cpc::api::write_struct(info, out, "info");
    CPC_END(nullptr)
}

cpc_result cpc_mesh_get_block_vertices(cpc_mesh mesh, uint32_t* whole_index, uint32_t* owner, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    const cpc::MeshData& data = *mesh->data;
    const size_t n = data.vertex_count();
    if (capacity < n)
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "capacity " + std::to_string(capacity) + " is below the vertex count " +
                                                  std::to_string(n));
    for (size_t v = 0; v < n; ++v) {
        if (whole_index) whole_index[v] = data.vertex_key(uint32_t(v));
        if (owner) owner[v] = data.block ? data.block->owner[v] : 0;
    }
    CPC_END(nullptr)
}

cpc_result cpc_mesh_info_init(cpc_mesh_info* info) {
    return cpc::api::init_struct(info, cpc::api::sized<cpc_mesh_info>(), "info");
}

cpc_result cpc_mesh_get_info(cpc_mesh mesh, cpc_mesh_info* info) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    const cpc::MeshReport& r = mesh->data->report;
    cpc_mesh_info out = cpc::api::sized<cpc_mesh_info>();
    out.vertex_count = r.vertices;
    out.triangle_count = r.triangles;
    out.edge_count = r.edges;
    out.boundary_edge_count = r.boundary_edges;
    out.nonmanifold_edge_count = r.nonmanifold_edges;
    out.isolated_vertex_count = r.isolated_vertices;
    out.component_count = r.components;
    out.degenerate_triangle_count = r.degenerate_triangles;
    out.area = r.area;
    out.mean_edge_length = r.mean_edge_length;
    for (int k = 0; k < 3; ++k) out.bbox_min[k] = r.bbox_min[k], out.bbox_max[k] = r.bbox_max[k];
    out.bbox_diagonal = r.bbox_diagonal;
    out.has_uvs = mesh->data->corner_uvs.empty() ? 0 : 1;
    cpc::api::write_struct(info, out, "info");
    CPC_END(nullptr)
}

cpc_result cpc_map_desc_init(cpc_map_desc* desc) {
    return cpc::api::init_struct(desc, default_map_desc(), "desc");
}

cpc_result cpc_mesh_make_map(cpc_mesh mesh, const cpc_map_desc* desc, double* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(dst, "dst");
    const cpc_map_desc d = cpc::api::read_struct(desc, default_map_desc(), "desc");
    if (d.source < CPC_MAP_HEIGHT || d.source > CPC_MAP_CURVATURE)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "desc->source " + std::to_string(d.source) + " is unknown");
    if (d.source == CPC_MAP_PROPERTY && !d.property) cpc::fail(CPC_ERROR_NULL_ARGUMENT, "desc->property is NULL");
    const size_t n = mesh->data->vertex_count();
    if (capacity < n)
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "buffer holds " + std::to_string(capacity) + " values, the mesh has " +
                                                  std::to_string(n) + " vertices");
    cpc::MapSpec spec;
    spec.source = cpc::MapSource(d.source);
    spec.axis = d.axis;
    spec.point = {d.point[0], d.point[1], d.point[2]};
    if (d.property) spec.property = d.property;
    spec.low = d.low;
    spec.high = d.high;
    const std::vector<double> map = cpc::make_map(*mesh->data, spec);
    std::copy(map.begin(), map.end(), dst);
    CPC_END(nullptr)
}

cpc_result cpc_mesh_get_property(cpc_mesh mesh, const char* name, double* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(name, "name");
    cpc::api::require_handle(dst, "dst");
    const std::vector<double>& values = cpc::vertex_property(*mesh->data, name);
    if (capacity < values.size())
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "buffer holds " + std::to_string(capacity) + " values, the mesh has " +
                                                  std::to_string(values.size()) + " vertices");
    std::copy(values.begin(), values.end(), dst);
    CPC_END(nullptr)
}

cpc_result cpc_mesh_get_curvature_directions(cpc_mesh mesh, int32_t which, double* dst, size_t capacity) {
    CPC_BEGIN
    cpc::api::require_handle(mesh, "mesh");
    cpc::api::require_handle(dst, "dst");
    if (which != CPC_CURVATURE_MIN && which != CPC_CURVATURE_MAX)
        cpc::fail(CPC_ERROR_INVALID_PARAMETER, "which must be CPC_CURVATURE_MIN or CPC_CURVATURE_MAX");
    const size_t needed = 3 * mesh->data->vertex_count();
    if (capacity < needed)
        cpc::fail(CPC_ERROR_BUFFER_TOO_SMALL, "buffer holds " + std::to_string(capacity) + " values, the directions need " +
                                                  std::to_string(needed));
    const std::vector<double> directions = cpc::curvature_directions(*mesh->data, which == CPC_CURVATURE_MAX);
    std::copy(directions.begin(), directions.end(), dst);
    CPC_END(nullptr)
}

}  // extern "C"

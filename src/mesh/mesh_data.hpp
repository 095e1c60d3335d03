// SPDX-License-Identifier: Apache-2.0
// MeshData: a triangle mesh flattened for the fronts.  Positions and triangles
// as given, the CSR vertex adjacency with edge lengths, the per-vertex
// effective areas (one third of the incident triangle areas, MODEL.md §2), and
// a report of the mesh's defects.  Built once, immutable afterwards.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cpc {

struct MeshReport {
    std::size_t vertices = 0;
    std::size_t triangles = 0;
    std::size_t edges = 0;
    std::size_t boundary_edges = 0;
    std::size_t nonmanifold_edges = 0;
    std::size_t isolated_vertices = 0;
    std::size_t components = 0;
    std::size_t degenerate_triangles = 0;
    double area = 0.0;
    double mean_edge_length = 0.0;
    float longest_edge = 0.0f;  // of edge_lengths
    double bbox_min[3] = {0, 0, 0};
    double bbox_max[3] = {0, 0, 0};
    double bbox_diagonal = 0.0;

    // The largest |coordinate| of the bounding box: float's steps at the mesh are 2^-24 of it.
    double farthest_coordinate() const;
};

// Where a block of a larger mesh comes from (mesh/blocks.hpp): the whole
// mesh's numbering, so the block draws the same multipliers as the whole, and
// which of its vertices and triangles it owns.
struct BlockOrigin {
    uint32_t index = 0, count = 1;       // block index of count
    double halo = 0;                     // width kept around the owned region
    MeshReport whole;                    // the whole mesh's report: scales resolve against it
    std::vector<uint32_t> global_vertex;    // whole-mesh index of each vertex
    std::vector<uint32_t> global_triangle;  // whole-mesh index of each triangle
    std::vector<uint32_t> owner;            // block owning each vertex
    std::vector<uint8_t> owned_triangle;    // 1 if this block draws the triangle's multipliers
    std::vector<uint8_t> frontier;          // 1 for corners kept only to close halo triangles
};

struct MeshCache;  // what is derived from the mesh once, on first need (mesh/curve.hpp)

struct MeshData {
    std::vector<double> positions;      // xyz of vertex v at [3v, 3v+3)
    std::vector<uint32_t> triangles;    // vertex indices of triangle t at [3t, 3t+3)
    std::vector<double> uvs;            // uv of vertex v at [2v, 2v+2), or empty (the first seen on seams)
    std::vector<double> corner_uvs;     // uv of corner k of triangle t at [6t+2k, 6t+2k+2), or empty
    std::vector<uint32_t> row_offsets;  // neighbours of v at [row_offsets[v], row_offsets[v+1])
    std::vector<uint32_t> neighbours;   // adjacent vertex across each directed edge, sorted per row
    std::vector<float> edge_lengths;    // length of the edge to neighbours[e]
    std::vector<double> vertex_areas;   // effective area of each vertex
    std::vector<double> triangle_areas; // area of each triangle (0 if degenerate)
    std::vector<uint8_t> used;          // 1 if the vertex is in at least one triangle
    std::vector<uint32_t> corner_offsets;  // non-degenerate triangles around v: [corner_offsets[v], corner_offsets[v+1])
    std::vector<uint32_t> corner_pairs;    // for each (input order), its other two corners in its order after v, at 2c
    std::vector<float> corner_angles;      // the fans the fmm front unfolds in (mesh/corner_angles.hpp)
    std::map<std::string, std::vector<double>> vertex_properties;  // other per-vertex scalars of the file
    MeshReport report;
    uint64_t id = 0;                    // unique per built mesh, for engines' upload caches
    std::shared_ptr<const BlockOrigin> block;  // null unless this is a block of a larger mesh
    std::vector<std::string> input_files;  // the file it was loaded from and those it names (mesh_input_files): never written over
    std::shared_ptr<MeshCache> cache;   // shared by copies (same id); null: derived data made each time

    std::size_t vertex_count() const { return positions.size() / 3; }
    // The keys the randomness is drawn by: indices in the whole mesh.
    uint32_t vertex_key(uint32_t v) const { return block ? block->global_vertex[v] : v; }
    uint32_t triangle_key(uint32_t t) const { return block ? block->global_triangle[t] : t; }
    // Whether this mesh draws the multipliers of vertex v or triangle t.
    bool owns_vertex(uint32_t v) const { return !block || block->owner[v] == block->index; }
    bool owns_triangle(uint32_t t) const { return !block || block->owned_triangle[t]; }
    // The report scales (mean edge, bounding box) resolve against.
    const MeshReport& whole_report() const { return block ? block->whole : report; }
};

// Validates and flattens.  Throws cpc::Error on empty input, non-finite
// values or out-of-range indices.  Degenerate triangles are kept in
// `triangles` and counted, but contribute no edges between a vertex and itself.
// Per-corner uvs keep seams; without them they come from the vertices' uvs.
MeshData build_mesh_data(std::vector<double> positions, std::vector<uint32_t> triangles,
                         std::vector<double> uvs, std::vector<double> corner_uvs = {});

}  // namespace cpc

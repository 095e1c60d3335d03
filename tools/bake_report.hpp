// SPDX-License-Identifier: Apache-2.0
// cpc-bake's report of a run: the human-readable summary or the JSON one,
// from what the run measured and wrote.
#pragma once

#include <cpc.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>
#include <vector>

namespace bake_report {

struct Facts {
    cpc_params params;
    cpc_mesh_info info;
    cpc_field_report rep;
    cpc_field_stats st;
    cpc_atlas_info ainfo;
    cpc_image_info iinfo;
    bool atlas = false;  // an atlas was made (ainfo and iinfo hold it)
    double p1 = 0, p99 = 0;  // percentiles of ln Q
    std::string law, pattern, metric, centres, bake, mesh_path, mesh_name;
    std::string ply;  // the PLY's path as given, "-" for standard output
    std::string atlas_path, obj_path, colour_path, preview_path, gltf_path;  // "" where not written
    std::size_t coincident_vertices = 0;  // coincident_vertices()
    double unmapped_share = 0;            // unmapped_share(), where there is an atlas
    bool curvature_density = false;
    double displace = 0;
    const char* engine_text = "";
    double seconds_context = 0, seconds_load = 0, seconds_write = 0, seconds_total = 0;
    nlohmann::json mpi;    // cpc-bake-mpi: its "mpi" object; null otherwise
    std::string mpi_line;  // and its line of the summary
};

// The share of the surface whose triangles' uvs have their centre outside the unit square or no
// area: a mesh's own uvs that leave it without texels (tiles beyond [0, 1], collapsed uvs).
double unmapped_share(cpc_atlas atlas, cpc_mesh mesh, const cpc_mesh_info& info);

// What is wrong with the atlas that the bake will show: own uvs that overlap, or that leave 1% or
// more of the surface (`unmapped`, unmapped_share()) without texels.
std::vector<std::string> atlas_warnings(const cpc_atlas_info& a, double unmapped);

// Where the PLY's and the atlas's float q cannot hold Q on 1% or more of the vertices (ln Q beyond
// float's normal range at the 1st or 99th percentile, p1 and p99): lnq still holds it.
std::vector<std::string> texture_warnings(double p1, double p99);

// Where a tenth or more of the mesh's triangles have no area (a file in float far from the
// origin, whose points collapsed onto float's grid, is named as the likely cause).
std::vector<std::string> mesh_warnings(const cpc_mesh_info& m);

// The used vertices at exactly the position of another used vertex: where the mesh is cut
// (vertices split along uv seams), which distances, and so the texture, do not cross.
std::size_t coincident_vertices(cpc_mesh mesh, const cpc_mesh_info& info);

// Every warning of a run: the mesh's (its `coincident` vertices among them), then the texture's.
std::vector<std::string> run_warnings(const cpc_mesh_info& m, std::size_t coincident, double p1, double p99);

// The JSON summary with json, else the human-readable one unless quiet, on `report`.
void print(std::FILE* report, const Facts& facts, bool json, bool quiet);

}  // namespace bake_report

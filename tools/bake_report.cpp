// SPDX-License-Identifier: Apache-2.0
#include "bake_report.hpp"

#include "json_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

namespace bake_report {

double unmapped_share(cpc_atlas atlas, cpc_mesh mesh, const cpc_mesh_info& info) {
    std::vector<double> uv(6 * info.triangle_count), xyz(3 * info.vertex_count);
    std::vector<uint32_t> triangles(3 * info.triangle_count);
    if (cpc_atlas_get_uvs(atlas, CPC_SCALAR_FLOAT64, uv.data(), uv.size()) != CPC_SUCCESS ||
        cpc_mesh_get_positions(mesh, CPC_SCALAR_FLOAT64, xyz.data(), xyz.size()) != CPC_SUCCESS ||
        cpc_mesh_get_triangles(mesh, triangles.data(), triangles.size()) != CPC_SUCCESS)
        return 0;
    double total = 0, unmapped = 0;
    for (std::size_t t = 0; t < info.triangle_count; ++t) {
        const double* p[3];
        for (int k = 0; k < 3; ++k) p[k] = &xyz[3 * std::size_t(triangles[3 * t + k])];
        const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
        const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
        const double area = 0.5 * std::sqrt(std::pow(e1[1] * e2[2] - e1[2] * e2[1], 2) +
                                            std::pow(e1[2] * e2[0] - e1[0] * e2[2], 2) +
                                            std::pow(e1[0] * e2[1] - e1[1] * e2[0], 2));
        const double* u = &uv[6 * t];
        const double cu = (u[0] + u[2] + u[4]) / 3, cv = (u[1] + u[3] + u[5]) / 3;
        const double uv_area = (u[2] - u[0]) * (u[5] - u[1]) - (u[3] - u[1]) * (u[4] - u[0]);
        total += area;
        if (!(cu >= 0 && cu <= 1 && cv >= 0 && cv <= 1) || uv_area == 0) unmapped += area;
    }
    return total > 0 ? unmapped / total : 0;
}

std::vector<std::string> atlas_warnings(const cpc_atlas_info& a, double unmapped) {
    std::vector<std::string> out;
    if (!a.generated && unmapped >= 0.01) {
        char text[320];
        std::snprintf(text, sizeof text,
                      "%.0f%% of the mesh's surface has its own uvs outside the unit square, or of no area: the "
                      "atlas holds no texture of its own there; use --uv generate for an atlas of the whole surface",
                      100 * unmapped);
        out.push_back(text);
    }
    if (a.overlapping_texels > 0)
        out.push_back("the mesh's own uvs overlap: " + std::to_string(a.overlapping_texels) +
                      " texels lie in triangles of two islands and will show another part's texture; "
                      "use --uv generate for an atlas without overlaps");
    return out;
}

std::vector<std::string> mesh_warnings(const cpc_mesh_info& m) {
    std::vector<std::string> out;
    if (m.triangle_count == 0 || 10 * m.degenerate_triangle_count < m.triangle_count) return out;
    char text[480];
    std::snprintf(text, sizeof text,
                  "%zu of the mesh's %zu triangles (%.0f%%) have no area (repeated corners, or corners that "
                  "coincide or lie on a line): the texture there says nothing of the surface",
                  m.degenerate_triangle_count, m.triangle_count,
                  100.0 * double(m.degenerate_triangle_count) / double(m.triangle_count));
    std::string w = text;
    // Far from the origin, a file's float coordinates (4-byte PLY and STL) sit on a coarse grid.
    double centre = 0, diagonal = 0;
    for (int k = 0; k < 3; ++k) {
        const double c = 0.5 * (m.bbox_min[k] + m.bbox_max[k]), e = m.bbox_max[k] - m.bbox_min[k];
        centre += c * c, diagonal += e * e;
    }
    centre = std::sqrt(centre), diagonal = std::sqrt(diagonal);
    if (centre > 16 * diagonal) {
        std::snprintf(text, sizeof text,
                      "; the mesh lies %.3g from the origin at a size of %.3g, where single precision steps by "
                      "%.3g: if the file holds float coordinates, they lost the detail (write them as double, or "
                      "move the mesh near the origin first)",
                      centre, diagonal, double(std::nextafter(float(centre), INFINITY) - float(centre)));
        w += text;
    }
    out.push_back(w);
    return out;
}

std::size_t coincident_vertices(cpc_mesh mesh, const cpc_mesh_info& info) {
    std::vector<double> xyz(3 * info.vertex_count);
    if (cpc_mesh_get_positions(mesh, CPC_SCALAR_FLOAT64, xyz.data(), xyz.size()) != CPC_SUCCESS) return 0;
    std::vector<uint8_t> used(info.vertex_count, 1);
    if (info.isolated_vertex_count > 0) {  // stray points hold no texture: only triangles' corners count
        std::vector<uint32_t> triangles(3 * info.triangle_count);
        if (cpc_mesh_get_triangles(mesh, triangles.data(), triangles.size()) != CPC_SUCCESS) return 0;
        std::fill(used.begin(), used.end(), 0);
        for (uint32_t v : triangles) used[v] = 1;
    }
    // Grouped by a hash of the position's bits (a sort of integers, not of coordinate triples:
    // this runs on every bake), equal points compared within a group.
    const auto bits = [&](uint32_t v, int k) {
        const double x = xyz[3 * std::size_t(v) + k] + 0.0;  // -0 + 0 is +0: equal points, equal bits
        uint64_t b;
        std::memcpy(&b, &x, sizeof b);
        return b;
    };
    std::vector<std::pair<uint64_t, uint32_t>> keyed;
    keyed.reserve(info.vertex_count);
    for (uint32_t v = 0; v < info.vertex_count; ++v)
        if (used[v]) {
            uint64_t h = 0;
            for (int k = 0; k < 3; ++k) h = (h ^ bits(v, k)) * 0x9E3779B97F4A7C15ull, h ^= h >> 29;
            keyed.push_back({h, v});
        }
    std::sort(keyed.begin(), keyed.end());
    const auto point = [&](uint32_t v) { return &xyz[3 * std::size_t(v)]; };
    const auto less = [&](const std::pair<uint64_t, uint32_t>& a, const std::pair<uint64_t, uint32_t>& b) {
        return std::lexicographical_compare(point(a.second), point(a.second) + 3, point(b.second), point(b.second) + 3);
    };
    std::size_t count = 0;
    for (std::size_t i = 0; i < keyed.size();) {
        std::size_t j = i + 1;
        while (j < keyed.size() && keyed[j].first == keyed[i].first) ++j;
        // Within a group (one point's copies, or a rare collision) in coordinate order, each vertex
        // on the one before it counts once, as a cut.
        if (j - i > 1) {
            std::sort(keyed.begin() + std::ptrdiff_t(i), keyed.begin() + std::ptrdiff_t(j), less);
            for (std::size_t a = i + 1; a < j; ++a)
                count += std::equal(point(keyed[a].second), point(keyed[a].second) + 3, point(keyed[a - 1].second));
        }
        i = j;
    }
    return count;
}

std::vector<std::string> run_warnings(const cpc_mesh_info& m, std::size_t coincident, double p1, double p99) {
    std::vector<std::string> out = mesh_warnings(m);
    if (coincident > 0)
        out.push_back(std::to_string(coincident) +
                      " of the mesh's vertices lie exactly on others (the mesh is cut there, as files whose "
                      "vertices are split along uv seams are): distances stop at the cuts, so the texture breaks "
                      "along them; merge the vertices by position first");
    for (std::string& w : texture_warnings(p1, p99)) out.push_back(std::move(w));
    return out;
}

std::vector<std::string> texture_warnings(double p1, double p99) {
    const double lo = std::log(double(std::numeric_limits<float>::min())),
                 hi = std::log(double(std::numeric_limits<float>::max()));
    std::vector<std::string> out;
    char text[320];
    if (p1 < lo) {
        std::snprintf(text, sizeof text,
                      "Q underflows single precision on 1%% or more of the vertices (ln Q at the 1st percentile "
                      "%.4g, below %.4g): the float q written there is 0 or denormal; lnq holds it exactly", p1, lo);
        out.push_back(text);
    }
    if (p99 > hi) {
        std::snprintf(text, sizeof text,
                      "Q overflows single precision on 1%% or more of the vertices (ln Q at the 99th percentile "
                      "%.4g, above %.4g): the float q written there is infinite; lnq holds it exactly", p99, hi);
        out.push_back(text);
    }
    return out;
}

namespace {

std::string absolute(const std::string& p) { return std::filesystem::absolute(p).lexically_normal().string(); }

// "1 component", "2 components".
std::string counted(std::size_t n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}

// The JSON summary's "atlas" object.
nlohmann::json atlas_json(const Facts& f) {
    const cpc_atlas_info& ainfo = f.ainfo;
    const cpc_image_info& iinfo = f.iinfo;
    const std::string& bake_name = f.bake;
    return {{"resolution", ainfo.resolution},
            {"uvs", ainfo.generated ? "generated" : "mesh"},
            {"charts", ainfo.chart_count},
            {"efficiency", ainfo.efficiency},
            {"covered_texels", ainfo.covered_texels},
            {"flipped_triangles", ainfo.flipped_triangles},
            {"mirrored_charts", ainfo.mirrored_charts},
            {"overlapping_texels", ainfo.overlapping_texels},
            {"warnings", atlas_warnings(ainfo, f.unmapped_share)},
            {"area_stretch", {{"mean", ainfo.area_stretch_mean}, {"max", ainfo.area_stretch_max}}},
            {"angle_stretch", {{"mean", ainfo.angle_stretch_mean}, {"max", ainfo.angle_stretch_max}}},
            {"bake", bake_name},
            {"gutter_texels", iinfo.gutter_texels},
            {"lnq", {{"min", iinfo.log_q_min}, {"max", iinfo.log_q_max}, {"mean", iinfo.log_q_mean}}}};
}

// The JSON summary.
nlohmann::json summary_json(const Facts& f) {
    const cpc_params& params = f.params;
    const cpc_mesh_info& info = f.info;
    const cpc_field_report& rep = f.rep;
    const cpc_field_stats& st = f.st;
    const cpc_atlas_info& ainfo = f.ainfo;
    const cpc_image_info& iinfo = f.iinfo;
    const bool atlas = f.atlas, to_stdout = f.ply == "-";
    const double p1 = f.p1, p99 = f.p99;
    const std::string &law_name = f.law, &pattern_name = f.pattern, &metric_name = f.metric,
                      &centres_name = f.centres, &mesh_path = f.mesh_path, &mesh_name = f.mesh_name;
    const std::string out_abs = to_stdout ? "-" : absolute(f.ply);
    const std::string &atlas_path = f.atlas_path, &obj_path = f.obj_path, &colour_path = f.colour_path,
                      &preview_path = f.preview_path, &gltf_path = f.gltf_path;
    const bool curvature_density = f.curvature_density;
    const double displace = f.displace;
    const char* const engine_text = f.engine_text;
    const double seconds_context = f.seconds_context, seconds_load = f.seconds_load, seconds_write = f.seconds_write,
                 seconds_total = f.seconds_total;
    nlohmann::json law = {{"name", law_name}};
    if (law_name == "lognormal") law["sigma"] = params.sigma;
    if (law_name == "logpoisson") law["lambda"] = params.lp_lambda, law["beta"] = params.lp_beta;
    if (law_name == "gamma") law["k"] = params.gamma_k;
    if (law_name == "uniform") law["a"] = params.uniform_a;
    if (law_name == "twopoint") law["w1"] = params.tp_w1, law["w2"] = params.tp_w2;
    nlohmann::json j = {
        {"version", cpc_version_string()},
        {"mesh",
         {{"source", mesh_path.empty() ? mesh_name : mesh_path},
          {"vertices", info.vertex_count},
          {"triangles", info.triangle_count},
          {"edges", info.edge_count},
          {"boundary_edges", info.boundary_edge_count},
          {"nonmanifold_edges", info.nonmanifold_edge_count},
          {"isolated_vertices", info.isolated_vertex_count},
          {"components", info.component_count},
          {"degenerate_triangles", info.degenerate_triangle_count},
          {"area", info.area},
          {"mean_edge_length", info.mean_edge_length},
          {"bbox_diagonal", info.bbox_diagonal}}},
        {"params",
         {{"l", rep.l},
          {"L", rep.L},
          {"c", rep.c},
          {"law", law},
          {"pattern", pattern_name},
          {"metric", metric_name},
          {"centres", centres_name},
          {"seed", params.seed},
          {"curvature_density", curvature_density},
          {"displace", displace},
          {"engine", rep.engine},
          {"engine_description", engine_text},
          {"threads", rep.threads},
          {"K", rep.K}}},
        {"counts",
         {{"multipliers", rep.multipliers},
          {"expected_multipliers", rep.expected_multipliers},
          {"vertex_updates", rep.vertex_updates}}},
        {"lnq", {{"min", st.min}, {"max", st.max}, {"mean", st.mean}, {"stddev", st.stddev},
                 {"p1", p1}, {"p99", p99}}},
        {"seconds",
         {{"context", seconds_context},
          {"load", seconds_load},
          {"setup", rep.seconds_setup},
          {"synthesis", rep.seconds_synthesis},
          {"upload", rep.seconds_upload},
          {"sampling", rep.seconds_sampling},
          {"fronts", rep.seconds_fronts},
          {"readback", rep.seconds_readback},
          {"atlas", ainfo.seconds},
          {"bake", iinfo.seconds},
          {"write", seconds_write},
          {"total", seconds_total}}},
        {"outputs", {{"ply", out_abs}}},
        {"warnings", run_warnings(info, f.coincident_vertices, p1, p99)}};
    if (atlas) j["atlas"] = atlas_json(f);
    if (!atlas_path.empty())
        j["outputs"]["exr"] = absolute(atlas_path), j["outputs"]["obj"] = absolute(obj_path),
        j["outputs"]["colour"] = absolute(colour_path);
    if (!preview_path.empty()) j["outputs"]["preview"] = absolute(preview_path);
    if (!gltf_path.empty()) j["outputs"]["gltf"] = absolute(gltf_path);
    if (!f.mpi.is_null()) j["mpi"] = f.mpi;
    return j;
}

// The engine line: the context's description, where auto chooses by speed without its table of
// figures (hundreds of characters; --json's engine_description keeps them), and the engine this
// job ran on.
std::string engine_line(const Facts& f) {
    const std::string text = f.engine_text;
    const std::size_t automatic = text.find("; auto, by speed");
    const std::size_t table = automatic == std::string::npos ? automatic : text.find(": graph ", automatic);
    if (table == std::string::npos) return text;
    // What ran comes first: the context's device leads the description even where auto chose the other engine.
    return std::string("the ") + f.rep.engine + " engine ran this job (" + text.substr(automatic + 2, table - automatic - 2) +
           "; the context's device: " + text.substr(0, automatic) +
           "; every metric's figures: --json's engine_description)";
}

// The human-readable summary.
void print_text(std::FILE* report, const Facts& f) {
    const bool to_stdout = f.ply == "-";
    const std::string out_abs = to_stdout ? "-" : absolute(f.ply);
    std::fprintf(report, "mesh        %s: %s, %s, %s, %s\n",
                f.mesh_path.empty() ? f.mesh_name.c_str() : f.mesh_path.c_str(),
                counted(f.info.vertex_count, "vertex", "vertices").c_str(),
                counted(f.info.triangle_count, "triangle", "triangles").c_str(),
                counted(f.info.boundary_edge_count, "boundary edge", "boundary edges").c_str(),
                counted(f.info.component_count, "component", "components").c_str());
    std::fprintf(report, "cascade     l = %.6g, L = %.6g, c = %g, law %s, pattern %s, metric %s, seed %llu\n",
                f.rep.l, f.rep.L, f.rep.c, f.law.c_str(), f.pattern.c_str(), f.metric.c_str(),
                (unsigned long long)f.params.seed);
    std::fprintf(report, "work        %llu multipliers (expected %.1f), %llu vertex updates\n",
                (unsigned long long)f.rep.multipliers, f.rep.expected_multipliers,
                (unsigned long long)f.rep.vertex_updates);
    std::fprintf(report, "engine      %s\n", engine_line(f).c_str());
    if (!f.mpi_line.empty()) std::fprintf(report, "%s\n", f.mpi_line.c_str());
    std::fprintf(report, "ln Q        mean %.4f, std %.4f, 1%%..99%% [%.4f, %.4f]\n", f.st.mean, f.st.stddev, f.p1, f.p99);
    std::fprintf(report, "seconds     context %.3f, load %.3f, synthesis %.3f, write %.3f, total %.3f\n",
                f.seconds_context, f.seconds_load, f.rep.seconds_synthesis, f.seconds_write, f.seconds_total);
    // A mesh's own uvs may overlap (the warning says so too); generated ones never do.
    const std::string overlaps =
        f.ainfo.generated ? "" : ", " + std::to_string(f.ainfo.overlapping_texels) + " overlapping texels";
    if (f.atlas)
        std::fprintf(report, "atlas       %d x %d, %s uvs (%zu %s, %zu mirrored%s), efficiency %.1f%%, area stretch "
                    "mean %.3f max %.3f, %s bake %.3f s\n",
                    f.ainfo.resolution, f.ainfo.resolution, f.ainfo.generated ? "generated" : "the mesh's",
                    f.ainfo.chart_count, f.ainfo.generated ? "charts" : "islands", f.ainfo.mirrored_charts,
                    overlaps.c_str(), 100 * f.ainfo.efficiency, f.ainfo.area_stretch_mean, f.ainfo.area_stretch_max, f.bake.c_str(),
                    f.iinfo.seconds);
    std::fprintf(report, "wrote       %s\n", to_stdout ? "standard output" : out_abs.c_str());
    if (!f.atlas_path.empty())
        std::fprintf(report, "wrote       %s, %s (+ .mtl), %s\n", absolute(f.atlas_path).c_str(), absolute(f.obj_path).c_str(),
                    absolute(f.colour_path).c_str());
    if (!f.preview_path.empty()) std::fprintf(report, "wrote       %s\n", absolute(f.preview_path).c_str());
    if (!f.gltf_path.empty()) std::fprintf(report, "wrote       %s\n", absolute(f.gltf_path).c_str());
}

}  // namespace

void print(std::FILE* report, const Facts& f, bool json, bool quiet) {
    if (json)
        std::fprintf(report, "%s\n", json_text::dump(summary_json(f)).c_str());
    else if (!quiet)
        print_text(report, f);
}

}  // namespace bake_report

// SPDX-License-Identifier: Apache-2.0
#include "mesh/input_files.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace cpc {
namespace {

namespace fs = std::filesystem;

std::string lowercase(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// A name may hold spaces and a map's options come before it (`map_Kd -bm 1 skin tone.png`), and
// tinyobjloader reads several names on one `mtllib` line: every word and every run of words up
// to the line's end is a candidate; only those that exist are kept.
void add_candidates(const fs::path& folder, const std::vector<std::string>& words, std::size_t first,
                    std::vector<fs::path>& out) {
    for (std::size_t i = first; i < words.size(); ++i) {
        out.push_back(folder / words[i]);
        std::string run = words[i];
        for (std::size_t j = i + 1; j < words.size(); ++j) out.push_back(folder / (run += " " + words[j]));
    }
}

// Each line's words whose first word (lowercased) `keep` accepts, with the CR of CRLF files gone.
template <class Keep>
std::vector<std::vector<std::string>> lines_of(const fs::path& file, std::size_t max_lines, Keep keep) {
    std::vector<std::vector<std::string>> out;
    std::ifstream in(file, std::ios::binary);
    std::string line;
    for (std::size_t n = 0; n < max_lines && std::getline(in, line); ++n) {
        std::istringstream words(line);
        std::vector<std::string> w;
        for (std::string word; words >> word;) w.push_back(word);
        if (w.size() >= 2 && keep(lowercase(w[0]), w)) out.push_back(std::move(w));
        if (line == "end_header" || line == "end_header\r") break;
    }
    return out;
}

// The words of an OBJ's `mtllib` lines (indented or after a UTF-8 byte-order mark too).  Only
// lines whose first word is the keyword are split: a scan's millions of `v` and `f` lines split
// into words cost a tenth of its load.
std::vector<std::vector<std::string>> mtllib_lines(const fs::path& obj) {
    std::ifstream in(obj, std::ios::binary);
    std::vector<std::vector<std::string>> out;
    std::string line;
    for (bool first = true; std::getline(in, line); first = false) {
        if (first && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
        const std::size_t start = line.find_first_not_of(" \t");
        if (start == std::string::npos || line.compare(start, 6, "mtllib") != 0) continue;
        std::istringstream words(line);
        std::vector<std::string> w;
        for (std::string word; words >> word;) w.push_back(word);
        if (w.size() >= 2 && w[0] == "mtllib") out.push_back(std::move(w));
    }
    return out;
}

bool names_a_texture(const std::string& key) {
    return key.rfind("map_", 0) == 0 || key == "bump" || key == "disp" || key == "decal" || key == "refl" ||
           key == "norm";
}

}  // namespace

std::vector<std::string> mesh_input_files(const std::string& path) {
    std::error_code ec;
    const fs::path mesh = fs::absolute(path, ec);  // not normalised: `link/..` is not the folder
    const fs::path folder = mesh.parent_path();
    const std::string ext = lowercase(mesh.extension().string());
    std::vector<fs::path> candidates{mesh};
    if (ext == ".obj") {
        std::vector<fs::path> mtls{fs::path(mesh).replace_extension(".mtl")};
        for (const auto& w : mtllib_lines(mesh)) add_candidates(folder, w, 1, mtls);
        for (const fs::path& mtl : mtls) {
            if (!fs::is_regular_file(mtl, ec)) continue;
            candidates.push_back(mtl);
            for (const auto& w : lines_of(mtl, SIZE_MAX, [](const std::string& k, auto&) { return names_a_texture(k); }))
                add_candidates(mtl.parent_path(), w, 1, candidates);
        }
    } else if (ext == ".ply") {
        // MeshLab's header line; the header is read no further than its end.
        const auto texture_file = [](const std::string& k, const std::vector<std::string>& w) {
            return k == "comment" && w.size() >= 3 && lowercase(w[1]) == "texturefile";
        };
        for (const auto& w : lines_of(mesh, 10000, texture_file)) add_candidates(folder, w, 2, candidates);
    }
    std::vector<std::string> out;
    for (const fs::path& c : candidates) {
        const std::string name = c.string();
        if (fs::exists(c, ec) && std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
    }
    return out;
}

}  // namespace cpc

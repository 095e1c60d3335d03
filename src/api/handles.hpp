// SPDX-License-Identifier: Apache-2.0
// What the opaque handles of cpc.h hold.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bake/bake.hpp"
#include "bake/texel_map.hpp"
#include "cpc.h"
#include "engine/engine.hpp"
#include "mesh/mesh_data.hpp"
#include "process/cascade.hpp"
#include "util/percentile.hpp"

struct cpc_context_s {
    std::unique_ptr<cpc::Engine> engine;
    cpc_context_options options{};
    std::string description;  // what runs the work, and why when it fell back
    std::mutex synthesis_mutex;  // one synthesis at a time per context
    std::mutex error_mutex;
    std::map<std::thread::id, std::string> last_error;  // per calling thread
};

struct cpc_mesh_s {
    std::shared_ptr<const cpc::MeshData> data;
    // The last cut into blocks (count, the owner of each vertex), so cutting every block of
    // one count bisects the mesh once.
    std::mutex blocks_mutex;
    uint32_t blocks_count = 0;
    std::shared_ptr<const std::vector<uint32_t>> blocks_owner;
};

struct cpc_field_s {
    std::shared_ptr<const cpc::MeshData> mesh;  // kept alive with the field
    std::vector<cpc::Cascade> parts;            // what made it (summed), for texel-mode bakes
    bool oriented = false;                      // made with oriented patterns
    bool displaced = false;                     // its mesh moved off the surface the multipliers lie on
    std::vector<double> log_q;
    cpc::Percentiles<double> percentiles;  // of ln Q at the used vertices
    cpc_field_report report{};
};

struct cpc_atlas_s {
    std::shared_ptr<const cpc::MeshData> mesh;
    std::vector<double> corner_uvs;  // 6 per triangle
    cpc::bake::TexelMap map;
    cpc_atlas_options options{};
    cpc_atlas_info info{};
};

struct cpc_image_s {
    std::shared_ptr<const cpc::MeshData> mesh;
    cpc::bake::BakedImage image;
    cpc::Percentiles<float> percentiles;  // of ln Q at the covered texels
    cpc_image_info info{};
};

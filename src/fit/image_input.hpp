// SPDX-License-Identifier: Apache-2.0
// A grey image for the fit: one value per pixel from an EXR channel or an 8-
// or 16-bit PNG, and the regular grid mesh it lies on.
#pragma once

#include <string>
#include <vector>

#include "mesh/mesh_data.hpp"

namespace cpc::fit {

struct GreyImage {
    int width = 0, height = 0;
    std::vector<double> values;  // row-major, row 0 at the top
};

// channel: EXR channel name ("" = "Y", else the first).  PNG: the first
// channel, level k as (k + 0.5) / 2^bits, decoded from sRGB when srgb is set.
// Throws Error(FILE_NOT_FOUND, FILE_READ or FILE_FORMAT).
GreyImage read_grey_image(const std::string& path, const std::string& channel, bool srgb);

// The pixels as the vertices of a grid of width 1, vertex j * width + i at
// (i, j) / (width - 1) with j counting up from the bottom row, holding the
// values as the vertex property "value".
MeshData image_mesh(const GreyImage& image);

}  // namespace cpc::fit

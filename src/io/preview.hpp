// SPDX-License-Identifier: Apache-2.0
// A software render of a textured mesh for a quick look without a 3D viewer:
// a few views around the vertical (y) axis, z-buffered, Lambert shading from
// a light beside the eye, colours from the perceptual colour map of ln Q
// sampled through the uvs.
#pragma once

#include <cstdint>
#include <vector>

#include "io/colormap.hpp"
#include "mesh/mesh_data.hpp"
#include "util/parallel.hpp"

namespace cpc {

// ln Q per texel, row 0 at the top (bake/raster.hpp), and the range mapped
// onto the colour map.
struct TextureView {
    const float* values = nullptr;
    int width = 0, height = 0;
    double low = 0, high = 1;
    const ColourMap* colours = nullptr;  // null: the standard map
    // Colour textures: when green and blue are set, values is the red
    // channel and each channel's range maps onto its intensity, no colour map.
    const float* green = nullptr;
    const float* blue = nullptr;
    double green_low = 0, green_high = 1, blue_low = 0, blue_high = 1;
};

struct PreviewOptions {
    int view_size = 512;  // pixels of each square view
    int views = 3;        // side by side, turned 360 / views degrees apart
    int up = 1;           // the mesh's axis shown upwards: 0 x, 1 y, 2 z
    ProgressFn progress;  // the fraction rendered; true cancels (Error CANCELLED)
};

// The axis a mesh most likely stands on (0 x, 1 y, 2 z): the one whose
// lowest side holds the largest downward-facing flat base (at least 2% of
// the surface); without one, the axis of a flat mesh's least extent (a
// relief or terrain lies across it); otherwise y.
int detect_up_axis(const MeshData& mesh);

struct RgbImage {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;  // 3 bytes per pixel, rows top to bottom
};

// views images of view_size pixels side by side, white background: the first
// looks from +z toward -z with y up (with z up: from -y, x to the right; with
// x up: from +z, y to the left), each next one turns the mesh a further
// 360 / views degrees about the vertical axis through its bounding sphere's
// centre (its front moving to the right).  Orthographic, fitted to that
// sphere with a small margin; smooth two-sided Lambert shading plus ambient;
// texture sampled bilinearly (clamped) at each pixel's interpolated uv, colour
// colormap((value - low) / (high - low)) (a span of 1 when high <= low);
// 2 x 2 supersampled.  Deterministic.  corner_uvs: 6 values per triangle as
// in MeshData.  Throws cpc::Error(INVALID_PARAMETER) on sizes out of range
// (view_size 16..8192, views 1..8, up 0..2, texture size, corner uv count),
// (NULL_ARGUMENT) without texture values, (NONFINITE_VALUE) on a non-finite
// range and (EMPTY_MESH) without triangles.
RgbImage render_preview(const MeshData& mesh, const std::vector<double>& corner_uvs,
                        const TextureView& texture, const PreviewOptions& options);

}  // namespace cpc

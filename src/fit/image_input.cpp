// SPDX-License-Identifier: Apache-2.0
#include "fit/image_input.hpp"

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <png.h>

#include "io/png_error.hpp"
#include "mesh/generators.hpp"
#include "util/error.hpp"

namespace cpc::fit {
namespace {

bool has_suffix(std::string s, const std::string& suffix) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

GreyImage read_exr(const std::string& path, const std::string& wanted) {
    try {
        Imf::InputFile file(path.c_str());
        const Imf::Header& header = file.header();
        std::string channel = wanted.empty() ? (header.channels().findChannel("Y") ? "Y" : "") : wanted, names;
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
            names += (names.empty() ? "" : ", ") + std::string(it.name());
            if (channel.empty()) channel = it.name();
        }
        if (channel.empty() || !header.channels().findChannel(channel.c_str()))
            fail(CPC_ERROR_FILE_FORMAT, path + " has no channel '" + channel + "' (it has: " + names + ")");
        const Imath::Box2i window = header.dataWindow();
        GreyImage image;
        image.width = window.max.x - window.min.x + 1, image.height = window.max.y - window.min.y + 1;
        std::vector<float> pixels(std::size_t(image.width) * std::size_t(image.height));
        Imf::FrameBuffer frame;
        char* origin = reinterpret_cast<char*>(pixels.data()) -
                       (std::ptrdiff_t(window.min.x) + std::ptrdiff_t(window.min.y) * image.width) * sizeof(float);
        frame.insert(channel.c_str(), Imf::Slice(Imf::FLOAT, origin, sizeof(float), sizeof(float) * image.width));
        file.setFrameBuffer(frame);
        file.readPixels(window.min.y, window.max.y);
        image.values.assign(pixels.begin(), pixels.end());
        return image;
    } catch (const Iex::BaseExc& e) {
        fail(CPC_ERROR_FILE_FORMAT, path + ": " + e.what());
    }
}

// Plain C state only between setjmp and longjmp: no destructor is skipped.
bool read_png_rows(std::FILE* file, png_structp png, png_infop info) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_init_io(png, file);
    png_read_png(png, info, PNG_TRANSFORM_EXPAND, nullptr);
    return true;
}

double srgb_to_linear(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

GreyImage read_png(const std::string& path, bool srgb) {
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (!file) fail(CPC_ERROR_FILE_READ, "cannot open " + path);
    PngFailure failure;
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &failure, on_png_error, on_png_warning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    const bool ok = png && info && read_png_rows(file, png, info);
    std::fclose(file);
    GreyImage image;
    if (ok) {
        image.width = int(png_get_image_width(png, info)), image.height = int(png_get_image_height(png, info));
        const int depth = png_get_bit_depth(png, info), channels = png_get_channels(png, info);
        png_bytepp rows = png_get_rows(png, info);
        const double levels = std::pow(2.0, depth);
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x) {
                const png_bytep p = rows[y] + std::size_t(x) * channels * (depth / 8);
                const double k = depth == 16 ? double((p[0] << 8) | p[1]) : double(p[0]);
                const double v = (k + 0.5) / levels;
                image.values.push_back(srgb ? srgb_to_linear(v) : v);
            }
    }
    png_destroy_read_struct(png ? &png : nullptr, info ? &info : nullptr, nullptr);
    if (!ok) fail(CPC_ERROR_FILE_FORMAT, path + ": " + failure.message);
    return image;
}

}  // namespace

GreyImage read_grey_image(const std::string& path, const std::string& channel, bool srgb) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) fail(CPC_ERROR_FILE_NOT_FOUND, path + " does not exist");
    GreyImage image;
    if (has_suffix(path, ".exr"))
        image = read_exr(path, channel);
    else if (has_suffix(path, ".png"))
        image = read_png(path, srgb);
    else
        fail(CPC_ERROR_FILE_FORMAT, path + ": images are read from .exr or .png files");
    if (image.width < 2 || image.height < 2)
        fail(CPC_ERROR_FILE_FORMAT, path + " has fewer than 2 x 2 pixels");
    for (double v : image.values)
        if (!std::isfinite(v)) fail(CPC_ERROR_FILE_FORMAT, path + " holds a non-finite value");
    return image;
}

MeshData image_mesh(const GreyImage& image) {
    const double spacing = 1.0 / (image.width - 1);
    MeshData mesh = make_grid(1.0, spacing * (image.height - 1), uint32_t(image.width - 1), uint32_t(image.height - 1),
                              0.0, false, 0);
    std::vector<double> values(image.values.size());
    for (int j = 0; j < image.height; ++j)
        for (int i = 0; i < image.width; ++i)
            values[std::size_t(j) * image.width + i] = image.values[std::size_t(image.height - 1 - j) * image.width + i];
    mesh.vertex_properties["value"] = std::move(values);
    return mesh;
}

}  // namespace cpc::fit

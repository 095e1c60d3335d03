// SPDX-License-Identifier: Apache-2.0
#include "io/png_writer.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <png.h>
#include <zlib.h>

#include "io/atomic_file.hpp"
#include "io/png_error.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

void append_bytes(png_structp png, png_bytep data, png_size_t length) {
    auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
    out->insert(out->end(), data, data + length);
}

void flush_nothing(png_structp) {}

// Plain C state only between setjmp and longjmp: no destructor is skipped (out was made before).
bool encode_rows(std::vector<uint8_t>* out, const uint8_t* pixels, int width, int height, int channels, int depth,
                 const std::function<void(int)>* ready, PngFailure* failure) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, failure, on_png_error, on_png_warning);
    if (!png) {
        std::snprintf(failure->message, sizeof failure->message, "out of memory");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        std::snprintf(failure->message, sizeof failure->message, "out of memory");
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_set_write_fn(png, out, append_bytes, flush_nothing);
    // Fastest deflate, run-length matches only, and one cheap filter: the bunny's 2048-texel
    // colour texture deflates about six times faster than at the default level, for a file
    // about a quarter larger (the up filter with run-length matches: a quarter faster than
    // the sub filter with full matches, the same size).
    png_set_compression_level(png, 1);
    png_set_compression_strategy(png, Z_RLE);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), depth,
                 channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    if (depth == 16) png_set_swap(png);  // samples are given in the machine's (little endian) order
    const std::size_t stride = std::size_t(channels) * std::size_t(depth / 8) * std::size_t(width);
    for (int y = 0; y < height; ++y) {
        if (ready) (*ready)(y);
        png_write_row(png, pixels + stride * std::size_t(y));
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

}  // namespace

namespace {

std::vector<uint8_t> encode(const uint8_t* pixels, int width, int height, int channels, int depth,
                            const std::string& what, const std::function<void(int)>* ready) {
    const std::string where = what + ": ";
    if (!pixels) fail(CPC_ERROR_NULL_ARGUMENT, where + "no pixels");
    if (width <= 0 || height <= 0)
        fail(CPC_ERROR_INVALID_PARAMETER,
             where + "size " + std::to_string(width) + " x " + std::to_string(height) + " is not positive");
    if ((channels != 1 && channels != 3) || (depth != 8 && depth != 16))
        fail(CPC_ERROR_INVALID_PARAMETER, where + "channels must be 1 or 3 and depth 8 or 16");
    std::vector<uint8_t> out;
    PngFailure failure;
    if (!encode_rows(&out, pixels, width, height, channels, depth, ready, &failure))
        fail(CPC_ERROR_FILE_WRITE, "cannot encode " + where + failure.message);
    return out;
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
    write_file_atomically(path, [&](std::FILE* file) {
        return std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
    });
}

}  // namespace

std::vector<uint8_t> encode_png(const uint8_t* pixels, int width, int height, int channels, int depth,
                                const std::string& what) {
    return encode(pixels, width, height, channels, depth, what, nullptr);
}

void write_png(const std::string& path, const uint8_t* rgb, int width, int height) {
    write_bytes(path, encode(rgb, width, height, 3, 8, "PNG '" + path + "'", nullptr));
}

void write_png(const std::string& path, const uint8_t* rgb, int width, int height,
               const std::function<void(int row)>& ready) {
    write_bytes(path, encode(rgb, width, height, 3, 8, "PNG '" + path + "'", &ready));
}

}  // namespace cpc

#include "io/png_writer.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <png.h>

#include "io/atomic_file.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

// Where libpng's error callback leaves its message before it jumps back.
struct PngFailure {
    char message[256] = "libpng error";
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
    auto* failure = static_cast<PngFailure*>(png_get_error_ptr(png));
    std::snprintf(failure->message, sizeof failure->message, "%s", message ? message : "libpng error");
    png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

// Plain C state only between setjmp and longjmp: no destructor is skipped.
bool write_rows(std::FILE* file, const uint8_t* rgb, int width, int height, PngFailure* failure) {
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
    png_init_io(png, file);
    // Fastest deflate and one cheap filter: the bunny's 2048-texel colour texture deflates about
    // five times faster than at the default level, for a file about a quarter larger.
    png_set_compression_level(png, 1);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    const std::size_t stride = 3 * std::size_t(width);
    for (int y = 0; y < height; ++y) png_write_row(png, rgb + stride * std::size_t(y));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

}  // namespace

void write_png(const std::string& path, const uint8_t* rgb, int width, int height) {
    const std::string where = "PNG '" + path + "': ";
    if (!rgb) fail(CPC_ERROR_NULL_ARGUMENT, where + "no pixels");
    if (width <= 0 || height <= 0)
        fail(CPC_ERROR_INVALID_PARAMETER,
             where + "size " + std::to_string(width) + " x " + std::to_string(height) + " is not positive");
    PngFailure failure;
    write_file_atomically(path, [&](std::FILE* file) {
        if (!write_rows(file, rgb, width, height, &failure))
            fail(CPC_ERROR_FILE_WRITE, "cannot write " + where + failure.message);
        return true;
    });
}

}  // namespace cpc

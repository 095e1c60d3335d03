// SPDX-License-Identifier: Apache-2.0
// libpng's error and warning callbacks for readers and writers: the library
// never prints, and a failure jumps back to the caller's setjmp with its message.
#pragma once

#include <cstdio>

#include <png.h>

namespace cpc {

// Where libpng's error callback leaves its message before it jumps back.
struct PngFailure {
    char message[256] = "libpng error";
};

[[noreturn]] inline void on_png_error(png_structp png, png_const_charp message) {
    auto* failure = static_cast<PngFailure*>(png_get_error_ptr(png));
    std::snprintf(failure->message, sizeof failure->message, "%s", message ? message : "libpng error");
    png_longjmp(png, 1);
}

inline void on_png_warning(png_structp, png_const_charp) {}

}  // namespace cpc

// SPDX-License-Identifier: Apache-2.0
#include "io/png_writer.hpp"

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <png.h>
#include <zlib.h>

#include "io/atomic_file.hpp"
#include "io/png_error.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc {
namespace {

void append_bytes(png_structp png, png_bytep data, png_size_t length) {
    auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
    out->insert(out->end(), data, data + length);
}

void flush_nothing(png_structp) {}

constexpr int kBandRows = 64;  // rows deflated as one piece of the stream

// Rows [y0, y1) as PNG's filtered scanlines: a filter byte, then each byte less the one above
// (the up filter; none on the first row); each row's bytes as `load` gives them.
void filter_rows(const PngRows& load, std::size_t stride, int y0, int y1, std::vector<uint8_t>& out) {
    out.resize((stride + 1) * std::size_t(y1 - y0));
    std::vector<uint8_t> above(stride, 0), row(stride);
    if (y0 > 0) load(y0 - 1, above.data());
    uint8_t* o = out.data();
    for (int y = y0; y < y1; ++y, o += stride + 1) {
        load(y, row.data());
        o[0] = y == 0 ? 0 : 2;
        for (std::size_t i = 0; i < stride; ++i) o[1 + i] = uint8_t(row[i] - above[i]);
        std::swap(row, above);
    }
}

// One band's scanlines as a raw deflate stream of its own (fastest level, run-length matches:
// about six times faster than the default for a quarter more bytes on a colour texture), ended
// by a sync flush (the last band: finished), so that the bands joined are one deflate stream:
// the pieces do not depend on each other, only on the band size.
std::vector<uint8_t> deflate_band(const std::vector<uint8_t>& rows, bool last, std::vector<uint8_t>& scratch) {
    z_stream z{};
    if (deflateInit2(&z, 1, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK)
        fail(CPC_ERROR_OUT_OF_MEMORY, "out of memory for the PNG's compressor");
    scratch.resize(deflateBound(&z, uLong(rows.size())) + 16);
    z.next_in = const_cast<Bytef*>(rows.data());
    z.avail_in = uInt(rows.size());
    z.next_out = scratch.data();
    z.avail_out = uInt(scratch.size());
    const int result = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
    const bool done = last ? result == Z_STREAM_END : result == Z_OK && z.avail_in == 0 && z.avail_out > 0;
    const std::size_t size = z.total_out;
    deflateEnd(&z);
    if (!done) fail(CPC_ERROR_FILE_WRITE, "the PNG's compressor failed");
    return std::vector<uint8_t>(scratch.begin(), scratch.begin() + std::ptrdiff_t(size));
}

// The zlib stream of the image's scanlines, in pieces (one per band, deflated on all threads)
// that joined are the stream: its header before the first, the Adler-32 of all the scanlines
// after the last.
std::vector<std::vector<uint8_t>> image_stream(const PngRows& load, std::size_t stride, int height) {
    const std::size_t bands = std::size_t((height + kBandRows - 1) / kBandRows);
    std::vector<std::vector<uint8_t>> pieces(bands);
    std::vector<uLong> sums(bands);
    std::vector<std::size_t> lengths(bands);
    run_chunks(bands, resolve_threads(0), ProgressFn(), [&]() {
        return [&, rows = std::vector<uint8_t>(), scratch = std::vector<uint8_t>()](std::size_t b) mutable {
            const int y0 = int(b) * kBandRows, y1 = std::min(height, y0 + kBandRows);
            filter_rows(load, stride, y0, y1, rows);
            sums[b] = adler32(adler32(0, nullptr, 0), rows.data(), uInt(rows.size()));
            lengths[b] = rows.size();
            pieces[b] = deflate_band(rows, b + 1 == bands, scratch);
        };
    });
    uLong sum = sums[0];
    for (std::size_t b = 1; b < bands; ++b) sum = adler32_combine(sum, sums[b], z_off_t(lengths[b]));
    pieces.front().insert(pieces.front().begin(), {0x78, 0x01});  // deflate, 32 KiB window, fastest level
    for (int shift = 24; shift >= 0; shift -= 8) pieces.back().push_back(uint8_t(sum >> shift));
    return pieces;
}

// Plain C state only between setjmp and longjmp: no destructor is skipped (out was made before).
// libpng frames the file (signature, header, chunks and their checksums); the image data, whose
// deflate in libpng runs on one thread, comes compressed from image_stream.
bool encode_rows(std::vector<uint8_t>* out, std::vector<std::vector<uint8_t>>* pieces, int width, int height,
                 int channels, int depth, PngFailure* failure) {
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
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), depth,
                 channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    static const png_byte idat[5] = "IDAT", iend[5] = "IEND";
    for (std::vector<uint8_t>& piece : *pieces) {  // a chunk each, freed once written
        png_write_chunk(png, idat, piece.data(), piece.size());
        std::vector<uint8_t>().swap(piece);
    }
    png_write_chunk(png, iend, nullptr, 0);
    png_destroy_write_struct(&png, &info);
    return true;
}

}  // namespace

namespace {

std::vector<uint8_t> encode_rows_of(const PngRows& load, int width, int height, int channels, int depth,
                                    const std::string& where) {
    if (width <= 0 || height <= 0)
        fail(CPC_ERROR_INVALID_PARAMETER,
             where + "size " + std::to_string(width) + " x " + std::to_string(height) + " is not positive");
    if ((channels != 1 && channels != 3) || (depth != 8 && depth != 16))
        fail(CPC_ERROR_INVALID_PARAMETER, where + "channels must be 1 or 3 and depth 8 or 16");
    const std::size_t stride = std::size_t(channels) * std::size_t(depth / 8) * std::size_t(width);
    std::vector<std::vector<uint8_t>> pieces = image_stream(load, stride, height);
    std::vector<uint8_t> out;
    std::size_t bytes = 1024;  // signature, header and end, and 12 per chunk: the file grows in place
    for (const std::vector<uint8_t>& piece : pieces) bytes += piece.size() + 12;
    out.reserve(bytes);
    PngFailure failure;
    if (!encode_rows(&out, &pieces, width, height, channels, depth, &failure))
        fail(CPC_ERROR_FILE_WRITE, "cannot encode " + where + failure.message);
    return out;
}

// Rows of a pixel array, 16-bit samples big-endian as PNG has them.
std::vector<uint8_t> encode(const uint8_t* pixels, int width, int height, int channels, int depth,
                            const std::string& what) {
    const std::string where = what + ": ";
    if (!pixels) fail(CPC_ERROR_NULL_ARGUMENT, where + "no pixels");
    const std::size_t stride = std::size_t(channels) * std::size_t(depth / 8) * std::size_t(std::max(width, 0));
    const PngRows load = [&](int y, uint8_t* to) {
        const uint8_t* p = pixels + stride * std::size_t(y);
        if (depth == 16)
            for (std::size_t i = 0; i + 1 < stride; i += 2) to[i] = p[i + 1], to[i + 1] = p[i];
        else
            std::memcpy(to, p, stride);
    };
    return encode_rows_of(load, width, height, channels, depth, where);
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
    write_file_atomically(path, [&](std::FILE* file) {
        return std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
    });
}

}  // namespace

std::vector<uint8_t> encode_png(const uint8_t* pixels, int width, int height, int channels, int depth,
                                const std::string& what) {
    return encode(pixels, width, height, channels, depth, what);
}

void write_png(const std::string& path, const uint8_t* rgb, int width, int height) {
    write_bytes(path, encode(rgb, width, height, 3, 8, "PNG '" + path + "'"));
}

void write_png_rows(const std::string& path, const PngRows& rgb_rows, int width, int height) {
    write_bytes(path, encode_rows_of(rgb_rows, width, height, 3, 8, "PNG '" + path + "': "));
}

}  // namespace cpc

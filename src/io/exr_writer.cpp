// SPDX-License-Identifier: Apache-2.0
#include "io/exr_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <set>

#include <Imath/half.h>
#include <OpenEXR/openexr.h>
#include <libdeflate.h>
#include <unistd.h>

#include "io/atomic_file.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc {
namespace {

// OpenEXR's ZIP compresses blocks of 16 scanlines; an uncompressed file has one a chunk.
int lines_per_chunk(ExrCompression compression) { return compression == ExrCompression::kZip ? 16 : 1; }

void check_arguments(const std::string& path, int width, int height, const std::vector<ExrChannel>& channels) {
    const std::string where = "EXR '" + path + "': ";
    if (width <= 0 || height <= 0)
        fail(CPC_ERROR_INVALID_PARAMETER, where + "size " + std::to_string(width) + " x " +
                                              std::to_string(height) + " is not positive");
    if (channels.empty()) fail(CPC_ERROR_INVALID_PARAMETER, where + "no channels");
    std::set<std::string> names;
    for (const ExrChannel& c : channels) {
        if (c.name.empty()) fail(CPC_ERROR_INVALID_PARAMETER, where + "a channel has no name");
        if (!c.data) fail(CPC_ERROR_INVALID_PARAMETER, where + "channel '" + c.name + "' has no data");
        if (!names.insert(c.name).second)
            fail(CPC_ERROR_INVALID_PARAMETER, where + "channel '" + c.name + "' given twice");
    }
}

// float(exp(x)) of a row; runs of one value (the background, gutters) keep theirs.
const float* exp_row(const float* row, int width, std::vector<float>& out) {
    out.resize(std::size_t(width));
    for (int x = 0; x < width; ++x)
        out[std::size_t(x)] = x > 0 && row[x] == row[x - 1] ? out[std::size_t(x) - 1] : float(std::exp(double(row[x])));
    return out.data();
}

// One chunk's scanlines as the file lays them out: per line, each channel (in OpenEXR's
// order, sorted by name) in turn, little-endian float32 or half (rounded to nearest).
void pack_lines(const std::vector<const ExrChannel*>& sorted, int width, int first, int lines, bool half_float,
                std::vector<unsigned char>& out) {
    const std::size_t bytes = half_float ? 2 : 4;
    out.resize(std::size_t(lines) * sorted.size() * std::size_t(width) * bytes);
    unsigned char* p = out.data();
    std::vector<float> values;  // an exp channel's row
    for (int y = first; y < first + lines; ++y)
        for (const ExrChannel* c : sorted) {
            const float* row = c->data + std::size_t(y) * std::size_t(width);
            if (c->exp) row = exp_row(row, width, values);
            if (half_float) {
                for (int x = 0; x < width; ++x, p += 2) {
                    const uint16_t bits = Imath::half(row[x]).bits();
                    std::memcpy(p, &bits, 2);
                }
            } else {
                std::memcpy(p, row, std::size_t(width) * 4), p += std::size_t(width) * 4;
            }
        }
}

// OpenEXR's ZIP chunk: the bytes split into even and odd halves, each byte replaced by its
// difference to the one before (plus 128), then zlib-deflated.  The deflate is libdeflate's,
// about 2.5 times zlib's speed at its fastest level on these textures, for the same size.  A
// chunk that does not shrink is stored as it is, which readers tell by its size.
void compress_chunk(libdeflate_compressor* deflater, const std::vector<unsigned char>& packed,
                    std::vector<unsigned char>& scratch, std::vector<unsigned char>& out) {
    const std::size_t n = packed.size();
    scratch.resize(n);
    unsigned char* even = scratch.data();
    unsigned char* odd = scratch.data() + (n + 1) / 2;
    for (std::size_t i = 0; i + 1 < n; i += 2) *even++ = packed[i], *odd++ = packed[i + 1];
    if (n % 2) *even = packed[n - 1];
    for (std::size_t i = n; i-- > 1;) scratch[i] = uint8_t(scratch[i] - scratch[i - 1] + 128);
    out.resize(libdeflate_zlib_compress_bound(deflater, n));
    const std::size_t size = libdeflate_zlib_compress(deflater, scratch.data(), n, out.data(), out.size());
    if (size == 0 || size >= n)
        out = packed;
    else
        out.resize(size);
}

struct Deflater {
    explicit Deflater(bool wanted) : c(wanted ? libdeflate_alloc_compressor(1) : nullptr) {}
    Deflater(const Deflater&) = delete;
    Deflater& operator=(const Deflater&) = delete;
    libdeflate_compressor* c;
    ~Deflater() {
        if (c) libdeflate_free_compressor(c);
    }
};

// Every chunk compressed on all cores (each chunk's bytes depend on its lines alone) and handed
// to write(k, bytes) in chunk order, with one compressor per thread; a write that fails (false)
// stops the rest.
template <class Write>
void compress_in_order(const std::vector<const ExrChannel*>& sorted, int width, int height, bool half_float,
                       ExrCompression compression, int threads, Write&& write) {
    const int lines = lines_per_chunk(compression);
    const std::size_t chunks = std::size_t((height + lines - 1) / lines);
    using Bytes = std::vector<unsigned char>;
    run_in_order<Bytes>(chunks, threads, [&]() {
        auto deflater = std::make_shared<Deflater>(compression == ExrCompression::kZip);
        if (compression == ExrCompression::kZip && !deflater->c)
            fail(CPC_ERROR_OUT_OF_MEMORY, "out of memory for the EXR's compressor");
        auto packed = std::make_shared<Bytes>();
        auto scratch = std::make_shared<Bytes>();
        return [&, lines, deflater, packed, scratch](std::size_t k) {
            const int first = int(k) * lines;
            Bytes out;
            pack_lines(sorted, width, first, std::min(lines, height - first), half_float,
                       compression == ExrCompression::kZip ? *packed : out);
            if (compression == ExrCompression::kZip) compress_chunk(deflater->c, *packed, *scratch, out);
            return out;
        };
    }, write);
}

// The OpenEXR stream over the temporary file's descriptor; its errors are kept for the message.
struct Stream {
    int fd;
    std::string error;
};

int64_t write_at(exr_const_context_t, void* user, const void* buffer, uint64_t size, uint64_t offset,
                 exr_stream_error_func_ptr_t) {
    auto* s = static_cast<Stream*>(user);
    const char* p = static_cast<const char*>(buffer);
    for (uint64_t done = 0; done < size;) {
        const ssize_t n = ::pwrite(s->fd, p + done, size - done, off_t(offset + done));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            s->error = std::strerror(errno);
            return -1;
        }
        done += uint64_t(n);
    }
    return int64_t(size);
}

void keep_error(exr_const_context_t context, exr_result_t code, const char* message) {
    void* user = nullptr;
    if (exr_get_user_data(context, &user) == EXR_ERR_SUCCESS && user) {
        auto* s = static_cast<Stream*>(user);
        if (s->error.empty()) s->error = message ? message : exr_get_error_code_as_string(code);
    }
}

bool write_image(std::FILE* file, const std::string& path, int width, int height,
                 const std::vector<ExrChannel>& channels, bool half_float, ExrCompression compression, int threads) {
    std::vector<const ExrChannel*> sorted;
    for (const ExrChannel& c : channels) sorted.push_back(&c);
    std::sort(sorted.begin(), sorted.end(), [](const ExrChannel* a, const ExrChannel* b) { return a->name < b->name; });
    std::fflush(file);  // nothing is buffered: the stream writes the descriptor
    Stream stream{::fileno(file), ""};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.user_data = &stream;
    init.write_fn = write_at;
    init.error_handler_fn = keep_error;
    exr_context_t context = nullptr;
    auto check = [&](exr_result_t r) {
        if (r == EXR_ERR_SUCCESS) return;
        const std::string why = stream.error.empty() ? exr_get_error_code_as_string(r) : stream.error;
        if (context) exr_finish(&context);
        fail(CPC_ERROR_FILE_WRITE, "cannot write EXR '" + path + "': " + why);
    };
    // A label, not the path: the stream is ours, and OpenEXR never opens or removes a file.
    check(exr_start_write(&context, "EXR atlas", EXR_WRITE_FILE_DIRECTLY, &init));
    int part = 0;
    check(exr_add_part(context, nullptr, EXR_STORAGE_SCANLINE, &part));
    check(exr_initialize_required_attr_simple(
        context, part, width, height, compression == ExrCompression::kZip ? EXR_COMPRESSION_ZIP : EXR_COMPRESSION_NONE));
    for (const ExrChannel& c : channels)
        check(exr_add_channel(context, part, c.name.c_str(), half_float ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                              EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1));
    check(exr_write_header(context));
    // The first failed write stops the writing; it is reported once the compressors have ended.
    exr_result_t written = EXR_ERR_SUCCESS;
    const int lines = lines_per_chunk(compression);
    try {
        compress_in_order(sorted, width, height, half_float, compression, resolve_threads(threads),
                          [&](std::size_t k, const std::vector<unsigned char>& bytes) {
                              written = exr_write_scanline_chunk(context, part, int(k) * lines, bytes.data(),
                                                                 bytes.size());
                              return written == EXR_ERR_SUCCESS;
                          });
    } catch (...) {  // out of memory: the context's own memory goes too
        exr_finish(&context);
        throw;
    }
    check(written);
    check(exr_finish(&context));  // writes the chunk offsets
    if (!stream.error.empty()) fail(CPC_ERROR_FILE_WRITE, "cannot write EXR '" + path + "': " + stream.error);
    return true;
}

}  // namespace

void write_exr(const std::string& path, int width, int height, const std::vector<ExrChannel>& channels,
               bool half_float, int threads, ExrCompression compression) {
    check_arguments(path, width, height, channels);
    write_file_atomically(path, [&](std::FILE* file) {
        return write_image(file, path, width, height, channels, half_float, compression, threads);
    });
}

}  // namespace cpc

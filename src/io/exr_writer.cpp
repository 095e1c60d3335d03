// SPDX-License-Identifier: Apache-2.0
#include "io/exr_writer.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <set>

#include <Imath/half.h>
#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>

#include "io/atomic_file.hpp"
#include "util/error.hpp"
#include "util/parallel.hpp"

namespace cpc {
namespace {

// OpenEXR's output stream over the temporary file of write_file_atomically.
// OutputFile writes its line offset table from its destructor and swallows
// errors there, so failures are also remembered for the caller to check.
class FileStream : public Imf::OStream {
public:
    FileStream(std::FILE* file, const std::string& path) : Imf::OStream(path.c_str()), file_(file) {}

    void write(const char c[], int n) override {
        if (n > 0 && std::fwrite(c, 1, std::size_t(n), file_) != std::size_t(n)) raise("write");
    }
    uint64_t tellp() override {
        const off_t at = ::ftello(file_);
        if (at < 0) raise("tell");
        return uint64_t(at);
    }
    void seekp(uint64_t pos) override {
        if (::fseeko(file_, off_t(pos), SEEK_SET) != 0) raise("seek");
    }
    bool failed() const { return failed_ || std::ferror(file_); }

private:
    [[noreturn]] void raise(const char* what) {
        failed_ = true;
        throw Iex::IoExc(std::string(what) + " failed: " + std::strerror(errno));
    }

    std::FILE* file_;
    bool failed_ = false;
};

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

Imf::Header make_header(int width, int height, const std::vector<ExrChannel>& channels, bool half_float) {
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.lineOrder() = Imf::INCREASING_Y;
    const Imf::PixelType type = half_float ? Imf::HALF : Imf::FLOAT;
    for (const ExrChannel& c : channels) header.channels().insert(c.name, Imf::Channel(type));
    return header;
}

using HalfChannels = std::vector<std::vector<Imath::half>>;

// Half copies of the channels (rounded to nearest), as OpenEXR only writes
// half channels from half slices.
HalfChannels to_half(std::size_t texels, const std::vector<ExrChannel>& channels) {
    HalfChannels halves(channels.size());
    for (std::size_t c = 0; c < channels.size(); ++c)
        halves[c].assign(channels[c].data, channels[c].data + texels);
    return halves;
}

// Slices over the caller's floats, or over their half copies when given.
Imf::FrameBuffer make_frame_buffer(int width, const std::vector<ExrChannel>& channels,
                                   const HalfChannels& halves) {
    Imf::FrameBuffer frame;
    for (std::size_t c = 0; c < channels.size(); ++c) {
        if (halves.empty()) {
            char* base = reinterpret_cast<char*>(const_cast<float*>(channels[c].data));
            frame.insert(channels[c].name,
                         Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * std::size_t(width)));
        } else {
            char* base = reinterpret_cast<char*>(const_cast<Imath::half*>(halves[c].data()));
            frame.insert(channels[c].name, Imf::Slice(Imf::HALF, base, sizeof(Imath::half),
                                                      sizeof(Imath::half) * std::size_t(width)));
        }
    }
    return frame;
}

bool write_image(std::FILE* file, const std::string& path, int width, int height,
                 const std::vector<ExrChannel>& channels, bool half_float) {
    FileStream stream(file, path);
    const HalfChannels halves =
        half_float ? to_half(std::size_t(width) * std::size_t(height), channels) : HalfChannels{};
    try {
        // Destroyed inside the try: its destructor writes the line offsets.
        // Blocks are compressed on every core (ZIP's deflate is most of the write); the bytes do
        // not depend on the thread count.
        auto out = std::make_unique<Imf::OutputFile>(stream, make_header(width, height, channels, half_float),
                                                     resolve_threads(0));
        out->setFrameBuffer(make_frame_buffer(width, channels, halves));
        out->writePixels(height);
        out.reset();
    } catch (const std::exception& e) {
        fail(CPC_ERROR_FILE_WRITE, "cannot write EXR '" + path + "': " + e.what());
    }
    if (stream.failed()) fail(CPC_ERROR_FILE_WRITE, "cannot write EXR '" + path + "': write failed");
    return true;
}

}  // namespace

void write_exr(const std::string& path, int width, int height, const std::vector<ExrChannel>& channels,
               bool half_float) {
    check_arguments(path, width, height, channels);
    write_file_atomically(path, [&](std::FILE* file) {
        return write_image(file, path, width, height, channels, half_float);
    });
}

}  // namespace cpc

// SPDX-License-Identifier: Apache-2.0
#include "io/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util/error.hpp"

namespace cpc {

void write_file_atomically(const std::string& path, const std::function<bool(std::FILE*)>& write) {
    namespace fs = std::filesystem;
    if (path.empty()) fail(CPC_ERROR_FILE_WRITE, "empty output path");
    // Only regular files are replaced: renaming over a device, a FIFO or a folder would
    // destroy it.  A symbolic link keeps pointing at the file it names, which is replaced.
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (fs::is_symlink(fs::symlink_status(path, ec)) && !fs::exists(status))
        fail(CPC_ERROR_FILE_WRITE, "output path is a symbolic link to a missing file: " + path);
    if (fs::is_directory(status)) fail(CPC_ERROR_FILE_WRITE, "output path is a directory: " + path);
    if (fs::exists(status) && !fs::is_regular_file(status))
        fail(CPC_ERROR_FILE_WRITE, "output path is not a regular file (a device, FIFO or socket): " + path);
    const fs::path target = fs::is_symlink(fs::symlink_status(path, ec)) ? fs::canonical(path, ec) : fs::path(path);
    const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::string pattern = (folder / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    const int fd = ::mkstemp(name.data());
    if (fd < 0)
        fail(CPC_ERROR_FILE_WRITE, "cannot create a file in '" + folder.string() + "': " + std::strerror(errno));
    ::fchmod(fd, 0644);
    std::FILE* file = ::fdopen(fd, "wb");
    if (!file) {
        ::close(fd);
        ::unlink(name.data());
        fail(CPC_ERROR_FILE_WRITE, "cannot open a temporary file for '" + path + "'");
    }
    bool ok = false;
    std::string why = "write failed";
    try {
        ok = write(file);
    } catch (...) {
        std::fclose(file);
        ::unlink(name.data());
        throw;
    }
    if (ok && std::fflush(file) != 0) ok = false, why = std::strerror(errno);
    if (ok && std::ferror(file)) ok = false;
    if (ok && ::fsync(fileno(file)) != 0 && errno != EINVAL) ok = false, why = std::strerror(errno);
    if (std::fclose(file) != 0 && ok) ok = false, why = std::strerror(errno);
    if (ok && std::rename(name.data(), target.c_str()) != 0) ok = false, why = std::strerror(errno);
    if (!ok) {
        ::unlink(name.data());
        fail(CPC_ERROR_FILE_WRITE, "cannot write '" + path + "': " + why);
    }
}

void refuse_overwriting_source(const std::string& path, const std::vector<std::string>& inputs) {
    if (path.empty()) return;
    for (const std::string& input : inputs) {
        std::error_code ec;
        if (std::filesystem::equivalent(path, input, ec))
            fail(CPC_ERROR_FILE_WRITE, "output path '" + path + "' is the mesh's input file '" + input +
                                           "': an input is never written over");
    }
}

}  // namespace cpc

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
    std::error_code ec;
    if (fs::is_directory(path, ec)) fail(CPC_ERROR_FILE_WRITE, "output path is a directory: " + path);
    const fs::path target(path);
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
    if (ok && std::rename(name.data(), path.c_str()) != 0) ok = false, why = std::strerror(errno);
    if (!ok) {
        ::unlink(name.data());
        fail(CPC_ERROR_FILE_WRITE, "cannot write '" + path + "': " + why);
    }
}

}  // namespace cpc

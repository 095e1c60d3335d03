// SPDX-License-Identifier: Apache-2.0
#include "bake_outputs.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace bake_outputs {
namespace {

const char* kStagingPrefix = ".cpc-bake-";

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

std::vector<std::string> words(const std::string& line) {
    std::istringstream in(line);
    std::vector<std::string> out;
    for (std::string w; in >> w;) out.push_back(w);
    return out;
}

// A file name as a line gives it: the words after the keyword, each one and all of them
// together (names with spaces); only those that exist are kept later.
void add_named(const fs::path& folder, const std::vector<std::string>& w, size_t first, const std::string& what,
               std::vector<Output>& out) {
    std::string joined;
    for (size_t i = first; i < w.size(); ++i) {
        out.push_back({what, (folder / w[i]).string()});
        joined += (i > first ? " " : "") + w[i];
    }
    if (w.size() > first + 1) out.push_back({what, (folder / joined).string()});
}

// A map's file name comes after its options (-bm 1, -o u v w, ...) and may hold spaces: each
// tail of the line's words is a candidate.
void add_tails(const fs::path& folder, const std::vector<std::string>& w, const std::string& what,
               std::vector<Output>& out) {
    std::string tail;
    for (size_t i = w.size() - 1; i >= 1; --i) {
        tail = tail.empty() ? w[i] : w[i] + " " + tail;
        out.push_back({what, (folder / tail).string()});
    }
}

void textures_of_mtl(const fs::path& mtl, std::vector<Output>& out) {
    std::ifstream in(mtl);
    for (std::string line; std::getline(in, line);) {
        const std::vector<std::string> w = words(line);
        if (w.size() < 2) continue;
        const std::string key = lower(w[0]);
        if (key.rfind("map_", 0) == 0 || key == "bump" || key == "disp" || key == "decal" || key == "refl" ||
            key == "norm")
            add_tails(mtl.parent_path(), w, "a texture of the mesh", out);
    }
}

void companions_of_obj(const fs::path& obj, std::vector<Output>& out) {
    std::vector<Output> mtls{{"the mesh's MTL", fs::path(obj).replace_extension(".mtl").string()}};
    std::ifstream in(obj);
    std::string line;
    for (bool first = true; std::getline(in, line); first = false) {
        if (first && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);  // a UTF-8 byte-order mark
        const std::size_t start = line.find_first_not_of(" \t");  // an OBJ line may be indented
        if (start == std::string::npos || line.compare(start, 6, "mtllib") != 0) continue;
        const std::vector<std::string> w = words(line);
        if (w.empty() || w[0] != "mtllib") continue;
        add_named(obj.parent_path(), w, 1, "the mesh's MTL", mtls);
    }
    for (const Output& m : mtls) {
        std::error_code ec;
        if (!fs::is_regular_file(m.path, ec)) continue;
        out.push_back(m);
        textures_of_mtl(m.path, out);
    }
}

// MeshLab names a PLY's texture in its header: "comment TextureFile NAME".
void companions_of_ply(const fs::path& ply, std::vector<Output>& out) {
    std::ifstream in(ply, std::ios::binary);
    std::string line;
    for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line == "end_header") break;
        const std::vector<std::string> w = words(line);
        if (w.size() >= 3 && w[0] == "comment" && lower(w[1]) == "texturefile")
            add_named(ply.parent_path(), w, 2, "a texture of the mesh", out);
    }
}

const char* kind_of(fs::file_type type) {
    switch (type) {
        case fs::file_type::directory: return "a folder";
        case fs::file_type::character: return "a character device";
        case fs::file_type::block: return "a block device";
        case fs::file_type::fifo: return "a FIFO";
        case fs::file_type::socket: return "a socket";
        default: return "not a regular file";
    }
}

// Where the bytes of `path` go: the file a symbolic link names, else the path itself.
fs::path target_of(const std::string& path) {
    std::error_code ec;
    if (fs::is_symlink(fs::symlink_status(path, ec))) {
        const fs::path resolved = fs::canonical(path, ec);
        if (!ec) return resolved;
    }
    return fs::absolute(path, ec).lexically_normal();
}

// The commit journal: before the first rename, every other staging folder of the set names the
// first (".leader"), then the first gets the whole list, one "STAGED<tab>TARGET" line per file,
// under ".commit" by a rename: the set's commit point.  A commit cut short by SIGKILL is then
// finished by the next run instead of leaving a mix of old and new outputs.
const char* kJournal = ".commit";
const char* kLeader = ".leader";

std::string first_line(const fs::path& file) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    return line;
}

// Finishes the renames the leader's journal lists (the files still staged) and removes the
// staging folders they were in.
void roll_forward(const fs::path& leader) {
    std::ifstream journal(leader / kJournal);
    for (std::string line; std::getline(journal, line);) {
        const size_t tab = line.find('\t');
        if (tab == std::string::npos) continue;
        const fs::path staged = line.substr(0, tab);
        std::error_code ec;
        if (fs::is_regular_file(staged, ec)) std::rename(staged.c_str(), line.substr(tab + 1).c_str());
        if (fs::path(staged).parent_path().filename().string().rfind(kStagingPrefix, 0) == 0)
            fs::remove_all(staged.parent_path(), ec);
    }
}

// Staging folders left by processes that no longer run (a SIGKILL): a committed set is finished,
// anything else removed.
void recover_staging(const fs::path& folder) {
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.rfind(kStagingPrefix, 0) != 0) continue;
        const long pid = std::strtol(name.c_str() + std::strlen(kStagingPrefix), nullptr, 10);
        if (pid <= 0 || pid == long(::getpid())) continue;
        if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;  // its process still runs
        std::error_code ignored;
        const fs::path leader =
            fs::exists(it->path() / kLeader, ignored) ? fs::path(first_line(it->path() / kLeader)) : it->path();
        if (leader.filename().string().rfind(kStagingPrefix, 0) == 0 && fs::exists(leader / kJournal, ignored)) {
            roll_forward(leader);
            fs::remove_all(leader, ignored);
        }
        fs::remove_all(it->path(), ignored);
    }
}

volatile std::sig_atomic_t g_signal = 0;

void on_signal(int signal) {
    if (g_signal) {  // a second one: stop now (what is staged stays, as after SIGKILL)
        std::signal(signal, SIG_DFL);
        std::raise(signal);
        return;
    }
    g_signal = signal;
}

// SIGINT and SIGTERM held off while in scope, delivered after.
class HoldSignals {
public:
    HoldSignals() {
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGINT);
        sigaddset(&set, SIGTERM);
        sigprocmask(SIG_BLOCK, &set, &saved_);
    }
    ~HoldSignals() { sigprocmask(SIG_SETMASK, &saved_, nullptr); }

private:
    sigset_t saved_;
};

}  // namespace

std::vector<Output> inputs_of(const std::string& mesh_path, const std::string& preset_path) {
    std::vector<Output> found, out;
    if (!mesh_path.empty()) {
        found.push_back({"the input mesh", mesh_path});
        const std::string ext = lower(fs::path(mesh_path).extension().string());
        std::error_code ec;
        if (fs::is_regular_file(mesh_path, ec)) {
            if (ext == ".obj") companions_of_obj(mesh_path, found);
            if (ext == ".ply") companions_of_ply(mesh_path, found);
        }
    }
    if (!preset_path.empty()) found.push_back({"the preset", preset_path});
    for (const Output& f : found) {
        std::error_code ec;
        if (fs::exists(f.path, ec)) out.push_back(f);
    }
    return out;
}

std::string check_mesh_file(const std::string& path) {
    if (path.empty()) return "";
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) return "mesh file not found: " + path;
    if (fs::is_directory(status)) return "mesh '" + path + "' is a folder, not a regular file";
    return "";  // the loader refuses FIFOs and devices without opening them
}

void recover(const std::vector<Output>& outputs) {
    std::vector<fs::path> done;
    for (const Output& o : outputs) {
        if (o.path.empty()) continue;
        const fs::path folder = target_of(o.path).parent_path();
        if (std::find(done.begin(), done.end(), folder) != done.end()) continue;
        done.push_back(folder);
        recover_staging(folder);
    }
}

void check_outputs(const std::vector<Output>& outputs, const std::vector<Output>& inputs) {
    std::vector<std::pair<const Output*, fs::path>> seen;
    for (const Output& o : outputs) {
        if (o.path.empty()) continue;
        const std::string named = o.what + " '" + o.path + "'";
        std::error_code ec;
        const fs::file_status link = fs::symlink_status(o.path, ec);
        const fs::file_status status = fs::status(o.path, ec);
        if (fs::is_symlink(link) && !fs::exists(status))
            throw Refusal{named + " is a symbolic link to a missing file"};
        if (fs::exists(status) && !fs::is_regular_file(status))
            throw Refusal{named + " is " + kind_of(status.type()) + ", not a regular file: name a file to write"};
        const fs::path target = target_of(o.path);
        if (!fs::is_directory(target.parent_path(), ec))
            throw MissingFolder{{named + ": the folder '" + target.parent_path().string() + "' does not exist"}};
        if (fs::exists(status))
            for (const Output& in : inputs)
                if (fs::equivalent(o.path, in.path, ec))
                    throw Refusal{named + " is " + in.what + " '" + in.path + "': an input is never overwritten"};
        for (const auto& [other, other_target] : seen)
            if (other_target == target)
                throw Refusal{o.what + " and " + other->what + " both name '" + target.string() + "'"};
        seen.emplace_back(&o, target);
    }
    // After the checks above, whose messages say more: `-o scan.obj` wrote a PLY that an OBJ
    // importer then failed on, `--gltf t.gltf` binary glTF where text is expected.
    static const char* known[] = {".ply", ".obj", ".mtl", ".off", ".stl", ".exr", ".png", ".jpg", ".jpeg",
                                  ".tif", ".tiff", ".hdr", ".glb", ".gltf", ".fbx", ".usd", ".usda", ".usdc",
                                  ".abc", ".json"};
    for (const Output& o : outputs) {
        const std::string ext = lower(fs::path(o.path).extension().string());
        if (o.path.empty() || o.extension.empty() || ext == o.extension ||
            std::find(std::begin(known), std::end(known), ext) == std::end(known))
            continue;
        std::string format = o.extension.substr(1), claimed = ext.substr(1);
        for (std::string* s : {&format, &claimed})
            std::transform(s->begin(), s->end(), s->begin(), [](unsigned char c) { return char(std::toupper(c)); });
        throw Refusal{o.what + " '" + o.path + "' is written as " + format + ", not " + claimed + ": name it " +
                      fs::path(o.path).replace_extension(o.extension).string()};
    }
}

StreamedOutput::~StreamedOutput() {
    std::error_code ec;
    if (!folder_.empty()) fs::remove_all(folder_, ec);
}

std::string StreamedOutput::stage(const std::string& name) {
    std::error_code ec;
    const fs::path temp = fs::temp_directory_path(ec);
    const fs::path folder = ec ? fs::path("/tmp") : temp;
    recover_staging(folder);  // what a killed run left there
    std::string pattern = (folder / (kStagingPrefix + std::to_string(::getpid()) + "-XXXXXX")).string();
    if (!::mkdtemp(pattern.data()))
        throw std::runtime_error("cannot create a temporary file for standard output: " + std::string(std::strerror(errno)));
    folder_ = pattern;
    staged_ = (fs::path(folder_) / name).string();
    return staged_;
}

void StreamedOutput::send() {
    std::FILE* in = std::fopen(staged_.c_str(), "rb");
    if (!in) throw std::runtime_error("the PLY for standard output was not written");
    void (*previous)(int) = std::signal(SIGPIPE, SIG_IGN);
    char buffer[1 << 16];
    bool ok = true;
    int error = 0;
    for (size_t n; ok && (n = std::fread(buffer, 1, sizeof buffer, in)) > 0;)
        if (std::fwrite(buffer, 1, n, stdout) != n) ok = false, error = errno;
    if (ok && std::fflush(stdout) != 0) ok = false, error = errno;
    ok = ok && !std::ferror(in) && !std::ferror(stdout);
    std::fclose(in);
    std::signal(SIGPIPE, previous);
    if (!ok)
        throw std::runtime_error("cannot write the PLY to standard output: " +
                                 std::string(error ? std::strerror(error) : "write error"));
}

OutputSet::~OutputSet() { abandon(); }

std::string OutputSet::stage(const std::string& path) {
    const fs::path target = target_of(path);
    const fs::path folder = target.parent_path();
    std::string pattern = (folder / (kStagingPrefix + std::to_string(::getpid()) + "-XXXXXX")).string();
    if (!::mkdtemp(pattern.data()))
        throw std::runtime_error("cannot create a file in '" + folder.string() + "': " + std::strerror(errno));
    folders_.push_back(pattern);
    // The name the user gave, so that files naming each other (OBJ and MTL) agree.
    const std::string staged = (fs::path(pattern) / fs::path(path).filename()).string();
    entries_.push_back({pattern, staged, target.string()});
    return staged;
}

void OutputSet::stage_beside(const std::string& staged, const std::string& path) {
    const fs::path folder = fs::path(staged).parent_path();
    entries_.push_back({folder.string(), (folder / fs::path(path).filename()).string(), target_of(path).string()});
}

void OutputSet::commit() {
    if (folders_.empty()) return;
    for (const Entry& e : entries_) {
        std::error_code ec;
        if (!fs::is_regular_file(e.staged, ec)) throw std::runtime_error("'" + e.target + "' was not written");
    }
    std::string failure;
    {
        const HoldSignals hold;  // a signal now would leave a mix of old and new outputs
        const fs::path leader = folders_.front();
        for (size_t i = 1; i < folders_.size(); ++i)
            write_text_file((fs::path(folders_[i]) / kLeader).string(), leader.string() + "\n");
        std::string lines;
        for (const Entry& e : entries_) lines += e.staged + "\t" + e.target + "\n";
        write_text_file((leader / ".commit-part").string(), lines);
        if (std::rename((leader / ".commit-part").c_str(), (leader / kJournal).c_str()) != 0)
            throw std::runtime_error("cannot write in '" + leader.string() + "': " + std::strerror(errno));
        for (const Entry& e : entries_)
            if (std::rename(e.staged.c_str(), e.target.c_str()) != 0) {
                failure = "cannot write '" + e.target + "': " + std::strerror(errno);
                break;
            }
        abandon();
    }
    if (!failure.empty()) throw std::runtime_error(failure);
}

void OutputSet::abandon() {
    for (const std::string& folder : folders_) {
        std::error_code ec;
        fs::remove_all(folder, ec);
    }
    folders_.clear();
    entries_.clear();
}

void write_text_file(const std::string& path, const std::string& text) {
    std::FILE* file = std::fopen(path.c_str(), "wb");
    if (!file) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
    bool ok = std::fwrite(text.data(), 1, text.size(), file) == text.size() && std::fflush(file) == 0 &&
              ::fsync(fileno(file)) == 0;
    const int error = errno;
    if (std::fclose(file) != 0) ok = false;
    if (!ok) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(error ? error : errno));
}

void install_signal_handlers() {
    struct sigaction action;
    std::memset(&action, 0, sizeof action);
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

bool interrupted() { return g_signal != 0; }

int interrupting_signal() { return g_signal; }

}  // namespace bake_outputs

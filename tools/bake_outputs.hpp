// SPDX-License-Identifier: Apache-2.0
// cpc-bake's outputs: checked before any work, written under temporary names,
// committed together at the end or not at all; and the signals that cancel a run.
#pragma once

#include <string>
#include <vector>

namespace bake_outputs {

// A path refused before any work; the message names it and why.
struct Refusal {
    std::string message;
};

struct Output {
    std::string what;  // "PLY", "EXR atlas", ...: for messages
    std::string path;
    std::string extension = "";  // the one its format has, where its name must not claim another
};

// The files a run reads: the mesh, for an OBJ its MTL files and their textures
// (and a PLY's "comment TextureFile"), and the preset.  Missing ones are left out.
std::vector<Output> inputs_of(const std::string& mesh_path, const std::string& preset_path);

// Why the mesh file cannot be read ("mesh file not found: PATH", a folder), or ""
// (also for no path).
std::string check_mesh_file(const std::string& path);

// Throws Refusal when an output is not a regular file (a device, a FIFO, a
// folder, a link to nothing), names one of `inputs`, is named twice, or ends in another
// format's extension than its own (a PLY named scan.obj); and
// MissingFolder when its folder does not exist.
struct MissingFolder : Refusal {};
void check_outputs(const std::vector<Output>& outputs, const std::vector<Output>& inputs);

// Staging folders beside the outputs left by processes that no longer run (a
// SIGKILL): those killed while committing are finished (their renames done), the
// others removed.  Run before any work.
void recover(const std::vector<Output>& outputs);

// Outputs written in staging folders beside their targets (".cpc-bake-PID-XXXXXX")
// and renamed over them together by commit(), which first writes each folder's
// journal; anything uncommitted is removed when the set is abandoned or
// destroyed.  A symbolic link to a regular file has that file replaced, the
// link kept.
class OutputSet {
public:
    OutputSet() = default;
    ~OutputSet();
    OutputSet(const OutputSet&) = delete;
    OutputSet& operator=(const OutputSet&) = delete;

    // The path to write `path`'s content to now.  Throws std::runtime_error when
    // no staging folder can be made.
    std::string stage(const std::string& path);
    // A file the writer of `staged` puts beside it under `path`'s name (an OBJ's MTL).
    void stage_beside(const std::string& staged, const std::string& path);
    // Renames every staged file over its target, with SIGINT and SIGTERM held
    // off meanwhile; throws std::runtime_error if a rename fails.
    void commit();
    void abandon();

private:
    struct Entry {
        std::string folder, staged, target;
    };
    std::vector<Entry> entries_;
    std::vector<std::string> folders_;
};

// `-o -`: the PLY written in a private folder of the system's temporary directory,
// then copied to standard output by send() once every other output is staged (before
// they are committed); the folder is removed with the object.
class StreamedOutput {
public:
    StreamedOutput() = default;
    ~StreamedOutput();
    StreamedOutput(const StreamedOutput&) = delete;
    StreamedOutput& operator=(const StreamedOutput&) = delete;

    // The path to write the content to now; throws std::runtime_error.
    std::string stage(const std::string& name);
    // Copies it to standard output and flushes; throws std::runtime_error naming
    // the failure (a closed pipe is one: SIGPIPE is ignored meanwhile).
    void send();

private:
    std::string folder_, staged_;
};

// Writes text to path (a staged one) and checks that every byte reached the
// disk; throws std::runtime_error naming the problem.
void write_text_file(const std::string& path, const std::string& text);

// SIGINT and SIGTERM set a flag that the progress callbacks and the phases of
// the run read; a second signal ends the process at once.
void install_signal_handlers();
bool interrupted();
int interrupting_signal();  // SIGINT, SIGTERM or 0

}  // namespace bake_outputs

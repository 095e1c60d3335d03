// SPDX-License-Identifier: Apache-2.0
// Checks of mesh files before OpenMesh reads them (OBJ, OFF, STL).  OpenMesh's
// readers trust what files declare: huge declared counts (OFF counts and corner
// counts) make them read or allocate without end, an OBJ face without corners
// aborts them, and they read coordinates as float32 through streams, so a
// "nan", "inf" or a value beyond float's range breaks their reading without a
// word.  These checks refuse such files, naming the problem.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace cpc {

// The body of a text file starts after a UTF-8 byte order mark, if there is one.
std::size_t byte_order_mark(const std::string& first_line);

// A number token parsed whole (strtod); out_of_range when it over- or underflows a double.
bool parse_real(const std::string& token, double& value, bool& out_of_range);

// Refuses a value of vertex `vertex` that is not finite (NONFINITE_VALUE, "vertex N has a
// non-finite coordinate" for positions) or that float32 cannot hold: beyond its range, or
// nonzero and rounding to zero (FILE_FORMAT).  `what` names it ("coordinate", "normal", ...);
// `text` is its spelling in the file, for the message (empty for binary values).
void check_vertex_value(double value, bool out_of_range, const std::string& text, const char* what,
                        unsigned long long vertex, const std::string& path);

// A declared count that could not fit in the file's bytes (FILE_FORMAT).
void check_declared_count(unsigned long long count, std::uintmax_t bytes, unsigned long long min_bytes,
                          const std::string& what, const std::string& path);

// A line as a message may quote it: printable ASCII, at most 60 characters.
std::string printable(const std::string& line);

// Whether the OFF holds comment lines (which OpenMesh's reader cannot read).
bool check_off_file(const std::string& path, std::uintmax_t bytes);
// What an OBJ holds beyond its checked lines: the most corners of a face, whether a
// carriage return stands inside a line (not before its line feed), and whether a NUL byte does.
struct ObjLayout {
    std::size_t most_corners = 0;
    bool inner_carriage_return = false;
    bool nul_byte = false;
};
ObjLayout check_obj_file(const std::string& path);
// What an STL holds: its facets (triangles), and whether it is ascii (its numbers text, which
// OpenMesh reads as float; a binary STL's are float themselves).
struct StlLayout {
    uint64_t facets = 0;
    bool ascii = false;
};
StlLayout check_stl_file(const std::string& path, std::uintmax_t bytes);

}  // namespace cpc

#include "mesh/pack.hpp"

#include <xxhash.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <string>
#include <type_traits>

#include "util/error.hpp"

namespace cpc {
namespace {

// The magic, then the XXH3 64-bit hash of everything after it, then the mesh: bytes changed in
// transfer or storage are refused before anything in them is believed.
constexpr char kMagic[8] = {'C', 'P', 'C', 'M', 'E', 'S', 'H', '2'};
constexpr std::size_t kHashBytes = 8;
constexpr std::size_t kHeader = sizeof kMagic + kHashBytes;

uint64_t body_hash(const uint8_t* bytes, std::size_t size) {
    return XXH3_64bits(bytes + kHeader, size - kHeader);
}

class Writer {
public:
    template <class T>
    void scalar(T value) {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto* p = reinterpret_cast<const uint8_t*>(&value);
        bytes.insert(bytes.end(), p, p + sizeof(T));
    }
    template <class T>
    void array(const std::vector<T>& values) {
        scalar(uint64_t(values.size()));
        const auto* p = reinterpret_cast<const uint8_t*>(values.data());
        bytes.insert(bytes.end(), p, p + sizeof(T) * values.size());
    }
    std::vector<uint8_t> bytes;
};

class Reader {
public:
    Reader(const uint8_t* data, std::size_t size) : data_(data), left_(size) {}
    template <class T>
    T scalar() {
        T value;
        take(&value, sizeof(T));
        return value;
    }
    template <class T>
    std::vector<T> array(const char* what) {
        const uint64_t count = scalar<uint64_t>();
        if (count > left_ / sizeof(T)) bad(std::string(what) + " claims more values than the bytes hold");
        std::vector<T> values(count);
        take(values.data(), sizeof(T) * count);
        return values;
    }
    std::size_t left() const { return left_; }
    [[noreturn]] static void bad(const std::string& why) { fail(CPC_ERROR_FILE_FORMAT, "packed mesh: " + why); }

private:
    void take(void* out, std::size_t n) {
        if (n > left_) bad("the bytes end early");
        if (n) std::memcpy(out, data_, n);
        data_ += n;
        left_ -= n;
    }
    const uint8_t* data_;
    std::size_t left_;
};

void write_report(Writer& w, const MeshReport& r) {
    for (std::size_t x : {r.vertices, r.triangles, r.edges, r.boundary_edges, r.nonmanifold_edges,
                          r.isolated_vertices, r.components, r.degenerate_triangles})
        w.scalar(uint64_t(x));
    for (double x : {r.area, r.mean_edge_length, r.bbox_min[0], r.bbox_min[1], r.bbox_min[2], r.bbox_max[0],
                     r.bbox_max[1], r.bbox_max[2], r.bbox_diagonal})
        w.scalar(x);
}

MeshReport read_report(Reader& in) {
    MeshReport r;
    for (std::size_t* x : {&r.vertices, &r.triangles, &r.edges, &r.boundary_edges, &r.nonmanifold_edges,
                           &r.isolated_vertices, &r.components, &r.degenerate_triangles})
        *x = std::size_t(in.scalar<uint64_t>());
    for (double* x : {&r.area, &r.mean_edge_length, &r.bbox_min[0], &r.bbox_min[1], &r.bbox_min[2], &r.bbox_max[0],
                      &r.bbox_max[1], &r.bbox_max[2], &r.bbox_diagonal}) {
        *x = in.scalar<double>();
        if (!std::isfinite(*x)) Reader::bad("the whole mesh's report holds a non-finite value");
    }
    return r;
}

}  // namespace

std::vector<uint8_t> pack_mesh(const MeshData& mesh) {
    Writer w;
    w.bytes.assign(kMagic, kMagic + sizeof kMagic);
    w.scalar(uint64_t(0));  // the hash, once the rest is written
    w.array(mesh.positions);
    w.array(mesh.triangles);
    w.array(mesh.uvs);
    w.array(mesh.corner_uvs);
    w.scalar(uint64_t(mesh.vertex_properties.size()));
    for (const auto& [name, values] : mesh.vertex_properties) {
        w.array(std::vector<char>(name.begin(), name.end()));
        w.array(values);
    }
    w.scalar(uint8_t(mesh.block ? 1 : 0));
    if (const BlockOrigin* b = mesh.block.get()) {
        w.scalar(b->index);
        w.scalar(b->count);
        w.scalar(b->halo);
        write_report(w, b->whole);
        w.array(b->global_vertex);
        w.array(b->global_triangle);
        w.array(b->owner);
        w.array(b->owned_triangle);
        w.array(b->frontier);
    }
    const uint64_t hash = body_hash(w.bytes.data(), w.bytes.size());
    std::memcpy(w.bytes.data() + sizeof kMagic, &hash, kHashBytes);
    return std::move(w.bytes);
}

MeshData unpack_mesh(const uint8_t* bytes, std::size_t size) {
    if (!bytes) fail(CPC_ERROR_NULL_ARGUMENT, "packed mesh bytes are NULL");
    if (size >= sizeof kMagic && std::memcmp(bytes, kMagic, sizeof kMagic - 1) == 0 &&
        bytes[sizeof kMagic - 1] != uint8_t(kMagic[sizeof kMagic - 1]) && std::isdigit(bytes[sizeof kMagic - 1]))
        Reader::bad("bytes of another packed format version (" + std::string(reinterpret_cast<const char*>(bytes), 8) +
                    ", this library reads " + std::string(kMagic, 8) +
                    "): pack the mesh again with this version's cpc_mesh_pack");
    if (size < kHeader || std::memcmp(bytes, kMagic, sizeof kMagic) != 0)
        Reader::bad("not bytes from cpc_mesh_pack (no CPCMESH magic)");
    uint64_t hash = 0;
    std::memcpy(&hash, bytes + sizeof kMagic, kHashBytes);
    if (hash != body_hash(bytes, size))
        Reader::bad("checksum mismatch: the bytes were corrupted or cut short in transfer or storage");
    Reader in(bytes + kHeader, size - kHeader);
    std::vector<double> positions = in.array<double>("positions");
    std::vector<uint32_t> triangles = in.array<uint32_t>("triangles");
    std::vector<double> uvs = in.array<double>("uvs");
    std::vector<double> corner_uvs = in.array<double>("corner uvs");
    if (positions.size() % 3 || triangles.size() % 3) Reader::bad("positions or triangles are not triples");
    const std::size_t n = positions.size() / 3, t = triangles.size() / 3;
    if (!uvs.empty() && uvs.size() != 2 * n) Reader::bad("uvs do not match the vertices");
    if (!corner_uvs.empty() && corner_uvs.size() != 6 * t) Reader::bad("corner uvs do not match the triangles");
    // A packed mesh with uvs carries its corners' too (the mesh derives them): one packing per mesh.
    if (!uvs.empty() && corner_uvs.empty()) Reader::bad("uvs come without their corner uvs");
    const uint64_t properties = in.scalar<uint64_t>();
    std::map<std::string, std::vector<double>> named;
    for (uint64_t i = 0; i < properties; ++i) {
        const std::vector<char> name = in.array<char>("a property name");
        std::vector<double> values = in.array<double>("a property");
        if (values.size() != n) Reader::bad("a property does not match the vertices");
        std::string key(name.begin(), name.end());
        if (!named.empty() && !(named.rbegin()->first < key)) Reader::bad("property names are not in order");
        named.emplace_hint(named.end(), std::move(key), std::move(values));
    }
    std::shared_ptr<BlockOrigin> origin;
    const uint8_t is_block = in.scalar<uint8_t>();
    if (is_block > 1) Reader::bad("the block flag is neither 0 nor 1");
    if (is_block) {
        origin = std::make_shared<BlockOrigin>();
        origin->index = in.scalar<uint32_t>();
        origin->count = in.scalar<uint32_t>();
        origin->halo = in.scalar<double>();
        if (origin->count == 0 || origin->index >= origin->count) Reader::bad("the block index is not below its count");
        if (!std::isfinite(origin->halo) || origin->halo < 0)
            Reader::bad("the halo is not a finite width");
        origin->whole = read_report(in);
        origin->global_vertex = in.array<uint32_t>("whole-mesh vertex indices");
        origin->global_triangle = in.array<uint32_t>("whole-mesh triangle indices");
        origin->owner = in.array<uint32_t>("owners");
        origin->owned_triangle = in.array<uint8_t>("owned triangles");
        origin->frontier = in.array<uint8_t>("frontier flags");
        if (origin->global_vertex.size() != n || origin->owner.size() != n || origin->frontier.size() != n ||
            origin->global_triangle.size() != t || origin->owned_triangle.size() != t)
            Reader::bad("the block's tables do not match its vertices and triangles");
        // The draws are keyed by whole-mesh indices: they must be distinct, in order, and exist.
        for (std::size_t v = 0; v < n; ++v) {
            if (origin->global_vertex[v] >= origin->whole.vertices || (v && origin->global_vertex[v] <= origin->global_vertex[v - 1]))
                Reader::bad("whole-mesh vertex indices are not increasing below the whole's count");
            if (origin->owner[v] >= origin->count || origin->frontier[v] > 1) Reader::bad("an owner or flag is out of range");
        }
        for (std::size_t i = 0; i < t; ++i)
            if (origin->global_triangle[i] >= origin->whole.triangles ||
                (i && origin->global_triangle[i] <= origin->global_triangle[i - 1]) || origin->owned_triangle[i] > 1)
                Reader::bad("whole-mesh triangle indices are not increasing below the whole's count");
    }
    if (in.left() != 0) Reader::bad("bytes are left over after the mesh");
    MeshData mesh = build_mesh_data(std::move(positions), std::move(triangles), std::move(uvs), std::move(corner_uvs));
    mesh.vertex_properties = std::move(named);
    mesh.block = std::move(origin);
    return mesh;
}

}  // namespace cpc

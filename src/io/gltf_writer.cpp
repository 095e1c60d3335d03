#include "io/gltf_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include <tiny_gltf.h>

#include "io/atomic_file.hpp"
#include "util/error.hpp"

namespace cpc {
namespace {

// Appends bytes to the single buffer (4-byte aligned, as accessors need) and returns their view.
int add_view(tinygltf::Model& model, const void* data, std::size_t bytes, int target) {
    std::vector<unsigned char>& buffer = model.buffers[0].data;
    buffer.resize((buffer.size() + 3) & ~std::size_t(3), 0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buffer.size();
    view.byteLength = bytes;
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buffer.insert(buffer.end(), p, p + bytes);
    model.bufferViews.push_back(view);
    return int(model.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model& model, int view, int component, int type, std::size_t count, bool normalized = false) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = component;
    a.type = type;
    a.count = count;
    a.normalized = normalized;
    model.accessors.push_back(a);
    return int(model.accessors.size() - 1);
}

int add_floats(tinygltf::Model& model, const std::vector<float>& values, int width, int type) {
    const int view = add_view(model, values.data(), values.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
    return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, type, values.size() / width);
}

// An embedded PNG image and a texture sampling it (linear, repeat); returns the texture.
int add_texture(tinygltf::Model& model, const std::vector<uint8_t>& png, const std::string& name) {
    tinygltf::Image image;
    image.name = name;
    image.mimeType = "image/png";
    image.bufferView = add_view(model, png.data(), png.size(), 0);
    image.as_is = true;
    model.images.push_back(image);
    tinygltf::Texture texture;
    texture.source = int(model.images.size() - 1);
    texture.sampler = 0;
    model.textures.push_back(texture);
    return int(model.textures.size() - 1);
}

tinygltf::Model make_model(const GltfMesh& m) {
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "libcpc";
    model.buffers.resize(1);
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    model.samplers.push_back(sampler);

    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] = add_floats(model, m.positions, 3, TINYGLTF_TYPE_VEC3);
    tinygltf::Accessor& pos = model.accessors.back();  // glTF requires POSITION's bounds
    pos.minValues.assign(3, std::numeric_limits<double>::max());
    pos.maxValues.assign(3, std::numeric_limits<double>::lowest());
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
        pos.minValues[i % 3] = std::min(pos.minValues[i % 3], double(m.positions[i]));
        pos.maxValues[i % 3] = std::max(pos.maxValues[i % 3], double(m.positions[i]));
    }
    prim.attributes["NORMAL"] = add_floats(model, m.normals, 3, TINYGLTF_TYPE_VEC3);
    if (!m.uvs.empty()) prim.attributes["TEXCOORD_0"] = add_floats(model, m.uvs, 2, TINYGLTF_TYPE_VEC2);
    if (!m.colors.empty()) {
        // glTF's vertex colours are linear: the sRGB bytes decoded.
        std::vector<float> linear(m.colors.size());
        for (std::size_t i = 0; i < linear.size(); ++i) {
            const double x = m.colors[i] / 255.0;
            linear[i] = float(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
        }
        prim.attributes["COLOR_0"] = add_floats(model, linear, 3, TINYGLTF_TYPE_VEC3);
    }
    const int iview =
        add_view(model, m.indices.data(), m.indices.size() * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    prim.indices = add_accessor(model, iview, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                                m.indices.size());

    tinygltf::Material material;
    material.name = "cpc";
    material.pbrMetallicRoughness.metallicFactor = 0.0;
    material.pbrMetallicRoughness.roughnessFactor = 0.8;
    if (!m.base_color_png.empty())
        material.pbrMetallicRoughness.baseColorTexture.index = add_texture(model, m.base_color_png, "cpc_color");
    if (!m.q_png.empty()) {
        tinygltf::Value::Object q;
        q["index"] = tinygltf::Value(add_texture(model, m.q_png, "cpc_q"));
        q["texCoord"] = tinygltf::Value(0);
        q["lnq_min"] = tinygltf::Value(m.lnq_min);
        q["lnq_max"] = tinygltf::Value(m.lnq_max);
        tinygltf::Value::Object extras;
        extras["cpc_q"] = tinygltf::Value(q);
        material.extras = tinygltf::Value(extras);
    }
    model.materials.push_back(material);
    prim.material = 0;

    tinygltf::Mesh mesh;
    mesh.name = "cpc";
    mesh.primitives.push_back(prim);
    model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.mesh = 0;
    node.name = "cpc";
    model.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    model.scenes.push_back(scene);
    model.defaultScene = 0;
    return model;
}

}  // namespace

void write_gltf(const std::string& path, const GltfMesh& m) {
    const std::size_t n = m.positions.size() / 3;
    if (n == 0 || m.positions.size() != 3 * n || m.normals.size() != 3 * n || (!m.uvs.empty() && m.uvs.size() != 2 * n) ||
        (!m.colors.empty() && m.colors.size() != 3 * n) || m.indices.empty() || m.indices.size() % 3 != 0 ||
        (!m.base_color_png.empty() && m.uvs.empty()) || (!m.q_png.empty() && m.uvs.empty()))
        fail(CPC_ERROR_INVALID_PARAMETER, "glTF '" + path + "': inconsistent vertex, index or texture arrays");
    for (uint32_t i : m.indices)
        if (i >= n) fail(CPC_ERROR_INVALID_PARAMETER, "glTF '" + path + "': an index names a vertex that does not exist");
    const tinygltf::Model model = make_model(m);
    std::ostringstream bytes;
    tinygltf::TinyGLTF gltf;
    if (!gltf.WriteGltfSceneToStream(&model, bytes, false, true))
        fail(CPC_ERROR_FILE_WRITE, "cannot write glTF '" + path + "': tinygltf could not encode the model");
    const std::string data = bytes.str();
    write_file_atomically(path, [&](std::FILE* file) { return std::fwrite(data.data(), 1, data.size(), file) == data.size(); });
}

}  // namespace cpc

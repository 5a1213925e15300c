#include "touchshell/render/gltf_content.h"

#include <fmt/format.h>
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "touchshell/core/atomic_file.h"
#include "touchshell/core/log.h"
#include "touchshell/render/head_generator.h"
#include "gltf_image.h"

namespace touchshell::render {
namespace {

constexpr float kMetresToMm = 1000.0f;
const char* const kLandmarkCentre = "landmark.centre";
const char* const kLandmarkNose = "landmark.nose_tip";
const char* const kLandmarkPrefix = "landmark.";

// ---- reading

struct Reader {
  const tinygltf::Model& model;
  std::string file;

  Error fail(const std::string& what) const { return Error{fmt::format("content: {}: {}", file, what)}; }

  // An accessor's floats, `components` per element, honouring the view's stride.
  Result<std::vector<float>> floats(int index, int components, const std::string& what) const {
    if (index < 0 || static_cast<size_t>(index) >= model.accessors.size()) return fail(fmt::format("{}: accessor {} does not exist", what, index));
    const tinygltf::Accessor& a = model.accessors[static_cast<size_t>(index)];
    if (a.sparse.isSparse) return fail(fmt::format("{}: sparse accessors are not supported (export dense morph targets)", what));
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) return fail(fmt::format("{}: components are not 32-bit floats", what));
    if (tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type)) != components) {
      return fail(fmt::format("{}: {} components per element, expected {}", what, tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type)), components));
    }
    const size_t element = sizeof(float) * static_cast<size_t>(components);
    if (a.bufferView < 0) {
      if (a.count > (1u << 26)) return fail(fmt::format("{}: accessor {} has {} elements", what, index, a.count));
      return std::vector<float>(a.count * static_cast<size_t>(components), 0.0f);  // all zeros, as the spec says
    }
    if (static_cast<size_t>(a.bufferView) >= model.bufferViews.size()) return fail(fmt::format("{}: buffer view {} does not exist", what, a.bufferView));
    const tinygltf::BufferView& v = model.bufferViews[static_cast<size_t>(a.bufferView)];
    if (v.buffer < 0 || static_cast<size_t>(v.buffer) >= model.buffers.size()) return fail(fmt::format("{}: buffer {} does not exist", what, v.buffer));
    const tinygltf::Buffer& b = model.buffers[static_cast<size_t>(v.buffer)];
    const size_t stride = v.byteStride != 0 ? v.byteStride : element;
    if (stride < element) return fail(fmt::format("{}: a stride of {} bytes is shorter than an element", what, stride));
    const size_t start = v.byteOffset + a.byteOffset;
    // Checked before anything is allocated, and without overflow: every element must lie
    // inside the buffer.
    if (a.count > 0 && (start > b.data.size() || b.data.size() - start < element || (a.count - 1) > (b.data.size() - start - element) / stride)) {
      return fail(fmt::format("{}: accessor {} runs past its buffer", what, index));
    }
    std::vector<float> out(a.count * static_cast<size_t>(components), 0.0f);
    for (size_t i = 0; i < a.count; ++i) std::memcpy(&out[i * components], b.data.data() + start + i * stride, element);
    return out;
  }

  Result<std::vector<uint32_t>> indices(int index, const std::string& what) const {
    if (index < 0 || static_cast<size_t>(index) >= model.accessors.size()) return fail(fmt::format("{}: no indices (non-indexed triangles are not supported)", what));
    const tinygltf::Accessor& a = model.accessors[static_cast<size_t>(index)];
    const int size = a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                     : a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                     : a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                                 : 0;
    if (size == 0 || a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= model.bufferViews.size()) {
      return fail(fmt::format("{}: indices are not unsigned integers in a buffer", what));
    }
    const tinygltf::BufferView& v = model.bufferViews[static_cast<size_t>(a.bufferView)];
    if (v.buffer < 0 || static_cast<size_t>(v.buffer) >= model.buffers.size()) return fail(fmt::format("{}: buffer {} does not exist", what, v.buffer));
    const tinygltf::Buffer& b = model.buffers[static_cast<size_t>(v.buffer)];
    const auto element = static_cast<size_t>(size);
    const size_t stride = v.byteStride != 0 ? v.byteStride : element;
    const size_t start = v.byteOffset + a.byteOffset;
    if (stride < element || (a.count > 0 && (start > b.data.size() || b.data.size() - start < element || (a.count - 1) > (b.data.size() - start - element) / stride))) {
      return fail(fmt::format("{}: indices run past their buffer", what));
    }
    std::vector<uint32_t> out(a.count);
    for (size_t i = 0; i < a.count; ++i) {
      const unsigned char* p = b.data.data() + start + i * stride;
      uint32_t value = 0;
      if (size == 1) value = *p;
      if (size == 2) { uint16_t s; std::memcpy(&s, p, 2); value = s; }
      if (size == 4) std::memcpy(&value, p, 4);
      out[i] = value;
    }
    return out;
  }

  // The base colour texture of a material as BGRA, or its colour.
  Status material(int index, ContentPart& part) const {
    if (index < 0 || static_cast<size_t>(index) >= model.materials.size()) return {};
    const tinygltf::Material& m = model.materials[static_cast<size_t>(index)];
    const auto& f = m.pbrMetallicRoughness.baseColorFactor;
    if (f.size() == 4) part.colour = cv::Scalar(f[2] * 255, f[1] * 255, f[0] * 255, f[3] * 255);
    const int t = m.pbrMetallicRoughness.baseColorTexture.index;
    if (t < 0) return {};
    if (static_cast<size_t>(t) >= model.textures.size()) return fail(fmt::format("part \"{}\": texture {} does not exist", part.name, t));
    const int source = model.textures[static_cast<size_t>(t)].source;
    if (source < 0 || static_cast<size_t>(source) >= model.images.size()) return fail(fmt::format("part \"{}\": texture {} has no image", part.name, t));
    const tinygltf::Image& image = model.images[static_cast<size_t>(source)];
    const std::string what = fmt::format("part \"{}\": image {} \"{}\"", part.name, source, image.name);
    if (image.bufferView < 0 || static_cast<size_t>(image.bufferView) >= model.bufferViews.size()) {
      return fail(fmt::format("{} is not in a buffer view of the .glb (embed the textures)", what));
    }
    const tinygltf::BufferView& v = model.bufferViews[static_cast<size_t>(image.bufferView)];
    if (v.buffer < 0 || static_cast<size_t>(v.buffer) >= model.buffers.size()) return fail(fmt::format("{}: buffer {} does not exist", what, v.buffer));
    const tinygltf::Buffer& b = model.buffers[static_cast<size_t>(v.buffer)];
    if (v.byteOffset > b.data.size() || v.byteLength > b.data.size() - v.byteOffset) return fail(fmt::format("{}: its buffer view runs past its buffer", what));
    auto texture = decode_texture(std::span<const uint8_t>(b.data.data() + v.byteOffset, v.byteLength), what);
    if (!texture) return fail(texture.error().message);
    part.texture = std::move(*texture);
    return {};
  }

  Result<ContentPart> part(const tinygltf::Mesh& mesh, const std::string& name, const Eigen::Affine3f& world) const {
    if (mesh.primitives.size() != 1) return fail(fmt::format("part \"{}\" has {} primitives; join them into one", name, mesh.primitives.size()));
    const tinygltf::Primitive& p = mesh.primitives.front();
    if (p.mode != -1 && p.mode != TINYGLTF_MODE_TRIANGLES) return fail(fmt::format("part \"{}\" is not made of triangles", name));
    ContentPart part;
    part.name = name;
    const auto position = p.attributes.find("POSITION");
    if (position == p.attributes.end()) return fail(fmt::format("part \"{}\" has no POSITION", name));
    auto xyz = floats(position->second, 3, fmt::format("part \"{}\" POSITION", name));
    if (!xyz) return xyz.error();
    const size_t n = xyz->size() / 3;
    for (size_t i = 0; i < n; ++i) part.positions.push_back(world * (kMetresToMm * Eigen::Vector3f((*xyz)[3 * i], (*xyz)[3 * i + 1], (*xyz)[3 * i + 2])));
    const auto uv = p.attributes.find("TEXCOORD_0");
    if (uv == p.attributes.end()) return fail(fmt::format("part \"{}\" has no TEXCOORD_0", name));
    auto st = floats(uv->second, 2, fmt::format("part \"{}\" TEXCOORD_0", name));
    if (!st) return st.error();
    if (st->size() / 2 != n) return fail(fmt::format("part \"{}\": {} texture coordinates for {} vertices", name, st->size() / 2, n));
    for (size_t i = 0; i < n; ++i) part.uvs.emplace_back((*st)[2 * i], (*st)[2 * i + 1]);
    auto idx = indices(p.indices, fmt::format("part \"{}\"", name));
    if (!idx) return idx.error();
    if (idx->size() % 3 != 0) return fail(fmt::format("part \"{}\": {} indices is not a whole number of triangles", name, idx->size()));
    for (size_t i = 0; i < idx->size(); i += 3) part.triangles.push_back({(*idx)[i], (*idx)[i + 1], (*idx)[i + 2]});
    std::vector<std::string> names;
    if (mesh.extras.Has("targetNames") && mesh.extras.Get("targetNames").IsArray()) {
      const tinygltf::Value& v = mesh.extras.Get("targetNames");
      for (size_t k = 0; k < v.ArrayLen(); ++k) names.push_back(v.Get(static_cast<int>(k)).IsString() ? v.Get(static_cast<int>(k)).Get<std::string>() : "");
    }
    const Eigen::Matrix3f linear = world.linear();
    for (size_t k = 0; k < p.targets.size(); ++k) {
      MorphTarget target;
      target.name = k < names.size() && !names[k].empty() ? names[k] : fmt::format("target_{}", k);
      const auto d = p.targets[k].find("POSITION");
      if (d == p.targets[k].end()) {
        target.deltas.assign(n, Eigen::Vector3f::Zero());
      } else {
        auto delta = floats(d->second, 3, fmt::format("part \"{}\" morph target \"{}\"", name, target.name));
        if (!delta) return delta.error();
        if (delta->size() / 3 != n) return fail(fmt::format("part \"{}\" morph target \"{}\": {} deltas for {} vertices", name, target.name, delta->size() / 3, n));
        for (size_t i = 0; i < n; ++i) target.deltas.push_back(linear * (kMetresToMm * Eigen::Vector3f((*delta)[3 * i], (*delta)[3 * i + 1], (*delta)[3 * i + 2])));
      }
      part.morphs.push_back(std::move(target));
    }
    if (auto s = material(p.material, part); !s) return s.error();
    return part;
  }
};

Eigen::Affine3f node_transform(const tinygltf::Node& node) {
  Eigen::Affine3f t = Eigen::Affine3f::Identity();
  if (node.matrix.size() == 16) {
    Eigen::Matrix4f m;
    for (int i = 0; i < 16; ++i) m(i % 4, i / 4) = static_cast<float>(node.matrix[static_cast<size_t>(i)]);  // column-major
    t.matrix() = m;
    t.translation() *= kMetresToMm;
    return t;
  }
  if (node.translation.size() == 3) t.translate(kMetresToMm * Eigen::Vector3f(static_cast<float>(node.translation[0]), static_cast<float>(node.translation[1]), static_cast<float>(node.translation[2])));
  if (node.rotation.size() == 4) {
    t.rotate(Eigen::Quaternionf(static_cast<float>(node.rotation[3]), static_cast<float>(node.rotation[0]), static_cast<float>(node.rotation[1]), static_cast<float>(node.rotation[2])).normalized());
  }
  if (node.scale.size() == 3) t.scale(Eigen::Vector3f(static_cast<float>(node.scale[0]), static_cast<float>(node.scale[1]), static_cast<float>(node.scale[2])));
  return t;
}

// ---- writing

struct Writer {
  tinygltf::Model model;

  size_t append(const void* data, size_t bytes) {
    auto& buffer = model.buffers.front().data;
    while (buffer.size() % 4 != 0) buffer.push_back(0);
    const size_t offset = buffer.size();
    buffer.insert(buffer.end(), static_cast<const unsigned char*>(data), static_cast<const unsigned char*>(data) + bytes);
    return offset;
  }
  int view(const void* data, size_t bytes, int target) {
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = append(data, bytes);
    v.byteLength = bytes;
    v.target = target;
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size() - 1);
  }
  int vec3(const std::vector<Eigen::Vector3f>& mm) {
    std::vector<float> m;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const Eigen::Vector3f& x : mm) {
      const Eigen::Vector3f metres = x / kMetresToMm;
      lo = lo.cwiseMin(metres);
      hi = hi.cwiseMax(metres);
      m.insert(m.end(), {metres.x(), metres.y(), metres.z()});
    }
    tinygltf::Accessor a;
    a.bufferView = view(m.data(), m.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = TINYGLTF_TYPE_VEC3;
    a.count = mm.size();
    a.minValues = {lo.x(), lo.y(), lo.z()};  // the spec requires bounds on POSITION, morph targets' too
    a.maxValues = {hi.x(), hi.y(), hi.z()};
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  }
  int vec2(const std::vector<Eigen::Vector2f>& uv) {
    tinygltf::Accessor a;
    a.bufferView = view(uv.data(), uv.size() * sizeof(Eigen::Vector2f), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = TINYGLTF_TYPE_VEC2;
    a.count = uv.size();
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  }
  int triangles(const std::vector<Triangle>& t) {
    tinygltf::Accessor a;
    a.bufferView = view(t.data(), t.size() * sizeof(Triangle), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    a.type = TINYGLTF_TYPE_SCALAR;
    a.count = t.size() * 3;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  }
  Result<int> material(const ContentPart& part) {
    tinygltf::Material m;
    m.name = part.name;
    m.doubleSided = true;
    m.extensions["KHR_materials_unlit"] = tinygltf::Value(tinygltf::Value::Object());  // projected light is the colour, not lit
    if (part.texture.empty()) {
      m.pbrMetallicRoughness.baseColorFactor = {part.colour[2] / 255, part.colour[1] / 255, part.colour[0] / 255, 1.0};
    } else {
      std::vector<unsigned char> png;
      if (!cv::imencode(".png", part.texture, png)) return make_error(fmt::format("content: cannot encode the texture of \"{}\" as PNG", part.name));
      tinygltf::Image image;
      image.name = part.name;
      image.mimeType = "image/png";
      image.bufferView = view(png.data(), png.size(), 0);
      model.images.push_back(image);
      tinygltf::Texture texture;
      texture.source = static_cast<int>(model.images.size() - 1);
      model.textures.push_back(texture);
      m.pbrMetallicRoughness.baseColorTexture.index = static_cast<int>(model.textures.size() - 1);
      m.alphaMode = "MASK";
      m.alphaCutoff = 0.5;
    }
    model.materials.push_back(m);
    return static_cast<int>(model.materials.size() - 1);
  }
};

}  // namespace

Result<HeadContent> read_head_glb(const std::filesystem::path& file) {
  // Read here, so that tinygltf itself opens no file (no_files()).
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(fmt::format("content: {}: cannot be read", file.string()));
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() > (size_t{1} << 30)) return make_error(fmt::format("content: {}: over 1 GB", file.string()));
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image_decoding, nullptr);
  loader.SetFsCallbacks(no_files());
  tinygltf::Model model;
  std::string error, warning;
  if (!loader.LoadBinaryFromMemory(&model, &error, &warning, bytes.data(), static_cast<unsigned int>(bytes.size()), "")) {
    return make_error(fmt::format("content: {}: not a readable glTF binary: {}", file.string(), error.empty() ? "unknown error" : error));
  }
  auto& log = log::category("render");
  if (!warning.empty()) log.warn("{}: {}", file.string(), warning);
  const Reader reader{model, file.string()};
  HeadContent content;
  bool centre = false, nose = false;
  // glTF's nodes form trees. A node that is its own ancestor is a cycle; a node reached a
  // second time has two parents, and a chain of such nodes would be walked 2^depth times.
  std::vector<char> on_path(model.nodes.size(), 0), visited(model.nodes.size(), 0);
  std::function<Status(int, const Eigen::Affine3f&)> visit = [&](int index, const Eigen::Affine3f& parent) -> Status {
    if (index < 0 || static_cast<size_t>(index) >= model.nodes.size()) return reader.fail(fmt::format("node {} does not exist", index));
    if (on_path[static_cast<size_t>(index)]) return reader.fail(fmt::format("node {} is its own ancestor", index));
    if (visited[static_cast<size_t>(index)]) return reader.fail(fmt::format("node {} has two parents (glTF's nodes form trees)", index));
    on_path[static_cast<size_t>(index)] = visited[static_cast<size_t>(index)] = 1;
    const tinygltf::Node& node = model.nodes[static_cast<size_t>(index)];
    const Eigen::Affine3f world = parent * node_transform(node);
    if (node.name == kLandmarkCentre) { content.landmarks.centre = world.translation(); centre = true; }
    if (node.name == kLandmarkNose) { content.landmarks.nose_tip = world.translation(); nose = true; }
    if (node.name.starts_with(kLandmarkPrefix) && node.name != kLandmarkCentre && node.name != kLandmarkNose) {
      content.landmarks.face[node.name.substr(std::string_view(kLandmarkPrefix).size())] = world.translation();
    }
    if (node.mesh >= 0) {
      if (static_cast<size_t>(node.mesh) >= model.meshes.size()) return reader.fail(fmt::format("node \"{}\" uses mesh {}, which does not exist", node.name, node.mesh));
      const tinygltf::Mesh& mesh = model.meshes[static_cast<size_t>(node.mesh)];
      const std::string name = part_layer(mesh.name) ? mesh.name : node.name;
      if (!part_layer(name)) {
        log.warn("{}: mesh \"{}\" (node \"{}\") is not a head part; ignored", file.string(), mesh.name, node.name);
      } else {
        auto part = reader.part(mesh, name, world);
        if (!part) return part.error();
        content.parts.push_back(std::move(*part));
      }
    }
    for (int child : node.children) {
      if (auto s = visit(child, world); !s) return s;
    }
    on_path[static_cast<size_t>(index)] = 0;
    return {};
  };
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int scene = model.defaultScene >= 0 && static_cast<size_t>(model.defaultScene) < model.scenes.size() ? model.defaultScene : 0;
    roots = model.scenes[static_cast<size_t>(scene)].nodes;
  } else {
    // No scene: the roots are the nodes that are nobody's child.
    std::vector<char> child(model.nodes.size(), 0);
    for (const tinygltf::Node& node : model.nodes) {
      for (int c : node.children) {
        if (c >= 0 && static_cast<size_t>(c) < child.size()) child[static_cast<size_t>(c)] = 1;
      }
    }
    for (size_t i = 0; i < model.nodes.size(); ++i) {
      if (!child[i]) roots.push_back(static_cast<int>(i));
    }
  }
  for (int root : roots) {
    if (auto s = visit(root, Eigen::Affine3f::Identity()); !s) return s.error();
  }
  if (!centre || !nose) {
    return reader.fail(fmt::format("no {} node: add an empty named so (the fit needs the head's centre and the nose's tip)", !centre ? kLandmarkCentre : kLandmarkNose));
  }
  if (auto s = validate_content(content); !s) return reader.fail(s.error().message);
  return content;
}

Result<HeadContent> load_head_content(const std::filesystem::path& file) {
  if (file.empty()) return generate_default_head();
  return read_head_glb(file);
}

Status write_head_glb(const HeadContent& content, const std::filesystem::path& file) {
  if (auto s = validate_content(content); !s) return s;
  Writer w;
  w.model.asset.version = "2.0";
  w.model.asset.generator = "touchshell content generate";
  w.model.buffers.emplace_back();
  w.model.extensionsUsed.push_back("KHR_materials_unlit");
  tinygltf::Scene scene;
  for (const ContentPart& part : content.parts) {
    tinygltf::Primitive p;
    p.mode = TINYGLTF_MODE_TRIANGLES;
    p.attributes["POSITION"] = w.vec3(part.positions);
    p.attributes["NORMAL"] = w.vec3(vertex_normals(part.positions, part.triangles));
    p.attributes["TEXCOORD_0"] = w.vec2(part.uvs);
    p.indices = w.triangles(part.triangles);
    auto material = w.material(part);
    if (!material) return material.error();
    p.material = *material;
    tinygltf::Value::Array names;
    for (const MorphTarget& m : part.morphs) {
      p.targets.push_back({{"POSITION", w.vec3(m.deltas)}});
      names.emplace_back(m.name);
    }
    tinygltf::Mesh mesh;
    mesh.name = part.name;
    mesh.primitives.push_back(p);
    if (!names.empty()) mesh.extras = tinygltf::Value(tinygltf::Value::Object{{"targetNames", tinygltf::Value(names)}});
    w.model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.name = part.name;
    node.mesh = static_cast<int>(w.model.meshes.size() - 1);
    w.model.nodes.push_back(node);
    scene.nodes.push_back(static_cast<int>(w.model.nodes.size() - 1));
  }
  std::vector<std::pair<std::string, Eigen::Vector3f>> landmarks = {{kLandmarkCentre, content.landmarks.centre},
                                                                      {kLandmarkNose, content.landmarks.nose_tip}};
  for (const auto& [name, at] : content.landmarks.face) landmarks.emplace_back(kLandmarkPrefix + name, at);
  for (const auto& [name, at] : landmarks) {
    tinygltf::Node node;
    node.name = name;
    node.translation = {at.x() / kMetresToMm, at.y() / kMetresToMm, at.z() / kMetresToMm};
    w.model.nodes.push_back(node);
    scene.nodes.push_back(static_cast<int>(w.model.nodes.size() - 1));
  }
  w.model.scenes.push_back(scene);
  w.model.defaultScene = 0;
  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&w.model, out, false, true)) return make_error(fmt::format("content: {}: tinygltf could not write the model", file.string()));
  return write_file_atomically(file, out.str());
}

}  // namespace touchshell::render

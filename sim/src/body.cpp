#include <mocap/sim/body.h>

#include <mocap/sim/error.h>

#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>

namespace mocap::sim {
namespace {

// Part anchors: a joint belongs to the part of its nearest ancestor (itself included) in this
// table. The names are MakeHuman's default rig; a rig without them gets everything in "body".
// The pelvis is part of the torso: MakeHuman's root and pelvis bones drive only ~60 vertices.
struct PartAnchor {
  const char* joint;
  const char* part;
};
constexpr PartAnchor k_part_anchors[] = {
    {"root", "torso"},           {"neck01", "head"},
    {"upperarm01.L", "upper_arm.L"}, {"lowerarm01.L", "forearm.L"}, {"wrist.L", "hand.L"},
    {"upperarm01.R", "upper_arm.R"}, {"lowerarm01.R", "forearm.R"}, {"wrist.R", "hand.R"},
    {"upperleg01.L", "thigh.L"},  {"lowerleg01.L", "shin.L"},     {"foot.L", "foot.L"},
    {"upperleg01.R", "thigh.R"},  {"lowerleg01.R", "shin.R"},     {"foot.R", "foot.R"},
};

Eigen::Matrix4d node_local_matrix(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) {
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m(i % 4, i / 4) = node.matrix[static_cast<size_t>(i)];  // column-major
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3) {
    t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  }
  if (node.rotation.size() == 4) {  // glTF stores x, y, z, w
    t.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  }
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

int component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

// Reads an accessor as doubles (count × components), converting and, where the accessor says so,
// normalising integer components. Every offset is bounds-checked: the file is untrusted.
std::vector<double> read_accessor(const tinygltf::Model& model, int index, int components,
                                  const std::string& path, const std::string& field) {
  const std::string where = field + " (accessors[" + std::to_string(index) + "])";
  if (index < 0 || static_cast<size_t>(index) >= model.accessors.size()) {
    throw error_at(path, 0, field + ": accessor index " + std::to_string(index) + " out of range");
  }
  const tinygltf::Accessor& accessor = model.accessors[static_cast<size_t>(index)];
  if (component_count(accessor.type) != components) {
    throw error_at(path, 0, where + ": expected " + std::to_string(components) + " components per element");
  }
  if (accessor.sparse.isSparse) throw error_at(path, 0, where + ": sparse accessors are not supported");
  if (accessor.bufferView < 0 || static_cast<size_t>(accessor.bufferView) >= model.bufferViews.size()) {
    throw error_at(path, 0, where + ": bufferView missing or out of range");
  }
  const tinygltf::BufferView& view = model.bufferViews[static_cast<size_t>(accessor.bufferView)];
  if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model.buffers.size()) {
    throw error_at(path, 0, where + ": buffer index out of range");
  }
  const std::vector<unsigned char>& data = model.buffers[static_cast<size_t>(view.buffer)].data;
  const int component_size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(accessor.componentType));
  if (component_size <= 0) throw error_at(path, 0, where + ": unknown componentType");
  const int stride = accessor.ByteStride(view);
  if (stride <= 0) throw error_at(path, 0, where + ": invalid byteStride");
  const size_t element_size = static_cast<size_t>(component_size) * static_cast<size_t>(components);
  const size_t count = accessor.count;
  const size_t start = view.byteOffset + accessor.byteOffset;
  const size_t needed = count == 0 ? 0 : (count - 1) * static_cast<size_t>(stride) + element_size;
  if (accessor.byteOffset + needed > view.byteLength || view.byteOffset + view.byteLength > data.size()) {
    throw error_at(path, 0, where + ": data runs past the end of its buffer view or buffer");
  }
  std::vector<double> out(count * static_cast<size_t>(components));
  for (size_t e = 0; e < count; ++e) {
    const unsigned char* element = data.data() + start + e * static_cast<size_t>(stride);
    for (int c = 0; c < components; ++c) {
      const unsigned char* p = element + static_cast<size_t>(c * component_size);
      double v = 0;
      switch (accessor.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); v = f; break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = *p; if (accessor.normalized) v /= 255.0; break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          uint16_t u; std::memcpy(&u, p, 2); v = u; if (accessor.normalized) v /= 65535.0; break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t u; std::memcpy(&u, p, 4); v = u; break; }
        default: throw error_at(path, 0, where + ": unsupported componentType " + std::to_string(accessor.componentType));
      }
      out[e * static_cast<size_t>(components) + static_cast<size_t>(c)] = v;
    }
  }
  return out;
}

int attribute(const tinygltf::Primitive& primitive, const char* name, const std::string& path,
              const std::string& field) {
  const auto it = primitive.attributes.find(name);
  if (it == primitive.attributes.end()) throw error_at(path, 0, field + ".attributes: no " + name);
  return it->second;
}

}  // namespace

std::vector<uint8_t> Body::vertex_part() const {
  std::vector<uint8_t> parts(rest_positions_m.size());
  for (size_t v = 0; v < parts.size(); ++v) {
    const auto& w = skin_weights[v];
    const size_t k = static_cast<size_t>(std::max_element(w.begin(), w.end()) - w.begin());
    parts[v] = joint_part_id[skin_joints[v][k]];
  }
  return parts;
}

std::vector<Eigen::Vector3d> Body::rest_normals() const {
  std::vector<Eigen::Vector3d> normals(rest_positions_m.size(), Eigen::Vector3d::Zero());
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = rest_positions_m[t[0]].cast<double>();
    // The cross product's length is twice the area: the sum weights each triangle by its area.
    const Eigen::Vector3d n = (rest_positions_m[t[1]].cast<double>() - a).cross(rest_positions_m[t[2]].cast<double>() - a);
    for (uint32_t v : t) normals[v] += n;
  }
  for (Eigen::Vector3d& n : normals)
    if (n.squaredNorm() > 0) n.normalize();
  return normals;
}

uint8_t find_part(const Body& body, std::string_view name) {
  for (size_t i = 1; i < body.part_names.size(); ++i) {
    if (body.part_names[i] == name) return static_cast<uint8_t>(i);
  }
  return 0;
}

std::string default_body_path() { return MOCAP_DATA_DIR "/mesh/makehuman_body_default_rig.glb"; }

Body load_body(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw error_at(path, 0, "cannot open file");
  }
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err;
  std::string warn;
  char magic[4] = {};
  std::ifstream(path, std::ios::binary).read(magic, 4);
  const bool binary = std::memcmp(magic, "glTF", 4) == 0;
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                         : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) {
    std::string first_line = err.substr(0, err.find('\n'));
    if (first_line.empty()) first_line = "not a glTF 2.0 file";
    throw error_at(path, 0, "not a valid glTF 2.0 file: " + first_line);
  }

  // The one skinned mesh.
  int mesh_node = -1;
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    if (model.nodes[i].mesh >= 0 && model.nodes[i].skin >= 0) {
      if (mesh_node >= 0) throw error_at(path, 0, "nodes: more than one skinned mesh node");
      mesh_node = static_cast<int>(i);
    }
  }
  if (mesh_node < 0) throw error_at(path, 0, "skins: no node has both a mesh and a skin");
  const tinygltf::Node& node = model.nodes[static_cast<size_t>(mesh_node)];
  if (static_cast<size_t>(node.mesh) >= model.meshes.size() || static_cast<size_t>(node.skin) >= model.skins.size()) {
    throw error_at(path, 0, "nodes[" + std::to_string(mesh_node) + "]: mesh or skin index out of range");
  }
  const tinygltf::Skin& skin = model.skins[static_cast<size_t>(node.skin)];
  const std::string skin_field = "skins[" + std::to_string(node.skin) + "]";
  const size_t skin_joint_count = skin.joints.size();
  if (skin_joint_count == 0) throw error_at(path, 0, skin_field + ".joints: empty");
  if (skin_joint_count > 65535) throw error_at(path, 0, skin_field + ".joints: more than 65535 joints");

  // Node parents and global rest transforms (glTF allows non-identity rest rotations; they are
  // folded into joint_from_mesh, so our world-aligned joint frames hold for any file).
  std::vector<int> node_parent(model.nodes.size(), -1);
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    for (int c : model.nodes[i].children) {
      if (c < 0 || static_cast<size_t>(c) >= model.nodes.size() || node_parent[static_cast<size_t>(c)] >= 0) {
        throw error_at(path, 0, "nodes[" + std::to_string(i) + "].children: bad or repeated child " + std::to_string(c));
      }
      node_parent[static_cast<size_t>(c)] = static_cast<int>(i);
    }
  }
  std::vector<Eigen::Matrix4d> node_global(model.nodes.size());
  std::vector<int> state(model.nodes.size(), 0);  // 0 = not done, 1 = in progress, 2 = done
  for (size_t start = 0; start < model.nodes.size(); ++start) {
    std::vector<int> chain;
    for (int n = static_cast<int>(start); n >= 0 && state[static_cast<size_t>(n)] != 2; n = node_parent[static_cast<size_t>(n)]) {
      if (state[static_cast<size_t>(n)] == 1) throw error_at(path, 0, "nodes: the hierarchy has a cycle");
      state[static_cast<size_t>(n)] = 1;
      chain.push_back(n);
    }
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const size_t n = static_cast<size_t>(*it);
      const int p = node_parent[n];
      node_global[n] = (p < 0 ? Eigen::Matrix4d::Identity() : node_global[static_cast<size_t>(p)]) * node_local_matrix(model.nodes[n]);
      state[n] = 2;
    }
  }

  // Skeleton in skin order, re-sorted so that parents come before children.
  std::map<int, size_t> skin_index_of_node;
  for (size_t i = 0; i < skin_joint_count; ++i) {
    const int n = skin.joints[i];
    if (n < 0 || static_cast<size_t>(n) >= model.nodes.size() || !skin_index_of_node.emplace(n, i).second) {
      throw error_at(path, 0, skin_field + ".joints[" + std::to_string(i) + "]: bad or repeated node " + std::to_string(n));
    }
  }
  std::vector<int> skin_parent(skin_joint_count, -1);
  for (size_t i = 0; i < skin_joint_count; ++i) {
    for (int n = node_parent[static_cast<size_t>(skin.joints[i])]; n >= 0; n = node_parent[static_cast<size_t>(n)]) {
      const auto it = skin_index_of_node.find(n);
      if (it != skin_index_of_node.end()) {
        skin_parent[i] = static_cast<int>(it->second);
        break;
      }
    }
  }
  std::vector<int32_t> skeleton_of_skin(skin_joint_count, -1);
  std::vector<size_t> skin_of_skeleton;
  while (skin_of_skeleton.size() < skin_joint_count) {
    const size_t before = skin_of_skeleton.size();
    for (size_t i = 0; i < skin_joint_count; ++i) {
      if (skeleton_of_skin[i] >= 0) continue;
      const int p = skin_parent[i];
      if (p < 0 || skeleton_of_skin[static_cast<size_t>(p)] >= 0) {
        skeleton_of_skin[i] = static_cast<int32_t>(skin_of_skeleton.size());
        skin_of_skeleton.push_back(i);
      }
    }
    if (skin_of_skeleton.size() == before) throw error_at(path, 0, skin_field + ".joints: the hierarchy has a cycle");
  }

  std::vector<double> inverse_bind;
  if (skin.inverseBindMatrices >= 0) {
    inverse_bind = read_accessor(model, skin.inverseBindMatrices, 16, path, skin_field + ".inverseBindMatrices");
    if (inverse_bind.size() < 16 * skin_joint_count) {
      throw error_at(path, 0, skin_field + ".inverseBindMatrices: fewer matrices than joints");
    }
  }

  Body body;
  body.source_path = path;
  Skeleton& sk = body.skeleton;
  std::vector<Eigen::Vector3d> heads(skin_joint_count);
  int32_t root_count = 0;
  for (size_t j = 0; j < skin_joint_count; ++j) {
    const size_t i = skin_of_skeleton[j];
    const tinygltf::Node& joint_node = model.nodes[static_cast<size_t>(skin.joints[i])];
    const Eigen::Matrix4d& global = node_global[static_cast<size_t>(skin.joints[i])];
    heads[j] = global.block<3, 1>(0, 3);
    std::string name = joint_node.name.empty() ? "joint" + std::to_string(i) : joint_node.name;
    if (sk.find(name) >= 0) throw error_at(path, 0, skin_field + ".joints: joint name '" + name + "' repeated");
    sk.names.push_back(name);
    const int32_t parent = skin_parent[i] < 0 ? -1 : skeleton_of_skin[static_cast<size_t>(skin_parent[i])];
    if (parent < 0) ++root_count;
    sk.parent.push_back(parent);
    sk.rest_offset_m.push_back(parent < 0 ? heads[j] : Eigen::Vector3d(heads[j] - heads[static_cast<size_t>(parent)]));

    Eigen::Matrix4d ibm = Eigen::Matrix4d::Identity();
    if (!inverse_bind.empty()) {
      for (int e = 0; e < 16; ++e) ibm(e % 4, e / 4) = inverse_bind[16 * i + static_cast<size_t>(e)];
    }
    // T(head)^-1 * global * ibm: from the mesh into the joint's world-aligned rest frame.
    Eigen::Matrix4d joint_from_mesh = Eigen::Matrix4d::Identity();
    joint_from_mesh.noalias() = global * ibm;
    joint_from_mesh.block<3, 1>(0, 3) -= heads[j];
    body.joint_from_mesh.emplace_back(joint_from_mesh);

    Eigen::Vector3d tail = heads[j];
    const tinygltf::Value& extras = joint_node.extras;
    if (extras.IsObject() && extras.Has("tail")) {
      const tinygltf::Value& t = extras.Get("tail");
      if (t.IsArray() && t.ArrayLen() == 3 && t.Get(0).IsNumber() && t.Get(1).IsNumber() && t.Get(2).IsNumber()) {
        tail = Eigen::Vector3d(t.Get(0).GetNumberAsDouble(), t.Get(1).GetNumberAsDouble(), t.Get(2).GetNumberAsDouble());
      }
    }
    body.rest_tail_m.push_back(tail);
  }
  if (root_count != 1) {
    throw error_at(path, 0, skin_field + ".joints: " + std::to_string(root_count) + " root joints, one is expected");
  }

  // Geometry: every triangle primitive of the mesh, concatenated.
  const tinygltf::Mesh& mesh = model.meshes[static_cast<size_t>(node.mesh)];
  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const tinygltf::Primitive& primitive = mesh.primitives[pi];
    const std::string field = "meshes[" + std::to_string(node.mesh) + "].primitives[" + std::to_string(pi) + "]";
    if (primitive.mode != TINYGLTF_MODE_TRIANGLES && primitive.mode != -1) {
      throw error_at(path, 0, field + ".mode: only triangles (4) are supported");
    }
    const std::vector<double> positions = read_accessor(model, attribute(primitive, "POSITION", path, field), 3, path, field + ".attributes.POSITION");
    const std::vector<double> joints = read_accessor(model, attribute(primitive, "JOINTS_0", path, field), 4, path, field + ".attributes.JOINTS_0");
    const std::vector<double> weights = read_accessor(model, attribute(primitive, "WEIGHTS_0", path, field), 4, path, field + ".attributes.WEIGHTS_0");
    const size_t count = positions.size() / 3;
    if (joints.size() != 4 * count || weights.size() != 4 * count) {
      throw error_at(path, 0, field + ".attributes: JOINTS_0/WEIGHTS_0 count differs from POSITION");
    }
    const size_t base = body.rest_positions_m.size();
    if (base + count > std::numeric_limits<uint32_t>::max()) throw error_at(path, 0, field + ": too many vertices");
    for (size_t v = 0; v < count; ++v) {
      body.rest_positions_m.emplace_back(static_cast<float>(positions[3 * v]), static_cast<float>(positions[3 * v + 1]),
                                         static_cast<float>(positions[3 * v + 2]));
      std::array<uint16_t, 4> sj{};
      std::array<float, 4> sw{};
      double sum = 0;
      for (size_t k = 0; k < 4; ++k) {
        const double j = joints[4 * v + k];
        const double w = weights[4 * v + k];
        if (!(w >= 0)) throw error_at(path, 0, field + ".attributes.WEIGHTS_0[" + std::to_string(v) + "]: negative weight");
        if (j >= static_cast<double>(skin_joint_count)) {
          throw error_at(path, 0, field + ".attributes.JOINTS_0[" + std::to_string(v) + "]: joint " +
                                      std::to_string(static_cast<long>(j)) + " beyond the skin's " +
                                      std::to_string(skin_joint_count) + " joints");
        }
        sj[k] = static_cast<uint16_t>(skeleton_of_skin[static_cast<size_t>(j)]);
        sw[k] = static_cast<float>(w);
        sum += w;
      }
      if (!(sum > 0)) throw error_at(path, 0, field + ".attributes.WEIGHTS_0[" + std::to_string(v) + "]: weights sum to 0");
      for (float& w : sw) w = static_cast<float>(w / sum);
      body.skin_joints.push_back(sj);
      body.skin_weights.push_back(sw);
    }
    std::vector<double> indices;
    if (primitive.indices >= 0) {
      indices = read_accessor(model, primitive.indices, 1, path, field + ".indices");
    } else {
      for (size_t v = 0; v < count; ++v) indices.push_back(static_cast<double>(v));
    }
    if (indices.size() % 3 != 0) throw error_at(path, 0, field + ".indices: count is not a multiple of 3");
    for (size_t t = 0; t < indices.size(); t += 3) {
      std::array<uint32_t, 3> tri{};
      for (size_t c = 0; c < 3; ++c) {
        if (indices[t + c] >= static_cast<double>(count)) {
          throw error_at(path, 0, field + ".indices[" + std::to_string(t + c) + "]: vertex index out of range");
        }
        tri[c] = static_cast<uint32_t>(base + static_cast<size_t>(indices[t + c]));
      }
      body.triangles.push_back(tri);
    }
  }
  if (body.triangles.empty()) throw error_at(path, 0, "meshes[" + std::to_string(node.mesh) + "]: no triangles");

  // Body parts.
  body.part_names = {"background"};
  std::vector<int> anchor_part(skin_joint_count, 0);
  for (const PartAnchor& anchor : k_part_anchors) {
    const int32_t j = sk.find(anchor.joint);
    if (j < 0) continue;
    body.part_names.emplace_back(anchor.part);
    anchor_part[static_cast<size_t>(j)] = static_cast<int>(body.part_names.size() - 1);
  }
  body.joint_part_id.resize(skin_joint_count);
  for (size_t j = 0; j < skin_joint_count; ++j) {
    int part = anchor_part[j];
    if (part == 0 && sk.parent[j] >= 0) part = body.joint_part_id[static_cast<size_t>(sk.parent[j])];
    if (part == 0) {  // no named ancestor: one catch-all part
      auto it = std::find(body.part_names.begin(), body.part_names.end(), "body");
      if (it == body.part_names.end()) it = body.part_names.insert(body.part_names.end(), "body");
      part = static_cast<int>(it - body.part_names.begin());
    }
    body.joint_part_id[j] = static_cast<uint8_t>(part);
  }
  // A triangle's part is the one with the most skin weight over its three vertices.
  body.triangle_part.reserve(body.triangles.size());
  std::vector<float> part_weight(body.part_names.size());
  for (const auto& tri : body.triangles) {
    std::fill(part_weight.begin(), part_weight.end(), 0.0f);
    for (uint32_t v : tri) {
      for (size_t k = 0; k < 4; ++k) part_weight[body.joint_part_id[body.skin_joints[v][k]]] += body.skin_weights[v][k];
    }
    body.triangle_part.push_back(static_cast<uint8_t>(std::max_element(part_weight.begin() + 1, part_weight.end()) - part_weight.begin()));
  }
  return body;
}

}  // namespace mocap::sim

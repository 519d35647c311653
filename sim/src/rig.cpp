#include <mocap/sim/error.h>
#include <mocap/sim/rig.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>
#include <toml++/toml.h>

namespace mocap::sim {
namespace {

struct FieldReader {
  const std::string& path;
  const std::string& section;
  const toml::table& table;
  int section_line;

  int line_of(const toml::node& node) const { return static_cast<int>(node.source().begin.line); }

  Error fail(const toml::node* node, const std::string& field, const std::string& what) const {
    return error_at(path, node ? line_of(*node) : section_line, section + "." + field + ": " + what);
  }

  const toml::node& require(const std::string& field) const {
    const toml::node* node = table.get(field);
    if (!node) throw fail(nullptr, field, "missing");
    return *node;
  }

  std::vector<double> numbers(const std::string& field) const {
    const toml::node& node = require(field);
    const toml::array* array = node.as_array();
    if (!array) throw fail(&node, field, "expected an array of numbers");
    std::vector<double> out;
    for (const toml::node& element : *array) {
      std::optional<double> value = element.value<double>();
      if (!value || !std::isfinite(*value)) throw fail(&element, field, "expected a finite number");
      out.push_back(*value);
    }
    return out;
  }

  std::vector<double> numbers(const std::string& field, size_t count) const {
    std::vector<double> out = numbers(field);
    if (out.size() != count) {
      throw fail(&require(field), field,
                 "expected " + std::to_string(count) + " numbers, found " + std::to_string(out.size()));
    }
    return out;
  }

  Eigen::Matrix3d matrix3(const std::string& field) const {
    const toml::node& node = require(field);
    const toml::array* rows = node.as_array();
    if (!rows || rows->size() != 3) throw fail(&node, field, "expected 3 rows of 3 numbers");
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; ++r) {
      const toml::array* row = (*rows)[static_cast<size_t>(r)].as_array();
      if (!row || row->size() != 3) throw fail(&node, field, "expected 3 rows of 3 numbers");
      for (int c = 0; c < 3; ++c) {
        std::optional<double> value = (*row)[static_cast<size_t>(c)].value<double>();
        if (!value || !std::isfinite(*value)) throw fail(&node, field, "expected a finite number");
        m(r, c) = *value;
      }
    }
    return m;
  }
};

struct RawCamera {
  Camera camera;  // camera_from_world still in the calibration world, file units
  int line = 0;
  bool from_pose2sim = false;
};

RawCamera read_camera(const std::string& path, const std::string& section, const toml::table& table) {
  RawCamera raw;
  FieldReader reader{path, section, table, static_cast<int>(table.source().begin.line)};
  raw.line = reader.section_line;
  Camera& camera = raw.camera;
  camera.name = section;
  if (const toml::node* name = table.get("name")) {
    std::optional<std::string> text = name->value<std::string>();
    if (!text) throw reader.fail(name, "name", "expected a string");
    camera.name = *text;
  }
  const std::vector<double> size = reader.numbers("size", 2);
  for (int i = 0; i < 2; ++i) {
    if (size[i] < 1 || size[i] > 65535 || size[i] != std::floor(size[i])) {
      throw reader.fail(&reader.require("size"), "size", "expected two whole numbers in 1..65535");
    }
  }
  camera.width_px = static_cast<int32_t>(size[0]);
  camera.height_px = static_cast<int32_t>(size[1]);
  camera.intrinsics = reader.matrix3("matrix");
  const Eigen::Matrix3d& k = camera.intrinsics;
  if (!(k(0, 0) > 0) || !(k(1, 1) > 0) || k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1) {
    throw reader.fail(&reader.require("matrix"), "matrix",
                      "expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0");
  }
  const std::vector<double> distortion = reader.numbers("distortions");
  if (distortion.size() != 4 && distortion.size() != 5) {
    throw reader.fail(&reader.require("distortions"), "distortions",
                      "expected 4 or 5 numbers (k1 k2 p1 p2 [k3]), found " +
                          std::to_string(distortion.size()));
  }
  std::copy(distortion.begin(), distortion.end(), camera.distortion.begin());
  raw.from_pose2sim = distortion.size() == 4;
  if (const toml::node* fisheye = table.get("fisheye")) {
    std::optional<bool> flag = fisheye->value<bool>();
    if (!flag) throw reader.fail(fisheye, "fisheye", "expected true or false");
    if (*flag) throw reader.fail(fisheye, "fisheye", "fisheye cameras are not supported (pinhole model)");
    raw.from_pose2sim = true;
  }
  const std::vector<double> rotation = reader.numbers("rotation", 3);
  const std::vector<double> translation = reader.numbers("translation", 3);
  camera.camera_from_world.linear() =
      rotation_from_rodrigues(Eigen::Vector3d(rotation[0], rotation[1], rotation[2]));
  camera.camera_from_world.translation() = Eigen::Vector3d(translation[0], translation[1], translation[2]);
  return raw;
}

}  // namespace

RigUnit parse_rig_unit(const std::string& text) {
  if (text == "auto") return RigUnit::kFromFile;
  if (text == "m") return RigUnit::kMetre;
  if (text == "mm") return RigUnit::kMillimetre;
  throw Error("rig unit '" + text + "': expected auto, m or mm");
}

Eigen::Matrix3d rotation_from_rodrigues(const Eigen::Vector3d& rodrigues) {
  const double angle = rodrigues.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rodrigues / angle).toRotationMatrix();
}

Eigen::Vector3d rodrigues_from_rotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd axis_angle(rotation);
  return axis_angle.axis() * axis_angle.angle();
}

Eigen::Isometry3d actor_from_world(const RigPlacement& placement,
                                   const std::vector<Eigen::Vector3d>& camera_centres_world) {
  if (!(placement.up_world.norm() > 1e-12)) throw Error("rig placement: up vector is zero");
  const Eigen::Vector3d up = placement.up_world.normalized();
  const auto horizontal = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(v - v.dot(up) * up); };
  Eigen::Vector3d facing;
  if (placement.facing_world) {
    facing = horizontal(*placement.facing_world);
    if (!(facing.norm() > 1e-9 * std::max(1.0, placement.facing_world->norm()))) {
      throw Error("rig placement: facing direction is parallel to up");
    }
  } else {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& c : camera_centres_world) centroid += c;
    if (!camera_centres_world.empty()) centroid /= static_cast<double>(camera_centres_world.size());
    facing = horizontal(centroid - placement.actor_position_world);
    if (camera_centres_world.empty() || facing.norm() < 0.10) {
      facing = horizontal(Eigen::Vector3d::UnitZ());
      if (facing.norm() < 0.5) facing = horizontal(Eigen::Vector3d::UnitX());
    }
  }
  const Eigen::Vector3d z = facing.normalized();
  const Eigen::Vector3d x = up.cross(z);  // right-handed: X = Y × Z, the actor's left
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear().row(0) = x.transpose();
  out.linear().row(1) = up.transpose();
  out.linear().row(2) = z.transpose();
  out.translation() = -(out.linear() * placement.actor_position_world);
  return out;
}

Rig load_rig(const std::string& path, const RigPlacement& placement, RigUnit unit) {
  if (!std::ifstream(path)) throw error_at(path, 0, "cannot open rig file");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw error_at(path, static_cast<int>(e.source().begin.line), std::string(e.description()));
  }
  std::vector<RawCamera> raws;
  std::optional<std::string> metadata_unit;
  int metadata_unit_line = 0;
  std::optional<Eigen::Vector3d> metadata_facing;
  for (const auto& [key, node] : root) {
    const std::string section(key.str());
    const toml::table* table = node.as_table();
    if (section == "metadata") {
      if (table) {
        if (const toml::node* u = table->get("unit")) {
          metadata_unit = u->value<std::string>();
          metadata_unit_line = static_cast<int>(u->source().begin.line);
          if (!metadata_unit) throw error_at(path, metadata_unit_line, "metadata.unit: expected a string");
        }
        if (table->get("facing")) {
          const FieldReader reader{path, "metadata", *table, static_cast<int>(table->source().begin.line)};
          const std::vector<double> f = reader.numbers("facing", 3);
          metadata_facing = Eigen::Vector3d(f[0], f[1], f[2]);
        }
      }
      continue;
    }
    if (!table) throw error_at(path, static_cast<int>(node.source().begin.line), section + ": expected a camera table");
    raws.push_back(read_camera(path, section, *table));
  }
  if (raws.empty()) throw error_at(path, 0, "no camera tables");
  // toml++ keeps tables sorted by key; the file's order is the camera order.
  std::sort(raws.begin(), raws.end(), [](const RawCamera& a, const RawCamera& b) { return a.line < b.line; });

  Rig rig;
  rig.source_path = path;
  if (unit == RigUnit::kMetre) {
    rig.file_unit_m = 1.0;
  } else if (unit == RigUnit::kMillimetre) {
    rig.file_unit_m = 1e-3;
  } else if (metadata_unit) {
    if (*metadata_unit == "m") {
      rig.file_unit_m = 1.0;
    } else if (*metadata_unit == "mm") {
      rig.file_unit_m = 1e-3;
    } else {
      throw error_at(path, metadata_unit_line, "metadata.unit: expected \"m\" or \"mm\", found \"" + *metadata_unit + "\"");
    }
  } else {
    const bool pose2sim = std::any_of(raws.begin(), raws.end(), [](const RawCamera& r) { return r.from_pose2sim; });
    rig.file_unit_m = pose2sim ? 1.0 : 1e-3;
  }
  std::vector<Eigen::Vector3d> centres;
  for (RawCamera& raw : raws) {
    raw.camera.camera_from_world.translation() *= rig.file_unit_m;
    centres.push_back(raw.camera.centre_world());
  }
  RigPlacement effective = placement;
  if (!effective.facing_world && metadata_facing) effective.facing_world = metadata_facing;
  rig.facing_from_cameras = !effective.facing_world;
  rig.actor_from_world = actor_from_world(effective, centres);
  const Eigen::Isometry3d world_from_actor = rig.actor_from_world.inverse();
  for (RawCamera& raw : raws) {
    raw.camera.camera_from_world = raw.camera.camera_from_world * world_from_actor;
    rig.cameras.push_back(raw.camera);
  }
  return rig;
}

std::string rig_to_toml(const Rig& rig) {
  std::ostringstream out;
  out << std::setprecision(17);
  const auto vec = [&](const auto& v, int n) {
    out << "[";
    for (int i = 0; i < n; ++i) out << (i ? ", " : "") << v[i];
    out << "]";
  };
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const Camera& c = rig.cameras[i];
    out << "[cam_" << i << "]\n";
    out << "name = \"" << c.name << "\"\n";
    out << "size = [" << c.width_px << ", " << c.height_px << "]\n";
    out << "matrix = [";
    for (int r = 0; r < 3; ++r) {
      out << (r ? ", " : "");
      vec(c.intrinsics.row(r), 3);
    }
    out << "]\n";
    out << "distortions = ";
    vec(c.distortion, 5);
    out << "\nrotation = ";
    const Eigen::Vector3d rodrigues = rodrigues_from_rotation(c.camera_from_world.linear());
    vec(rodrigues, 3);
    out << "\ntranslation = ";
    const Eigen::Vector3d t = c.camera_from_world.translation();
    vec(t, 3);
    out << "\n\n";
  }
  out << "[metadata]\nunit = \"m\"\n";
  return out.str();
}

namespace {

// Byte offset of a toml++ source position (1-based line and column) in `text`.
size_t offset_of(const std::string& text, const toml::source_position& position) {
  size_t offset = 0;
  for (uint32_t line = 1; line < position.line; ++line) {
    offset = text.find('\n', offset);
    if (offset == std::string::npos) return text.size();
    ++offset;
  }
  return std::min(text.size(), offset + position.column - 1);
}

std::string number_array(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << std::setprecision(17) << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
  return out.str();
}

}  // namespace

std::string rig_file_with_poses(const Rig& rig, const std::vector<Camera>& cameras) {
  const std::string& path = rig.source_path;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw error_at(path, 0, "cannot open rig file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw error_at(path, static_cast<int>(e.source().begin.line), std::string(e.description()));
  }
  // The camera tables in file order, as load_rig numbers them.
  std::vector<std::pair<int, const toml::table*>> tables;
  for (const auto& [key, node] : root)
    if (key.str() != "metadata" && node.as_table())
      tables.emplace_back(static_cast<int>(node.source().begin.line), node.as_table());
  std::sort(tables.begin(), tables.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (tables.size() != cameras.size() || tables.size() != rig.cameras.size())
    throw error_at(path, 0, std::to_string(tables.size()) + " camera tables, but " + std::to_string(cameras.size()) +
                                " cameras to write");
  struct Replacement {
    size_t begin, end;
    std::string value;
  };
  std::vector<Replacement> replacements;
  for (size_t c = 0; c < tables.size(); ++c) {
    const toml::table& table = *tables[c].second;
    const toml::node* rotation = table.get("rotation");
    const toml::node* translation = table.get("translation");
    if (!rotation || !translation || !rotation->as_array() || !translation->as_array())
      throw error_at(path, tables[c].first, "camera " + std::to_string(c) + ": rotation or translation is not an array");
    const Eigen::Isometry3d camera_from_file_world = cameras[c].camera_from_world * rig.actor_from_world;
    const Eigen::Vector3d rodrigues = rodrigues_from_rotation(camera_from_file_world.linear());
    const Eigen::Vector3d translation_file = camera_from_file_world.translation() / rig.file_unit_m;
    replacements.push_back({offset_of(text, rotation->source().begin), offset_of(text, rotation->source().end),
                            number_array(rodrigues)});
    replacements.push_back({offset_of(text, translation->source().begin), offset_of(text, translation->source().end),
                            number_array(translation_file)});
  }
  // The actor's facing was derived from the cameras' centroid, which the new poses move: the file
  // says the facing it was loaded with, so that it loads back into the same actor frame.
  if (rig.facing_from_cameras) {
    const std::string facing = number_array(rig.actor_from_world.linear().row(2).transpose());
    const toml::table* metadata = root["metadata"].as_table();
    if (metadata && metadata->get("facing")) {
      const toml::node& node = *metadata->get("facing");
      replacements.push_back({offset_of(text, node.source().begin), offset_of(text, node.source().end), facing});
    } else if (metadata) {
      const size_t header_end = text.find('\n', offset_of(text, metadata->source().begin));
      const size_t at = header_end == std::string::npos ? text.size() : header_end + 1;
      replacements.push_back({at, at, std::string(header_end == std::string::npos ? "\n" : "") + "facing = " + facing + "\n"});
    } else {
      const std::string gap = text.empty() || text.back() == '\n' ? "\n" : "\n\n";
      replacements.push_back({text.size(), text.size(), gap + "[metadata]\nfacing = " + facing + "\n"});
    }
  }
  std::sort(replacements.begin(), replacements.end(), [](const Replacement& a, const Replacement& b) { return a.begin > b.begin; });
  std::string out = text;
  for (const Replacement& r : replacements) out.replace(r.begin, r.end - r.begin, r.value);
  return out;
}

}  // namespace mocap::sim

#include <mocap/sim/bvh.h>

#include <mocap/sim/error.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace mocap::sim {
namespace {

struct Token {
  std::string text;
  int line;
};

const char* channel_name(BvhChannel c) {
  switch (c) {
    case BvhChannel::x_position: return "Xposition";
    case BvhChannel::y_position: return "Yposition";
    case BvhChannel::z_position: return "Zposition";
    case BvhChannel::x_rotation: return "Xrotation";
    case BvhChannel::y_rotation: return "Yrotation";
    case BvhChannel::z_rotation: return "Zrotation";
  }
  return "?";
}

bool parse_channel(const std::string& s, BvhChannel& out) {
  static const BvhChannel all[] = {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position,
                                   BvhChannel::x_rotation, BvhChannel::y_rotation, BvhChannel::z_rotation};
  for (BvhChannel c : all) {
    if (s == channel_name(c)) {
      out = c;
      return true;
    }
  }
  return false;
}

bool parse_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && errno == 0 && std::isfinite(out);
}

// The hierarchy part of a BVH file as a token stream with line numbers.
class Parser {
 public:
  Parser(const std::string& path, std::vector<std::vector<std::string>> lines) : path_(path), lines_(std::move(lines)) {}

  const std::string& path() const { return path_; }
  size_t line_count() const { return lines_.size(); }
  const std::vector<std::string>& line_tokens(size_t i) const { return lines_[i]; }

  int line_number() const { return static_cast<int>(std::min(line_, lines_.size() == 0 ? 0 : lines_.size() - 1)) + 1; }
  size_t line_index() const { return line_; }
  // Moves to the start of the next line (used when switching to the line-based MOTION section).
  void finish_line() {
    if (token_ > 0) {
      ++line_;
      token_ = 0;
    }
  }

  Token next(const char* what) {
    skip_empty();
    if (line_ >= lines_.size()) {
      throw error_at(path_, static_cast<int>(lines_.size()), std::string("unexpected end of file, expected ") + what);
    }
    Token t{lines_[line_][token_], static_cast<int>(line_) + 1};
    if (++token_ >= lines_[line_].size()) {
      ++line_;
      token_ = 0;
    }
    return t;
  }
  void expect(const char* keyword) {
    const Token t = next(keyword);
    if (t.text != keyword) throw error_at(path_, t.line, std::string("expected '") + keyword + "', got '" + t.text + "'");
  }
  double number(const char* what) {
    const Token t = next(what);
    double v = 0;
    if (!parse_number(t.text, v)) throw error_at(path_, t.line, std::string("expected ") + what + ", got '" + t.text + "'");
    return v;
  }
  // The rest of the current line (a joint name may contain spaces), without a trailing '{'.
  std::string rest_of_line(const char* what) {
    skip_empty();
    const int line = line_number();
    if (line_ >= lines_.size() || token_ == 0) throw error_at(path_, line, std::string("expected ") + what);
    std::string s;
    while (token_ < lines_[line_].size() && lines_[line_][token_] != "{") {
      if (!s.empty()) s += ' ';
      s += lines_[line_][token_++];
    }
    if (token_ >= lines_[line_].size()) {
      ++line_;
      token_ = 0;
    }
    if (s.empty()) throw error_at(path_, line, std::string("expected ") + what);
    return s;
  }

 private:
  void skip_empty() {
    while (line_ < lines_.size() && token_ >= lines_[line_].size()) {
      ++line_;
      token_ = 0;
    }
  }
  std::string path_;
  std::vector<std::vector<std::string>> lines_;
  size_t line_ = 0;
  size_t token_ = 0;
};

void parse_joint(Parser& p, BvhClip& clip, int32_t parent, int depth) {
  if (depth > 256) throw error_at(p.path(), p.line_number(), "joints nested deeper than 256");
  BvhJoint joint;
  joint.name = p.rest_of_line("a joint name");
  joint.parent = parent;
  if (clip.find(joint.name) >= 0) throw error_at(p.path(), p.line_number(), "joint name '" + joint.name + "' repeated");
  p.expect("{");
  p.expect("OFFSET");
  for (int a = 0; a < 3; ++a) joint.offset[a] = p.number("an OFFSET value");
  const Token keyword = p.next("CHANNELS");
  if (keyword.text != "CHANNELS") throw error_at(p.path(), keyword.line, "expected 'CHANNELS', got '" + keyword.text + "'");
  const Token count_token = p.next("a channel count");
  double count = 0;
  if (!parse_number(count_token.text, count) || count != std::floor(count) || count < 0 || count > 6) {
    throw error_at(p.path(), count_token.line, "CHANNELS count must be 0..6, got '" + count_token.text + "'");
  }
  for (int c = 0; c < static_cast<int>(count); ++c) {
    const Token t = p.next("a channel name");
    BvhChannel channel{};
    if (t.line != count_token.line) {
      throw error_at(p.path(), count_token.line, "CHANNELS " + count_token.text + " but " + std::to_string(c) +
                                                     " channel names on the line");
    }
    if (!parse_channel(t.text, channel)) {
      throw error_at(p.path(), t.line, "'" + t.text + "' is not a channel name (Xposition ... Zrotation)");
    }
    for (BvhChannel seen : joint.channels) {
      if (seen == channel) throw error_at(p.path(), t.line, std::string("channel ") + channel_name(channel) + " repeated");
    }
    joint.channels.push_back(channel);
  }
  const int32_t index = clip.joint_count();
  clip.joints.push_back(joint);
  for (;;) {
    const Token t = p.next("'JOINT', 'End Site' or '}'");
    if (t.text == "}") return;
    if (t.text == "JOINT") {
      parse_joint(p, clip, index, depth + 1);
    } else if (t.text == "End") {
      p.expect("Site");
      p.expect("{");
      p.expect("OFFSET");
      Eigen::Vector3d offset;
      for (int a = 0; a < 3; ++a) offset[a] = p.number("an End Site OFFSET value");
      p.expect("}");
      clip.joints[static_cast<size_t>(index)].has_end_site = true;
      clip.joints[static_cast<size_t>(index)].end_site_offset = offset;
    } else {
      throw error_at(p.path(), t.line, "expected 'JOINT', 'End Site' or '}', got '" + t.text + "'");
    }
  }
}

Eigen::Quaterniond axis_rotation(BvhChannel c, double degrees) {
  const double a = degrees * M_PI / 180.0;
  switch (c) {
    case BvhChannel::x_rotation: return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()));
    case BvhChannel::y_rotation: return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()));
    case BvhChannel::z_rotation: return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()));
    default: return Eigen::Quaterniond::Identity();
  }
}

void write_joint(std::ostream& out, const BvhClip& clip, int32_t j, int depth) {
  const BvhJoint& joint = clip.joints[static_cast<size_t>(j)];
  const std::string indent(static_cast<size_t>(depth), '\t');
  char buffer[256];
  out << indent << (joint.parent < 0 ? "ROOT " : "JOINT ") << joint.name << "\n" << indent << "{\n";
  std::snprintf(buffer, sizeof buffer, "%s\tOFFSET %.9g %.9g %.9g\n", indent.c_str(), joint.offset.x(), joint.offset.y(), joint.offset.z());
  out << buffer << indent << "\tCHANNELS " << joint.channels.size();
  for (BvhChannel c : joint.channels) out << ' ' << channel_name(c);
  out << "\n";
  for (int32_t c = j + 1; c < clip.joint_count(); ++c) {
    if (clip.joints[static_cast<size_t>(c)].parent == j) write_joint(out, clip, c, depth + 1);
  }
  if (joint.has_end_site) {
    std::snprintf(buffer, sizeof buffer, "%s\tEnd Site\n%s\t{\n%s\t\tOFFSET %.9g %.9g %.9g\n%s\t}\n", indent.c_str(),
                  indent.c_str(), indent.c_str(), joint.end_site_offset.x(), joint.end_site_offset.y(),
                  joint.end_site_offset.z(), indent.c_str());
    out << buffer;
  }
  out << indent << "}\n";
}

}  // namespace

int32_t BvhClip::channel_count() const {
  int32_t n = 0;
  for (const BvhJoint& j : joints) n += static_cast<int32_t>(j.channels.size());
  return n;
}

int32_t BvhClip::find(std::string_view name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int32_t>(i);
  }
  return -1;
}

std::vector<int32_t> BvhClip::channel_offsets() const {
  std::vector<int32_t> offsets;
  int32_t n = 0;
  for (const BvhJoint& j : joints) {
    offsets.push_back(n);
    n += static_cast<int32_t>(j.channels.size());
  }
  return offsets;
}

BvhClip read_bvh(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw error_at(path, 0, "cannot open file");
  std::vector<std::vector<std::string>> lines;
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::vector<std::string> tokens;
    for (std::string w; words >> w;) tokens.push_back(w);
    lines.push_back(std::move(tokens));
  }
  if (in.bad()) throw error_at(path, 0, "read error");

  BvhClip clip;
  clip.source_path = path;
  Parser p(path, std::move(lines));
  p.expect("HIERARCHY");
  p.expect("ROOT");
  parse_joint(p, clip, -1, 0);
  p.expect("MOTION");
  p.expect("Frames:");
  const Token frames_token = p.next("a frame count");
  double frame_count = 0;
  if (!parse_number(frames_token.text, frame_count) || frame_count < 0 || frame_count != std::floor(frame_count) ||
      frame_count > 1e8) {
    throw error_at(path, frames_token.line, "Frames: expected a count, got '" + frames_token.text + "'");
  }
  p.expect("Frame");
  p.expect("Time:");
  const Token time_token = p.next("a frame time");
  if (!parse_number(time_token.text, clip.frame_time_s) || !(clip.frame_time_s > 0)) {
    throw error_at(path, time_token.line, "Frame Time: expected a positive number of seconds, got '" + time_token.text + "'");
  }
  p.finish_line();

  // Frames: one line each, with exactly one value per channel.
  const size_t channels = static_cast<size_t>(clip.channel_count());
  const size_t wanted = static_cast<size_t>(frame_count);
  clip.frames.reserve(wanted);
  for (size_t i = p.line_index(); i < p.line_count(); ++i) {
    const std::vector<std::string>& tokens = p.line_tokens(i);
    const int line = static_cast<int>(i) + 1;
    if (tokens.empty()) continue;
    if (clip.frames.size() == wanted) {
      throw error_at(path, line, "more frame lines than 'Frames: " + frames_token.text + "'");
    }
    if (tokens.size() != channels) {
      throw error_at(path, line, std::to_string(tokens.size()) + " values, expected " + std::to_string(channels) +
                                     " (one per channel)");
    }
    std::vector<double> frame(channels);
    for (size_t c = 0; c < channels; ++c) {
      if (!parse_number(tokens[c], frame[c])) throw error_at(path, line, "value " + std::to_string(c + 1) + " '" + tokens[c] + "' is not a number");
    }
    clip.frames.push_back(std::move(frame));
  }
  if (clip.frames.size() != wanted) {
    throw error_at(path, static_cast<int>(p.line_count()), "truncated: 'Frames: " + frames_token.text + "' but " +
                                                               std::to_string(clip.frames.size()) + " frame lines");
  }
  return clip;
}

void write_bvh(const std::string& path, const BvhClip& clip) {
  if (clip.joints.empty() || clip.joints[0].parent != -1) throw error_at(path, 0, "clip has no root joint");
  const size_t channels = static_cast<size_t>(clip.channel_count());
  std::ostringstream out;
  out << "HIERARCHY\n";
  write_joint(out, clip, 0, 0);
  out << "MOTION\nFrames: " << clip.frames.size() << "\n";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "Frame Time: %.9g\n", clip.frame_time_s);
  out << buffer;
  for (size_t f = 0; f < clip.frames.size(); ++f) {
    if (clip.frames[f].size() != channels) {
      throw error_at(path, 0, "frame " + std::to_string(f) + " has " + std::to_string(clip.frames[f].size()) +
                                  " values for " + std::to_string(channels) + " channels");
    }
    for (size_t c = 0; c < channels; ++c) {
      std::snprintf(buffer, sizeof buffer, c == 0 ? "%.9g" : " %.9g", clip.frames[f][c]);
      out << buffer;
    }
    out << "\n";
  }
  const std::string text = out.str();

  std::string temp = path + ".tmp.XXXXXX";
  const int fd = mkstemp(temp.data());
  if (fd < 0) throw error_at(path, 0, std::string("cannot create a temporary file: ") + std::strerror(errno));
  // mkstemp makes the file private (0600); a motion file is an ordinary document.
  ::fchmod(fd, 0644);
  size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      ::unlink(temp.c_str());
      throw error_at(path, 0, std::string("write failed: ") + std::strerror(e));
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0 || std::rename(temp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(temp.c_str());
    throw error_at(path, 0, std::string("cannot finish writing: ") + std::strerror(e));
  }
}

Eigen::Quaterniond bvh_local_rotation(const BvhClip& clip, int32_t frame, int32_t joint) {
  const std::vector<double>& values = clip.frames.at(static_cast<size_t>(frame));
  int32_t offset = 0;
  for (int32_t j = 0; j < joint; ++j) offset += static_cast<int32_t>(clip.joints[static_cast<size_t>(j)].channels.size());
  Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
  const BvhJoint& jt = clip.joints.at(static_cast<size_t>(joint));
  for (size_t c = 0; c < jt.channels.size(); ++c) r = r * axis_rotation(jt.channels[c], values[static_cast<size_t>(offset) + c]);
  return r;
}

std::vector<Eigen::Isometry3d> bvh_world_from_joint(const BvhClip& clip, int32_t frame, double metres_per_unit) {
  const std::vector<double>& values = clip.frames.at(static_cast<size_t>(frame));
  std::vector<Eigen::Isometry3d> world(clip.joints.size());
  size_t offset = 0;
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    const BvhJoint& joint = clip.joints[j];
    Eigen::Vector3d translation = joint.offset;
    Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
    for (BvhChannel c : joint.channels) {
      const double v = values[offset++];
      switch (c) {
        case BvhChannel::x_position: translation.x() += v; break;
        case BvhChannel::y_position: translation.y() += v; break;
        case BvhChannel::z_position: translation.z() += v; break;
        default: rotation = rotation * axis_rotation(c, v); break;
      }
    }
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = rotation.toRotationMatrix();
    local.translation() = translation * metres_per_unit;
    world[j] = joint.parent < 0 ? local : world[static_cast<size_t>(joint.parent)] * local;
  }
  return world;
}

BvhClip bvh_from_poses(const Skeleton& skeleton, const std::vector<Pose>& poses, double frame_time_s) {
  const int32_t n = skeleton.joint_count();
  if (n == 0) throw Error("bvh_from_poses: empty skeleton");
  BvhClip clip;
  clip.frame_time_s = frame_time_s;
  std::vector<bool> has_child(static_cast<size_t>(n), false);
  for (int32_t j = 0; j < n; ++j) {
    if (skeleton.parent[static_cast<size_t>(j)] >= 0) has_child[static_cast<size_t>(skeleton.parent[static_cast<size_t>(j)])] = true;
  }
  // The writer nests children right after their parent, so the joints are stored depth-first
  // (the order a reader gives back); `order` maps clip joint -> skeleton joint.
  std::vector<int32_t> order;
  std::vector<int32_t> clip_of_skeleton(static_cast<size_t>(n), -1);
  std::vector<int32_t> stack;
  for (int32_t j = n - 1; j >= 0; --j) {
    if (skeleton.parent[static_cast<size_t>(j)] < 0) stack.push_back(j);
  }
  if (stack.size() != 1) throw Error("bvh_from_poses: the skeleton must have exactly one root");
  while (!stack.empty()) {
    const int32_t j = stack.back();
    stack.pop_back();
    clip_of_skeleton[static_cast<size_t>(j)] = static_cast<int32_t>(order.size());
    order.push_back(j);
    for (int32_t c = n - 1; c > j; --c) {
      if (skeleton.parent[static_cast<size_t>(c)] == j) stack.push_back(c);
    }
  }
  for (int32_t j : order) {
    BvhJoint joint;
    joint.name = skeleton.names[static_cast<size_t>(j)];
    const int32_t p = skeleton.parent[static_cast<size_t>(j)];
    joint.parent = p < 0 ? -1 : clip_of_skeleton[static_cast<size_t>(p)];
    joint.offset = skeleton.rest_offset_m[static_cast<size_t>(j)];
    if (p < 0) joint.channels = {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position};
    joint.channels.insert(joint.channels.end(), {BvhChannel::z_rotation, BvhChannel::y_rotation, BvhChannel::x_rotation});
    joint.has_end_site = !has_child[static_cast<size_t>(j)];
    clip.joints.push_back(joint);
  }
  for (size_t f = 0; f < poses.size(); ++f) {
    const Pose& pose = poses[f];
    if (pose.local_rotation.size() != static_cast<size_t>(n)) {
      throw Error("bvh_from_poses: pose " + std::to_string(f) + " has " + std::to_string(pose.local_rotation.size()) +
                  " rotations for " + std::to_string(n) + " joints");
    }
    std::vector<double> values;
    values.reserve(static_cast<size_t>(3 * n + 3));
    for (int32_t j : order) {
      if (skeleton.parent[static_cast<size_t>(j)] < 0) {
        for (int a = 0; a < 3; ++a) values.push_back(pose.root_translation_m[a]);
      }
      // R = Rz(a) Ry(b) Rx(c), the channel order written above.
      const Eigen::Vector3d zyx = pose.local_rotation[static_cast<size_t>(j)].normalized().toRotationMatrix().eulerAngles(2, 1, 0);
      for (int a = 0; a < 3; ++a) values.push_back(zyx[a] * 180.0 / M_PI);
    }
    clip.frames.push_back(std::move(values));
  }
  return clip;
}

}  // namespace mocap::sim

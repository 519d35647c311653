// The VMC stream (mocapd --output vmc:HOST:PORT): mocapd's bundles read on the loopback by liblo
// (python3-liblo, tests/firmware/vmc_receive.py), an OSC decoder that shares no code with
// mocapd's encoder, and compared with the JSON lines of the same run through the conversion of
// mocap/runtime/vmc_output.h, computed here again with Eigen.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "mocap/runtime/vmc_output.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

struct OscMessage {
  std::string address, types;
  std::vector<std::string> args;
  float number(size_t i) const { return std::strtof(args.at(i).c_str(), nullptr); }
};
using OscBundle = std::vector<OscMessage>;

// vmc_receive.py run through a pipe: the port it listens on, then the bundles it printed.
class LibloReceiver {
 public:
  explicit LibloReceiver(int count) {
    const std::string command = "/usr/bin/python3 " MOCAP_VMC_RECEIVER " " + std::to_string(count) + " 10";
    pipe_ = ::popen(command.c_str(), "r");
    REQUIRE(pipe_ != nullptr);
    const std::string first = line();
    port_ = static_cast<uint16_t>(std::strtoul(first.c_str(), nullptr, 10));
    REQUIRE_MESSAGE(port_ != 0, first);
  }
  ~LibloReceiver() {
    if (pipe_ != nullptr) ::pclose(pipe_);
  }
  uint16_t port() const { return port_; }
  /// Reads until the script ends: every bundle received.
  std::vector<OscBundle> bundles() {
    std::vector<OscBundle> out;
    for (std::string l = line(); !l.empty() && l.rfind("end ", 0) != 0; l = line()) {
      if (l == "bundle") {
        out.emplace_back();
        continue;
      }
      REQUIRE(!out.empty());
      std::istringstream fields(l);
      OscMessage m;
      std::getline(fields, m.address, '\t');
      std::getline(fields, m.types, '\t');
      for (std::string a; std::getline(fields, a, '\t');) m.args.push_back(a);
      out.back().push_back(m);
    }
    CHECK(::pclose(pipe_) == 0);
    pipe_ = nullptr;
    return out;
  }

 private:
  std::string line() {
    char buf[4096];
    if (std::fgets(buf, sizeof buf, pipe_) == nullptr) return "";
    std::string s = buf;
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  FILE* pipe_ = nullptr;
  uint16_t port_ = 0;
};

// The "q" of the joint `name` in a JSON line's live "joints" (the first occurrence).
Eigen::Quaterniond json_joint(const std::string& line, const std::string& name) {
  const std::string key = "{\"name\":\"" + name + "\",\"q\":";
  const size_t at = line.find(key);
  REQUIRE(at != std::string::npos);
  const std::vector<double> q = json_array(line.substr(at + 1), "q");
  REQUIRE(q.size() == 4);
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}

// What the VMC header says a bone's rotation is, recomputed: C_parent⁻¹ · (q_first ⋯ q_last) · C_b
// in the project's frame, C the least rotation from the T-pose side onto the bone's rest
// direction: from its head to its child bone's head (the hand: its joint's own bone).
struct ExpectedBones {
  std::vector<Eigen::Quaterniond> turn;
  std::vector<std::vector<std::string>> joints;
  explicit ExpectedBones(const std::vector<BlobJoint>& skeleton) {
    auto find = [&](const std::string& name) {
      for (size_t j = 0; j < skeleton.size(); ++j)
        if (name == skeleton[j].name) return j;
      FAIL("no joint " << name);
      return size_t{0};
    };
    std::vector<Eigen::Vector3d> head;
    for (const BlobJoint& j : skeleton) {
      const Eigen::Vector3d offset(j.offset_from_parent_m[0], j.offset_from_parent_m[1], j.offset_from_parent_m[2]);
      head.push_back(j.parent >= 0 ? head[static_cast<size_t>(j.parent)] + offset : offset);
    }
    for (size_t b = 0; b < static_cast<size_t>(kVmcBoneCount); ++b) {
      const VmcBone& bone = kVmcBones[b];
      std::vector<std::string> names;
      for (const char* j : bone.joints)
        if (j != nullptr) names.push_back(j);
      joints.push_back(names);
      Eigen::Quaterniond c = Eigen::Quaterniond::Identity();
      if (bone.t_pose_side != 0) {
        const BlobJoint& last = skeleton[find(names.back())];
        Eigen::Vector3d rest(last.rest_bone_direction[0], last.rest_bone_direction[1], last.rest_bone_direction[2]);
        for (size_t child = 0; child < static_cast<size_t>(kVmcBoneCount); ++child)
          if (kVmcBones[child].parent == static_cast<int32_t>(b))
            rest = head[find(kVmcBones[child].head)] - head[find(bone.head)];
        c = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(bone.t_pose_side, 0, 0), rest.normalized());
      }
      turn.push_back(c);
    }
  }
  // Unity's x y z w of bone b for the pose of `line` (joints absent from the pose rest).
  Eigen::Vector4d unity(size_t b, const std::string& line) const {
    const int32_t parent = kVmcBones[b].parent;
    Eigen::Quaterniond q = parent >= 0 ? turn[static_cast<size_t>(parent)].conjugate() : Eigen::Quaterniond::Identity();
    for (const std::string& j : joints[b])
      if (line.find("{\"name\":\"" + j + "\"") != std::string::npos) q = q * json_joint(line, j);
    q = q * turn[b];
    return Eigen::Vector4d(q.x(), -q.y(), -q.z(), q.w());
  }
};

}  // namespace

TEST_SUITE("runtime vmc output") {
  TEST_CASE("every pose's bundle reaches an independent OSC decoder: bone names and quaternions as the JSON lines") {
    // Given a model on the MakeHuman skeleton and a short clip
    TempDir dir, frames;
    const BlobContents contents = makehuman_two_bar_model(120, 77);
    const std::string blob = dir.write("model.blob", write_blob(contents));
    constexpr int kPoses = 12;
    write_two_bar_frames(frames.path(), kPoses);
    LibloReceiver rx(kPoses);
    // When mocapd streams it over VMC
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--output",
                                        "vmc:127.0.0.1:" + std::to_string(rx.port())});
    REQUIRE_MESSAGE(r.exit_code == 0, r.err);
    const std::vector<std::string> lines = split_lines(r.out);
    REQUIRE(lines.size() == kPoses);  // the JSON lines stay on stdout
    const std::vector<OscBundle> bundles = rx.bundles();
    // Then liblo decodes one bundle per pose: OK, T, the root, then each bone with its rotation
    REQUIRE(bundles.size() == kPoses);
    const ExpectedBones expected(contents.joints);
    double worst = 0, last_time_s = -1;
    for (size_t i = 0; i < bundles.size(); ++i) {
      CAPTURE(i);
      const OscBundle& bundle = bundles[i];
      REQUIRE(bundle.size() == 3 + kVmcBoneCount);
      CHECK(bundle[0].address == "/VMC/Ext/OK");
      CHECK(bundle[0].types == "iii");
      CHECK(bundle[0].args == std::vector<std::string>{"1", "3", "0"});
      CHECK(bundle[1].address == "/VMC/Ext/T");
      CHECK(bundle[1].types == "f");
      CHECK(bundle[1].number(0) >= last_time_s);
      last_time_s = bundle[1].number(0);
      CHECK(bundle[2].address == "/VMC/Ext/Root/Pos");
      CHECK(bundle[2].types == "sfffffff");
      CHECK(bundle[2].args.at(0) == "root");
      for (size_t k = 1; k < 7; ++k) CHECK(bundle[2].number(k) == 0.0f);  // no root estimate: at rest
      CHECK(bundle[2].number(7) == 1.0f);
      for (size_t b = 0; b < static_cast<size_t>(kVmcBoneCount); ++b) {
        const OscMessage& m = bundle[3 + b];
        CAPTURE(m.args.at(0));
        CHECK(m.address == "/VMC/Ext/Bone/Pos");
        CHECK(m.types == "sfffffff");
        CHECK(m.args.at(0) == kVmcBones[b].name);
        const Eigen::Vector4d want = expected.unity(b, lines[i]);
        const Eigen::Vector4d got(m.number(4), m.number(5), m.number(6), m.number(7));
        // q and −q are one rotation
        worst = std::max(worst, std::min((got - want).cwiseAbs().maxCoeff(), (got + want).cwiseAbs().maxCoeff()));
      }
    }
    MESSAGE("largest difference of a VMC quaternion component from the JSON lines': " << worst);
    CHECK(worst < 1e-6);
    // And on a T-pose avatar, every arm bone then points where the rig's bone points (mirrored)
    double worst_direction = 0;
    for (size_t i = 0; i < bundles.size(); ++i) {
      std::vector<Eigen::Quaterniond> avatar(kVmcBoneCount), rig(kVmcBoneCount);
      for (size_t b = 0; b < static_cast<size_t>(kVmcBoneCount); ++b) {
        const OscMessage& m = bundles[i][3 + b];
        const Eigen::Quaterniond local(m.number(7), m.number(4), m.number(5), m.number(6));
        const int32_t parent = kVmcBones[b].parent;
        avatar[b] = parent >= 0 ? avatar[static_cast<size_t>(parent)] * local : local;
        Eigen::Quaterniond chain = Eigen::Quaterniond::Identity();
        for (const std::string& j : expected.joints[b])
          if (lines[i].find("{\"name\":\"" + j + "\"") != std::string::npos) chain = chain * json_joint(lines[i], j);
        rig[b] = parent >= 0 ? rig[static_cast<size_t>(parent)] * chain : chain;
        if (kVmcBones[b].t_pose_side == 0) continue;
        const Eigen::Vector3d rest = expected.turn[b] * Eigen::Vector3d(kVmcBones[b].t_pose_side, 0, 0);
        const Eigen::Vector3d ours = rig[b] * rest;
        const Eigen::Vector3d theirs = avatar[b] * Eigen::Vector3d(-kVmcBones[b].t_pose_side, 0, 0);
        worst_direction = std::max(worst_direction, (theirs - Eigen::Vector3d(-ours.x(), ours.y(), ours.z())).norm());
      }
    }
    CHECK(worst_direction < 1e-5);
    // The arms' bones are the ones that move, so they were compared with something
    CHECK(bundles[0][3 + 7].args[0] == "LeftUpperArm");
    CHECK(std::abs(bundles[0][3 + 7].number(7) - bundles.back()[3 + 7].number(7)) > 1e-3);
    CHECK(bundles[0][3 + 12].args[0] == "RightLowerArm");
    CHECK(std::abs(bundles[0][3 + 12].number(7) - bundles.back()[3 + 12].number(7)) > 1e-3);
    // And the Hips (the pelvis's centre, where the spine and the legs start) stand above the soles
    // by the rig's rest height over its lowest joint, the upper legs at its hip joints
    CHECK(bundles[0][3].args[0] == "Hips");
    CHECK(bundles[0][3].number(2) == doctest::Approx(0.07268 + 0.74479).epsilon(1e-5));
    CHECK(bundles[0][3 + 14].args[0] == "LeftUpperLeg");
    CHECK(bundles[0][3 + 14].number(1) == doctest::Approx(-0.11037).epsilon(1e-5));  // the left side is Unity's -x
    CHECK(bundles[0][3 + 14].number(2) == doctest::Approx(0.04862 - 0.07268).epsilon(1e-5));
  }

  TEST_CASE("each bundle is one datagram of the size mocapd announces at start-up") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(makehuman_two_bar_model(60, 5)));
    write_two_bar_frames(frames.path(), 3);
    UdpReceiver rx;
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--output",
                                        "vmc:127.0.0.1:" + std::to_string(rx.port())});
    REQUIRE_MESSAGE(r.exit_code == 0, r.err);
    const size_t at = r.err.find("-byte bundles");
    REQUIRE(at != std::string::npos);
    const size_t size = std::strtoul(r.err.c_str() + r.err.rfind('(', at) + 1, nullptr, 10);
    MESSAGE("VMC bundle: " << size << " bytes for " << kVmcBoneCount << " bones");
    for (int i = 0; i < 3; ++i) {
      const std::string d = rx.next();
      CHECK(d.size() == size);
      CHECK(d.compare(0, 8, std::string("#bundle\0", 8)) == 0);
      CHECK(d.size() % 4 == 0);
    }
  }

  TEST_CASE("a bad vmc destination is a one-line error naming the value") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(makehuman_two_bar_model(30, 5)));
    write_two_bar_frames(frames.path(), 1);
    for (const std::string bad : {"vmc:localhost", "vmc:127.0.0.1:0", "vmc::39539", "vmc:host:65536"}) {
      CAPTURE(bad);
      const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--output", bad});
      CHECK(r.exit_code == 2);
      CHECK(r.err == "mocapd: --output " + bad + ": expected vmc:HOST:PORT with PORT in 1..65535\n");
    }
    const ProcessResult host = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--output",
                                           "vmc:no-such-host.invalid:39539"});
    CHECK(host.exit_code == 1);
    CHECK(host.err.find("mocapd: output vmc:no-such-host.invalid:39539: cannot resolve: ") == 0);
    CHECK(split_lines(host.err).size() == 1);
  }

  TEST_CASE("a skeleton that is not the MakeHuman rig is refused at start-up, naming the missing joint") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(two_bar_model(30, 0.1, 1.5, 5)));
    write_two_bar_frames(frames.path(), 1);
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(), "--output",
                                        "vmc:127.0.0.1:39539"});
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("mocapd: output vmc:127.0.0.1:39539: the blob's skeleton has no joint ") == 0);
    CHECK(split_lines(r.err).size() == 1);
  }
}

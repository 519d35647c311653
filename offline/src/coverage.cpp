#include "mocap/offline/coverage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mocap/offline/evaluate.h"
#include "mocap/offline/pose_features.h"
#include "mocap/offline/report_file.h"
#include "mocap/offline/training_parts.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/error.h"
#include "mocap/sim/skeleton.h"
#include "mocap/statistics.h"

namespace mocap::offline {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

struct PartSpread {
  double p50 = 0, p95 = 0, max = 0;
};

PartSpread spread(const CoverageReport& r, int32_t part) {
  std::vector<double> v;
  for (const LimbCoverage& row : r.rows)
    if (row.part == part) v.push_back(row.nearest_deg);
  PartSpread s;
  if (v.empty()) return s;
  s.p50 = percentile(v.data(), static_cast<int32_t>(v.size()), 0.5);
  s.p95 = percentile(v.data(), static_cast<int32_t>(v.size()), 0.95);
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

}  // namespace

CoverageTraining coverage_training(const BlobView& blob) {
  const ModelView& mv = blob.model;
  if (mv.part_count == 0) throw sim::Error("coverage: the blob has no parts (part-knn)");
  CoverageTraining t;
  t.n = mv.n;
  t.pose_dim = mv.pose_dim;
  t.poses.assign(mv.training_poses, mv.training_poses + static_cast<size_t>(mv.n) * mv.pose_dim);
  for (int32_t j = 0; j < blob.joint_count; ++j)
    if (blob.joints[j].active) t.joints.push_back(blob.joints[j].name);
  t.parts.assign(mv.parts, mv.parts + mv.part_count);
  return t;
}

CoverageTraining coverage_training(const sim::Body& body, const sim::PoseSet& training) {
  std::vector<int32_t> active;
  for (const std::string& name : training.active_joints) active.push_back(body.skeleton.require(name, training.spec));
  const std::vector<TrainingPart> parts = side_parts(body, active);
  if (parts.empty()) throw sim::Error("coverage: the pose set '" + training.spec + "' moves joints of fewer than two sides");
  CoverageTraining t;
  t.n = static_cast<int32_t>(training.poses.size());
  t.pose_dim = 6 * static_cast<int32_t>(active.size());
  t.joints = training.active_joints;
  for (const sim::Pose& pose : training.poses) {
    const Eigen::VectorXd v = pose_vector(pose, active);
    for (Eigen::Index c = 0; c < v.size(); ++c) t.poses.push_back(static_cast<float>(v(c)));
  }
  for (const TrainingPart& part : parts) {
    BlobPart record{};
    record.first_joint = static_cast<uint32_t>(part.first_joint);
    record.joint_count = static_cast<uint32_t>(part.joint_count);
    t.parts.push_back(record);
  }
  return t;
}

CoverageReport limb_coverage(const CoverageTraining& training, const sim::Body& body, const sim::PoseSet& poses) {
  // The training side as a model view: all the nearest-pose search reads.
  ModelView mv{};
  mv.n = training.n;
  mv.pose_dim = training.pose_dim;
  mv.training_poses = training.poses.data();
  mv.parts = training.parts.data();
  mv.part_count = static_cast<int32_t>(training.parts.size());
  std::vector<int32_t> skeleton;
  std::vector<Eigen::Vector3d> rest;
  const std::vector<Eigen::Vector3d> heads = sim::rest_heads_m(body.skeleton);
  for (const std::string& name : training.joints) {
    const int32_t j = body.skeleton.require(name, "coverage: body " + body.source_path);
    skeleton.push_back(j);
    rest.push_back((body.rest_tail_m[static_cast<size_t>(j)] - heads[static_cast<size_t>(j)]).normalized());
  }
  const sim::PoseSet set = poses.active_joints == training.joints ? poses : sim::select_joints(poses, training.joints, body);
  TrainingSet test;  // poses only: all nearest_training_part_pose_error_deg reads
  test.n = static_cast<int32_t>(set.poses.size());
  test.poses.resize(test.n, mv.pose_dim);
  for (int32_t i = 0; i < test.n; ++i) test.poses.row(i) = pose_vector(set.poses[static_cast<size_t>(i)], skeleton).transpose();
  const std::vector<double> nearest = nearest_training_part_pose_error_deg(mv, test);
  const int32_t joints = static_cast<int32_t>(training.joints.size());

  CoverageReport out;
  for (const BlobPart& part : training.parts) out.part_names.push_back(training.joints[part.first_joint]);
  for (int32_t q = 0; q < test.n; ++q) {
    const sim::Pose& pose = set.poses[static_cast<size_t>(q)];
    for (int32_t p = 0; p < mv.part_count; ++p) {
      const int32_t first = static_cast<int32_t>(mv.parts[p].first_joint), count = static_cast<int32_t>(mv.parts[p].joint_count);
      LimbCoverage c;
      c.pose = q;
      c.part = p;
      for (int32_t j = first; j < first + count; ++j) c.nearest_deg += nearest[static_cast<size_t>(q * joints + j)] / count;
      const Eigen::Quaterniond upper = pose.local_rotation[static_cast<size_t>(skeleton[first])];
      const Eigen::Vector3d d = upper * rest[first];
      c.elevation_deg = std::asin(std::clamp(d.y(), -1.0, 1.0)) * kDegPerRad;
      c.azimuth_deg = std::atan2(d.x(), d.z()) * kDegPerRad;
      c.twist_deg = sim::twist_about(upper, rest[first]) * kDegPerRad;
      if (count >= 2) {
        // Both in the upper bone's frame: the bend is the angle between the bone and the one below.
        const Eigen::Vector3d child = pose.local_rotation[static_cast<size_t>(skeleton[first + 1])] * rest[first + 1];
        c.bend_deg = std::acos(std::clamp(rest[first].dot(child), -1.0, 1.0)) * kDegPerRad;
      }
      out.rows.push_back(c);
    }
  }
  return out;
}

std::string coverage_table(const CoverageReport& r) {
  std::string out = "  nearest training pose per limb (mean geodesic over its joints, deg):\n";
  char line[200];
  for (int32_t p = 0; p < static_cast<int32_t>(r.part_names.size()); ++p) {
    const PartSpread s = spread(r, p);
    std::snprintf(line, sizeof line, "    %-14s p50 %6.2f  p95 %6.2f  max %6.2f\n", r.part_names[static_cast<size_t>(p)].c_str(),
                  s.p50, s.p95, s.max);
    out += line;
  }
  return out;
}

std::string coverage_json(const CoverageReport& r) {
  std::string out = "{\"poses\": " + std::to_string(r.part_names.empty() ? 0 : r.rows.size() / r.part_names.size()) +
                    ", \"nearest_deg\": [";
  char buf[200];
  for (int32_t p = 0; p < static_cast<int32_t>(r.part_names.size()); ++p) {
    const PartSpread s = spread(r, p);
    std::snprintf(buf, sizeof buf, "%s{\"part\": \"%s\", \"p50\": %.6g, \"p95\": %.6g, \"max\": %.6g}", p ? ", " : "",
                  r.part_names[static_cast<size_t>(p)].c_str(), s.p50, s.p95, s.max);
    out += buf;
  }
  return out + "]}\n";
}

void write_coverage_csv(const CoverageReport& r, const std::string& path) {
  std::string text = "pose,part,nearest_deg,elevation_deg,azimuth_deg,twist_deg,bend_deg\n";
  char buf[200];
  for (const LimbCoverage& c : r.rows) {
    std::snprintf(buf, sizeof buf, "%d,%s,%.4f,%.3f,%.3f,%.3f,%.3f\n", c.pose, r.part_names[static_cast<size_t>(c.part)].c_str(),
                  c.nearest_deg, c.elevation_deg, c.azimuth_deg, c.twist_deg, c.bend_deg);
    text += buf;
  }
  write_report_file(path, text);
}

}  // namespace mocap::offline

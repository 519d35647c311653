// Skinning speed of the shipped body: median and p95 time of skin() over many random poses.
// Prints one JSON object. Usage: bench_skinning [iterations]
#include <mocap/sim/body.h>
#include <mocap/sim/skinning.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>

int main(int argc, char** argv) {
  using namespace mocap::sim;
  try {
    const int iterations = argc > 1 ? std::max(10, std::atoi(argv[1])) : 2000;
    const Body body = load_body(default_body_path());
    std::mt19937_64 random(7);
    std::uniform_real_distribution<double> angle(-0.6, 0.6);
    std::vector<Pose> poses(64, rest_pose(body.skeleton));
    for (Pose& pose : poses) {
      for (auto& q : pose.local_rotation) {
        q = Eigen::AngleAxisd(angle(random), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(angle(random), Eigen::Vector3d::UnitX());
      }
    }
    std::vector<Eigen::Vector3f> positions;
    skin(body, poses[0], positions);
    std::vector<double> times_us;
    double checksum = 0;
    for (int i = 0; i < iterations; ++i) {
      const auto start = std::chrono::steady_clock::now();
      skin(body, poses[static_cast<size_t>(i) % poses.size()], positions);
      const auto stop = std::chrono::steady_clock::now();
      times_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
      checksum += positions[static_cast<size_t>(i) % positions.size()].x();
    }
    std::sort(times_us.begin(), times_us.end());
    const auto at = [&](double q) { return times_us[static_cast<size_t>(q * static_cast<double>(times_us.size() - 1))]; };
    std::printf("{\"benchmark\": \"skinning\", \"vertices\": %d, \"joints\": %d, \"iterations\": %d, "
                "\"median_us\": %.1f, \"p95_us\": %.1f, \"min_us\": %.1f, \"checksum\": %.3f}\n",
                body.vertex_count(), body.skeleton.joint_count(), iterations, at(0.5), at(0.95), at(0.0), checksum);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_skinning: %s\n", e.what());
    return 1;
  }
}

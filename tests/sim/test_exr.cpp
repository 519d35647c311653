#include <doctest/doctest.h>
#include <mocap/sim/error.h>
#include <mocap/sim/exr.h>
#include <mocap/sim/rig.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <cstdio>
#include <filesystem>
#include <fstream>

using namespace mocap::sim;

namespace {

ExrFrame sample_frame(bool channels) {
  ExrFrame frame;
  frame.camera.name = "cam_1";
  frame.camera.width_px = 64;
  frame.camera.height_px = 48;
  frame.camera.intrinsics << 600, 0.5, 31.5, 0, 601, 23.5, 0, 0, 1;
  frame.camera.distortion = {-0.05, 0.15, -0.0001, 0.0006, 0.01};
  frame.camera.camera_from_world =
      Eigen::Translation3d(0.1, -0.2, 3.3) * Eigen::AngleAxisd(0.8, Eigen::Vector3d(0.2, 1, 0.1).normalized());
  frame.sequence = 1234;
  frame.timestamp_ns = 10283333333.0;
  frame.pose = {0.01f, -0.02f, 0.03f, 1, 0, 0, 0, 0.5f, 0.5f, 0.5f, 0.5f};
  frame.pose_joints = {"upperarm01.L", "lowerarm01.L"};
  CameraImage& image = frame.image;
  image.width_px = 64;
  image.height_px = 48;
  image.mask.assign(64 * 48, 0);
  for (int y = 10; y < 30; ++y) {
    for (int x = 20; x < 41; ++x) image.mask[static_cast<size_t>(y * 64 + x)] = 255;
  }
  if (channels) {
    frame.part_names = {"background", "torso", "arm"};
    image.depth_m.assign(64 * 48, 0.0f);
    image.part.assign(64 * 48, 0);
    for (size_t i = 0; i < image.mask.size(); ++i) {
      if (image.mask[i]) {
        image.depth_m[i] = 2.75f + 0.001f * static_cast<float>(i % 64);
        image.part[i] = i % 2 ? 1 : 2;
      }
    }
  }
  return frame;
}

std::string temp_path(const std::string& name) { return "/tmp/mocap_test_exr_" + name; }

}  // namespace

TEST_SUITE("exr") {
  TEST_CASE("an EXR frame round-trips its channels and header attributes") {
    for (bool channels : {false, true}) {
      const ExrFrame frame = sample_frame(channels);
      const std::string path = temp_path(channels ? "all.exr" : "mask.exr");
      write_exr(path, frame);
      CHECK_FALSE(std::filesystem::exists(path + ".partial"));
      const ExrFrame back = read_exr(path);
      CHECK(back.camera.name == "cam_1");
      CHECK(back.camera.width_px == 64);
      CHECK(back.camera.height_px == 48);
      CHECK((back.camera.intrinsics - frame.camera.intrinsics).norm() == 0.0);
      CHECK((back.camera.camera_from_world.matrix() - frame.camera.camera_from_world.matrix()).norm() == 0.0);
      for (size_t i = 0; i < 5; ++i) {
        CHECK(back.camera.distortion[i] == doctest::Approx(frame.camera.distortion[i]).epsilon(1e-6));
      }
      CHECK(back.sequence == 1234);
      CHECK(back.timestamp_ns == frame.timestamp_ns);
      CHECK(back.pose == frame.pose);
      CHECK(back.pose_joints == frame.pose_joints);
      CHECK(back.image.mask == frame.image.mask);
      CHECK(back.image.depth_m == frame.image.depth_m);
      CHECK(back.image.part == frame.image.part);
      CHECK(back.part_names == frame.part_names);
      std::remove(path.c_str());
    }
  }

  TEST_CASE("camera_from_world is stored in Imath's row-vector convention") {
    // A reader using Imath directly (p · M) must get the camera-frame point.
    const ExrFrame frame = sample_frame(false);
    const std::string path = temp_path("convention.exr");
    write_exr(path, frame);
    Imf::InputFile file(path.c_str());
    const Imath::M44d& m = file.header().typedAttribute<Imf::M44dAttribute>("camera_from_world").value();
    const Imath::M33d& k = file.header().typedAttribute<Imf::M33dAttribute>("intrinsics").value();
    const Eigen::Vector3d p(0.3, 1.1, -0.4);
    const Eigen::Vector3d expected = frame.camera.camera_from_world * p;
    Imath::V3d q;
    m.multVecMatrix(Imath::V3d(p.x(), p.y(), p.z()), q);
    CHECK((Eigen::Vector3d(q.x, q.y, q.z) - expected).norm() < 1e-12);
    // K the same way: (x, y, 1) · M = (u, v, 1) for a point on the z = 1 plane.
    const Imath::V3d uv = Imath::V3d(0.1, -0.05, 1.0) * k;
    CHECK(uv.x == doctest::Approx(600 * 0.1 + 0.5 * -0.05 + 31.5).epsilon(1e-12));
    CHECK(uv.y == doctest::Approx(601 * -0.05 + 23.5).epsilon(1e-12));
    std::remove(path.c_str());
  }

  TEST_CASE("a truncated, a foreign and a missing EXR are rejected with the file's name") {
    const std::string path = temp_path("truncated.exr");
    write_exr(path, sample_frame(true));
    const auto size = std::filesystem::file_size(path);
    std::filesystem::resize_file(path, size / 2);
    CHECK_THROWS_WITH_AS(read_exr(path), doctest::Contains((path + ": ").c_str()), Error);
    std::filesystem::resize_file(path, 20);
    CHECK_THROWS_WITH_AS(read_exr(path), doctest::Contains((path + ": ").c_str()), Error);
    std::remove(path.c_str());

    const std::string text_path = temp_path("text.exr");
    std::ofstream(text_path) << "this is not an OpenEXR file\n";
    CHECK_THROWS_WITH_AS(read_exr(text_path), doctest::Contains((text_path + ": cannot read EXR").c_str()), Error);
    std::remove(text_path.c_str());

    CHECK_THROWS_WITH_AS(read_exr("/nonexistent/frame.exr"), doctest::Contains("/nonexistent/frame.exr: cannot open"), Error);
  }

  TEST_CASE("an EXR from another tool, without our header attributes, is refused by name") {
    const std::string path = temp_path("foreign.exr");
    {
      Imf::Header header(8, 4);
      header.channels().insert("mask", Imf::Channel(Imf::FLOAT));
      std::vector<float> pixels(32, 1.0f);
      Imf::FrameBuffer buffer;
      buffer.insert("mask", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data()), sizeof(float), 8 * sizeof(float)));
      Imf::OutputFile file(path.c_str(), header);
      file.setFrameBuffer(buffer);
      file.writePixels(4);
    }
    CHECK_THROWS_WITH_AS(read_exr(path), doctest::Contains((path + ": missing or mistyped header attribute 'camera_name'").c_str()), Error);
    std::remove(path.c_str());
  }

  TEST_CASE("a write into a missing directory fails cleanly and leaves no partial file") {
    const std::string path = temp_path("missing_dir/x.exr");
    CHECK_THROWS_WITH_AS(write_exr(path, sample_frame(false)), doctest::Contains((path + ": cannot write EXR").c_str()), Error);
    CHECK_FALSE(std::filesystem::exists(path + ".partial"));
    CHECK_FALSE(std::filesystem::exists(path));
  }

  TEST_CASE("a frame whose buffers do not match its size is not written") {
    ExrFrame frame = sample_frame(false);
    frame.image.mask.pop_back();
    const std::string path = temp_path("mismatch.exr");
    CHECK_THROWS_WITH_AS(write_exr(path, frame), doctest::Contains((path + ": image buffers").c_str()), Error);
    CHECK_FALSE(std::filesystem::exists(path));
  }
}

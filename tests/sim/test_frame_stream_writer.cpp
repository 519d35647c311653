#include <doctest/doctest.h>
#include <mocap/frame_stream.h>
#include <mocap/sim/error.h>
#include <mocap/sim/frame_stream_writer.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace mocap::sim;

namespace {

Camera camera_of(int32_t w, int32_t h) {
  Camera camera;
  camera.width_px = w;
  camera.height_px = h;
  return camera;
}

CameraImage image_of(int32_t w, int32_t h, uint8_t value) {
  CameraImage image;
  image.width_px = w;
  image.height_px = h;
  image.mask.assign(static_cast<size_t>(w * h), value);
  return image;
}

}  // namespace

TEST_SUITE("frame stream writer") {
  TEST_CASE("the stream file holds the header and records of frame_stream.h") {
    const std::string path = "/tmp/mocap_test_stream.bin";
    {
      FrameStreamWriter writer(path, {camera_of(8, 4), camera_of(6, 2)});
      writer.write(5, 1000, {1.5f, -2.0f, 0.25f}, {image_of(8, 4, 255), image_of(6, 2, 0)});
      writer.write(6, 2000, {}, {image_of(8, 4, 0), image_of(6, 2, 255)});
      CHECK_FALSE(std::filesystem::exists(path));  // still partial
      writer.finish();
      CHECK(writer.records_written() == 2);
    }
    std::ifstream in(path, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t record1 = 24 + 3 * 4 + 32 + 12, record2 = 24 + 32 + 12;
    REQUIRE(bytes.size() == 32 + record1 + record2);
    mocap::FrameStreamHeader header;
    std::memcpy(&header, bytes.data(), sizeof header);
    CHECK(std::memcmp(header.magic, mocap::kFrameStreamMagic, 8) == 0);
    CHECK(header.version == mocap::kFrameStreamVersion);
    CHECK(header.camera_count == 2);
    CHECK(header.width[0] == 8);
    CHECK(header.height[0] == 4);
    CHECK(header.width[1] == 6);
    CHECK(header.height[1] == 2);
    CHECK(header.width[2] == 0);
    mocap::FrameSetRecordHeader record;
    std::memcpy(&record, bytes.data() + 32, sizeof record);
    CHECK(std::memcmp(record.magic, mocap::kFrameSetMagic, 4) == 0);
    CHECK(record.pose_floats == 3);
    CHECK(record.sequence == 5);
    CHECK(record.timestamp_ns == 1000);
    float pose[3];
    std::memcpy(pose, bytes.data() + 32 + 24, sizeof pose);
    CHECK(pose[1] == -2.0f);
    CHECK(static_cast<uint8_t>(bytes[32 + 24 + 12]) == 255);
    CHECK(static_cast<uint8_t>(bytes[32 + 24 + 12 + 32]) == 0);
    std::memcpy(&record, bytes.data() + 32 + record1, sizeof record);
    CHECK(record.sequence == 6);
    CHECK(record.pose_floats == 0);
    std::remove(path.c_str());
  }

  TEST_CASE("an unfinished stream file is removed and a mismatched image is refused") {
    const std::string path = "/tmp/mocap_test_stream_unfinished.bin";
    {
      FrameStreamWriter writer(path, {camera_of(8, 4)});
      CHECK_THROWS_WITH_AS(writer.write(0, 0, {}, {image_of(7, 4, 0)}), doctest::Contains("does not match"), Error);
    }
    CHECK_FALSE(std::filesystem::exists(path));
    CHECK_FALSE(std::filesystem::exists(path + ".partial"));
    CHECK_THROWS_AS(FrameStreamWriter(path, std::vector<Camera>(5, camera_of(8, 4))), Error);
  }

  TEST_CASE("pose floats hold the root translation and the joints' quaternions") {
    Pose pose;
    pose.root_translation_m = Eigen::Vector3d(0.1, 0.2, 0.3);
    pose.local_rotation.assign(3, Eigen::Quaterniond::Identity());
    pose.local_rotation[2] = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
    const std::vector<float> floats = pose_floats(pose, {2});
    REQUIRE(floats.size() == 7);
    CHECK(floats[0] == 0.1f);
    CHECK(floats[3] == doctest::Approx(std::sqrt(0.5)));
    CHECK(floats[6] == doctest::Approx(std::sqrt(0.5)));
    CHECK_THROWS_AS(pose_floats(pose, {3}), Error);
  }
}

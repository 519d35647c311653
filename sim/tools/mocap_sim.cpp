// mocap-sim: render silhouettes of the skinned body in a camera rig, for a pose set, to EXR files,
// a frame stream and/or a PNG. Thin: parsing here, everything else in the mocap_sim library.
#include <mocap/sim/body.h>
#include <mocap/sim/body_shape.h>
#include <mocap/sim/error.h>
#include <mocap/sim/exr.h>
#include <mocap/sim/frame_stream_writer.h>
#include <mocap/sim/noise.h>
#include <mocap/sim/placement.h>
#include <mocap/sim/pose_set.h>
#include <mocap/sim/renderer.h>
#include <mocap/sim/rig.h>
#include <mocap/sim/skinning.h>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>

namespace {

using namespace mocap::sim;

// The cameras' silhouettes side by side (camera order), separated by a 4 px grey bar.
void write_png(const std::string& path, const std::vector<CameraImage>& images) {
  constexpr int32_t kGap = 4;
  int32_t width = 0, height = 0;
  for (const CameraImage& image : images) {
    width += image.width_px + (width ? kGap : 0);
    height = std::max(height, image.height_px);
  }
  std::vector<uint8_t> pixels(static_cast<size_t>(width) * static_cast<size_t>(height), 128);
  int32_t x0 = 0;
  for (const CameraImage& image : images) {
    for (int32_t y = 0; y < image.height_px; ++y) {
      for (int32_t x = 0; x < image.width_px; ++x) {
        pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x0 + x)] =
            image.mask[static_cast<size_t>(y) * static_cast<size_t>(image.width_px) + static_cast<size_t>(x)] ? 255 : 0;
      }
    }
    x0 += image.width_px + kGap;
  }
  const std::string partial = path + ".partial";
  if (!stbi_write_png(partial.c_str(), width, height, 1, pixels.data(), width)) {
    std::remove(partial.c_str());
    throw error_at(path, 0, "cannot write PNG");
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    throw error_at(path, 0, "cannot rename the PNG into place");
  }
}

Eigen::Vector3d vector3(const std::vector<double>& values) { return {values[0], values[1], values[2]}; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "mocap-sim: renders binary silhouettes of the skinned body, posed by a pose set, in every camera "
      "of a rig (Embree ray casting, lens distortion applied). Writes one EXR per frame and camera "
      "(OUT/frame_NNNNNN_camC.exr: mask, optional depth and part id, pose and camera in the header), "
      "a binary frame stream for mocapd, and/or a side-by-side PNG."};
  std::string rig_path, body_path = default_body_path(), poses, out_dir, stream_path, png_path, noise_text, rig_unit = "auto",
              placement_text, body_shape_text;
  std::vector<double> actor_position{0, 0, 0}, up{0, 1, 0}, facing;
  bool depth = false, parts = false, quiet = false;
  int32_t threads = 0, png_frame = 0, frame_limit = 0;
  app.add_option("--rig", rig_path, "calibration.toml (aniposelib / Pose2Sim format)")->required();
  app.add_option("--rig-unit", rig_unit,
                 "unit of the rig's translations: auto ([metadata] unit, else Pose2Sim = m, aniposelib = mm), m or mm")
      ->capture_default_str();
  app.add_option("--actor-position", actor_position, "where the actor stands in the rig's world, X,Y,Z in metres")
      ->expected(3)->delimiter(',')->capture_default_str();
  app.add_option("--up", up, "the up direction in the rig's world, X,Y,Z")->expected(3)->delimiter(',')->capture_default_str();
  app.add_option("--facing", facing,
                 "the direction the actor faces in the rig's world, X,Y,Z (default: towards the cameras)")
      ->expected(3)->delimiter(',');
  app.add_option("--body", body_path, "skinned glTF 2.0 body")->capture_default_str();
  app.add_option("--body-shape", body_shape_text,
                 "the actor's build: height=1.04,arms=0.97,legs=1,shoulders=1.02,girth=1.1 (scale factors in "
                 "0.7..1.4, missing ones 1) or FILE.json (mocap-fit-actor writes it); default the shipped body");
  app.add_option("--poses", poses, "pose set: " + pose_set_kind_names())->required();
  app.add_option("--frames", frame_limit, "render only the first N poses of the set (0 = all)")->capture_default_str();
  app.add_option("--out", out_dir, "directory for the EXR files (created if missing)");
  app.add_flag("--depth", depth, "add a depth channel to the EXR files (camera z, metres)");
  app.add_flag("--parts", parts, "add a body-part id channel to the EXR files");
  app.add_option("--noise", noise_text,
                 "noise models, e.g. flips=0.05,erode=2,dilate=1,blobs=3,blob_radius=10,holes=3,hole_radius=4,speckle=10,"
                 "speckle_radius=1,outline_flips=0.05,outline_px=2,jitter_deg=0.5,jitter_mm=5,seed=7 "
                 "(image noise on the mask only; jitter moves the rendering cameras, the headers keep the rig's)");
  app.add_option("--placement", placement_text,
                 "where the actor stands and faces in the capture area: x=0.2,z=-0.1,yaw=15 (metres, metres, degrees; "
                 "every pose) or area=1,yaw=30,seed=3 (per pose, uniform in +-area/2 and +-yaw around the centre spot); "
                 "default none (the centre, facing +Z)");
  app.add_option("--stream", stream_path, "write the binary frame stream (frame_stream.h) to FILE, or - for stdout");
  app.add_option("--png", png_path, "write the silhouettes of one frame side by side to FILE.png");
  app.add_option("--png-frame", png_frame, "the frame for --png")->capture_default_str();
  app.add_option("--threads", threads, "render threads (0 = all cores)")->capture_default_str();
  std::string rendered_rig_path;
  app.add_option("--rendered-rig", rendered_rig_path, "write the cameras the frames were rendered with (after --noise "
                                                      "jitter_deg / jitter_mm) as a calibration file like --rig");
  app.add_flag("--quiet", quiet, "no progress line");
  CLI11_PARSE(app, argc, argv);

  try {
    if (out_dir.empty() && stream_path.empty() && png_path.empty()) {
      throw Error("nothing to write: give --out DIR, --stream FILE|- and/or --png FILE");
    }
    RigPlacement placement;
    placement.actor_position_world = vector3(actor_position);
    placement.up_world = vector3(up);
    if (!facing.empty()) placement.facing_world = vector3(facing);
    // Cheap checks first, so a typo fails before the body is loaded and the poses are built.
    const NoiseSpec noise = parse_noise_spec(noise_text);
    const PlacementSpec placement_spec = parse_placement(placement_text);
    const BodyShape body_shape = parse_body_shape(body_shape_text);
    const Rig rig = load_rig(rig_path, placement, parse_rig_unit(rig_unit));
    const Body body = shape_body(load_body(body_path), body_shape);
    PoseSet pose_set = make_pose_set(poses, body);
    apply_placement(placement_spec, body, pose_set);
    std::vector<int32_t> active;
    for (const std::string& name : pose_set.active_joints) active.push_back(body.skeleton.require(name, poses));

    int32_t frame_count = static_cast<int32_t>(pose_set.poses.size());
    if (frame_limit < 0) throw Error("--frames must not be negative");
    if (frame_limit > 0) frame_count = std::min(frame_count, frame_limit);
    if (frame_count == 0) throw Error("pose set '" + poses + "' is empty");
    if (!png_path.empty() && (png_frame < 0 || png_frame >= frame_count)) {
      throw Error("--png-frame " + std::to_string(png_frame) + " is outside 0.." + std::to_string(frame_count - 1));
    }
    // Calibration error: the rendering cameras are jittered once per run; headers and stream keep
    // the rig's cameras, which is what a system calibrated with error would believe.
    Rig render_rig = rig;
    if (noise.jitter_rotation_deg > 0 || noise.jitter_translation_mm > 0) {
      for (size_t c = 0; c < render_rig.cameras.size(); ++c) {
        std::mt19937_64 rng = noise_rng(noise.seed, ~uint64_t{0}, c);
        render_rig.cameras[c] = jitter_camera(rig.cameras[c], noise.jitter_rotation_deg, noise.jitter_translation_mm, rng);
      }
    }
    if (!rendered_rig_path.empty()) {
      std::ofstream file(rendered_rig_path);
      file << rig_file_with_poses(rig, render_rig.cameras);
      if (!file) throw error_at(rendered_rig_path, 0, "cannot write the rendered rig");
    }
    if (!out_dir.empty()) {
      std::error_code error;
      std::filesystem::create_directories(out_dir, error);
      if (error) throw error_at(out_dir, 0, "cannot create output directory: " + error.message());
    }
    std::unique_ptr<FrameStreamWriter> stream;
    if (!stream_path.empty()) stream = std::make_unique<FrameStreamWriter>(stream_path, rig.cameras);
    const double frame_time_s = pose_set.frame_time_s > 0 ? pose_set.frame_time_s : 1.0 / 30.0;
    const auto timestamp_ns = [&](int32_t frame) { return static_cast<uint64_t>(frame * frame_time_s * 1e9 + 0.5); };

    RenderOptions options;
    options.depth = depth;
    options.parts = parts;
    std::vector<CameraImage> png_images;
    std::mutex png_mutex;
    const PositionsFn positions = [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
      skin(body, pose_set.poses[static_cast<size_t>(frame)], out);
    };
    const FrameFn any_order = [&](int32_t frame, std::vector<CameraImage>& images) {
      if (noise.any_image_noise()) {
        for (size_t c = 0; c < images.size(); ++c) {
          std::mt19937_64 rng = noise_rng(noise.seed, static_cast<uint64_t>(frame), c);
          apply_image_noise(noise, images[c].mask, images[c].width_px, images[c].height_px, rng);
        }
      }
      if (!out_dir.empty()) {
        const std::vector<float> pose = pose_floats(pose_set.poses[static_cast<size_t>(frame)], active);
        for (size_t c = 0; c < images.size(); ++c) {
          ExrFrame exr;
          exr.camera = rig.cameras[c];
          exr.sequence = frame;
          exr.timestamp_ns = static_cast<double>(timestamp_ns(frame));
          exr.pose = pose;
          exr.pose_joints = pose_set.active_joints;
          if (parts) exr.part_names = body.part_names;
          exr.image = images[c];
          write_exr(exr_frame_path(out_dir, frame, c), exr);
        }
      }
      if (!png_path.empty() && frame == png_frame) {
        std::lock_guard<std::mutex> lock(png_mutex);
        png_images = images;
      }
    };
    FrameFn in_order;
    if (stream) {
      in_order = [&](int32_t frame, std::vector<CameraImage>& images) {
        stream->write(static_cast<uint64_t>(frame), timestamp_ns(frame),
                      pose_floats(pose_set.poses[static_cast<size_t>(frame)], active), images);
      };
    }
    RenderRunOptions run;
    run.threads = threads;
    run.progress = !quiet;
    run.label = "mocap-sim";
    const double wall_s = render_frames(render_rig, body.triangles, static_cast<uint32_t>(body.vertex_count()),
                                        body.triangle_part, options, frame_count, positions, any_order, in_order, run);
    if (stream) stream->finish();
    if (!png_path.empty()) write_png(png_path, png_images);

    // With the stream on stdout, the report goes to stderr so the stream stays clean.
    std::ostream& report = stream_path == "-" ? std::cerr : std::cout;
    report << "mocap-sim: rendered " << frame_count << " poses x " << rig.cameras.size() << " cameras in " << wall_s
           << " s\n";
    if (!out_dir.empty()) {
      report << "  EXR files: " << exr_frame_path(out_dir, 0, 0) << " .. " << exr_frame_path(out_dir, frame_count - 1, rig.cameras.size() - 1)
             << "\n";
    }
    if (stream && stream_path != "-") report << "  frame stream: " << stream_path << "\n";
    if (!png_path.empty()) report << "  PNG (frame " << png_frame << "): " << png_path << "\n";
  } catch (const std::exception& e) {
    std::cerr << "mocap-sim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

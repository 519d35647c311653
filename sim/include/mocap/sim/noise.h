// Seeded noise models for robustness studies: what real segmentation and calibration get wrong.
//
// Every model draws from a std::mt19937_64 the caller seeds; noise_rng() derives the generator for
// one (seed, frame, camera) so that a multi-threaded run gives the same images as a serial one.
#pragma once
#include <mocap/sim/camera.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace mocap::sim {

struct NoiseSpec {
  double flip_fraction = 0;         ///< flips=F: each pixel flipped independently with probability F
  int32_t erode_px = 0;             ///< erode=R: person pixels within R px (Euclidean) of background removed
  int32_t dilate_px = 0;            ///< dilate=R: background pixels within R px of the person added
  int32_t blob_count = 0;           ///< blobs=N: N discs or rectangles cut out of the person
  double blob_radius_px = 12;       ///< blob_radius=PX: largest blob half-size (each is 0.5–1× of it)
  int32_t hole_count = 0;           ///< holes=N: N discs cleared wholly inside the person (never touching its outline)
  double hole_radius_px = 4;        ///< hole_radius=PX: largest hole radius (each is 0.5–1× of it)
  int32_t speckle_count = 0;        ///< speckle=N: N false-person discs on background pixels anywhere in the frame
  double speckle_radius_px = 1;     ///< speckle_radius=PX: speck radius (a 1 px radius is a 5-pixel cross)
  double outline_flip_fraction = 0; ///< outline_flips=F: pixels of the outline band flipped with probability F
  int32_t outline_px = 2;           ///< outline_px=W: the band, pixels within W px (Euclidean) of the other side
  double jitter_rotation_deg = 0;   ///< jitter_deg=A: every camera rotated by A° about a random axis
  double jitter_translation_mm = 0; ///< jitter_mm=T: every camera moved by T mm in a random direction
  uint64_t seed = 1;                ///< seed=S

  bool any_image_noise() const {
    return flip_fraction > 0 || erode_px > 0 || dilate_px > 0 || blob_count > 0 || hole_count > 0 || speckle_count > 0 ||
           outline_flip_fraction > 0;
  }
};

/// Parses "flips=0.05,erode=2,dilate=1,blobs=3,blob_radius=10,holes=3,hole_radius=4,speckle=10,
/// speckle_radius=1,outline_flips=0.05,outline_px=2,jitter_deg=0.5,jitter_mm=5,seed=7" (any subset,
/// any order; "" or "none" = no noise). Throws Error "noise 'TEXT': what".
NoiseSpec parse_noise_spec(const std::string& text);

/// The generator for one frame and camera of a run seeded with `seed`.
std::mt19937_64 noise_rng(uint64_t seed, uint64_t frame, uint64_t camera);

/// Flips each pixel of `mask` (0/255) independently with probability `fraction`.
void flip_pixels(std::vector<uint8_t>& mask, double fraction, std::mt19937_64& rng);
/// Morphological erosion / dilation with a disc of radius `radius_px` (Euclidean, pixel centres).
void erode(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t radius_px);
void dilate(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t radius_px);
/// Clears `count` blobs, each a disc or an axis-aligned rectangle (even odds) centred on a random
/// person pixel, half-size uniform in [0.5, 1] × `radius_px`. Does nothing on an empty mask.
void remove_blobs(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t count, double radius_px,
                  std::mt19937_64& rng);
/// Clears up to `count` holes: discs of radius uniform in [0.5, 1] × `radius_px` whose every pixel,
/// and every pixel next to it, is a person pixel of the mask as given (the hole never opens onto
/// the outline: a segmenter's hole where the clothing matches the background). A centre is drawn
/// among the person pixels up to 32 times per hole; a hole that finds no room is skipped.
void punch_holes(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t count, double radius_px,
                 std::mt19937_64& rng);
/// Sets `count` discs of radius `radius_px` centred on background pixels drawn uniformly over the
/// whole frame: isolated false-person specks. Does nothing on a mask without background.
void add_speckle(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t count, double radius_px,
                 std::mt19937_64& rng);
/// Flips with probability `fraction` each pixel within `band_px` px (Euclidean) of a pixel of the
/// other side: person pixels near the background and background pixels near the person.
void flip_outline(std::vector<uint8_t>& mask, int32_t width, int32_t height, double fraction, int32_t band_px,
                  std::mt19937_64& rng);
/// Applies the spec's image models in the order blobs, holes, erode, dilate, outline flips, flips,
/// speckle.
void apply_image_noise(const NoiseSpec& spec, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                       std::mt19937_64& rng);

/// Returns `camera` with camera_from_world perturbed in the camera frame by a rotation of exactly
/// `rotation_deg` about a uniformly random axis and a translation of exactly `translation_mm` in a
/// uniformly random direction: a calibration error of known size.
Camera jitter_camera(const Camera& camera, double rotation_deg, double translation_mm, std::mt19937_64& rng);

}  // namespace mocap::sim

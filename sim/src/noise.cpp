#include <mocap/sim/error.h>
#include <mocap/sim/key_numbers.h>
#include <mocap/sim/noise.h>

#include <algorithm>
#include <cmath>

namespace mocap::sim {
namespace {

Eigen::Vector3d random_unit_vector(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (;;) {
    const Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
    if (v.norm() > 1e-9) return v.normalized();
  }
}

// Disc offsets (dx, dy) with dx² + dy² <= r², excluding the centre.
std::vector<std::pair<int32_t, int32_t>> disc_offsets(int32_t radius_px) {
  std::vector<std::pair<int32_t, int32_t>> offsets;
  for (int32_t dy = -radius_px; dy <= radius_px; ++dy) {
    for (int32_t dx = -radius_px; dx <= radius_px; ++dx) {
      if ((dx || dy) && dx * dx + dy * dy <= radius_px * radius_px) offsets.emplace_back(dx, dy);
    }
  }
  return offsets;
}

// Sets every pixel within `radius_px` of a pixel whose value is `source` (and that is itself not
// `source`) to `source`: dilation of `source`, i.e. dilation of 255 or erosion of 255 (= dilation of 0).
void check_size(const std::vector<uint8_t>& mask, int32_t width, int32_t height) {
  if (mask.size() != static_cast<size_t>(width) * static_cast<size_t>(height)) {
    throw Error("noise: mask size does not match " + std::to_string(width) + "x" + std::to_string(height));
  }
}

// Indices of the person pixels (or of the background ones).
std::vector<size_t> pixels_equal_to(const std::vector<uint8_t>& mask, bool person) {
  std::vector<size_t> out;
  for (size_t i = 0; i < mask.size(); ++i)
    if ((mask[i] != 0) == person) out.push_back(i);
  return out;
}

// Calls f(index) for every pixel of the image within `radius` (Euclidean, pixel centres) of (cx, cy).
template <class F>
void for_disc(int32_t width, int32_t height, int32_t cx, int32_t cy, double radius, F&& f) {
  const int32_t reach = static_cast<int32_t>(std::floor(radius));
  for (int32_t y = std::max(0, cy - reach); y <= std::min(height - 1, cy + reach); ++y)
    for (int32_t x = std::max(0, cx - reach); x <= std::min(width - 1, cx + reach); ++x) {
      const double dx = x - cx, dy = y - cy;
      if (dx * dx + dy * dy <= radius * radius) f(static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x));
    }
}

void set_disc(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t cx, int32_t cy, double radius,
              uint8_t value) {
  for_disc(width, height, cx, cy, radius, [&](size_t i) { mask[i] = value; });
}

// Whether the disc lies inside the image and every pixel of it is `value` (nonzero = person).
bool disc_all(const std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t cx, int32_t cy, double radius,
              uint8_t value) {
  const int32_t reach = static_cast<int32_t>(std::floor(radius));
  if (cx - reach < 0 || cy - reach < 0 || cx + reach >= width || cy + reach >= height) return false;
  bool all = true;
  for_disc(width, height, cx, cy, radius, [&](size_t i) { all = all && (mask[i] != 0) == (value != 0); });
  return all;
}

void grow(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t radius_px, uint8_t source) {
  if (radius_px <= 0) return;
  check_size(mask, width, height);
  const auto offsets = disc_offsets(radius_px);
  const std::vector<uint8_t> in = mask;
  const auto is_source = [&](int32_t x, int32_t y) {
    // Outside the image counts as background: erosion eats silhouettes that touch the border.
    if (x < 0 || y < 0 || x >= width || y >= height) return source == 0;
    return (in[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)] != 0) == (source != 0);
  };
  // Only pixels within radius_px of the person's bounding box can change either way.
  int32_t x0 = width, y0 = height, x1 = -1, y1 = -1;
  for (int32_t y = 0; y < height; ++y) {
    for (int32_t x = 0; x < width; ++x) {
      if (in[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)]) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
  }
  if (x1 < 0) return;
  for (int32_t y = std::max(0, y0 - radius_px); y <= std::min(height - 1, y1 + radius_px); ++y) {
    for (int32_t x = std::max(0, x0 - radius_px); x <= std::min(width - 1, x1 + radius_px); ++x) {
      if (is_source(x, y)) continue;
      bool near = false;
      for (const auto& [dx, dy] : offsets) {
        if (is_source(x + dx, y + dy)) {
          near = true;
          break;
        }
      }
      if (near) mask[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)] = source;
    }
  }
}

}  // namespace

NoiseSpec parse_noise_spec(const std::string& text) {
  NoiseSpec spec;
  if (text.empty() || text == "none") return spec;
  const auto fail = [&](const std::string& what) { return Error("noise '" + text + "': " + what); };
  for (const KeyNumber& item : parse_key_numbers(text, "noise")) {
    const std::string& key = item.key;
    const double number = item.number;
    const auto whole = [&](double lo) {
      if (number < lo || number != std::floor(number) || number > 1e9) {
        throw fail("'" + key + "' needs a whole number >= " + std::to_string(static_cast<int>(lo)));
      }
      return number;
    };
    if (key == "flips") {
      if (!(number >= 0 && number <= 1)) throw fail("'flips' is a fraction in [0, 1]");
      spec.flip_fraction = number;
    } else if (key == "erode") {
      spec.erode_px = static_cast<int32_t>(whole(0));
    } else if (key == "dilate") {
      spec.dilate_px = static_cast<int32_t>(whole(0));
    } else if (key == "blobs") {
      spec.blob_count = static_cast<int32_t>(whole(0));
    } else if (key == "blob_radius") {
      if (!(number > 0)) throw fail("'blob_radius' must be > 0");
      spec.blob_radius_px = number;
    } else if (key == "holes") {
      spec.hole_count = static_cast<int32_t>(whole(0));
    } else if (key == "hole_radius") {
      if (!(number >= 1 && number <= 1e4)) throw fail("'hole_radius' is in [1, 10000] px");
      spec.hole_radius_px = number;
    } else if (key == "speckle") {
      spec.speckle_count = static_cast<int32_t>(whole(0));
    } else if (key == "speckle_radius") {
      if (!(number >= 0 && number <= 1e4)) throw fail("'speckle_radius' is in [0, 10000] px");
      spec.speckle_radius_px = number;
    } else if (key == "outline_flips") {
      if (!(number >= 0 && number <= 1)) throw fail("'outline_flips' is a fraction in [0, 1]");
      spec.outline_flip_fraction = number;
    } else if (key == "outline_px") {
      spec.outline_px = static_cast<int32_t>(whole(1));
    } else if (key == "jitter_deg") {
      if (!(number >= 0 && number <= 180)) throw fail("'jitter_deg' is in [0, 180]");
      spec.jitter_rotation_deg = number;
    } else if (key == "jitter_mm") {
      if (!(number >= 0 && std::isfinite(number))) throw fail("'jitter_mm' must be >= 0");
      spec.jitter_translation_mm = number;
    } else if (key == "seed") {
      spec.seed = static_cast<uint64_t>(whole(0));
    } else {
      throw fail("unknown key '" + key + "' (flips, erode, dilate, blobs, blob_radius, holes, hole_radius, speckle, speckle_radius, "
                 "outline_flips, outline_px, jitter_deg, jitter_mm, seed)");
    }
  }
  return spec;
}

std::mt19937_64 noise_rng(uint64_t seed, uint64_t frame, uint64_t camera) {
  std::seed_seq sequence{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(frame),
                         static_cast<uint32_t>(frame >> 32), static_cast<uint32_t>(camera)};
  return std::mt19937_64(sequence);
}

void flip_pixels(std::vector<uint8_t>& mask, double fraction, std::mt19937_64& rng) {
  if (!(fraction > 0)) return;
  if (fraction >= 1) {
    for (uint8_t& p : mask) p = p ? 0 : 255;
    return;
  }
  // Gaps between independent flips are geometric: one draw per flipped pixel, not per pixel.
  std::geometric_distribution<size_t> gap(fraction);
  for (size_t i = gap(rng); i < mask.size(); i += gap(rng) + 1) mask[i] = mask[i] ? 0 : 255;
}

void erode(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t radius_px) {
  grow(mask, width, height, radius_px, 0);
}

void dilate(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t radius_px) {
  grow(mask, width, height, radius_px, 255);
}

void remove_blobs(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t count, double radius_px,
                  std::mt19937_64& rng) {
  const std::vector<size_t> person = pixels_equal_to(mask, true);
  if (person.empty()) return;
  std::uniform_int_distribution<size_t> pick(0, person.size() - 1);
  std::uniform_real_distribution<double> scale(0.5, 1.0);
  std::bernoulli_distribution disc(0.5);
  for (int32_t b = 0; b < count; ++b) {
    const size_t centre = person[pick(rng)];
    const int32_t cx = static_cast<int32_t>(centre % static_cast<size_t>(width));
    const int32_t cy = static_cast<int32_t>(centre / static_cast<size_t>(width));
    const bool is_disc = disc(rng);
    const double rx = radius_px * scale(rng);
    const double ry = is_disc ? rx : radius_px * scale(rng);
    const int32_t reach_x = static_cast<int32_t>(std::ceil(rx)), reach_y = static_cast<int32_t>(std::ceil(ry));
    for (int32_t y = std::max(0, cy - reach_y); y <= std::min(height - 1, cy + reach_y); ++y) {
      for (int32_t x = std::max(0, cx - reach_x); x <= std::min(width - 1, cx + reach_x); ++x) {
        const double dx = x - cx, dy = y - cy;
        const bool inside = is_disc ? dx * dx + dy * dy <= rx * rx : std::abs(dx) <= rx && std::abs(dy) <= ry;
        if (inside) mask[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)] = 0;
      }
    }
  }
}

void punch_holes(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t count, double radius_px,
                 std::mt19937_64& rng) {
  check_size(mask, width, height);
  const std::vector<size_t> person = pixels_equal_to(mask, true);
  if (person.empty()) return;
  const std::vector<uint8_t> in = mask;
  std::uniform_int_distribution<size_t> pick(0, person.size() - 1);
  std::uniform_real_distribution<double> scale(0.5, 1.0);
  constexpr int32_t kTries = 32;
  for (int32_t h = 0; h < count; ++h) {
    const double r = radius_px * scale(rng);
    // The disc, and a one-pixel ring around it, must be person in the mask as given.
    const double room = r + 1.5;
    for (int32_t t = 0; t < kTries; ++t) {
      const size_t centre = person[pick(rng)];
      const int32_t cx = static_cast<int32_t>(centre % static_cast<size_t>(width));
      const int32_t cy = static_cast<int32_t>(centre / static_cast<size_t>(width));
      if (!disc_all(in, width, height, cx, cy, room, 255)) continue;
      set_disc(mask, width, height, cx, cy, r, 0);
      break;
    }
  }
}

void add_speckle(std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t count, double radius_px,
                 std::mt19937_64& rng) {
  check_size(mask, width, height);
  const std::vector<size_t> background = pixels_equal_to(mask, false);
  if (background.empty()) return;
  std::uniform_int_distribution<size_t> pick(0, background.size() - 1);
  for (int32_t s = 0; s < count; ++s) {
    const size_t centre = background[pick(rng)];
    set_disc(mask, width, height, static_cast<int32_t>(centre % static_cast<size_t>(width)),
             static_cast<int32_t>(centre / static_cast<size_t>(width)), radius_px, 255);
  }
}

void flip_outline(std::vector<uint8_t>& mask, int32_t width, int32_t height, double fraction, int32_t band_px,
                  std::mt19937_64& rng) {
  check_size(mask, width, height);
  if (!(fraction > 0) || band_px < 1) return;
  std::vector<uint8_t> outer = mask, inner = mask;
  dilate(outer, width, height, band_px);
  erode(inner, width, height, band_px);
  std::bernoulli_distribution flip(fraction);
  for (size_t i = 0; i < mask.size(); ++i)
    if (outer[i] != inner[i] && flip(rng)) mask[i] = mask[i] ? 0 : 255;
}

void apply_image_noise(const NoiseSpec& spec, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                       std::mt19937_64& rng) {
  if (spec.blob_count > 0) remove_blobs(mask, width, height, spec.blob_count, spec.blob_radius_px, rng);
  if (spec.hole_count > 0) punch_holes(mask, width, height, spec.hole_count, spec.hole_radius_px, rng);
  if (spec.erode_px > 0) erode(mask, width, height, spec.erode_px);
  if (spec.dilate_px > 0) dilate(mask, width, height, spec.dilate_px);
  if (spec.outline_flip_fraction > 0) flip_outline(mask, width, height, spec.outline_flip_fraction, spec.outline_px, rng);
  if (spec.flip_fraction > 0) flip_pixels(mask, spec.flip_fraction, rng);
  if (spec.speckle_count > 0) add_speckle(mask, width, height, spec.speckle_count, spec.speckle_radius_px, rng);
}

Camera jitter_camera(const Camera& camera, double rotation_deg, double translation_mm, std::mt19937_64& rng) {
  Camera out = camera;
  const Eigen::Vector3d axis = random_unit_vector(rng);
  const Eigen::Vector3d direction = random_unit_vector(rng);
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.linear() = Eigen::AngleAxisd(rotation_deg * M_PI / 180.0, axis).toRotationMatrix();
  delta.translation() = direction * (translation_mm * 1e-3);
  out.camera_from_world = delta * camera.camera_from_world;
  return out;
}

}  // namespace mocap::sim

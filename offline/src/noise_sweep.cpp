#include "mocap/offline/noise_sweep.h"
#include "mocap/offline/model_blob.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

#include "mocap/sim/error.h"

namespace mocap::offline {
namespace {

// Frames whose error is above this count as failures for the "does the confidence flag the bad
// frames" ROC.
constexpr double kFailureDeg = 10.0;
// Blobs per frame for the missing-chunk kind; the level is their radius.
constexpr int32_t kBlobsPerFrame = 2;

NoiseLevel make_level(const std::string& kind, double level, uint64_t seed) {
  const std::string s = ",seed=" + std::to_string(seed);
  char value[32];
  std::snprintf(value, sizeof value, "%g", level);
  NoiseLevel l{kind, level, "", NoiseTarget::kSilhouetteBox};
  if (kind == "clean") {
    l.level = 0;
  } else if (kind == "flips_box" || kind == "flips_tile") {
    if (!(level > 0 && level <= 1)) throw sim::Error("noise sweep: '" + kind + ":" + value + "': a fraction in (0, 1]");
    l.spec = std::string("flips=") + value + s;
    if (kind == "flips_tile") l.flips_on = NoiseTarget::kTile;
  } else if (kind == "erode" || kind == "dilate") {
    if (!(level >= 1 && level == static_cast<double>(static_cast<int32_t>(level))))
      throw sim::Error("noise sweep: '" + kind + ":" + value + "': a whole number of pixels >= 1");
    l.spec = kind + "=" + value + s;
  } else if (kind == "blobs") {
    if (!(level > 0)) throw sim::Error("noise sweep: 'blobs:" + std::string(value) + "': a radius in px > 0");
    l.spec = "blobs=" + std::to_string(kBlobsPerFrame) + ",blob_radius=" + value + s;
  } else if (kind == "holes" || kind == "speckle") {
    if (!(level >= 1 && level == static_cast<double>(static_cast<int32_t>(level))))
      throw sim::Error("noise sweep: '" + kind + ":" + value + "': a whole count >= 1");
    l.spec = kind + "=" + value + s;
  } else if (kind == "outline_flips") {
    if (!(level > 0 && level <= 1)) throw sim::Error("noise sweep: 'outline_flips:" + std::string(value) + "': a fraction in (0, 1]");
    l.spec = std::string("outline_flips=") + value + s;
  } else if (kind == "camera_deg") {
    if (!(level > 0 && level <= 180)) throw sim::Error("noise sweep: 'camera_deg:" + std::string(value) + "': in (0, 180]");
    l.spec = std::string("jitter_deg=") + value + s;
  } else {
    throw sim::Error("noise sweep: unknown kind '" + kind +
                     "' (clean, flips_box, flips_tile, erode, dilate, blobs, holes, speckle, outline_flips, camera_deg)");
  }
  return l;
}

double mean_of(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()); }

// Low confidence flags a frame: the ROC score is the negated confidence.
std::vector<double> negated(const std::vector<double>& v) {
  std::vector<double> out(v.size());
  std::transform(v.begin(), v.end(), out.begin(), [](double x) { return -x; });
  return out;
}

// Splits one row's frames into (error > 10°, not) by negated confidence; NaN when one side is empty.
double error10_auc(const std::vector<double>& error_deg, const std::vector<double>& confidence, int32_t* count) {
  std::vector<double> bad, good;
  for (size_t i = 0; i < error_deg.size(); ++i) (error_deg[i] > kFailureDeg ? bad : good).push_back(-confidence[i]);
  if (count) *count = static_cast<int32_t>(bad.size());
  return bad.empty() || good.empty() ? std::nan("") : roc_auc(bad, good);
}

// The spec inside a CSV field: its commas become semicolons.
std::string csv_spec(const NoiseLevel& level) {
  std::string s = level.spec;
  std::replace(s.begin(), s.end(), ',', ';');
  return s + (level.flips_on == NoiseTarget::kTile ? " on tile" : "");
}

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

}  // namespace

std::vector<NoiseLevel> default_noise_levels(uint64_t seed) {
  return parse_noise_levels(
      "flips_box:0.01,flips_box:0.02,flips_box:0.05,flips_box:0.1,flips_tile:0.01,flips_tile:0.02,flips_tile:0.05,"
      "flips_tile:0.1,erode:1,erode:2,erode:3,dilate:1,dilate:2,dilate:3,blobs:10,blobs:20,blobs:40,holes:3,holes:10,"
      "speckle:3,speckle:20,outline_flips:0.05,outline_flips:0.2,camera_deg:1,camera_deg:2",
      seed);
}

std::vector<NoiseLevel> parse_noise_levels(const std::string& text, uint64_t seed) {
  std::vector<NoiseLevel> levels{make_level("clean", 0, seed)};
  std::istringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item == "clean") continue;
    const size_t colon = item.find(':');
    if (colon == std::string::npos) throw sim::Error("noise sweep: '" + item + "': expected kind:level");
    const std::string kind = item.substr(0, colon), value = item.substr(colon + 1);
    double level = 0;
    try {
      size_t used = 0;
      level = std::stod(value, &used);
      if (used != value.size()) throw std::invalid_argument(value);
    } catch (const std::exception&) {
      throw sim::Error("noise sweep: '" + item + "': the level needs a number, found '" + value + "'");
    }
    levels.push_back(make_level(kind, level, seed));
  }
  return levels;
}

double roc_auc(const std::vector<double>& positive, const std::vector<double>& negative) {
  if (positive.empty() || negative.empty()) throw sim::Error("roc_auc: needs at least one positive and one negative");
  // Rank-sum over the sorted union: O((p + n) log(p + n)), ties get their mean rank.
  std::vector<std::pair<double, bool>> all;
  all.reserve(positive.size() + negative.size());
  for (double x : positive) all.emplace_back(x, true);
  for (double x : negative) all.emplace_back(x, false);
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  double positive_rank_sum = 0;
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j].first == all[i].first) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + 1 + j);  // ranks i+1 .. j
    for (size_t t = i; t < j; ++t)
      if (all[t].second) positive_rank_sum += mean_rank;
    i = j;
  }
  const double p = static_cast<double>(positive.size()), n = static_cast<double>(negative.size());
  return (positive_rank_sum - p * (p + 1) / 2) / (p * n);
}

std::vector<NoiseSweep> run_noise_sweep(const BlobView& blob, const sim::Rig& rig, const sim::Body& body,
                                        const sim::PoseSet& test_poses, const std::vector<NoiseLevel>& levels,
                                        const std::vector<EvalMethod>& methods, int32_t threads, bool progress,
                                        const EstimatorConfig& config) {
  if (levels.empty() || levels.front().kind != "clean") throw sim::Error("noise sweep: the first level must be clean");
  std::vector<NoiseSweep> sweeps;
  for (EvalMethod method : methods) {
    if (method == EvalMethod::kResolve) throw sim::Error("noise sweep: --method resolve has no confidence (oos, image-knn, part-knn)");
    sweeps.emplace_back();
    sweeps.back().method = eval_method_name(method);
  }
  for (const NoiseLevel& level : levels) {
    const sim::NoiseSpec spec = sim::parse_noise_spec(level.spec);
    sim::Rig jittered = rig;
    if (spec.jitter_rotation_deg > 0 || spec.jitter_translation_mm > 0)
      for (size_t c = 0; c < jittered.cameras.size(); ++c) {
        // The same stream as mocap-eval --noise: frame ~0 is "the rig", not a frame.
        std::mt19937_64 rng = sim::noise_rng(spec.seed, ~uint64_t{0}, c);
        jittered.cameras[c] =
            sim::jitter_camera(rig.cameras[c], spec.jitter_rotation_deg, spec.jitter_translation_mm, rng);
      }
    const RenderSetOptions render_options = blob_preprocessing(blob.model);  // the blob's own preprocessing
    const TrainingSet test = render_training_set(jittered, body, test_poses, threads, false, &spec, level.flips_on,
                                                 render_options);
    for (size_t m = 0; m < methods.size(); ++m) {
      NoiseSweep& sweep = sweeps[m];
      const EvaluationResult r = evaluate_blob(blob, test, methods[m], config, nullptr,
                                               test_poses.frame_time_s > 0 ? TestOrder::kClip : TestOrder::kUnrelated);
      NoiseSweepRow row;
      row.noise = level;
      row.error_deg = r.direction_error_deg;
      row.confidence = r.confidence;
      row.mean_deg = r.mean_deg;
      row.p95_deg = r.p95_deg;
      row.max_deg = r.max_deg;
      row.mean_geodesic_deg = r.mean_geodesic_deg;
      row.mean_confidence = mean_of(row.confidence);
      sweep.rows.push_back(std::move(row));
      NoiseSweepRow& back = sweep.rows.back();
      const NoiseSweepRow& clean = sweep.rows.front();
      back.mean_ratio = clean.mean_deg > 0 ? back.mean_deg / clean.mean_deg : std::nan("");
      back.auc_noisy = &back == &clean ? 0.5 : roc_auc(negated(back.confidence), negated(clean.confidence));
      back.auc_error10 = error10_auc(back.error_deg, back.confidence, &back.error10_count);
      if (progress)
        std::fprintf(stderr, "noise sweep: %-9s %-10s %-6g mean %.3f deg (x%.2f), confidence %.3f, AUC noisy %.3f\n",
                     sweep.method.c_str(), level.kind.c_str(), level.level, back.mean_deg, back.mean_ratio,
                     back.mean_confidence, back.auc_noisy);
    }
  }
  for (NoiseSweep& sweep : sweeps) {
    std::vector<double> all_error, all_confidence;
    for (const NoiseSweepRow& row : sweep.rows) {
      all_error.insert(all_error.end(), row.error_deg.begin(), row.error_deg.end());
      all_confidence.insert(all_confidence.end(), row.confidence.begin(), row.confidence.end());
    }
    sweep.auc_error10_pooled = error10_auc(all_error, all_confidence, nullptr);
  }
  return sweeps;
}

std::string noise_sweep_table(const NoiseSweep& sweep) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "  %-10s %6s %9s %9s %9s %7s %10s %9s %11s %5s\n", "kind", "level", "dir_mean",
                "dir_p95", "dir_max", "ratio", "confidence", "auc_noisy", "auc_error10", ">10");
  out << line;
  for (const NoiseSweepRow& r : sweep.rows) {
    std::snprintf(line, sizeof line, "  %-10s %6g %9.3f %9.3f %9.3f %7.2f %10.3f %9.3f %11.3f %5d\n", r.noise.kind.c_str(),
                  r.noise.level, r.mean_deg, r.p95_deg, r.max_deg, r.mean_ratio, r.mean_confidence, r.auc_noisy,
                  r.auc_error10, r.error10_count);
    out << line;
  }
  std::snprintf(line, sizeof line, "  AUC of error > %g deg by low confidence, all rows pooled: %.3f\n", kFailureDeg,
                sweep.auc_error10_pooled);
  out << line;
  return out.str();
}

std::string noise_sweep_json(const NoiseSweep& sweep) {
  std::string json = "[";
  for (size_t i = 0; i < sweep.rows.size(); ++i) {
    const NoiseSweepRow& r = sweep.rows[i];
    json += std::string(i ? ", " : "") + "{\"method\": \"" + sweep.method + "\", \"kind\": \"" + r.noise.kind + "\", \"level\": " + json_number(r.noise.level) + ", \"spec\": \"" +
            r.noise.spec + (r.noise.flips_on == NoiseTarget::kTile ? " on tile" : "") +
            "\", \"n_test\": " + std::to_string(r.error_deg.size()) +
            ", \"bone_direction_error_deg\": {\"mean\": " + json_number(r.mean_deg) + ", \"p95\": " + json_number(r.p95_deg) +
            ", \"max\": " + json_number(r.max_deg) + "}, \"geodesic_error_deg\": {\"mean\": " + json_number(r.mean_geodesic_deg) +
            "}, \"bone_direction_error_mean_ratio\": " + json_number(r.mean_ratio) + ", \"mean_confidence\": " + json_number(r.mean_confidence) +
            ", \"auc_noisy\": " + json_number(r.auc_noisy) + ", \"auc_error10\": " + json_number(r.auc_error10) +
            ", \"error10_count\": " + std::to_string(r.error10_count) +
            ", \"auc_error10_pooled\": " + json_number(sweep.auc_error10_pooled) + "}";
  }
  return json + "]";
}

void write_noise_sweep_csv(const NoiseSweep& sweep, const std::string& dir, const std::string& label) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw sim::error_at(dir, 0, "cannot create the directory: " + ec.message());
  const auto open = [&](const std::string& name, const char* header) {
    std::ofstream out(dir + "/" + name);
    if (!out) throw sim::error_at(dir + "/" + name, 0, "cannot write");
    out << header << "\n";
    return out;
  };
  {
    std::ofstream out = open("noise_sweep.csv", "kind,level,spec,bone_direction_error_deg_mean,bone_direction_error_deg_p95,"
                                                "bone_direction_error_deg_max,bone_direction_error_mean_ratio,"
                                                "mean_confidence,auc_noisy,auc_error10");
    for (const NoiseSweepRow& r : sweep.rows)
      out << r.noise.kind << "," << r.noise.level << "," << csv_spec(r.noise) << "," << r.mean_deg << "," << r.p95_deg << ","
          << r.max_deg << "," << r.mean_ratio << "," << r.mean_confidence << "," << r.auc_noisy << "," << r.auc_error10
          << "\n";
  }
  {
    std::ofstream out = open("noise_frames.csv", "kind,level,index,bone_direction_error_deg,confidence");
    for (const NoiseSweepRow& r : sweep.rows)
      for (size_t i = 0; i < r.error_deg.size(); ++i)
        out << r.noise.kind << "," << r.noise.level << "," << i << "," << r.error_deg[i] << "," << r.confidence[i] << "\n";
  }
  std::ofstream out(dir + "/label.txt");
  out << label << " (" << sweep.method << ")\n";
  if (!out) throw sim::error_at(dir + "/label.txt", 0, "cannot write");
}

}  // namespace mocap::offline

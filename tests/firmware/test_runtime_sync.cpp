// Frame ↔ trigger matching, the soft trigger and the latency histogram.
#include <doctest/doctest.h>
#include <time.h>

#include <string>

#include "mocap/runtime/counters.h"
#include "mocap/runtime/sync.h"
#include "mocap/runtime/trigger.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

using Entry = ScriptedSource::Entry;

constexpr uint64_t kMs = 1'000'000;

// Frames of two cameras for sequences `seqs`, each arriving 1 ms after trigger time seq·10 ms.
std::vector<Entry> camera_script(const std::vector<uint64_t>& seqs) {
  std::vector<Entry> out;
  for (uint64_t s : seqs) out.push_back(Entry{s, s * 10 * kMs + kMs, 4, 4});
  return out;
}

TriggerEvent trigger_at(uint64_t sequence) { return TriggerEvent{sequence, sequence * 10 * kMs}; }

SyncConfig two_cameras(uint64_t window_ns = 5 * kMs) {
  SyncConfig config;
  config.camera_count = 2;
  config.window_ns = window_ns;
  return config;
}

SyncVerdict match_one(FrameSync& sync, ScriptedSource& source, FrameSet& frames,
                      RuntimeCounters& counters, uint64_t trigger_sequence) {
  SyncVerdict verdict = SyncVerdict::kMatched;
  REQUIRE(sync.match(trigger_at(trigger_sequence), source, frames, verdict, counters) == PullResult::kOk);
  return verdict;
}

}  // namespace

TEST_SUITE("runtime sync") {
  TEST_CASE("frames with the trigger's sequence and in its window are matched, one trigger each") {
    ScriptedSource source({camera_script({0, 1, 2}), camera_script({0, 1, 2})});
    FrameSync sync(two_cameras());
    FrameSet frames;
    RuntimeCounters counters;
    for (uint64_t t = 0; t < 3; ++t) {
      CHECK(match_one(sync, source, frames, counters, t) == SyncVerdict::kMatched);
      CHECK(frames.frames[0].sequence == t);
      CHECK(frames.frames[1].sequence == t);
    }
    CHECK(counters.frames_stale == 0);
    SyncVerdict verdict;
    CHECK(sync.match(trigger_at(3), source, frames, verdict, counters) == PullResult::kEnd);
  }

  TEST_CASE("a frame sequence offset is learnt at the first trigger") {
    ScriptedSource source({camera_script({50, 51}), camera_script({50, 51})});
    FrameSync sync(two_cameras(0));
    FrameSet frames;
    RuntimeCounters counters;
    CHECK(match_one(sync, source, frames, counters, 0) == SyncVerdict::kMatched);
    CHECK(match_one(sync, source, frames, counters, 1) == SyncVerdict::kMatched);
    CHECK(sync.frame_sequence_of(1) == 51);
  }

  TEST_CASE("a camera that lost a frame drops that trigger as missing and keeps its newer frame for the next") {
    ScriptedSource source({camera_script({0, 1, 2, 3}), camera_script({0, 1, 3})});
    FrameSync sync(two_cameras());
    FrameSet frames;
    RuntimeCounters counters;
    CHECK(match_one(sync, source, frames, counters, 0) == SyncVerdict::kMatched);
    CHECK(match_one(sync, source, frames, counters, 1) == SyncVerdict::kMatched);
    // Camera 1's frame 3 was exposed 20 ms before trigger 3 arrives here; the window only
    // rejects frames that come after it, so this is a sequence test.
    CHECK(match_one(sync, source, frames, counters, 2) == SyncVerdict::kMissing);
    CHECK(match_one(sync, source, frames, counters, 3) == SyncVerdict::kMatched);
    CHECK(frames.frames[0].sequence == 3);
    CHECK(frames.frames[1].sequence == 3);
    CHECK(source.position(1) == 3);  // no frame of camera 1 was thrown away
    CHECK(counters.frames_stale == 0);
  }

  TEST_CASE("frames older than the trigger are discarded and counted stale, never used") {
    // Camera 0 delivers frame 1 twice (a repeat); trigger 2 comes after a missed trigger 1.
    ScriptedSource source({camera_script({0, 1, 1, 2}), camera_script({0, 1, 2})});
    FrameSync sync(two_cameras());
    FrameSet frames;
    RuntimeCounters counters;
    CHECK(match_one(sync, source, frames, counters, 0) == SyncVerdict::kMatched);
    CHECK(match_one(sync, source, frames, counters, 2) == SyncVerdict::kMatched);
    CHECK(frames.frames[0].sequence == 2);
    CHECK(frames.frames[1].sequence == 2);
    CHECK(counters.frames_stale == 3);  // camera 0: 1, 1; camera 1: 1
  }

  TEST_CASE("a frame that arrives after the window is late and the trigger is dropped") {
    std::vector<Entry> slow = camera_script({0, 1, 2});
    slow[1].timestamp_ns = 10 * kMs + 6 * kMs;  // 6 ms after trigger 1, window 5 ms
    ScriptedSource source({camera_script({0, 1, 2}), slow});
    FrameSync sync(two_cameras(5 * kMs));
    FrameSet frames;
    RuntimeCounters counters;
    CHECK(match_one(sync, source, frames, counters, 0) == SyncVerdict::kMatched);
    CHECK(match_one(sync, source, frames, counters, 1) == SyncVerdict::kLate);
    CHECK(match_one(sync, source, frames, counters, 2) == SyncVerdict::kMatched);
  }

  TEST_CASE("a frame of the wrong size for its camera is mismatched") {
    std::vector<Entry> odd = camera_script({0, 1});
    odd[0].width = 5;
    ScriptedSource source({camera_script({0, 1}), odd});
    SyncConfig config = two_cameras();
    config.width[0] = config.width[1] = 4;
    config.height[0] = config.height[1] = 4;
    FrameSync sync(config);
    FrameSet frames;
    RuntimeCounters counters;
    CHECK(match_one(sync, source, frames, counters, 0) == SyncVerdict::kMismatched);
    CHECK(match_one(sync, source, frames, counters, 1) == SyncVerdict::kMatched);
  }

  TEST_CASE("a camera that stays behind the trigger gives up after the stale bound as mismatched") {
    ScriptedSource source({camera_script({0, 1, 2, 3}), camera_script({0, 0, 0, 0, 0, 3})});
    SyncConfig config = two_cameras(0);
    config.max_stale_frames = 3;
    FrameSync sync(config);
    FrameSet frames;
    RuntimeCounters counters;
    CHECK(match_one(sync, source, frames, counters, 0) == SyncVerdict::kMatched);
    CHECK(match_one(sync, source, frames, counters, 1) == SyncVerdict::kMismatched);
    CHECK(counters.frames_stale == 3);
    // The bound is per trigger: the next one carries on discarding and catches up with frame 3.
    CHECK(match_one(sync, source, frames, counters, 3) == SyncVerdict::kMatched);
    CHECK(counters.frames_stale == 5);
  }
}

TEST_SUITE("runtime soft trigger") {
  TEST_CASE("a soft trigger at a rate fires on absolute deadlines a whole number of periods apart") {
    SoftTrigger trigger(100.0);
    CHECK_FALSE(trigger.follows_frames());
    CHECK(trigger.period_ns() == 10'000'000);
    TriggerEvent first, e, previous;
    REQUIRE(trigger.wait(first) == PullResult::kOk);
    previous = first;
    for (int32_t i = 0; i < 5; ++i) {
      REQUIRE(trigger.wait(e) == PullResult::kOk);
      // Nominal deadlines: no drift with the time spent between waits. (A machine too slow for
      // the period, as under qemu, shows a gap here instead of a late timestamp.)
      CHECK(e.sequence > previous.sequence);
      CHECK(e.timestamp_ns == first.timestamp_ns + (e.sequence - first.sequence) * 10'000'000);
      CHECK(monotonic_now_ns() >= e.timestamp_ns);  // it slept until the deadline
      previous = e;
    }
  }

  TEST_CASE("a soft trigger whose caller was busy for several periods shows the missed ones as a sequence gap") {
    SoftTrigger trigger(1000.0);
    TriggerEvent a, b;
    REQUIRE(trigger.wait(a) == PullResult::kOk);
    const timespec busy{0, 5'500'000};
    nanosleep(&busy, nullptr);
    REQUIRE(trigger.wait(b) == PullResult::kOk);
    CHECK(b.sequence >= a.sequence + 5);
    CHECK(b.timestamp_ns == a.timestamp_ns + (b.sequence - a.sequence) * 1'000'000);
  }

  TEST_CASE("a free-running soft trigger follows the frames and counts up at once") {
    SoftTrigger trigger(0.0);
    CHECK(trigger.follows_frames());
    TriggerEvent a, b;
    REQUIRE(trigger.wait(a) == PullResult::kOk);
    REQUIRE(trigger.wait(b) == PullResult::kOk);
    CHECK(b.sequence == a.sequence + 1);
    CHECK(b.timestamp_ns >= a.timestamp_ns);
  }
}

TEST_SUITE("runtime counters") {
  TEST_CASE("the latency histogram gives exact percentiles below its linear limit") {
    LatencyHistogram h;
    CHECK(h.percentile_us(0.5) == 0);
    for (uint64_t v = 1; v <= 100; ++v) h.record(v);
    CHECK(h.count() == 100);
    CHECK(h.percentile_us(0.50) == 50);
    CHECK(h.percentile_us(0.99) == 99);
    CHECK(h.percentile_us(1.0) == 100);
  }

  TEST_CASE("latencies above the linear limit land in power-of-two bins capped at the maximum seen") {
    LatencyHistogram h;
    h.record(10);
    h.record(5000);    // [4096, 8192)
    h.record(100000);  // [65536, 131072)
    CHECK(h.percentile_us(0.34) == 8191);
    CHECK(h.percentile_us(1.0) == 100000);
    CHECK(h.max_us() == 100000);
    h.record(uint64_t{1} << 40);  // beyond the last bin's lower edge: kept, not lost
    CHECK(h.count() == 4);
    CHECK(h.percentile_us(1.0) == uint64_t{1} << 40);
  }

  TEST_CASE("the counters print as one JSON line with drops by cause and latency percentiles") {
    RuntimeCounters c;
    c.frames = 8;
    c.triggers = 4;
    c.poses = 2;
    c.drops_missing = 1;
    c.drops_late = 1;
    c.latency.record(300);
    c.latency.record(500);
    char buf[1024];
    const size_t n = format_counters_json(c, buf, sizeof buf);
    REQUIRE(n > 0);
    const std::string line(buf, n);
    CHECK(line.back() == '\n');
    CHECK(line.find('\n') == n - 1);
    CHECK(json_number(line, "frames") == 8);
    CHECK(json_number(line, "missing") == 1);
    CHECK(json_number(line, "late") == 1);
    CHECK(json_number(line, "p50") == 300);
    CHECK(json_number(line, "p99") == 500);
    CHECK(format_counters_json(c, buf, 20) == 0);
  }
}

#!/usr/bin/python3
"""Host-side verdict on one gpio-sim HIL run: reads results.jsonl (the guest's JSON lines plus the
host's timing, written by hil-test.sh), prints a summary, exits 1 naming every failed check.

Usage: check-gpio-sim.py ARCH RESULTS_JSONL
"""
import json
import sys


def load(path):
    by_probe = {}
    with open(path, encoding="utf-8") as f:
        for line_no, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as e:
                sys.exit(f"{path}:{line_no}: not JSON ({e.msg})")
            by_probe[record.get("probe", "?")] = record
    return by_probe


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: check-gpio-sim.py ARCH RESULTS_JSONL")
    arch, path = sys.argv[1], sys.argv[2]
    r = load(path)
    missing = [p for p in ("pulse", "listen", "latency", "drive", "sample") if p not in r]
    if missing:
        sys.exit(f"{path}: no result from {', '.join(missing)} (see console.log beside it)")
    pulse, listen, lat, drive, sample = (r[p] for p in ("pulse", "listen", "latency", "drive",
                                                        "sample"))
    period_ms = 1000.0 / pulse["rate_hz"]
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)

    # Slave (gpio-in): every pulse gives exactly one rising edge, in order, with kernel stamps.
    check(listen["events"] == pulse["pulses_sent"],
          f"pulses sent {pulse['pulses_sent']} != rising-edge events {listen['events']}")
    check(listen["falling_events"] == 0,
          f"{listen['falling_events']} falling-edge events on a rising-edge request")
    check(listen["ts_monotonic"], "kernel event timestamps are not strictly increasing")
    check(lat["paired"] == pulse["pulses_sent"] and lat["pulses_without_event"] == 0
          and lat["events_without_pulse"] == 0 and lat["events_on_same_pulse"] == 0,
          "pulse/event pairing: "
          f"{lat['paired']} paired, {lat['pulses_without_event']} pulses without event, "
          f"{lat['events_without_pulse']} events before any pulse, "
          f"{lat['events_on_same_pulse']} extra events on one pulse")
    # The generator runs on an absolute schedule, so the mean interval is the period unless
    # the kernel timestamps are wrong; single intervals carry the guest scheduler's jitter.
    mean_ms = listen["interval_ms"]["mean"]
    check(abs(mean_ms - period_ms) <= 0.01 * period_ms,
          f"mean edge interval {mean_ms:.3f} ms is not within 1% of {period_ms:.3f} ms")

    # Master (gpio-out): every driven pulse is seen on the line, at the configured rate.
    check(sample["pulses_seen"] == drive["pulses_driven"],
          f"pulses driven {drive['pulses_driven']} != pulses seen {sample['pulses_seen']}")
    check(abs(drive["rate_hz_measured"] - drive["rate_hz"]) <= 0.01 * drive["rate_hz"],
          f"master rate {drive['rate_hz_measured']:.3f} Hz is not within 1% of {drive['rate_hz']}")
    # A count from a sampler slower than the pulses would prove nothing: it must sample at
    # least 4 times per high phase on average.
    drive_s = drive["pulses_driven"] / drive["rate_hz"]
    sample_ms = 1000.0 * drive_s / max(sample["samples"], 1)
    check(sample_ms <= drive["width_ms"] / 4,
          f"value sampler averaged {sample_ms:.3f} ms per sample, too slow for "
          f"{drive['width_ms']} ms pulses")

    host = r.get("host", {})
    pe = lat["pull_to_edge_us"]
    wk = listen["wake_latency_us"]
    print(f"hil {arch}: slave  sent {pulse['pulses_sent']} received {listen['events']} "
          f"at {pulse['rate_hz_measured']:.2f} Hz; mean interval {mean_ms:.3f} ms "
          f"(min {listen['interval_ms']['min']:.3f}, max {listen['interval_ms']['max']:.3f})")
    print(f"hil {arch}: pull->edge us p50 {pe['p50']:.0f} p90 {pe['p90']:.0f} "
          f"p99 {pe['p99']:.0f} max {pe['max']:.0f}; edge->read us p50 {wk['p50']:.0f} "
          f"p90 {wk['p90']:.0f} p99 {wk['p99']:.0f} max {wk['max']:.0f}")
    print(f"hil {arch}: master driven {drive['pulses_driven']} seen {sample['pulses_seen']} "
          f"at {drive['rate_hz_measured']:.2f} Hz ({sample['samples']} samples, "
          f"{1000 * sample_ms:.0f} us each)")
    if host:
        print(f"hil {arch}: wall s setup {host['setup_s']} image {host['image_s']} "
              f"vm {host['vm_s']} total {host['total_s']} (icount shift {host['icount_shift']})")
    for f in failures:
        print(f"hil {arch}: FAIL {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

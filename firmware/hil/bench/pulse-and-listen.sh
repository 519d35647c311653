#!/bin/sh
# Bench test on real hardware: pulse a GPIO output line (wired to the cameras' trigger input and
# to the line mocapd listens on) COUNT times at RATE_HZ, run mocapd in gpio-in mode meanwhile, and
# report the poses received, drops by cause and the trigger -> pose latency percentiles (mocapd's
# latency_us: the kernel's edge timestamp to the JSON line written).
#
# Usage: pulse-and-listen.sh [-r RATE_HZ] [-n COUNT] [-w WIDTH_MS] [-p PROBE] [-o OUT_DIR]
#                            OUT_CHIP OUT_LINE -- MOCAPD [MOCAPD_ARGS...]
#   OUT_CHIP OUT_LINE  the generator line (e.g. gpiochip0 17, or a line name on that chip)
#   MOCAPD_ARGS        e.g. --blob model.blob --camera ... --trigger gpio-in:gpiochip0:27
#   -p PROBE           hil_gpio_probe (firmware/hil/hil_gpio_probe.cpp) as the generator: an
#                      absolute-time schedule; without it, gpioset (libgpiod tools) once per
#                      edge, whose fork per pulse makes the rate approximate
# Defaults: 30 Hz, 300 pulses, 5 ms high, output in ./pulse-and-listen.out/
# Needs: sh, awk, sort, and gpioset when no probe is given. Exit 0 when every pulse gave one
# pose or one counted drop, 1 otherwise.
set -eu
rate=30 count=300 width_ms=5 probe='' out=./pulse-and-listen.out
while getopts r:n:w:p:o: opt; do
  case $opt in
    r) rate=$OPTARG ;; n) count=$OPTARG ;; w) width_ms=$OPTARG ;; p) probe=$OPTARG ;;
    o) out=$OPTARG ;; *) exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ $# -lt 4 ] || [ "$3" != -- ]; then
  echo "usage: pulse-and-listen.sh [options] OUT_CHIP OUT_LINE -- MOCAPD ARGS..." >&2
  exit 2
fi
chip=$1 line=$2
shift 3
mkdir -p "$out"

"$@" > "$out/poses.jsonl" 2> "$out/mocapd.err" &
mocapd=$!
n=0
until grep -q "mocapd: blob" "$out/mocapd.err" 2>/dev/null; do
  if ! kill -0 "$mocapd" 2>/dev/null; then cat "$out/mocapd.err" >&2; echo "pulse-and-listen: mocapd exited at start-up" >&2; exit 1; fi
  n=$((n + 1)); [ $n -le 300 ] || { echo "pulse-and-listen: mocapd did not start in 30 s" >&2; kill "$mocapd"; exit 1; }
  sleep 0.1
done

t0=$(date +%s.%N)
if [ -n "$probe" ]; then
  "$probe" drive "$chip" "$line" "$rate" "$count" "$width_ms" > "$out/drive.json"
else
  period_us=$((1000000 / rate))
  width_us=$((width_ms * 1000))
  i=0
  while [ $i -lt "$count" ]; do
    gpioset --mode=time --usec="$width_us" "$chip" "$line=1"
    gpioset "$chip" "$line=0"
    i=$((i + 1))
    # gpioset's own run time is not subtracted: the rate is at most RATE_HZ
    usleep $((period_us - width_us)) 2>/dev/null || sleep "$(awk -v u=$((period_us - width_us)) 'BEGIN{print u/1e6}')"
  done
fi
t1=$(date +%s.%N)
sleep 0.5
kill -INT "$mocapd"
wait "$mocapd" || true

counters=$(grep '"counters"' "$out/mocapd.err" | tail -n 1)
num() { echo "$counters" | sed -n "s/.*\"$1\":\([0-9]*\).*/\1/p"; }
poses=$(num poses) missed=$(num triggers_missed) triggers=$(num triggers)
missing=$(num missing) late=$(num late) mismatched=$(num mismatched) estimate=$(num estimate)
sed -n 's/.*"status":"ok","latency_us":\([0-9]*\).*/\1/p' "$out/poses.jsonl" | sort -n > "$out/latency_us.txt"
pct() { awk -v p="$1" '{ v[NR] = $1 } END { if (NR == 0) { print "null"; exit } i = int(p * NR + 0.999999); if (i < 1) i = 1; print v[i] }' "$out/latency_us.txt"; }
drops=$((missing + late + mismatched + estimate))
printf '{"pulses_sent":%s,"seconds":%s,"triggers":%s,"poses":%s,"missed":%s,"drops":{"missing":%s,"late":%s,"mismatched":%s,"estimate":%s},"latency_us":{"p50":%s,"p90":%s,"p99":%s,"max":%s}}\n' \
  "$count" "$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.3f", b - a}')" "$triggers" "$poses" "$missed" \
  "$missing" "$late" "$mismatched" "$estimate" "$(pct 0.5)" "$(pct 0.9)" "$(pct 0.99)" "$(pct 1)" | tee "$out/summary.json"
[ $((poses + drops + missed)) -eq "$count" ]

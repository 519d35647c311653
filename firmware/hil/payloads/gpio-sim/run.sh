#!/bin/sh
# Guest payload: the libgpiod v1.6 trigger chain through gpio-sim on the real kernel.
#  slave (gpio-in):  hil_gpio_probe listens for rising edges on "trigger" while the generator
#                    pulses gpio-sim's pull attribute of that line at HIL_RATE_HZ;
#  master (gpio-out): hil_gpio_probe drives "trigger_out" and this script counts the pulses in
#                    gpio-sim's value attribute, the way a camera input would see them.
# Prints HIL-JSON lines (checked on the host by hil-test.sh); exits non-zero when a step fails.
. /hil/lib.sh
probe=./hil_gpio_probe
# hil-test.sh may drop overrides here (HIL_PULSES=..., ...); the defaults are the CI test.
if [ -f ./hil-params.env ]; then . ./hil-params.env; fi
pulses=${HIL_PULSES:-300}
rate_hz=${HIL_RATE_HZ:-30}
width_ms=${HIL_WIDTH_MS:-5}
master_width_ms=${HIL_MASTER_WIDTH_MS:-10}
sample_sleep_s=${HIL_SAMPLE_SLEEP_S:-0.001}

# --- slave mode --------------------------------------------------------------------------
"$probe" listen "$HIL_CHIP" trigger 1000 /tmp/events.txt > /tmp/listen.json 2> /tmp/listen.err &
listener=$!
hil_wait_for /tmp/listen.err listening 20 || { cat /tmp/listen.err; exit 1; }
"$probe" pulse "$(hil_sim_attr trigger pull)" "$rate_hz" "$pulses" "$width_ms" /tmp/pulses.txt \
  > /tmp/pulse.json || exit 1
wait "$listener" || { cat /tmp/listen.err; exit 1; }
"$probe" latency /tmp/pulses.txt /tmp/events.txt > /tmp/latency.json || exit 1
hil_report /tmp/pulse.json /tmp/listen.json /tmp/latency.json

# --- master mode -------------------------------------------------------------------------
# The sampler uses shell builtins only (read, test, arithmetic): no fork per sample. Between
# samples it sleeps HIL_SAMPLE_SLEEP_S in a builtin `read -t` on an idle fifo (0: busy loop):
# under icount sleep=off an idle guest costs no wall time, and guest time cannot stall, so
# ~1.3 ms per sample (7 per 10 ms pulse) is exact; under plain TCG use a busy loop.
value=$(hil_sim_attr trigger_out value) || exit 1
rm -f /tmp/drive.done
mkfifo /tmp/sampler.tick || exit 1
(
  exec 3<> /tmp/sampler.tick
  prev=0 seen=0 samples=0
  while [ ! -e /tmp/drive.done ]; do
    read -r v < "$value"
    if [ "$v" = 1 ] && [ "$prev" = 0 ]; then seen=$((seen + 1)); fi
    prev=$v
    samples=$((samples + 1))
    # shellcheck disable=SC3045 # busybox ash has read -t with fractions
    if [ "$sample_sleep_s" != 0 ]; then read -r -t "$sample_sleep_s" -u 3 _; fi
  done
  echo "{\"probe\":\"sample\",\"line\":\"trigger_out\",\"pulses_seen\":$seen,\"samples\":$samples}" \
    > /tmp/sample.json
) &
sampler=$!
usleep 200000
"$probe" drive "$HIL_CHIP" trigger_out "$rate_hz" "$pulses" "$master_width_ms" > /tmp/drive.json
drive_rc=$?
usleep 100000
touch /tmp/drive.done
wait "$sampler"
[ "$drive_rc" -eq 0 ] || exit 1
hil_report /tmp/drive.json /tmp/sample.json

#!/bin/sh
# Guest payload of the mocapd hardware-in-loop test (hil-mocapd.sh builds it): mocapd, static for
# the guest arch and built with an allocation counter (mocapd_alloc_count), runs on a PGM frame
# sequence of the synthetic bar scene (model.blob, frames/) with a GPIO trigger through gpio-sim:
#   slave   gpio-in on "trigger", hil_gpio_probe pulses it at 30 Hz (HIL_PULSES pulses), the
#           poses also recorded with --bvh
#   strobe  gpio-in with --strobe-lines strobe0,strobe1; every 10th trigger lacks strobe1
#   master  gpio-out on "trigger_out" at 30 Hz, 10 ms pulses; this script counts the rising
#           transitions in gpio-sim's value attribute, as a camera input would see them
#   storm   gpio-in, pulses at HIL_STORM_RATE_HZ (faster than mocapd handles them), then
#           HIL_RECOVER_PULSES at 30 Hz: counted missed triggers, then every trigger a pose
#   resume  gpio-in with --trigger-rate-hz 30: a burst, a pause of HIL_PAUSE_S, a burst: the pause
#           is counted as missed triggers by time, and poses resume
#   errors  a missing chip and a busy line: exit 1 with one line, no output
# Every mocapd stdout line, its counters line and its allocation count go to the console as
# HIL-JSON lines tagged with the phase; the host (check-mocapd.py) judges them.
. /hil/lib.sh
if [ -f ./hil-params.env ]; then . ./hil-params.env; fi
pulses=${HIL_PULSES:-300}
storm_pulses=${HIL_STORM_PULSES:-200}
storm_rate_hz=${HIL_STORM_RATE_HZ:-500}
recover_pulses=${HIL_RECOVER_PULSES:-60}
burst_pulses=${HIL_BURST_PULSES:-45}
pause_s=${HIL_PAUSE_S:-2}
probe=./hil_gpio_probe
mocapd=./mocapd_alloc_count
common="--blob ./model.blob --camera files:./frames --filter off"
pull=$(hil_sim_attr trigger pull) || exit 1

tag() { # PHASE KIND FILE: every JSON line of FILE with "phase" and "kind" added, as HIL-JSON
  while IFS= read -r l; do
    case "$l" in
      '{'*) echo "HIL-JSON {\"phase\":\"$1\",\"kind\":\"$2\",${l#\{}" ;;
    esac
  done < "$3"
}

stamps() { # PHASE FILE: a stamp file (one ns value per line) as one HIL-JSON line
  printf 'HIL-JSON {"phase":"%s","kind":"pulse_stamps","ns":[' "$1"
  sep=
  while IFS= read -r t; do printf '%s%s' "$sep" "$t"; sep=,; done < "$2"
  echo ']}'
}

start_mocapd() { # PHASE ARGS...: mocapd in the background, waits for its start-up line
  phase=$1
  shift
  # shellcheck disable=SC2086 # $common is a word list on purpose
  "$mocapd" $common "$@" > "/tmp/$phase.out" 2> "/tmp/$phase.err" &
  mocapd_pid=$!
  hil_wait_for "/tmp/$phase.err" "mocapd: blob" 30 || { cat "/tmp/$phase.err"; exit 1; }
}

stop_mocapd() { # PHASE: SIGINT, wait, report its lines
  usleep 300000  # the last trigger's pose is out well before this
  kill -INT "$mocapd_pid"
  wait "$mocapd_pid"
  rc=$?
  echo "HIL-JSON {\"phase\":\"$1\",\"kind\":\"exit\",\"code\":$rc}"
  tag "$1" line "/tmp/$1.out"
  tag "$1" stderr "/tmp/$1.err"
  grep -v '^{' "/tmp/$1.err" | sed 's/^/mocapd: /'
}

# --- slave ----------------------------------------------------------------------------------
start_mocapd slave --trigger gpio-in:trigger --bvh /tmp/slave.bvh
"$probe" pulse "$pull" 30 "$pulses" 5 /tmp/slave.pulses > /tmp/slave.pulse.json || exit 1
stop_mocapd slave
stamps slave /tmp/slave.pulses
bvh_frames=$(sed -n 's/^Frames: *\([0-9]*\).*/\1/p' /tmp/slave.bvh)
bvh_motion=$(($(sed -n '/^Frame Time/,$p' /tmp/slave.bvh | wc -l) - 1))
echo "HIL-JSON {\"phase\":\"slave\",\"kind\":\"bvh\",\"frames\":${bvh_frames:-0},\"motion_lines\":$bvh_motion}"

# --- master ---------------------------------------------------------------------------------
value=$(hil_sim_attr trigger_out value) || exit 1
rm -f /tmp/master.done
mkfifo /tmp/sampler.tick || exit 1
(
  exec 3<> /tmp/sampler.tick
  prev=0 seen=0 samples=0
  while [ ! -e /tmp/master.done ]; do
    read -r v < "$value"
    if [ "$v" = 1 ] && [ "$prev" = 0 ]; then seen=$((seen + 1)); fi
    prev=$v
    samples=$((samples + 1))
    # shellcheck disable=SC3045 # busybox ash has read -t with fractions
    read -r -t 0.001 -u 3 _
  done
  echo "{\"pulses_seen\":$seen,\"samples\":$samples}" > /tmp/master.sample
) &
sampler=$!
usleep 200000
# shellcheck disable=SC2086
"$mocapd" $common --trigger gpio-out:trigger_out --trigger-rate-hz 30 --pulse-us 10000 \
  --frames "$pulses" > /tmp/master.out 2> /tmp/master.err
rc=$?
usleep 100000
touch /tmp/master.done
wait "$sampler"
echo "HIL-JSON {\"phase\":\"master\",\"kind\":\"exit\",\"code\":$rc}"
tag master sample /tmp/master.sample
tag master line /tmp/master.out
tag master stderr /tmp/master.err

# --- storm, then recovery at 30 Hz ----------------------------------------------------------
start_mocapd storm --trigger gpio-in:trigger
"$probe" pulse "$pull" "$storm_rate_hz" "$storm_pulses" 1 /tmp/storm.pulses > /dev/null || exit 1
usleep 300000
"$probe" pulse "$pull" 30 "$recover_pulses" 5 /tmp/recover.pulses > /dev/null || exit 1
stop_mocapd storm
stamps storm /tmp/storm.pulses
stamps recover /tmp/recover.pulses

# --- a generator that stops and resumes -----------------------------------------------------
start_mocapd resume --trigger gpio-in:trigger --trigger-rate-hz 30
"$probe" pulse "$pull" 30 "$burst_pulses" 5 /tmp/resume1.pulses > /dev/null || exit 1
sleep "$pause_s"
"$probe" pulse "$pull" 30 "$burst_pulses" 5 /tmp/resume2.pulses > /dev/null || exit 1
stop_mocapd resume
stamps resume1 /tmp/resume1.pulses
stamps resume2 /tmp/resume2.pulses

# --- exposure strobes: every 10th trigger without camera 1's strobe ------------------------
# The generator is this shell (builtins only, timed by read -t on an idle fifo): both strobes
# rise just before the trigger (within the check's 1 ms), as a camera's strobe precedes its frame.
strobe_pulses=${HIL_STROBE_PULSES:-60}
start_mocapd strobe --trigger gpio-in:trigger --strobe-lines strobe0,strobe1
s0=$(hil_sim_attr strobe0 pull) || exit 1
s1=$(hil_sim_attr strobe1 pull) || exit 1
mkfifo /tmp/strobe.tick || exit 1
exec 4<> /tmp/strobe.tick
i=0
while [ "$i" -lt "$strobe_pulses" ]; do
  echo pull-up > "$s0"
  if [ $((i % 10)) -ne 9 ]; then echo pull-up > "$s1"; fi
  echo pull-up > "$pull"
  # shellcheck disable=SC3045 # busybox ash has read -t with fractions
  read -r -t 0.005 -u 4 _
  echo pull-down > "$pull"
  echo pull-down > "$s0"
  echo pull-down > "$s1"
  # shellcheck disable=SC3045
  read -r -t 0.028 -u 4 _
  i=$((i + 1))
done
exec 4<&-
stop_mocapd strobe
echo "HIL-JSON {\"phase\":\"strobe\",\"kind\":\"plan\",\"pulses\":$strobe_pulses,\"without_strobe1\":$((strobe_pulses / 10))}"

# --- errors: a missing chip, a busy line ----------------------------------------------------
for spec in gpiochip-none:0 busy; do
  if [ "$spec" = busy ]; then
    start_mocapd holder --trigger gpio-in:trigger
    line=trigger
  else
    line=$spec
  fi
  # shellcheck disable=SC2086
  "$mocapd" $common --trigger "gpio-in:$line" > /tmp/error.out 2> /tmp/error.err
  rc=$?
  lines=$(wc -l < /tmp/error.out)
  msg=$(grep -v '^{' /tmp/error.err | head -n 1 | sed 's/\\/\\\\/g; s/"/\\"/g')
  echo "HIL-JSON {\"phase\":\"errors\",\"kind\":\"error\",\"case\":\"$spec\",\"code\":$rc,\"stdout_lines\":$lines,\"message\":\"$msg\"}"
  if [ "$spec" = busy ]; then
    # --list while the holder has the line: names, directions and the consumer.
    "$mocapd" --list > /tmp/list.out 2> /tmp/list.err
    rc=$?
    echo "HIL-JSON {\"phase\":\"list\",\"kind\":\"exit\",\"code\":$rc}"
    while IFS= read -r l; do
      l=$(echo "$l" | sed 's/\\/\\\\/g; s/"/\\"/g')
      echo "HIL-JSON {\"phase\":\"list\",\"kind\":\"text\",\"line\":\"$l\"}"
    done < /tmp/list.out
    kill -INT "$mocapd_pid"
    wait "$mocapd_pid"
  fi
done
# --- UDP output on the guest's loopback ----------------------------------------------------
ip link set lo up || ifconfig lo 127.0.0.1 up
./hil_udp_listen 9000 1500 /tmp/udp.out > /tmp/udp.json 2> /tmp/udp.err &
listener=$!
hil_wait_for /tmp/udp.err listening 20 || { cat /tmp/udp.err; exit 1; }
# shellcheck disable=SC2086
"$mocapd" $common --trigger soft:100 --frames 50 --output udp:127.0.0.1:9000 > /tmp/udp.stdout 2> /tmp/udp.mocapd.err
rc=$?
wait "$listener"
echo "HIL-JSON {\"phase\":\"udp\",\"kind\":\"exit\",\"code\":$rc,\"stdout_lines\":$(wc -l < /tmp/udp.stdout)}"
tag udp received /tmp/udp.json
tag udp line /tmp/udp.out
tag udp stderr /tmp/udp.mocapd.err

# --- V4L2 through vivid: two virtual capture devices, mmap streaming, background model ------
# vivid's webcam input draws a test pattern (colour bars, a changing text overlay), not the bar
# scene: this checks the capture path (formats, buffers, sequences, timestamps, sync, no
# allocation), not pose accuracy.
vivid_loaded=true
while IFS= read -r m; do
  if [ "$m" = vivid ]; then
    insmod "./vivid/$m.ko" n_devs=2 node_types=0x1,0x1 num_inputs=1,1 || vivid_loaded=false
  else
    insmod "./vivid/$m.ko" || vivid_loaded=false
  fi
done < ./vivid/order
echo "HIL-JSON {\"phase\":\"vivid\",\"kind\":\"load\",\"loaded\":$vivid_loaded,\"devices\":\"$(echo /dev/video*)\"}"
# shellcheck disable=SC2086
"$mocapd" --blob ./rig-320x180.blob --camera v4l2:/dev/video0,/dev/video1 --frames 60 --filter off \
  > /tmp/vivid.out 2> /tmp/vivid.err
rc=$?
echo "HIL-JSON {\"phase\":\"vivid\",\"kind\":\"exit\",\"code\":$rc}"
tag vivid line /tmp/vivid.out
tag vivid stderr /tmp/vivid.err
grep -v '^{' /tmp/vivid.err | sed 's/^/vivid: /'

# --- the GPIO chip vanishes mid-run (last: it takes the simulated chip away) ----------------
start_mocapd vanish --trigger gpio-in:trigger
"$probe" pulse "$pull" 30 10 5 /tmp/vanish.pulses > /dev/null || exit 1
usleep 200000
if echo 0 > /sys/kernel/config/gpio-sim/hil/live; then live_rc=0; else live_rc=1; fi
n=0
while kill -0 "$mocapd_pid" 2> /dev/null && [ "$n" -lt 30 ]; do usleep 100000; n=$((n + 1)); done
if kill -0 "$mocapd_pid" 2> /dev/null; then
  still_running=true
  kill -INT "$mocapd_pid"
else
  still_running=false
fi
wait "$mocapd_pid"
rc=$?
echo "HIL-JSON {\"phase\":\"vanish\",\"kind\":\"exit\",\"code\":$rc,\"live_write_rc\":$live_rc,\"running_3s_after\":$still_running}"
tag vanish line /tmp/vanish.out
tag vanish stderr /tmp/vanish.err
msg=$(grep -v '^{' /tmp/vanish.err | grep -v '^mocapd: blob' | head -n 1 | sed 's/\\/\\\\/g; s/"/\\"/g')
echo "HIL-JSON {\"phase\":\"vanish\",\"kind\":\"message\",\"text\":\"$msg\"}"
exit 0

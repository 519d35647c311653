# Helpers for a payload's run.sh inside the HIL VM (sourced: `. /hil/lib.sh`). Also loads
# /run/hil.env: HIL_ARCH, HIL_CHIP (e.g. gpiochip1), HIL_SIM_SYSFS (gpio-sim's per-chip sysfs
# directory), HIL_LINES and HIL_LINE_<name>=<offset> for every named line.
. /run/hil.env

hil_offset() { # LINE_NAME -> offset on $HIL_CHIP
  eval "o=\${HIL_LINE_$1:-}"
  [ -n "$o" ] || { echo "hil: no line named '$1' (lines: $HIL_LINES)" >&2; return 1; }
  echo "$o"
}

hil_sim_attr() { # LINE_NAME ATTR(pull|value) -> sysfs path of that attribute
  o=$(hil_offset "$1") || return 1
  echo "$HIL_SIM_SYSFS/sim_gpio$o/$2"
}

hil_pull() { # LINE_NAME up|down: what an external device driving the pin would do
  p=$(hil_sim_attr "$1" pull) || return 1
  echo "pull-$2" > "$p"
}

hil_report() { # FILE... : every JSON line, marked so that the host finds it in the console log
  for f in "$@"; do
    while IFS= read -r l; do echo "HIL-JSON $l"; done < "$f"
  done
}

hil_wait_for() { # FILE PATTERN TIMEOUT_S: wait until FILE contains PATTERN
  n=0
  while ! grep -q "$2" "$1" 2>/dev/null; do
    n=$((n + 1))
    [ "$n" -le $(($3 * 100)) ] || { echo "hil: timed out waiting for '$2' in $1" >&2; return 1; }
    usleep 10000
  done
}

#!/usr/bin/env bash
# Takes a screenshot of the real window under Xvfb: docs/screenshot.png, showing the sample
# care-home day at 12:30 with Mrs Kim selected (map with tracks and beacons, wearer list,
# counts/min bars). Needs Debian's xvfb xauth xdotool imagemagick (the real `import`).
# Usage: scripts/screenshot.sh [OUT.png] [pns-station GUI options...]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/screenshot.png}
shift || true
args=("$@")
if [ ${#args[@]} -eq 0 ]; then
  args=(--log sample-logs/care-home-day.pnslog.gz --at 12:30 --select 1)
fi
cargo build --release --quiet
XDG_CONFIG_HOME=$(mktemp -d)   # a clean first start: nothing persisted
export XDG_CONFIG_HOME
xvfb-run -a -s "-screen 0 ${SCREEN:-1400x900}x24" bash -c '
  target/release/pns-station "$@" &
  pid=$!
  sleep 6
  # egui_plot draws a crosshair under the pointer: move it off the plots.
  xdotool mousemove 5 5 || true
  sleep 1
  import -window root "'"$out"'"
  kill $pid
' _ "${args[@]}"
echo "wrote $out"

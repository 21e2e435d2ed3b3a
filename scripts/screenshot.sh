#!/usr/bin/env bash
# Takes a screenshot of the real window under Xvfb: docs/screenshot.png.
# Needs Debian's xvfb xauth xdotool imagemagick (the real `import`).
# Usage: scripts/screenshot.sh [seconds to let the demo run, default 8] [extra args]
set -euo pipefail
cd "$(dirname "$0")/.."
wait_s=${1:-8}
cargo build --release --quiet
out=docs/screenshot.png
export XDG_CONFIG_HOME=$(mktemp -d)   # a clean first start, nothing persisted
xvfb-run -a -s "-screen 0 1400x900x24" bash -c "
  target/release/pns-station &
  pid=\$!
  sleep $wait_s
  # egui_plot draws a crosshair under the pointer: move it off the plots.
  xdotool mousemove 1399 899 || true
  sleep 1
  import -window root $out
  kill \$pid
"
echo "wrote $out"

#!/usr/bin/env bash
# Room accuracy on real radio: each walk of data/ble_tracks through the station
# (`simulate --recorded-track`, seeds 1-5) with the room's site, assets/sites/ble-lab.ron,
# whose rooms are four quadrants of the plan split at the middle of the receivers' extent,
# and replayed with `replay --summary`. Prints each
# run's room_accuracy (the room shown, causally, against the true room, once a second) and
# the share over all runs' seconds.
# Usage: scripts/ble-room-accuracy.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
data=data/ble_tracks
out=${1:-$(mktemp -d)}
mkdir -p "$out"
cargo build --release --quiet
for trk in "$data"/trk/*.mbd.gz; do
  name=$(basename "$trk" .mbd.gz)
  for seed in 1 2 3 4 5; do
    log=$out/$name-$seed.pnslog
    target/release/pns-station simulate --recorded-track "$trk" --devices "$data/cnf/tetam.dev" \
      --out "$log" --seed "$seed" >/dev/null
    target/release/pns-station replay "$log" --summary | python3 -c "
import json, sys
w = json.load(sys.stdin)['wearers'][0]
print('$name', $seed, w['room_accuracy'], w['room_samples'])"
  done
done | tee "$out/rooms.txt"
python3 - "$out/rooms.txt" <<'PY'
import sys
rows = [l.split() for l in open(sys.argv[1])]
hits = sum(float(r[2]) * int(r[3]) for r in rows)
n = sum(int(r[3]) for r in rows)
print(f"all runs: {hits / n:.3f} of {n} seconds; runs at 0.90 or more: "
      f"{sum(float(r[2]) >= 0.9 for r in rows)} of {len(rows)}")
PY

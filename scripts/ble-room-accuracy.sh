#!/usr/bin/env bash
# Room accuracy on real radio: each walk of ../shared/data/ble_tracks through the station
# (`simulate --recorded-track`, seeds 1-5), its site given four rooms — the quadrants of the
# receivers' extent, split at its middle — and replayed with `replay --summary`. Prints each
# run's room_accuracy (the room shown, causally, against the true room, once a second) and
# the share over all runs' seconds.
# Usage: scripts/ble-room-accuracy.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
data=../shared/data/ble_tracks
out=${1:-$(mktemp -d)}
mkdir -p "$out"
cargo build --release --quiet
for trk in "$data"/trk/*.mbd.gz; do
  name=$(basename "$trk" .mbd.gz)
  for seed in 1 2 3 4 5; do
    log=$out/$name-$seed.pnslog
    target/release/pns-station simulate --recorded-track "$trk" --devices "$data/cnf/tetam.dev" \
      --out "$log" --seed "$seed" >/dev/null
    python3 - "$log.site.ron" <<'PY'
import re, sys
p = sys.argv[1]
s = open(p).read()
es = [float(x) for x in re.findall(r'east_m: (-?[0-9.]+)', s)]
ns = [float(x) for x in re.findall(r'north_m: (-?[0-9.]+)', s)]
me, mn, far = (min(es) + max(es)) / 2, (min(ns) + max(ns)) / 2, 100.0
def q(name, x0, y0, x1, y1):
    return f'(name: "{name}", polygon: [({x0}, {y0}), ({x1}, {y0}), ({x1}, {y1}), ({x0}, {y1})])'
rooms = ",\n".join([q("SW", -far, -far, me, mn), q("SE", me, -far, far, mn),
                    q("NW", -far, mn, me, far), q("NE", me, mn, far, far)])
s = s.replace("        beacons: [", "        rooms: [\n" + rooms + "\n        ],\n        beacons: [", 1)
open(p, "w").write(s)
PY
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

#!/usr/bin/env python3
"""The room's radio residuals on the shared BLE tracks, for docs/accuracy.md.

    python3 -m venv V && V/bin/pip install numpy
    V/bin/python scripts/ble_radio_residuals.py [data/ble_tracks]

Fits rssi = P0 + o_b - 10 n log10(d) (d in 3-D to the unit at 1.83 m, offsets zero-mean) to
every reading at its true position, as `pns-station radio-fit` does, and prints:
* the residuals' spread by distance, and sigma(d)^2 = far^2 + (C/d)^2 by least squares;
* each track's mean residual per receiver (its offset on that walk about the room's), and how
  much those spread against what the readings alone would give;
* the held-out residual RMS of one exponent against one per receiver (ridge-shrunk), each
  track scored with a fit of the other six;
* straight_02's mean residual per receiver along the walk, in 3 m of east;
* whether the desks, walls and columns of the occupancy grid between a receiver and the unit
  take any of the signal (a term per metre of occupied cells on the line between them, fitted
  beside the model and scored on the tracks left out);
* where the radio alone puts straight_02's walker (the posterior mean on a 0.25 m grid from
  each 3 s of readings, no map), with the room's model fitted on the tracks off its path and on
  all seven: how far behind the walker along the path the readings themselves place it.
Readings with a positive RSSI (two in straight_05) are left out, as the program does.
"""
import glob
import gzip
import json
import re
import sys

import numpy as np

ROOT = sys.argv[1] if len(sys.argv) > 1 else "data/ble_tracks"
UNIT_H = 1.83

dev = open(f"{ROOT}/cnf/tetam.dev").read()
D = json.loads(re.search(r"Dongles:(\{.*?\})\s*\n", dev + "\n").group(1))
macs = list(D)
names = [D[m][2] for m in macs]
pos = np.array([D[m][0] for m in macs])
tracks = sorted(glob.glob(f"{ROOT}/trk/*.mbd.gz"))
rows = []
for k, t in enumerate(tracks):
    for line in gzip.open(t, "rt"):
        f = line.split(",")
        if len(f) < 7 or f[1] not in D or float(f[3]) > 0:
            continue
        rows.append((k, macs.index(f[1]), float(f[3]), float(f[4]), float(f[5]), float(f[0])))
A = np.array(rows)
trk, b = A[:, 0].astype(int), A[:, 1].astype(int)
rssi, x, y, T = A[:, 2], A[:, 3], A[:, 4], A[:, 5]
d = np.sqrt((x - pos[b, 0]) ** 2 + (y - pos[b, 1]) ** 2 + (UNIT_H - pos[b, 2]) ** 2)
L = np.log10(np.maximum(d, 0.5))
NB = len(macs)


def fit(m, per_beacon_exponent=False, ridge=0.0):
    cols = 2 + NB + (NB if per_beacon_exponent else 0)
    X = np.zeros((m.sum(), cols))
    i = np.arange(m.sum())
    X[:, 0], X[:, 1] = 1.0, -10 * L[m]
    X[i, 2 + b[m]] = 1.0
    extra = [np.r_[0, 0, np.ones(NB), np.zeros(cols - 2 - NB)] * 1e3]
    if per_beacon_exponent:
        X[i, 2 + NB + b[m]] = -10 * L[m]
        extra.append(np.r_[0, 0, np.zeros(NB), np.ones(NB)] * 1e3)
        for k in range(NB):
            r = np.zeros(cols)
            r[2 + NB + k] = np.sqrt(ridge)
            extra.append(r)
    c = np.linalg.lstsq(np.vstack([X] + extra), np.r_[rssi[m], np.zeros(len(extra))], rcond=None)[0]
    return c


def predict(c, m):
    n = c[1] + (c[2 + NB + b[m]] if len(c) > 2 + NB else 0.0)
    return c[0] + c[2 + b[m]] - 10 * n * L[m]


everything = np.ones(len(rssi), bool)
c = fit(everything)
res = rssi - predict(c, everything)
print(f"{len(rssi)} readings: P0 {c[0]:.1f} dBm, n {c[1]:.2f}, sigma {res.std():.2f} dB")

print("\nspread by distance (robust = 1.4826 x MAD)")
for lo, hi in [(1, 2), (2, 3), (3, 4), (4, 6), (6, 10), (10, 25)]:
    q = (d >= lo) & (d < hi)
    r = res[q]
    mad = 1.4826 * np.median(np.abs(r - np.median(r)))
    print(f"  {lo:>2}-{hi:<2} m  {q.sum():5d} readings  robust {mad:.2f} dB  sd {r.std():.2f} dB")
u = 1 / np.maximum(d, 0.5) ** 2
a, c2 = np.linalg.lstsq(np.c_[np.ones(len(u)), u], res**2, rcond=None)[0]
print(f"  sigma(d)^2 = far^2 + (C/d)^2: far {np.sqrt(a):.2f} dB, C {np.sqrt(max(c2, 0)):.2f} dB m")

print("\neach track's mean residual per receiver, dB")
print("  " + " ".join(f"{n:>8}" for n in names))
M = np.array([[res[(trk == k) & (b == j)].mean() for j in range(NB)] for k in range(len(tracks))])
for k, t in enumerate(tracks):
    print("  " + " ".join(f"{v:+8.1f}" for v in M[k]), " ", t.split("/")[-1].replace("_all_sensors.mbd.gz", ""))
dev_ = M - M.mean(1, keepdims=True)
counts = [((trk == k) & (b == j)).sum() for k in range(len(tracks)) for j in range(NB)]
# A reading per receiver every 0.52 s, independent over 3.2 s: about 6 to one.
noise = res.std() / np.sqrt(np.mean(counts) / (3.2 / 0.52))
print(f"  spread of a track's offsets about the room's: {dev_.std():.2f} dB; "
      f"from the readings' noise alone about {noise:.2f} dB")

print("\nheld-out residual RMS (each track scored with a fit of the other six)")
for label, per, ridge in [("one exponent", False, 0.0), ("an exponent per receiver", True, 1e3)]:
    out = []
    for k in range(len(tracks)):
        cf = fit(trk != k, per, ridge)
        out.extend(rssi[trk == k] - predict(cf, trk == k))
    print(f"  {label}: {np.sqrt(np.mean(np.square(out))):.2f} dB")

k = [i for i, t in enumerate(tracks) if "straight_02" in t]
if k:
    s = trk == k[0]
    print("\nstraight_02: mean residual per receiver (readings) by 3 m of east")
    print("  east   " + " ".join(f"{n:>9}" for n in names))
    for lo in range(0, 18, 3):
        cells = []
        for j in range(NB):
            q = s & (b == j) & (x >= lo) & (x < lo + 3)
            cells.append(f"{res[q].mean():+5.1f}({q.sum():2d})" if q.any() else "    -    ")
        print(f"  {lo:2d}-{lo + 3:<2d}  " + " ".join(cells))


print("\noccupied cells between receiver and unit (occ/tetam_0.1.occ.gz, 1 = desk, wall, column)")
occ_lines = gzip.open(f"{ROOT}/occ/tetam_0.1.occ.gz", "rt").read().split("\n")
cells = {}
for line in occ_lines[1:]:
    if "::" in line:
        at, v = line.split("::")
        cx, cy = json.loads(at)
        cells[(round(cx * 10), round(cy * 10))] = int(v)
GW, GH = max(c[0] for c in cells) + 1, max(c[1] for c in cells) + 1
G = np.zeros((GW, GH))
for (i, j), v in cells.items():
    G[i, j] = v


def occupied_m(x0, y0, x1, y1, skip=0.5):
    """Metres of occupied cells on the line, the first and last half metre left out."""
    dd = np.hypot(x1 - x0, y1 - y0)
    n = max(int(dd / 0.05), 1)
    s = np.linspace(0, 1, n + 1)
    keep = (s * dd > skip) & ((1 - s) * dd > skip)
    i = np.clip(((x0 + (x1 - x0) * s) * 10).round().astype(int), 0, GW - 1)
    j = np.clip(((y0 + (y1 - y0) * s) * 10).round().astype(int), 0, GH - 1)
    return (G[i, j] * keep).sum() * dd / n


OCC = np.array([occupied_m(pos[j, 0], pos[j, 1], xi, yi) for j, xi, yi in zip(b, x, y)])


def fit_occ(m):
    X = np.zeros((m.sum(), 3 + NB))
    X[:, 0], X[:, 1], X[:, 2] = 1.0, -10 * L[m], -OCC[m]
    X[np.arange(m.sum()), 3 + b[m]] = 1.0
    C = np.r_[0, 0, 0, np.ones(NB)] * 1e3
    return np.linalg.lstsq(np.vstack([X, C]), np.r_[rssi[m], 0], rcond=None)[0]


def predict_occ(c, m):
    return c[0] - 10 * c[1] * L[m] - c[2] * OCC[m] + c[3 + b[m]]


plain, with_occ = [], []
for k in range(len(tracks)):
    plain.extend(rssi[trk == k] - predict(fit(trk != k), trk == k))
    with_occ.extend(rssi[trk == k] - predict_occ(fit_occ(trk != k), trk == k))
c_occ = fit_occ(everything)
print(f"  occupied length on the line: mean {OCC.mean():.2f} m, p90 {np.percentile(OCC, 90):.2f} m")
print(f"  fitted on all: a metre occupied changes the reading by {-c_occ[2]:+.2f} dB")
print(f"  held-out RMS: {np.sqrt(np.mean(np.square(plain))):.3f} dB without it, "
      f"{np.sqrt(np.mean(np.square(with_occ))):.3f} dB with it")

k = [i for i, t in enumerate(tracks) if "straight_02" in t]
if k:
    s02 = trk == k[0]
    # The tracks that walk a fifth or more of straight_02's path (examples/real_radio's
    # off-path survey leaves these out with it).
    near = ("straight_02", "rectangular_with_rotation", "rectangular_without_rotation")
    off = np.array([not any(n in tracks[t] for n in near) for t in trk])
    gx, gy = np.meshgrid(np.arange(0, 20.7, 0.25), np.arange(0, 17.6, 0.25), indexing="ij")
    t02, b02, r02, x02 = T[s02], b[s02], rssi[s02], x[s02]

    def east_errors(cf, sigma, r02):
        """(posterior mean − walker, walker) east, m, a second at a time from 3 s of readings."""
        out = []
        for t0 in np.arange(t02[0] + 3, t02[-1], 1.0):
            w = (t02 > t0 - 3) & (t02 <= t0)
            ll = np.zeros(gx.shape)
            for j in np.where(w)[0]:
                dd = np.sqrt((gx - pos[b02[j], 0]) ** 2 + (gy - pos[b02[j], 1]) ** 2
                             + (UNIT_H - pos[b02[j], 2]) ** 2)
                mu = cf[0] + cf[2 + b02[j]] - 10 * cf[1] * np.log10(np.maximum(dd, 0.5))
                z = (r02[j] - mu) / sigma
                # Student's t (nu 4), each reading a share of an independent one (0.52 / 3.2 s).
                ll += -2.5 * np.log1p(z * z / 4) * (0.52 / 3.2)
            p = np.exp(ll - ll.max())
            p /= p.sum()
            truth = x02[np.argmin(np.abs(t02 - t0))]
            out.append(((p * gx).sum() - truth, truth))
        return out

    rng = np.random.default_rng(1)
    for label, m, draws in [
        ("the tracks off its path", off, 0),
        ("all seven", everything, 0),
        ("all seven, readings drawn from it at the walker 20 times (the method's own pull)",
         everything, 20),
    ]:
        cf = fit(m)
        sigma = (rssi[m] - predict(cf, m)).std()
        print(f"\nstraight_02 (walking west), the radio alone with the model of {label}: east error "
              "of its 3 s posterior mean (+ is behind the walker)")
        if draws:
            errs = []
            for _ in range(draws):
                drawn = predict(cf, s02) + sigma * rng.standard_normal(s02.sum())
                errs.extend(east_errors(cf, sigma, drawn))
        else:
            errs = east_errors(cf, sigma, r02)
        errs = np.array(errs)
        for lo in range(0, 18, 3):
            q = (errs[:, 1] >= lo) & (errs[:, 1] < lo + 3)
            if q.any():
                print(f"  walker {lo:2d}-{lo + 3:<2d} m east: mean {errs[q, 0].mean():+.2f} m")

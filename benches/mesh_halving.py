"""Mesh-halving table of the default channels (benches/mesh_halving.sh; issue 11 defect 10).

Usage: python mesh_halving.py OUT_CSV DIR...   with each DIR = .../le{L}_v{V}_s{S} holding the
timeseries.parquet of `maglev simulate`. Window: from t = 2 lambda_max / v (the rear magnet leaves
the lead-in taper, as `maglev run`) to the end. Per channel: the peak on the physical side (signed
minimum for deflections, largest |x| for accelerations and gap deviations, maximum for the
magnet force), refined by the 3-point parabola (analysis.md §1.1), and sigma = RMS about the window
mean; accelerations also after the zero-phase order-4 Butterworth low-pass at each candidate
cut-off (scipy sosfiltfilt, odd padding of max(scipy's, 3 time constants) samples = the default of
maglev_stochastic::analysis::filter). Prints, per channel and metric, the largest relative change on
halving l_e over the speeds and seeds, and writes every value to OUT_CSV.
"""
import re
import sys
from collections import defaultdict

import numpy as np
import pyarrow.parquet as pq
from scipy import signal

LAMBDA_MAX_M = 80.0
CUTOFFS_HZ = [20.0, 30.0, 64.0, 100.0]
SIDE = {
    "span3_mid_disp_m": "min", "car_disp_m": "min", "magnet1_force_n": "max",
    "span3_mid_accel_m_s2": "abs", "car_accel_m_s2": "abs", "magnet1_gap_dev_m": "abs",
    "car_front_accel_m_s2": "abs", "car_rear_accel_m_s2": "abs",
}


def padlen(sos):
    """max(scipy default, ceil(3 tau)), tau = -1/ln|z_max| samples (filter.rs Padding::default)."""
    ntaps = 2 * len(sos) + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum())
    r = max(abs(s[4]) if s[5] == 0 else np.sqrt(abs(s[5])) for s in sos)
    return max(3 * ntaps, int(np.ceil(3 * (-1.0 / np.log(r)))))


def peak(x, side):
    """Refined extreme on the physical side: 3-point parabola through the extreme sample."""
    y = -x if side == "min" else (np.abs(x) if side == "abs" else x)
    i = int(np.argmax(y))
    v = y[i]
    if 0 < i < len(y) - 1:
        a, b, c = y[i - 1], y[i], y[i + 1]
        den = a - 2 * b + c
        if den < 0:
            v = b - 0.125 * (a - c) ** 2 / den
    return -v if side == "min" else v


def metrics(path, v_km_h):
    t = pq.read_table(path)
    ts = np.asarray(t["t_s"])
    fs = (len(ts) - 1) / (ts[-1] - ts[0])
    w = ts >= LAMBDA_MAX_M * 2 / (v_km_h / 3.6)
    out = {}
    for ch, side in SIDE.items():
        x = np.asarray(t[ch])
        variants = [("raw", x)]
        if "accel" in ch:
            for fc in CUTOFFS_HZ:
                sos = signal.butter(4, fc, fs=fs, output="sos")
                variants.append((f"lp{fc:g}", signal.sosfiltfilt(sos, x, padlen=padlen(sos))))
        for name, y in variants:
            yw = y[w]
            out[(ch, name, "peak")] = peak(yw, side)
            out[(ch, name, "sigma")] = float(np.std(yw))
    return out


def main():
    rows = {}
    for d in sys.argv[2:]:
        m = re.search(r"le([0-9.]+)_v([0-9.]+)_s([0-9]+)$", d.rstrip("/"))
        le, v, s = float(m[1]), float(m[2]), int(m[3])
        rows[(le, v, s)] = metrics(d + "/timeseries.parquet", v)
    les = sorted({k[0] for k in rows}, reverse=True)
    worst = defaultdict(lambda: (0.0, ""))
    with open(sys.argv[1], "w") as f:
        f.write("channel,variant,metric,speed_km_h,seed," + ",".join(f"le_{l:g}" for l in les)
                + ",halving_change_1,halving_change_2\n")
        for (v, s) in sorted({(k[1], k[2]) for k in rows}):
            have = [l for l in les if (l, v, s) in rows]
            for key in rows[(have[0], v, s)]:
                vals = [rows[(l, v, s)][key] for l in have]
                changes = [abs(b / a - 1.0) for a, b in zip(vals[1:], vals[:-1])]
                f.write(",".join([*key, f"{v:g}", str(s)]
                                 + [f"{rows[(l, v, s)][key]:.6e}" if (l, v, s) in rows else ""
                                    for l in les]
                                 + [f"{c:.4e}" for c in changes] + [""] * (2 - len(changes)))
                        + "\n")
                for j, c in enumerate(changes):
                    k = (*key, f"{have[j]:g}->{have[j + 1]:g}")
                    if c >= worst[k][0]:
                        worst[k] = (c, f"{v:g} km/h seed {s}")
    print(f"{'channel':22} {'variant':8} {'metric':6} {'halving':10} {'max change':>10}  where")
    for k in sorted(worst):
        c, where = worst[k]
        flag = "" if c <= 0.02 else "  > 2 %"
        print(f"{k[0]:22} {k[1]:8} {k[2]:6} {k[3]:10} {100 * c:9.2f} %  {where}{flag}")


main()

"""The deck accelerations of a 1 ms record against a 0.1 ms record of the same passage (same
time step), both low-passed by scipy's zero-phase Butterworth at the deck cut-off of analysis.md
§4, max(30 Hz, 1.5 f1, f3) from the closed-form bare-span frequencies: away from the record's
ends the coarse record must be the fine one's every tenth sample to TOL of the peak (largest
difference) and of the RMS. Point samples of the per-step accelerations alias the mesh's
element-scale modes into the band (4.4 % of the peak, 1.7 % RMS on two spans at 80 km/h); the
anti-aliased record leaves the pass-band ripple and stop band of its FIR (1e-4 each) and the
difference of the two digital Butterworth filters (bilinear transforms at 1 and 10 kHz), 3.2e-4
and 2.1e-4 measured, so TOL is 2e-3 of the peak and 1e-3 of the RMS.
Usage: check_accel_sampling.py COARSE.parquet FINE.parquet EI m L T_FROM"""
import sys
import numpy as np
import pyarrow.parquet as pq
from scipy.signal import butter, sosfiltfilt

coarse, fine = pq.read_table(sys.argv[1]), pq.read_table(sys.argv[2])
ei, m, length, t_from = map(float, sys.argv[3:7])
f = [j * j * np.pi / (2 * length**2) * np.sqrt(ei / m) for j in (1, 3)]
cutoff = max(30.0, 1.5 * f[0], f[1])
TOL_PEAK, TOL_RMS = 2e-3, 1e-3


def filtered(t):
    ts = np.asarray(t["t_s"])
    fs = 1.0 / (ts[1] - ts[0])
    sos = butter(4, cutoff, fs=fs, output="sos")
    return ts, {c: sosfiltfilt(sos, np.asarray(t[c])) for c in t.column_names if c.endswith("_mid_accel_m_s2")}


tc, yc = filtered(coarse)
tf, yf = filtered(fine)
step = round((tc[1] - tc[0]) / (tf[1] - tf[0]))
assert np.allclose(tf[::step][: len(tc)], tc, rtol=0, atol=1e-9), "the records share their sample times"
w = (tc >= t_from) & (tc <= tc[-1] - 0.1)
bad = []
for c in yc:
    a, b = yc[c][w], yf[c][::step][: len(tc)][w]
    peak = np.max(np.abs(b))
    d_peak = np.max(np.abs(a - b)) / peak
    d_rms = np.sqrt(np.mean((a - b) ** 2) / np.mean(b * b))
    print(f"{c}: cut-off {cutoff:.2f} Hz, peak {peak:.4e}, largest difference {d_peak:.2e} of it, RMS difference {d_rms:.2e}")
    if not (d_peak <= TOL_PEAK and d_rms <= TOL_RMS):
        bad.append(c)
if bad:
    raise SystemExit(f"aliased: {bad}")

"""Compares maglev's zero-phase Butterworth low-pass with scipy.signal (analysis.md §1.1).

Usage: python3 check_filter.py CASES.json
CASES.json is written by tests/filter_vs_scipy.rs: for each case the order, cut-off, sample rate,
the input record and maglev's sos, sosfilt_zi, one forward sosfilt pass from rest, sosfiltfilt
with scipy's default padlen and with maglev's default padding (and its padlen). Every quantity
must equal scipy's to 1e-10 relative to its largest magnitude. Exits non-zero on any mismatch or
when numpy/scipy are missing. Prints "all filter checks passed" at the end.
"""
import json
import sys

import numpy as np
from scipy import signal

TOL = 1e-10


def close(name, got, want):
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    if got.shape != want.shape:
        raise SystemExit(f"{name}: shape {got.shape} != scipy {want.shape}")
    scale = max(np.abs(want).max(), 1e-300)
    err = np.abs(got - want).max() / scale
    if not err <= TOL:
        raise SystemExit(f"{name}: relative difference {err:.3e} > {TOL:g}")
    return err


def main():
    cases = json.load(open(sys.argv[1]))
    worst = 0.0
    for c in cases:
        n, fc, fs = c["order"], c["cutoff_hz"], c["fs_hz"]
        x = np.asarray(c["x"])
        tag = f"order {n}, fc {fc} Hz, fs {fs} Hz, {len(x)} samples"
        sos = signal.butter(n, fc, fs=fs, output="sos")
        worst = max(worst, close(f"{tag}: sos", c["sos"], sos))
        worst = max(worst, close(f"{tag}: sosfilt_zi", c["zi"], signal.sosfilt_zi(sos)))
        worst = max(worst, close(f"{tag}: sosfilt", c["forward"], signal.sosfilt(sos, x)))
        worst = max(worst, close(f"{tag}: sosfiltfilt", c["zero_phase_scipy_pad"],
                                 signal.sosfiltfilt(sos, x)))
        worst = max(worst, close(f"{tag}: sosfiltfilt padlen={c['padlen_default']}",
                                 c["zero_phase_default_pad"],
                                 signal.sosfiltfilt(sos, x, padlen=c["padlen_default"])))
        print(f"{tag}: ok")
    print(f"{len(cases)} cases, largest relative difference {worst:.2e}")
    print("all filter checks passed")


main()

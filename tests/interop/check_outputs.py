"""Interoperability checks: every kind of output read by pyarrow, and `maglev psd` against
scipy.signal.welch itself (analysis.md §2.3: max |P - P_scipy| <= 1e-10 * max P_scipy).

Run by tests/interop.rs as: python3 check_outputs.py MAGLEV_BINARY WORK_DIR
"""
import json
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from scipy import signal

maglev, work = sys.argv[1], Path(sys.argv[2])
REQUIRED = ["crate_name", "crate_version", "git_commit", "file_kind", "units_system", "scenario_name",
            "scenario_hash", "scenario_json", "seed", "seed_derivation", "rng", "n_realizations",
            "sign_convention"]
failures = []


def check(cond, msg):
    if not cond:
        failures.append(msg)


def run(*args):
    p = subprocess.run([maglev, *args], cwd=work, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"maglev {' '.join(args)} failed: {p.stderr}")
    return p.stdout


def read(path):
    t = pq.read_table(work / path)
    footer = {k.decode(): v.decode() for k, v in pq.read_metadata(work / path).metadata.items() if k != b"ARROW:schema"}
    schema_md = {k.decode(): v.decode() for k, v in (t.schema.metadata or {}).items() if k != b"ARROW:schema"}
    # the data checksum is footer-only: the CRC-32 of the file's first n bytes, checked here
    # independently of the crate's own reader
    crc = footer.pop("data_crc32", None)
    schema_md.pop("data_crc32", None)
    check(crc is not None, f"{path}: footer lacks data_crc32")
    if crc is not None:
        want, n = crc.split(":")
        data = (work / path).read_bytes()
        check(int(n) < len(data) and zlib.crc32(data[: int(n)]) == int(want, 16),
              f"{path}: data_crc32 {crc} does not match zlib.crc32 of its first {n} bytes")
    check(footer == schema_md, f"{path}: footer and schema metadata differ")
    for k in REQUIRED:
        check(k in footer, f"{path}: required key {k} missing")
    check(footer["scenario_hash"].startswith("sha256:") and len(footer["scenario_hash"]) == 71, f"{path}: hash format")
    json.loads(footer["scenario_json"])
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in t.schema}
    return t, footer, units


# --- irregularity (one and several realisations) ---
run("irregularity", "--spectrum", "german_low_vertical", "--length-m", "1000", "--dx-m", "0.125",
    "--wavelength-min-m", "1", "--wavelength-max-m", "80", "--seed", "7", "--out", "irr1.parquet")
t, md, units = read("irr1.parquet")
check(t.column_names == ["x_m", "irregularity_m"], f"irr1 columns {t.column_names}")
check(units == {"x_m": "m", "irregularity_m": "m"}, f"irr1 units {units}")
check(md["file_kind"] == "irregularity" and md["seed"] == "7" and md["srm_amplitudes"] == "random", "irr1 metadata")
check(md["spectrum_id"] == "german_low_vertical" and md["band_lambda_min_m"] == "1.0", "irr1 band metadata")
x = t.column("x_m").to_numpy()
r = t.column("irregularity_m").to_numpy()
check(abs(x[1] - 0.125) < 1e-15 and len(x) == 8000, "irr1 grid")
var_target = float(md["band_variance_m2"])
check(0.5 * var_target < r.var() < 1.5 * var_target, f"irr1 variance {r.var()} vs {var_target}")

run("irregularity", "--spectrum", "iso8608_c", "--length-m", "400", "--dx-m", "0.05",
    "--wavelength-min-m", "0.5", "--wavelength-max-m", "40", "--realizations", "4", "--method", "random-phase",
    "--out", "irr4.parquet")
t, md, units = read("irr4.parquet")
check(t.column_names == ["realization", "x_m", "irregularity_m"], f"irr4 columns {t.column_names}")
rz = t.column("realization").to_numpy()
check(list(np.unique(rz)) == [0, 1, 2, 3] and md["n_realizations"] == "4", "irr4 realisations")
for i in range(4):
    ri = t.column("irregularity_m").to_numpy()[rz == i]
    # deterministic amplitudes: the variance over one period equals the target exactly
    check(abs(ri.var() / float(md["band_variance_m2"]) - 1) < 1e-9, f"irr4 realisation {i} variance")

# --- psd against scipy.signal.welch ---
rng = np.random.default_rng(12345)
cases = [
    dict(n=20000, fs=100.0, nperseg=256, overlap=0.5, window="hann", detrend="constant", nfft=None),
    dict(n=20001, fs=37.5, nperseg=1000, overlap=0.75, window="hamming", detrend="linear", nfft=None),
    dict(n=9999, fs=1.0, nperseg=333, overlap=0.0, window="boxcar", detrend="none", nfft=None),
    dict(n=12000, fs=200.0, nperseg=512, overlap=0.5, window="hann", detrend="linear", nfft=777),
    dict(n=5000, fs=10.0, nperseg=300, overlap=0.5, window="hann", detrend="constant", nfft=600),
]
for i, c in enumerate(cases):
    sig = np.cumsum(rng.standard_normal(c["n"])) * 0.01 + rng.standard_normal(c["n"])
    t_s = np.arange(c["n"]) / c["fs"]
    np.savetxt(work / f"rec{i}.csv", np.column_stack([t_s, sig]), delimiter=",", header="t_s,accel_m_s2",
               comments="", fmt="%.17g")
    args = ["psd", f"rec{i}.csv", "--column", "accel_m_s2", "--nperseg", str(c["nperseg"]),
            "--overlap", str(c["overlap"]), "--window", c["window"], "--detrend", c["detrend"], "--unit", "m/s^2",
            "--out", f"psd{i}.parquet"]
    args += ["--time-column", "t_s"] if i % 2 == 0 else ["--fs", str(c["fs"])]
    if c["nfft"]:
        args += ["--nfft", str(c["nfft"])]
    run(*args)
    t, md, units = read(f"psd{i}.parquet")
    noverlap = int(np.floor(c["overlap"] * c["nperseg"]))
    fs = 1.0 / np.mean(np.diff(t_s)) if i % 2 == 0 else c["fs"]
    f_ref, p_ref = signal.welch(sig, fs=fs, window=c["window"], nperseg=c["nperseg"], noverlap=noverlap,
                                nfft=c["nfft"], detrend=c["detrend"] if c["detrend"] != "none" else False,
                                scaling="density")
    p = t.column("psd").to_numpy()
    f = t.column("frequency_hz").to_numpy()
    check(len(p) == len(p_ref), f"case {i}: {len(p)} bins vs scipy {len(p_ref)}")
    if len(p) == len(p_ref):
        err = np.max(np.abs(p - p_ref)) / np.max(p_ref)
        check(err <= 1e-10, f"case {i}: max relative deviation from scipy {err:.3e}")
        check(np.max(np.abs(f - f_ref)) <= 1e-12 * f_ref[-1], f"case {i}: frequencies")
    check(t.column_names == ["frequency_hz", "psd", "ci_lower", "ci_upper", "edof_bin"], f"psd columns {t.column_names}")
    check(units["psd"] == "(m/s^2)^2/Hz" and units["frequency_hz"] == "Hz", f"psd units {units}")
    check(md["psd_convention"] == "one-sided, per Hz" and md["nperseg"] == str(c["nperseg"]), "psd metadata")
    check(md["noverlap"] == str(noverlap) and md["window"] != "none", "psd overlap metadata")
    lo, hi = t.column("ci_lower").to_numpy(), t.column("ci_upper").to_numpy()
    check(np.all(lo <= p) and np.all(p <= hi), f"case {i}: interval brackets estimate")

# median averaging equals scipy's too
sig = rng.standard_normal(10000)
np.savetxt(work / "med.csv", sig[:, None], delimiter=",", header="v", comments="", fmt="%.17g")
run("psd", "med.csv", "--column", "v", "--fs", "50", "--nperseg", "256", "--average", "median", "--unit", "m",
    "--out", "med.parquet")
t, md, _ = read("med.parquet")
_, p_ref = signal.welch(sig, fs=50, nperseg=256, average="median")
err = np.max(np.abs(t.column("psd").to_numpy() - p_ref)) / np.max(p_ref)
check(err <= 1e-10, f"median: deviation {err:.3e}")
check(md["edof"] == "none" and "ci_lower" not in t.column_names, "median has no intervals")

# spatial PSD of a stacked irregularity file
run("psd", "irr4.parquet", "--column", "irregularity_m", "--x-column", "x_m", "--nperseg", "1024",
    "--out", "psd_sp.parquet")
t, md, units = read("psd_sp.parquet")
check(t.column_names[0] == "n_cyc_m" and units["psd"] == "m^2/(cycle/m)", f"spatial psd {t.column_names} {units}")
check(md["psd_convention"] == "one-sided, per cycle/m" and md["dx_m"] == "0.05", "spatial metadata")

# --- maglev frequency against a scipy re-implementation of analysis.md §13.2/§13.3 (real data) ---
data = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "steel-frame-weimar" / "measurement_1.npy"
if data.exists():
    x = np.load(data)[:, :5]
    fs, nper = 256.0, 8192
    k_seg = (len(x) - nper // 2) // (nper // 2)
    nu = 2 * k_seg / (1 + (1 - 1 / k_seg) / 18)
    from scipy.stats import chi2
    p_min = max(3.0, 10 * np.log10(chi2.ppf(0.975, nu) / chi2.ppf(0.025, nu)))

    def lowest_peak(spec, f):
        band = (f >= 5 * fs / nper) & (f <= 0.4 * fs)
        fb, L = f[band], 10 * np.log10(spec[band])
        peaks, props = signal.find_peaks(L, prominence=p_min)
        k = peaks[0]
        d = 0.5 * (L[k - 1] - L[k + 1]) / (L[k - 1] - 2 * L[k] + L[k + 1])
        return fb[k] + d * fs / nper, props["prominences"][0], band

    f, P = signal.welch(x.T, fs=fs, nperseg=nper)
    band = (f >= 5 * fs / nper) & (f <= 0.4 * fs)
    A = (P[:, band] / np.trapezoid(P[:, band], f[band], axis=1)[:, None]).mean(0)
    A_full = np.zeros_like(f)
    A_full[band] = A
    f_a, prom_a, _ = lowest_peak(np.where(band, A_full, 1.0), f)
    xs = x / np.sqrt(np.trapezoid(P[:, band], f[band], axis=1))
    G = np.zeros((len(f), 5, 5), complex)
    for i in range(5):
        for j in range(5):
            G[:, i, j] = signal.csd(xs[:, i], xs[:, j], fs=fs, nperseg=nper)[1]
    f_b, prom_b, _ = lowest_peak(np.linalg.eigvalsh(G)[:, -1], f)
    for method, f_ref, prom_ref in [("peak", f_a, prom_a), ("fdd", f_b, prom_b)]:
        run("frequency", str(data), "--columns", "0,1,2,3,4", "--fs", "256", "--nperseg", str(nper),
            "--method", method, "--out", f"modal_{method}.parquet")
        t, md, units = read(f"modal_{method}.parquet")
        row = t.to_pylist()[0]
        check(md["file_kind"] == "modal" and units["frequency_hz"] == "Hz", f"modal {method} metadata")
        check(abs(row["frequency_hz"] - f_ref) <= 1e-9, f"modal {method}: {row['frequency_hz']} vs scipy {f_ref}")
        check(abs(row["prominence_db"] - prom_ref) <= 1e-9, f"modal {method}: prominence vs scipy")
        check(row["ci_lower_hz"] <= 1.229 <= row["ci_upper_hz"], f"modal {method}: CI misses 1.229 Hz")

        # the background margin of a credible peak (src/analysis/modal/peak.rs), by scipy: the
        # reported peak stands above the median of the spectrum within ±30 % of its bin by
        # q_chi2(1 − α/M)/median(chi2), M the bins of the band
        spec = A_full if method == "peak" else np.linalg.eigvalsh(G)[:, -1]
        k = int(round(row["f_bin_hz"] / (fs / nper)))
        window = spec[int(np.ceil(k / 1.3)):int(np.floor(k * 1.3)) + 1]
        margin = chi2.ppf(1 - 0.05 / band.sum(), nu) / chi2.median(nu)
        check(spec[k] / np.median(window) >= margin, f"modal {method}: peak below the background margin")

# --- "not identified" is an answer: FDD finds no mode in a record of white noise (exit 2) ---
noise = rng.standard_normal((60_000, 3))
np.save(work / "noise.npy", noise)
fdd = subprocess.run([maglev, "frequency", "noise.npy", "--columns", "0,1,2", "--fs", "50",
                      "--method", "fdd", "--out", "modal_noise_fdd.parquet"],
                     cwd=work, capture_output=True, text=True)
check(fdd.returncode == 2 and "not identified" in fdd.stderr
      and not (work / "modal_noise_fdd.parquet").exists(),
      f"noise record, fdd: exit {fdd.returncode}: {fdd.stderr}")

# --- a small Monte Carlo run: every output read by pyarrow, consistent, plots valid ---
repo = Path(__file__).resolve().parents[2]
text = (repo / "scenarios" / "lowspeed-tongji-5span.toml").read_text()
small = (text.replace("spans = 5", "spans = 2").replace("element_length_m = 1.0", "element_length_m = 2.0")
         .replace("speeds_km_h = [60.0, 80.0, 100.0]", "speeds_km_h = [80.0]")
         .replace("lambda_min_m = 3.0", "lambda_min_m = 4.0").replace("lambda_max_m = 80.0", "lambda_max_m = 20.0"))
small += '\n[[analysis.limits]]\nchannel = "magnet1_gap_dev_m"\nbarrier = "abs"\nthreshold = 2.0e-5\n'
(work / "small.toml").write_text(small)
n_real = 3
run("run", "small.toml", "--realizations", str(n_real), "--seed", "3", "--out", "mc")
kinds = {"psd": "psd", "maxima": "maxima", "exceedance": "exceedance", "summary": "summary",
         "comfort": "comfort", "state": "run_state"}
tables = {}
for name, kind in kinds.items():
    t, md, units = read(f"mc/{name}.parquet")
    check(md["file_kind"] == kind, f"run {name}: file_kind {md['file_kind']}")
    check(md["n_realizations"] == str(n_real) and md["seed"] == "3", f"run {name}: n_realizations/seed")
    check(md["realization_range"] == "0..3", f"run {name}: realization_range")
    for field in t.schema:
        if str(field.type) == "double":
            check(units[field.name] != "", f"run {name}: float column {field.name} has no unit")
    tables[name] = t.to_pylist()
channels = sorted({r["channel"] for r in tables["maxima"]})
check("car_front_accel_m_s2" in channels and "magnet1_gap_dev_m" in channels, f"run channels {channels}")
check(len(tables["maxima"]) == n_real * len(channels), "maxima: one row per passage and channel")
for r in tables["maxima"]:
    check(r["status"] == "ok" and abs(r["absmax"] - max(abs(r["max"]), abs(r["min"]))) == 0, "maxima row")
for r in tables["psd"]:
    check(r["ci_lower"] <= r["psd"] <= r["ci_upper"] and r["realization"] is None, "psd CI brackets the estimate")
    check(r["speed_km_h"] == 80.0, f"psd speed label {r['speed_km_h']!r} is the value written")
for r in tables["exceedance"]:
    check(r["k_exceed"] / r["n_runs"] == r["p_mc"] and r["wilson_low"] <= r["p_mc"] <= r["wilson_high"],
          "exceedance: p_mc and its Wilson interval")
    for col in ("p_poisson_nonstationary", "p_vanmarcke_nonstationary", "p_poisson_stationary"):
        check(r[col] is not None and 0.0 <= r[col] <= 1.0, f"exceedance {col} = {r[col]}")
    check(r["gev_note"] is not None and r["p_gev"] is None, "exceedance: GEV null with its reason for 3 passages")
_, psd_md, psd_units = read("mc/psd.parquet")
_, ex_md, ex_units = read("mc/exceedance.parquet")
check(psd_units["psd"] == "per_row" and psd_md["fs_hz"] and abs(float(psd_md["fs_hz"]) - 1000.0) < 1e-9,
      f"psd fs_hz {psd_md['fs_hz']} is the true 1/output_interval")
pq_fields = {f.name: f.metadata for f in pq.read_schema(work / "mc/psd.parquet")}
check(pq_fields["psd"][b"unit_column"] == b"psd_unit", "psd: per-row unit named by unit_column")
summary = {r["channel"]: r for r in tables["summary"]}
check(summary["span1_mid_disp_m"]["barrier"] == "lower" and summary["span1_mid_disp_m"]["mean_extreme"] < 0,
      f"summary: the deflection's extreme is downward {summary['span1_mid_disp_m']}")
check(summary["magnet1_gap_dev_m"]["barrier"] == "abs" and summary["magnet1_force_n"]["barrier"] == "upper",
      "summary: gap deviation on abs, force on upper")
maxima = tables["maxima"]
for ch, r in summary.items():
    rows = [m for m in maxima if m["channel"] == ch]
    col = {"lower": "min", "upper": "max", "abs": "absmax"}[r["barrier"]]
    check(abs(r["mean_extreme"] - float(np.mean([m[col] for m in rows]))) <= 1e-12 * abs(r["mean_extreme"]),
          f"summary {ch}: mean_extreme is the mean of the maxima's {col}")
    check(all(m["clamp_events"] is not None for m in rows), f"maxima {ch}: clamp_events present")

# defect 1 of issue 11: run's PSD of the random part equals scipy.signal.welch of the same passages
# reproduced by `maglev simulate --realization i`, ensemble mean removed, times R/(R-1), on the same axis
psd_rows = tables["psd"]
passages = []
for i in range(n_real):
    run("simulate", "small.toml", "--speed-km-h", "80", "--irregularity-seed", "3", "--realization", str(i),
        "--out", f"sim{i}")
    passages.append(pq.read_table(work / f"sim{i}" / "timeseries.parquet"))
t_sim = passages[0].column("t_s").to_numpy()
dt_true = np.median(np.diff(t_sim))
check(abs(dt_true - 1e-3) < 1e-12, f"simulate records every {dt_true} s, not the asked 1 ms")
lowpass = json.loads(psd_md["lowpass_hz"])
check(psd_md["lowpass_order"] == "4" and "car_accel_m_s2" in lowpass and lowpass["car_accel_m_s2"] == 30.0,
      f"psd: acceleration low-pass recorded {lowpass}")


def lowpass_filtfilt(x, fc, fs):
    """analysis.md 1.1 filter as scipy does it: order-4 Butterworth, sosfiltfilt with odd padding of
    max(scipy's padlen, 3 time constants of the slowest pole)."""
    sos = signal.butter(4, fc, fs=fs, output="sos")
    r = max(abs(s[4]) if s[5] == 0 else np.sqrt(abs(s[5])) for s in sos)
    scipy_pad = 3 * (2 * len(sos) + 1 - min(int(np.sum(sos[:, 2] == 0)), int(np.sum(sos[:, 5] == 0))))
    return signal.sosfiltfilt(sos, x, padlen=max(scipy_pad, int(np.ceil(3 * -1.0 / np.log(r)))))


for ch in channels:
    rows = [r for r in psd_rows if r["channel"] == ch]
    t0 = rows[0]["analysis_t_start_s"]
    k0 = int(np.searchsorted(t_sim, t0))
    x = np.array([p.column(ch).to_numpy()[k0:] for p in passages])
    if ch in lowpass:
        x = np.array([lowpass_filtfilt(xi, lowpass[ch], 1.0 / dt_true) for xi in x])
    check(x.shape[1] == rows[0]["n_samples"], f"psd {ch}: window of {x.shape[1]} vs {rows[0]['n_samples']} samples")
    x = x - x.mean(axis=0)
    f, P = signal.welch(x, fs=1.0 / dt_true, window="hann", nperseg=rows[0]["nperseg"],
                        noverlap=rows[0]["noverlap"], nfft=rows[0]["nfft"], detrend="constant", axis=-1)
    ref = P.mean(axis=0) * n_real / (n_real - 1)
    got_f = np.array([r["frequency_hz"] for r in rows])
    got = np.array([r["psd"] for r in rows])
    check(np.max(np.abs(got_f - f)) <= 1e-9 * f[-1], f"psd {ch}: frequency axis differs from scipy's")
    check(np.max(np.abs(got - ref)) <= 1e-9 * ref.max(), f"psd {ch}: {np.max(np.abs(got - ref)) / ref.max()} of peak off scipy")
    # exceedance 'sigma': the time average of the ensemble variance of the same passages (ddof 1)
    sigma_ref = np.sqrt(np.mean(x.var(axis=0, ddof=1)))
    ex = [r for r in tables["exceedance"] if r["channel"] == ch]
    check(all(abs(r["sigma"] - sigma_ref) <= 1e-9 * sigma_ref for r in ex),
          f"exceedance {ch}: sigma {ex[0]['sigma']} vs time-averaged ensemble sigma {sigma_ref}")
limit = [r for r in tables["exceedance"] if r["level_source"] == "limit"]
check(len(limit) == 1 and limit[0]["barrier"] == "abs" and limit[0]["level_sigma"] is None, "limit row")
for point in ("centre", "front", "rear"):
    rows = [r for r in tables["comfort"] if r["point"] == point]
    per = [r["sperling_wz"] for r in rows if r["realization"] is not None]
    ens = [r for r in rows if r["realization"] is None]
    check(len(per) == n_real and len(ens) == 1, f"comfort {point}: rows")
    check(abs(ens[0]["sperling_wz"] - float(np.mean(per))) <= 1e-12 * ens[0]["sperling_wz"], f"comfort {point}: mean")
    check(ens[0]["sperling_wz_ci_low"] < ens[0]["sperling_wz"] < ens[0]["sperling_wz_ci_high"], f"comfort {point}: CI")
check(all(r["n_ok"] == n_real for r in tables["summary"]), "summary: n_ok")
for png in ("psd", "maxima", "exceedance", "comfort"):
    check((work / "mc" / f"{png}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{png}.png is a PNG")
for name in ("psd", "maxima", "exceedance", "comfort"):
    svg = (work / "mc" / f"{name}.svg").read_text()
    check("<svg" in svg and "</svg>" in svg and "<polyline" in svg, f"{name}.svg is an SVG with lines")

# pem's exceedance table against its own sigma.parquet, read by pyarrow: window_sigma is the
# random part's sqrt(mean sigma^2(t)) over the analysis window, and the sigma-levels lie k*sigma(t*)
# beyond the barrier-side extreme mu(t*) of the mean (the barrier of `maglev run`)
run("pem", "small.toml", "--speed-km-h", "80", "--lines", "6", "--out", "pem")
sig_t = pq.read_table(work / "pem" / "sigma.parquet")
t0 = float(sig_t.schema.metadata[b"analysis_t_start_s"])
sig = sig_t.to_pylist()
for r in [r for r in pq.read_table(work / "pem" / "exceedance.parquet").to_pylist() if r["level_sigma"] is not None]:
    w = [x for x in sig if x["channel"] == r["channel"] and x["t_s"] >= t0]
    s_ref = float(np.sqrt(np.mean([x["sigma"] ** 2 for x in w])))
    check(abs(r["window_sigma"] - s_ref) <= 1e-9 * s_ref, f"pem {r['channel']}: window_sigma {r['window_sigma']} vs {s_ref}")
    key = {"upper": lambda x: x["mean"], "lower": lambda x: -x["mean"], "abs": lambda x: abs(x["mean"])}[r["barrier"]]
    star = max(w, key=key)
    mu = abs(star["mean"]) if r["barrier"] == "abs" else star["mean"]
    side = -1.0 if r["barrier"] == "lower" else 1.0
    b_ref = mu + side * r["level_sigma"] * star["sigma"]
    check(abs(r["threshold"] - b_ref) <= 1e-9 * abs(b_ref), f"pem {r['channel']} k={r['level_sigma']}: level {r['threshold']} vs {b_ref}")
check(any(r["barrier"] == "lower" for r in pq.read_table(work / "pem" / "exceedance.parquet").to_pylist()),
      "pem: the span deflection on its lower barrier")
# the evolutionary PSD's units, as a reader finds them: quantity_unit is the channel's signal unit
# (as in sigma.parquet), psd_unit that unit squared per Hz, and the psd column points at psd_unit
epsd = pq.read_table(work / "pem" / "evolutionary_psd.parquet")
signal_unit = {r["channel"]: r["quantity_unit"] for r in sig_t.select(["channel", "quantity_unit"]).to_pylist()}
for r in epsd.select(["channel", "quantity_unit", "psd_unit"]).to_pylist():
    u = signal_unit[r["channel"]]
    squared = f"({u})^2/Hz" if "/" in u or "*" in u else f"{u}^2/Hz"
    check(r["quantity_unit"] == u and r["psd_unit"] == squared,
          f"pem evolutionary_psd {r['channel']}: units {r['quantity_unit']!r}, {r['psd_unit']!r} for a signal in {u!r}")
field = epsd.schema.field("psd").metadata or {}
check(field.get(b"unit") == b"per_row" and field.get(b"unit_column") == b"psd_unit",
      f"pem evolutionary_psd: psd field metadata {field}")
emd = pq.read_metadata(work / "pem" / "evolutionary_psd.parquet").metadata
check(emd[b"psd_unit"] == b"per_row" and emd[b"frequency_column"] == b"frequency_hz",
      f"pem evolutionary_psd metadata: psd_unit {emd.get(b'psd_unit')}, frequency_column {emd.get(b'frequency_column')}")

# --- speed labels: what a reader sees is the speed asked for (km/h -> m/s -> km/h does not
# round-trip: 60/3.6*3.6 = 60.00000000000001, 242/3.6*3.6 = 241.99999999999997) ---
run("pem", "small.toml", "--speed-km-h", "60", "--lines", "6", "--out", "pem60")
for f in ("sigma", "evolutionary_psd", "exceedance"):
    said = pq.read_metadata(work / "pem60" / f"{f}.parquet").metadata[b"speed_km_h"].decode()
    check(float(said) == 60.0, f"pem {f}: speed_km_h {said!r}")
run("sweep", str(repo / "scenarios" / "validation-moving-force-1span.toml"), "--speeds", "20:500:37",
    "--smooth", "--out", "sweep")
swept = sorted(set(pq.read_table(work / "sweep" / "sweep.parquet").column("speed_km_h").to_pylist()))
check(swept == [20.0 + 37.0 * k for k in range(13)], f"sweep speeds {swept}")
run("stability", str(repo / "scenarios" / "curved_lateral_bank_coil.toml"), "--out", "stab")
scanned = set(pq.read_table(work / "stab" / "eigenvalues.parquet").column("speed_km_h").to_pylist())
check(len(scanned) > 100 and all(v == round(v) for v in scanned),
      f"stability scan speeds are whole km/h (dv = 1): {sorted(v for v in scanned if v != round(v))[:3]}")

if failures:
    print("\n".join(failures))
    raise SystemExit(1)
print("interop: all checks passed")

//! A generated corpus of malformed inputs over every command and input kind: flags, scenario
//! files, spectrum files, CSV/Parquet/NPY records and output paths. Every case must exit with
//! code 2, name the input as the user wrote it and the value, leave the working folder exactly as
//! it was, and finish within [`CASE_TIMEOUT`] (the binary is killed otherwise, so a hang fails the
//! test instead of hanging CI). The summary line prints the counts the issue asks for.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{maglev, package_root, profile_psd_args};

/// Per-case limit (debug binary on a shared machine; the slowest case takes well under a second).
const CASE_TIMEOUT: Duration = Duration::from_secs(30);

/// One malformed input: the command line, the files it reads (written into a fresh folder that is
/// also the working directory) and the substrings the message must contain (case-insensitive).
struct Case {
    args: Vec<String>,
    files: Vec<(String, Vec<u8>)>,
    needles: Vec<String>,
}

fn case(args: &[&str], files: &[(&str, Vec<u8>)], needles: &[&str]) -> Case {
    Case {
        args: args.iter().map(|s| s.to_string()).collect(),
        files: files
            .iter()
            .map(|(n, b)| (n.to_string(), b.clone()))
            .collect(),
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

fn repo_file(rel: &str) -> String {
    std::fs::read_to_string(package_root().join(rel)).unwrap()
}

/// Every file below `dir`, relative, with its size.
fn listing(dir: &Path) -> BTreeSet<(PathBuf, u64)> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            if p.is_dir() {
                out.insert((rel, 0));
                stack.push(p);
            } else {
                out.insert((rel, e.metadata().map_or(0, |m| m.len())));
            }
        }
    }
    out
}

/// Outcome of one case: `None` if it passed, else what went wrong.
enum Failure {
    Hang,
    Abort(String),
    Exit(Option<i32>, String),
    Message(String, String),
    LeftFiles(Vec<PathBuf>),
}

fn run_case(c: &Case) -> Option<Failure> {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in &c.files {
        let p = dir.path().join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(p, bytes).unwrap();
    }
    let before = listing(dir.path());
    let mut child = Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args(&c.args)
        .current_dir(dir.path())
        .env_remove("MAGLEV_SPECTRA_DIR")
        .env_remove("MAGLEV_MEMORY_LIMIT_GB")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > CASE_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Some(Failure::Hang);
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    if err.contains("panicked") || err.contains("memory allocation") || status.code().is_none() {
        return Some(Failure::Abort(err));
    }
    if status.code() != Some(2) {
        return Some(Failure::Exit(status.code(), err));
    }
    let lower = err.to_lowercase();
    if let Some(n) = c
        .needles
        .iter()
        .find(|n| !lower.contains(&n.to_lowercase()))
    {
        return Some(Failure::Message(n.clone(), err));
    }
    let after = listing(dir.path());
    let left: Vec<PathBuf> = after.difference(&before).map(|(p, _)| p.clone()).collect();
    if !left.is_empty() || after != before {
        return Some(Failure::LeftFiles(left));
    }
    None
}

// ---------------------------------------------------------------------------------------------
// The corpus

fn scenario_cases(out: &mut Vec<Case>) {
    let shipped = repo_file("scenarios/tongji-3span-coarse.toml");
    let float_keys = [
        "span_length_m",
        "ei_n_m2",
        "mass_per_length_kg_m",
        "ea_n",
        "damping_ratio",
        "element_length_m",
        "carriage_mass_kg",
        "carriage_pitch_inertia_kg_m2",
        "bogie_mass_kg",
        "bogie_pitch_inertia_kg_m2",
        "bogie_spacing_m",
        "air_spring_offset_m",
        "air_spring_stiffness_n_m",
        "air_spring_damping_n_s_m",
        "magnet_lever_arm_m",
        "equilibrium_current_a",
        "kp_a_m",
        "kd_a_s_m",
        "nominal_gap_mm",
        "gravity_m_s2",
        "time_step_safety_factor",
        "output_interval_s",
        "free_vibration_s",
        "start_clearance_m",
    ];
    let values = [("-2.5", "-2.5"), ("nan", "nan"), ("1e308", "1e308")];
    for key in float_keys {
        let line = shipped
            .lines()
            .find(|l| l.starts_with(&format!("{key} =")))
            .unwrap_or_else(|| panic!("{key} in the shipped scenario"));
        for (v, shown) in values {
            let text = shipped.replace(line, &format!("{key} = {v}"));
            out.push(case(
                &["modes", "bad.toml"],
                &[("bad.toml", text.into_bytes())],
                &["bad.toml", key, shown],
            ));
        }
    }
    for (key, v) in [
        ("spans", "0"),
        ("spans", "-3"),
        ("bogies", "0"),
        ("bogies", "1000"),
        ("spans", "2.5"),
    ] {
        let line = shipped
            .lines()
            .find(|l| l.starts_with(&format!("{key} =")))
            .unwrap();
        let text = shipped.replace(line, &format!("{key} = {v}"));
        out.push(case(
            &["modes", "bad.toml"],
            &[("bad.toml", text.into_bytes())],
            &["bad.toml", key, v],
        ));
    }
    // structure: unknown key, wrong type, binary garbage, empty file, speeds
    let structural: [(String, &[&str]); 6] = [
        (
            shipped.replace("spans = 3", "spans = 3\nspan_count = 3"),
            &["bad.toml", "span_count"],
        ),
        (
            shipped.replace("span_length_m = 24.0", "span_length_m = \"long\""),
            &["bad.toml", "span_length_m", "long"],
        ),
        (
            shipped.replace("speeds_km_h = [60.0]", "speeds_km_h = [1e9]"),
            &["bad.toml", "speeds_km_h", "1e9"],
        ),
        (
            shipped.replace("speeds_km_h = [60.0]", "speeds_km_h = []"),
            &["bad.toml", "speeds_km_h"],
        ),
        (String::new(), &["bad.toml"]),
        (
            shipped.replace("type = \"maglev_car\"", "type = \"hovercraft\""),
            &["bad.toml", "hovercraft"],
        ),
    ];
    for (text, needles) in structural {
        out.push(case(
            &["modes", "bad.toml"],
            &[("bad.toml", text.into_bytes())],
            needles,
        ));
    }
    let garbage: Vec<u8> = (0..400u32).map(|i| (i * 37 % 251) as u8).collect();
    out.push(case(
        &["modes", "bad.toml"],
        &[("bad.toml", garbage.clone())],
        &["bad.toml"],
    ));
    out.push(case(&["modes", "missing.toml"], &[], &["missing.toml"]));
    // the same malformed scenario through simulate and run: nothing created
    let bad = shipped.replace("ei_n_m2 = 3.15e10", "ei_n_m2 = -1.5");
    for args in [
        &["simulate", "bad.toml", "--speed-km-h", "60", "--out", "sim"][..],
        &["run", "bad.toml", "--out", "runout"][..],
        &[
            "frequency",
            "r.csv",
            "--columns",
            "a",
            "--fs",
            "100",
            "--compare",
            "bad.toml",
        ][..],
    ] {
        out.push(case(
            args,
            &[
                ("bad.toml", bad.clone().into_bytes()),
                ("r.csv", cosine_csv(400).into_bytes()),
            ],
            &["bad.toml", "ei_n_m2", "-1.5"],
        ));
    }
    // curved-track scenarios
    let curved = repo_file("scenarios/curved_vertical_crest_coil.toml");
    for (from, to, needles) in [
        (
            "kp_v_m = 18000.0\n\n[control.vertical]",
            "kp_v_m = -5.0\n\n[control.vertical]",
            &["kp_v_m", "-5"][..],
        ),
        (
            "kd_v_s_m = 500.0",
            "kd_v_s_m = 1e308",
            &["kd_v_s_m", "1e308"][..],
        ),
        (
            "v_max_km_h = 700.0",
            "v_max_km_h = 1e9",
            &["v_max_km_h", "1e9"][..],
        ),
        ("dv_km_h = 1.0", "dv_km_h = 0.0", &["dv_km_h", "0"][..]),
        ("dt_s = 1e-3", "dt_s = -1e-3", &["dt_s", "-0.001"][..]),
        ("paths = 1000", "paths = 0", &["paths", "0"][..]),
        (
            "vertical_radius_m = 2000.0",
            "vertical_radius_m = nan",
            &["vertical_radius_m", "nan"][..],
        ),
        (
            "mode = \"coil\"",
            "mode = \"magic\"",
            &["mode", "magic"][..],
        ),
    ] {
        assert!(curved.contains(from), "{from}");
        let text = curved.replacen(from, to, 1);
        let mut needles = needles.to_vec();
        needles.push("c.toml");
        for cmd in [
            &["stability", "c.toml", "--out", "st"][..],
            &[
                "curve-response",
                "c.toml",
                "--speed-km-h",
                "100",
                "--out",
                "cr",
            ][..],
        ] {
            out.push(case(
                cmd,
                &[("c.toml", text.clone().into_bytes())],
                &needles,
            ));
        }
    }
    let mut kp = curved.replace("kp_v_m = 18000.0", "kp_v_m = 1e308");
    kp.push('\n');
    out.push(case(
        &["stability", "c.toml"],
        &[("c.toml", kp.into_bytes())],
        &["c.toml", "kp_v_m", "1e308"],
    ));
}

fn spectrum_cases(out: &mut Vec<Case>) {
    let file = repo_file("spectra/german_high_speed.toml");
    let mutations: [(&str, &str, &[&str]); 10] = [
        (
            "a       = { value = 4.032e-07",
            "a       = { value = -4.032e-07",
            &["params.a", "-4.032e-7"],
        ),
        (
            "omega_c = { value = 0.8246",
            "omega_c = { value = 0.0",
            &["params.omega_c", "0"],
        ),
        (
            "omega_r = { value = 0.0206",
            "omega_r = { value = nan",
            &["params.omega_r", "nan"],
        ),
        (
            "unit = \"m^2*rad/m\"",
            "unit = \"furlong\"",
            &["params.a.unit", "furlong"],
        ),
        (
            "form = \"german_profile\"",
            "form = \"german_profil\"",
            &["form", "german_profil"],
        ),
        (
            "lambda_min_m = 1.0",
            "lambda_min_m = -1.0",
            &["lambda_min_m", "-1"],
        ),
        ("sided = \"one\"", "sided = \"two\"", &["sided", "two"]),
        (
            "schema_version = 1",
            "schema_version = 7",
            &["schema_version", "7"],
        ),
        (
            "variable = \"rad/m\"",
            "variable = \"hz\"",
            &["variable", "hz"],
        ),
        (
            "component = \"vertical\"",
            "component = \"sideways\"",
            &["component", "sideways"],
        ),
    ];
    for (from, to, needles) in mutations {
        assert!(file.contains(from), "{from}");
        let text = file.replacen(from, to, 1);
        let mut needles = needles.to_vec();
        needles.push("s.toml");
        out.push(case(
            &[
                "irregularity",
                "--spectrum",
                "s.toml#german_low_vertical",
                "--length-m",
                "100",
                "--dx-m",
                "0.25",
                "--wavelength-min-m",
                "1",
                "--wavelength-max-m",
                "80",
                "--out",
                "p.parquet",
            ],
            &[("s.toml", text.clone().into_bytes())],
            &needles,
        ));
        out.push(case(
            &["--spectra-dir", "dir", "spectra"],
            &[("dir/s.toml", text.into_bytes())],
            &needles,
        ));
    }
    out.push(case(
        &["--spectra-dir", "nowhere", "spectra"],
        &[],
        &["nowhere"],
    ));
}

fn irregularity(extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "irregularity",
        "--spectrum",
        "german_low_vertical",
        "--length-m",
        "100",
        "--dx-m",
        "0.25",
        "--wavelength-min-m",
        "1",
        "--wavelength-max-m",
        "80",
        "--out",
        "p.parquet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for pair in extra.chunks(2) {
        if let Some(i) = a.iter().position(|x| x == pair[0]) {
            a[i + 1] = pair[1].to_string();
        } else {
            a.extend(pair.iter().map(|s| s.to_string()));
        }
    }
    a
}

fn flag_cases(out: &mut Vec<Case>) {
    for (flag, v) in [
        ("--length-m", "-100"),
        ("--length-m", "nan"),
        ("--length-m", "1e308"),
        ("--dx-m", "0"),
        ("--dx-m", "inf"),
        ("--dx-m", "50"),
        ("--wavelength-min-m", "-1"),
        ("--wavelength-max-m", "0.5"),
        ("--wavelength-max-m", "nan"),
        ("--realizations", "0"),
        ("--realizations", "abc"),
        ("--spectrum", "no_such_spectrum"),
        ("--method", "fourier"),
        ("--param", "a=1"),
    ] {
        let args = irregularity(&[flag, v]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let needles: &[&str] = if flag == "--param" {
            &["parameter 'a' = 1"]
        } else {
            &[flag, v]
        };
        out.push(case(&args, &[], needles));
    }
    let scen = repo_file("scenarios/tongji-3span-coarse.toml").into_bytes();
    for (args, needles) in [
        (
            &["simulate", "s.toml", "--speed-km-h", "-60"][..],
            &["--speed-km-h", "-60"][..],
        ),
        (
            &["simulate", "s.toml", "--speed-km-h", "0"][..],
            &["--speed-km-h", "0"][..],
        ),
        (
            &["simulate", "s.toml", "--speed-km-h", "1e6"][..],
            &["--speed-km-h", "1e6"][..],
        ),
        (
            &["simulate", "s.toml", "--speed-km-h", "1e-6"][..],
            &["--speed-km-h", "MAGLEV_MEMORY_LIMIT_GB"][..],
        ),
        (
            &["simulate", "s.toml", "--speed-km-h", "nan"][..],
            &["--speed-km-h", "nan"][..],
        ),
        (
            &[
                "simulate",
                "s.toml",
                "--speed-km-h",
                "60",
                "--irregularity-seed",
                "1",
            ][..],
            &["s.toml", "irregularity"][..],
        ),
        (
            &["modes", "s.toml", "--car-position-m", "-5"][..],
            &["--car-position-m", "-5"][..],
        ),
        (
            &["modes", "s.toml", "--car-position-m", "1e9"][..],
            &["--car-position-m", "1000000000"][..],
        ),
        (
            &["modes", "s.toml", "--car-position-m", "nan"][..],
            &["--car-position-m", "nan"][..],
        ),
        (
            &["--threads", "0", "modes", "s.toml"][..],
            &["--threads", "0"][..],
        ),
        (
            &["--threads", "100000", "modes", "s.toml"][..],
            &["--threads", "100000"][..],
        ),
        (
            &["run", "--realizations", "1", "--out", "r"][..],
            &["--realizations", "1"][..],
        ),
        (
            &[
                "run",
                "--first-realization",
                "9223372036854775807",
                "--out",
                "r",
            ][..],
            &["--first-realization", "9223372036854775807"][..],
        ),
        (
            &["run", "s.toml", "--out", "r"][..],
            &["s.toml", "irregularity"][..],
        ),
        (&["merge", "a", "b", "--out", "m"][..], &["a"][..]),
        (&["merge", "a", "--out", "m"][..], &["a"][..]),
        (
            &["curve-response", "c.toml", "--speed-km-h", "-1"][..],
            &["--speed-km-h", "-1"][..],
        ),
        (
            &["curve-response", "c.toml", "--speed-km-h", "1e6"][..],
            &["--speed-km-h", "1e6"][..],
        ),
        (
            &[
                "curve-response",
                "c.toml",
                "--speed-km-h",
                "100",
                "--paths",
                "0",
            ][..],
            &["--paths", "0"][..],
        ),
        (&["stability", "missing.toml"][..], &["missing.toml"][..]),
        (&["plot", "missing.parquet"][..], &["missing.parquet"][..]),
        (&["frobnicate"][..], &["frobnicate"][..]),
    ] {
        out.push(case(
            args,
            &[
                ("s.toml", scen.clone()),
                (
                    "c.toml",
                    repo_file("scenarios/curved_vertical_crest_coil.toml").into_bytes(),
                ),
            ],
            needles,
        ));
    }
}

fn cosine_csv(n: usize) -> String {
    let mut s = String::from("t_s,a,b\n");
    for i in 0..n {
        let t = i as f64 * 0.01;
        s.push_str(&format!(
            "{t},{},{}\n",
            (2.0 * std::f64::consts::PI * 5.0 * t).cos(),
            (i % 7) as f64
        ));
    }
    s
}

fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((header.len() as u16).to_le_bytes());
    out.extend(header.as_bytes());
    out.extend(data);
    out
}

fn record_cases(out: &mut Vec<Case>, parquet: &[u8]) {
    let good = cosine_csv(400);
    let backward = {
        let mut lines: Vec<String> = cosine_csv(1200).lines().map(String::from).collect();
        lines[1000] = lines[1000].replacen("9.99", "9.5", 1);
        lines.join("\n")
    };
    let csvs: Vec<(&str, String, Vec<&str>)> = vec![
        ("empty", String::new(), vec!["r.csv"]),
        ("header only", "t_s,a,b\n".into(), vec!["r.csv"]),
        ("one sample", "t_s,a,b\n0,1,2\n".into(), vec!["r.csv"]),
        (
            "text cell",
            good.replacen("\n0.05,", "\n0.05x,", 1),
            vec!["r.csv", "0.05x"],
        ),
        (
            "nan cell",
            good.replacen("\n0.05,", "\n0.05,nan,", 1)
                .replacen(",nan,1", ",nan", 1),
            vec!["r.csv"],
        ),
        (
            "ragged row",
            good.replacen("\n0.05,", "\n0.05,1,2,", 1),
            vec!["r.csv"],
        ),
        (
            "missing column",
            good.replace("t_s,a,b", "t_s,x,b"),
            vec!["r.csv", "a"],
        ),
        ("backward time", backward, vec!["r.csv", "t_s", "999"]),
        (
            "binary",
            String::from_utf8_lossy(&[0xff, 0x00, 0x13, 0x37]).into_owned(),
            vec!["r.csv"],
        ),
    ];
    for (_, text, needles) in &csvs {
        for cmd in [
            &[
                "psd",
                "r.csv",
                "--column",
                "a",
                "--time-column",
                "t_s",
                "--out",
                "o.parquet",
            ][..],
            &[
                "frequency",
                "r.csv",
                "--columns",
                "a",
                "--time-column",
                "t_s",
            ][..],
        ] {
            out.push(case(cmd, &[("r.csv", text.clone().into_bytes())], needles));
        }
    }
    let f = |args: &[&str], needles: &[&str]| -> Case {
        let mut a = vec!["psd", "r.csv", "--column", "a", "--out", "o.parquet"];
        if !args.contains(&"--fs") {
            a.extend_from_slice(&["--fs", "100"]);
        }
        a.extend_from_slice(args);
        case(&a, &[("r.csv", good.clone().into_bytes())], needles)
    };
    for (args, needles) in [
        (&["--nperseg", "1"][..], &["--nperseg", "1"][..]),
        (&["--nperseg", "100000"][..], &["--nperseg", "100000"][..]),
        (
            &["--nfft", "100000000000"][..],
            &["--nfft", "100000000000"][..],
        ),
        (
            &["--nfft", "8", "--nperseg", "64"][..],
            &["--nfft", "8"][..],
        ),
        (&["--overlap", "1"][..], &["--overlap", "1"][..]),
        (&["--overlap", "nan"][..], &["--overlap", "nan"][..]),
        (&["--confidence", "1.5"][..], &["--confidence", "1.5"][..]),
        (&["--fs", "-100"][..], &["--fs", "-100"][..]),
        (&["--fs", "nan"][..], &["--fs", "nan"][..]),
        (&["--window", "kaiser"][..], &["--window", "kaiser"][..]),
    ] {
        out.push(f(args, needles));
    }
    let q = |args: &[&str], needles: &[&str]| -> Case {
        let mut a = vec!["frequency", "r.csv", "--columns", "a", "--fs", "100"];
        a.extend_from_slice(args);
        case(&a, &[("r.csv", good.clone().into_bytes())], needles)
    };
    for (args, needles) in [
        (
            &["--bootstrap", "4000000000"][..],
            &["--bootstrap", "4000000000"][..],
        ),
        // 0 resamples is allowed for ssi/auto (the cluster interval stands alone)
        (
            &["--method", "fdd", "--bootstrap", "0"][..],
            &["--bootstrap", "0"][..],
        ),
        (
            &["--prominence-db", "nan"][..],
            &["--prominence-db", "nan"][..],
        ),
        (
            &["--prominence-db", "-3"][..],
            &["--prominence-db", "-3"][..],
        ),
        (&["--band", "10,1"][..], &["--band", "10"][..]),
        (&["--band", "1"][..], &["--band", "1"][..]),
        (&["--t-start", "100"][..], &["--t-start", "100"][..]),
        (&["--t-end", "-1"][..], &["--t-end", "-1"][..]),
        (
            &["--modes", "9", "--method", "decay"][..],
            &["--modes", "9"][..],
        ),
        (&["--confidence", "0"][..], &["--confidence", "0"][..]),
        (&["--reference-hz", "-1"][..], &["--reference-hz", "-1"][..]),
        (&["--columns", "a,zz"][..], &["zz"][..]),
        (&["--nperseg", "3"][..], &["--nperseg", "3"][..]),
    ] {
        out.push(q(args, needles));
    }
    // Parquet records: garbage, truncated, corrupted page bytes, missing column
    let mut truncated = parquet.to_vec();
    truncated.truncate(parquet.len() / 2);
    let mut corrupted = parquet.to_vec();
    for b in &mut corrupted[200..260] {
        *b ^= 0x5a;
    }
    for (bytes, needles) in [
        (b"PAR1 not really".to_vec(), &["p.parquet"][..]),
        (truncated, &["p.parquet"][..]),
        (corrupted, &["p.parquet", "corrupt"][..]),
    ] {
        for cmd in [
            &profile_psd_args("o.parquet")[..],
            &["plot", "p.parquet", "--out", "p.png"][..],
            &[
                "frequency",
                "p.parquet",
                "--columns",
                "irregularity_m",
                "--fs",
                "4",
            ][..],
        ] {
            out.push(case(cmd, &[("p.parquet", bytes.clone())], needles));
        }
    }
    out.push(case(
        &[
            "psd",
            "p.parquet",
            "--column",
            "nope",
            "--fs",
            "4",
            "--out",
            "o.parquet",
        ],
        &[("p.parquet", parquet.to_vec())],
        &["p.parquet", "nope", "irregularity_m"],
    ));
    // NPY records
    let floats: Vec<u8> = (0..800)
        .flat_map(|i| ((i as f64 * 0.3).sin()).to_le_bytes())
        .collect();
    for (bytes, needles) in [
        (b"not an npy file".to_vec(), &["r.npy"][..]),
        (npy("<f8", "(400, 2)", &floats[..1000]), &["r.npy"][..]),
        (npy("<c16", "(200, 2)", &floats), &["r.npy", "c16"][..]),
        (npy("<f8", "(400, 2, 1)", &floats), &["r.npy"][..]),
    ] {
        out.push(case(
            &["frequency", "r.npy", "--columns", "col0", "--fs", "100"],
            &[("r.npy", bytes)],
            needles,
        ));
    }
    out.push(case(
        &["frequency", "r.npy", "--columns", "col7", "--fs", "100"],
        &[("r.npy", npy("<f8", "(400, 2)", &floats))],
        &["r.npy", "col7"],
    ));
}

/// Arguments, input files and needles of an output-path case.
type OutputCase<'a> = (Vec<&'a str>, Vec<(&'a str, Vec<u8>)>, Vec<&'a str>);

fn output_cases(out: &mut Vec<Case>, parquet: &[u8]) {
    let csv = cosine_csv(400).into_bytes();
    let p = parquet.to_vec();
    let cases: Vec<OutputCase> = vec![
        (
            vec![
                "psd",
                "r.csv",
                "--column",
                "a",
                "--fs",
                "100",
                "--out",
                "nodir/o.parquet",
            ],
            vec![("r.csv", csv.clone())],
            vec!["nodir"],
        ),
        (
            vec![
                "psd",
                "r.csv",
                "--column",
                "a",
                "--fs",
                "100",
                "--out",
                "o.parquet",
            ],
            vec![("r.csv", csv.clone()), ("o.parquet", b"old".to_vec())],
            vec!["o.parquet", "--force"],
        ),
        (
            vec![
                "frequency",
                "r.csv",
                "--columns",
                "a",
                "--fs",
                "100",
                "--out",
                "nodir/m.parquet",
            ],
            vec![("r.csv", csv.clone())],
            vec!["nodir"],
        ),
        (
            vec!["plot", "p.parquet", "--out", "p.jpg"],
            vec![("p.parquet", p.clone())],
            vec!["p.jpg", ".png"],
        ),
        (
            vec!["plot", "p.parquet", "--out", "p.pdf"],
            vec![("p.parquet", p.clone())],
            vec!["p.pdf", ".svg"],
        ),
        (
            vec!["plot", "p.parquet", "--out", "nodir/p.png"],
            vec![("p.parquet", p.clone())],
            vec!["nodir"],
        ),
        (
            vec!["plot", "p.parquet", "--out", "p.png"],
            vec![("p.parquet", p.clone()), ("p.png", b"old".to_vec())],
            vec!["p.png", "--force"],
        ),
        (
            vec!["plot", "p.parquet"],
            vec![("p.parquet", p.clone()), ("p.png", b"old".to_vec())],
            vec!["p.png", "--force"],
        ),
        (
            vec![
                "irregularity",
                "--spectrum",
                "german_low_vertical",
                "--length-m",
                "100",
                "--dx-m",
                "0.25",
                "--wavelength-min-m",
                "1",
                "--wavelength-max-m",
                "80",
                "--out",
                "p.parquet",
            ],
            vec![("p.parquet", p.clone())],
            vec!["p.parquet", "--force"],
        ),
        (
            vec![
                "irregularity",
                "--spectrum",
                "german_low_vertical",
                "--length-m",
                "100",
                "--dx-m",
                "0.25",
                "--wavelength-min-m",
                "1",
                "--wavelength-max-m",
                "80",
                "--out",
                "nodir/p.parquet",
            ],
            vec![],
            vec!["nodir"],
        ),
        (
            vec!["run", "--out", "f"],
            vec![("f", b"a file".to_vec())],
            vec!["--out", "f", "not a folder"],
        ),
        (
            vec!["run", "--out", "d", "--force"],
            vec![("d/notes.txt", b"mine".to_vec())],
            vec!["--out", "notes.txt"],
        ),
        (
            vec!["run", "--out", "d"],
            vec![("d/psd.parquet", b"old".to_vec())],
            vec!["d", "--force"],
        ),
        (
            vec!["simulate", "s.toml", "--speed-km-h", "60", "--out", "d"],
            vec![
                (
                    "s.toml",
                    repo_file("scenarios/tongji-3span-coarse.toml").into_bytes(),
                ),
                ("d/summary.parquet", b"old".to_vec()),
            ],
            vec!["d", "--force"],
        ),
        (
            vec!["simulate", "s.toml", "--speed-km-h", "60", "--out", "."],
            vec![(
                "s.toml",
                repo_file("scenarios/tongji-3span-coarse.toml").into_bytes(),
            )],
            vec!["--out", "."],
        ),
        (
            vec!["stability", "c.toml", "--out", "d"],
            vec![
                (
                    "c.toml",
                    repo_file("scenarios/curved_vertical_crest_coil.toml").into_bytes(),
                ),
                ("d/eigenvalues.parquet", b"old".to_vec()),
            ],
            vec!["d", "--force"],
        ),
        (
            vec!["modes", "s.toml", "--out", "nodir/m.parquet"],
            vec![(
                "s.toml",
                repo_file("scenarios/tongji-3span-coarse.toml").into_bytes(),
            )],
            vec!["nodir"],
        ),
        (
            vec!["merge", "a", "b", "--out", "a", "--force"],
            vec![("a/x", b"".to_vec()), ("b/x", b"".to_vec())],
            vec!["--out", "a"],
        ),
    ];
    for (args, files, needles) in cases {
        out.push(case(&args, &files, &needles));
    }
}

/// A small valid irregularity Parquet file, made by the binary itself.
fn valid_parquet() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let args = irregularity(&[]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = maglev(&args, dir.path());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read(dir.path().join("p.parquet")).unwrap()
}

impl Case {
    /// The command line and the needles (several cases share a command line).
    fn label(&self) -> String {
        format!("{} [{}]", self.args.join(" "), self.needles.join(","))
    }
}

#[test]
fn every_malformed_input_exits_2_naming_it_and_leaves_nothing() {
    let parquet = valid_parquet();
    let mut cases = Vec::new();
    scenario_cases(&mut cases);
    spectrum_cases(&mut cases);
    flag_cases(&mut cases);
    record_cases(&mut cases, &parquet);
    output_cases(&mut cases, &parquet);
    assert!(cases.len() >= 150, "{} cases", cases.len());
    let results: Vec<Option<Failure>> = std::thread::scope(|s| {
        let chunks: Vec<_> = cases
            .chunks(cases.len().div_ceil(2))
            .map(|chunk| s.spawn(move || chunk.iter().map(run_case).collect::<Vec<_>>()))
            .collect();
        chunks.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let (mut hangs, mut aborts, mut left, mut wrong) = (0, 0, 0, Vec::new());
    for (c, r) in cases.iter().zip(&results) {
        let Some(f) = r else {
            continue;
        };
        let what = match f {
            Failure::Hang => {
                hangs += 1;
                "hang".to_string()
            }
            Failure::Abort(e) => {
                aborts += 1;
                format!("abort: {e}")
            }
            Failure::Exit(code, e) => format!("exit {code:?}: {e}"),
            Failure::Message(n, e) => format!("message lacks '{n}': {e}"),
            Failure::LeftFiles(p) => {
                left += 1;
                format!("left {p:?}")
            }
        };
        wrong.push(format!("maglev {}\n  -> {}", c.label(), what.trim_end()));
    }
    let ok = cases.len() - wrong.len();
    eprintln!(
        "bad-input corpus: {} cases, {} exit 2 as required ({:.1} %), {hangs} hangs, {aborts} aborts, \
         {left} left files behind",
        cases.len(),
        ok,
        100.0 * ok as f64 / cases.len() as f64
    );
    assert!(
        wrong.is_empty(),
        "{} failing cases:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}

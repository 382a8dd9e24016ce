//! Mutation fuzzing of the scenario (VFIFE and curved-track) and spectrum parsers (issue 12): every
//! bundled file, mutated by byte flips, deletions, duplicated lines and hostile numbers, must
//! parse to a value or a typed error — never a panic — and each parse must finish within
//! [`PER_INPUT`]. The case count bounds the time in CI; `PROPTEST_CASES` raises it for a longer run.

use std::path::{Path, PathBuf};
use std::sync::LazyLock;
use std::time::{Duration, Instant};

use maglev_stochastic::curved::scenario::CurvedScenario;
use maglev_stochastic::scenario::Scenario;
use maglev_stochastic::spectra::catalogue::parse_file;
use proptest::prelude::*;

/// Per-input time limit (debug build on a shared machine; a parse takes well under 10 ms).
const PER_INPUT: Duration = Duration::from_secs(2);

/// Cases per test: 20 000, or `PROPTEST_CASES` (an explicit `cases` in the config would
/// override proptest's own reading of it).
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000)
}

/// Values that break naive range checks.
const HOSTILE: [&str; 12] = [
    "-1", "0", "nan", "inf", "-inf", "1e308", "-1e308", "1e-308", "\"x\"", "1e9", "[]", "{}",
];

fn files(dir: &str) -> Vec<(PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut out: Vec<(PathBuf, String)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect();
    out.sort();
    assert!(
        out.len() >= 4,
        "bundled files missing from {}",
        dir.display()
    );
    out
}

/// One mutation of a text, chosen by `kind` at relative position `at` ∈ [0, 1).
#[derive(Debug, Clone)]
enum Mutation {
    FlipByte(f64, u8),
    DeleteRange(f64, usize),
    DuplicateLine(f64),
    HostileNumber(f64, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64, any::<u8>()).prop_map(|(a, b)| Mutation::FlipByte(a, b)),
        (0.0..1.0f64, 1usize..40).prop_map(|(a, n)| Mutation::DeleteRange(a, n)),
        (0.0..1.0f64).prop_map(Mutation::DuplicateLine),
        (0.0..1.0f64, 0..HOSTILE.len()).prop_map(|(a, k)| Mutation::HostileNumber(a, k)),
    ]
}

fn apply(text: &[u8], m: &Mutation) -> Vec<u8> {
    let at = |a: f64| ((a * text.len() as f64) as usize).min(text.len().saturating_sub(1));
    let mut out = text.to_vec();
    match *m {
        Mutation::FlipByte(a, b) if !out.is_empty() => out[at(a)] = b,
        Mutation::DeleteRange(a, n) if !out.is_empty() => {
            let i = at(a);
            out.drain(i..(i + n).min(out.len()));
        }
        Mutation::DuplicateLine(a) => {
            let s = String::from_utf8_lossy(text).into_owned();
            let lines: Vec<&str> = s.lines().collect();
            if !lines.is_empty() {
                let k = ((a * lines.len() as f64) as usize).min(lines.len() - 1);
                let mut v = lines.clone();
                v.insert(k, lines[k]);
                out = v.join("\n").into_bytes();
            }
        }
        Mutation::HostileNumber(a, k) => {
            // replace the value of the line at `a` (after its first '=')
            let s = String::from_utf8_lossy(text).into_owned();
            let mut lines: Vec<String> = s.lines().map(String::from).collect();
            let with_value: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].contains('='))
                .collect();
            if !with_value.is_empty() {
                let i =
                    with_value[((a * with_value.len() as f64) as usize).min(with_value.len() - 1)];
                let key = lines[i].split('=').next().unwrap().to_string();
                lines[i] = format!("{key}= {}", HOSTILE[k]);
                out = lines.join("\n").into_bytes();
            }
        }
        _ => {}
    }
    out
}

/// Parses `bytes` with every parser that takes a file of that directory, timing each.
fn parse_all(kind: &str, path: &Path, bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let start = Instant::now();
    match kind {
        "scenarios" => {
            let _ = Scenario::parse(path, &text);
            let _ = CurvedScenario::parse(path, &text);
        }
        _ => {
            let _ = parse_file(&text, path);
        }
    }
    let took = start.elapsed();
    assert!(
        took < PER_INPUT,
        "{}: parse took {took:?} on:\n{text}",
        path.display()
    );
}

/// The bundled files of each kind, read once for all cases.
static SCENARIOS: LazyLock<Vec<(PathBuf, String)>> = LazyLock::new(|| files("scenarios"));
static SPECTRA: LazyLock<Vec<(PathBuf, String)>> = LazyLock::new(|| files("spectra"));

/// Applies `muts` to the file `pick` of `kind` and parses the result.
fn fuzz(kind: &'static str, pick: usize, muts: &[Mutation]) {
    let corpus = if kind == "scenarios" {
        &SCENARIOS
    } else {
        &SPECTRA
    };
    let (path, text) = &corpus[pick % corpus.len()];
    let mut bytes = text.clone().into_bytes();
    for m in muts {
        bytes = apply(&bytes, m);
    }
    parse_all(kind, path, &bytes);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenarios_parse_or_fail_cleanly(pick in any::<usize>(), muts in prop::collection::vec(mutation(), 1..6)) {
        fuzz("scenarios", pick, &muts);
    }

    #[test]
    fn mutated_spectrum_files_parse_or_fail_cleanly(pick in any::<usize>(), muts in prop::collection::vec(mutation(), 1..6)) {
        fuzz("spectra", pick, &muts);
    }
}

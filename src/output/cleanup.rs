//! Temporary outputs that never outlive the process that made them.
//!
//! Every temporary file or folder the writers create is named `.{target}.{pid}.{kind}` beside its
//! target and registered here while it exists ([`TempPath`]). It is removed when its guard drops
//! (every error path), by the SIGINT/SIGTERM handler of [`install_signal_handler`], and — if a
//! process was killed outright (SIGKILL, power loss) — by the next writer into the same folder,
//! which removes entries of that pattern whose process no longer runs ([`remove_stale`]).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What the signal handler does with a registered path.
#[derive(Debug, Clone, PartialEq)]
enum Pending {
    /// A temporary file or folder: deleted.
    Remove(PathBuf),
    /// The previous output folder moved aside during a swap: put back at `to` when nothing is
    /// there (the new output did not arrive), deleted otherwise.
    Restore { from: PathBuf, to: PathBuf },
}

static PENDING: Mutex<Vec<Pending>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<Pending>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

fn remove_path(path: &Path) {
    if path.is_dir() {
        let _ = std::fs::remove_dir_all(path);
    } else {
        let _ = std::fs::remove_file(path);
    }
}

fn settle(p: &Pending) {
    match p {
        Pending::Remove(path) => remove_path(path),
        Pending::Restore { from, to } => {
            if to.exists() {
                remove_path(from);
            } else {
                let _ = std::fs::rename(from, to);
            }
        }
    }
}

/// The temporary name of `target` for this process: `.{name}.{pid}.{kind}` in the same folder.
pub fn temp_sibling(target: &Path, kind: &str) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    target.with_file_name(format!(".{name}.{}.{kind}", std::process::id()))
}

/// A registered temporary path, removed on drop unless [`TempPath::release`]d.
#[derive(Debug)]
pub struct TempPath {
    entry: Option<Pending>,
}

impl TempPath {
    /// Registers `path` (not yet created) for removal.
    pub fn remove_on_failure(path: PathBuf) -> Self {
        Self::register(Pending::Remove(path))
    }

    /// Registers a previous output moved from `to` to `from`: restored if nothing arrives at `to`.
    pub fn restore_on_failure(from: PathBuf, to: PathBuf) -> Self {
        Self::register(Pending::Restore { from, to })
    }

    fn register(entry: Pending) -> Self {
        pending().push(entry.clone());
        Self { entry: Some(entry) }
    }

    /// The registered temporary path.
    pub fn path(&self) -> &Path {
        match self.entry.as_ref().expect("registered until dropped") {
            Pending::Remove(p) | Pending::Restore { from: p, .. } => p,
        }
    }

    /// Unregisters the path without touching it (it has been renamed into place).
    pub fn release(mut self) {
        if let Some(e) = self.entry.take() {
            unregister(&e);
        }
    }
}

fn unregister(entry: &Pending) {
    let mut list = pending();
    if let Some(i) = list.iter().position(|p| p == entry) {
        list.swap_remove(i);
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        if let Some(e) = self.entry.take() {
            settle(&e);
            unregister(&e);
        }
    }
}

/// Settles every registered temporary path (used by the signal handler).
pub fn settle_all() {
    let list = std::mem::take(&mut *pending());
    for p in &list {
        settle(p);
    }
}

/// On SIGINT, SIGTERM or SIGHUP: removes every temporary output, restores a previous output
/// folder that was being replaced, and exits with 128 + the signal number (the shell convention).
/// Uses `signal-hook`'s iterator, so the clean-up runs on an ordinary thread, not in the handler.
pub fn install_signal_handler() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("maglev-signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                settle_all();
                std::process::exit(128 + sig);
            }
        })?;
    Ok(())
}

/// Whether process `pid` still runs (Linux: `/proc/{pid}`; elsewhere assumed running, so nothing
/// of another process is ever removed).
fn process_runs(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes `.{name}.{pid}.{kind}` entries beside `target` (kind `tmp`, `tmp.EXT`, `staging` or
/// `old`) left by processes that no longer run.
pub fn remove_stale(target: &Path) {
    let Some(name) = target.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let folder = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    let prefix = format!(".{name}.");
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        let Some((pid, kind)) = rest.split_once('.') else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        if (matches!(kind, "tmp" | "staging" | "old") || kind.starts_with("tmp."))
            && pid != std::process::id()
            && !process_runs(pid)
        {
            remove_path(&entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guard_removes_on_drop_and_release_keeps() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a");
        std::fs::write(&a, b"x").unwrap();
        drop(TempPath::remove_on_failure(a.clone()));
        assert!(!a.exists());
        std::fs::write(&a, b"x").unwrap();
        TempPath::remove_on_failure(a.clone()).release();
        assert!(a.exists());
    }

    #[test]
    fn restore_puts_back_only_when_target_is_missing() {
        let dir = tempfile::tempdir().unwrap();
        let (old, target) = (dir.path().join(".t.1.old"), dir.path().join("t"));
        std::fs::create_dir(&old).unwrap();
        drop(TempPath::restore_on_failure(old.clone(), target.clone()));
        assert!(target.is_dir() && !old.exists());
        std::fs::create_dir(&old).unwrap();
        drop(TempPath::restore_on_failure(old.clone(), target.clone()));
        assert!(target.is_dir() && !old.exists());
    }

    #[test]
    fn stale_entries_of_dead_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.parquet");
        // pid 4194304 + 1 exceeds Linux's pid_max, so no such process runs.
        let dead = dir.path().join(".out.parquet.4194305.tmp");
        let mine = temp_sibling(&target, "tmp");
        let other = dir.path().join(".out.parquet.4194305.keep");
        for p in [&dead, &mine, &other] {
            std::fs::write(p, b"x").unwrap();
        }
        remove_stale(&target);
        assert_eq!(!dead.exists(), cfg!(target_os = "linux"));
        assert!(mine.exists() && other.exists());
    }
}

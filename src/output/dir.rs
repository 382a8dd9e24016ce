//! Transactional output folders: a folder holds one command's complete output, or is untouched.
//!
//! [`OutputDir::begin`] creates a staging folder `.{name}.{pid}.staging` beside the target; the
//! command writes its whole set there and [`OutputDir::commit`] swaps it in: the previous folder
//! (if `--force` replaces one) is renamed to `.{name}.{pid}.old`, the staging folder renamed to the
//! target, and only then the old one deleted. An error or a signal before the swap removes the
//! staging folder; one between the two renames puts the old folder back (see [`super::cleanup`]).
//! Since `--force` replaces the whole folder, a folder holding anything the command does not write
//! is refused rather than emptied.

use std::path::{Path, PathBuf};

use super::cleanup::{TempPath, remove_stale, temp_sibling};
use crate::error::{Error, Result};

/// An output folder being written.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    staging: TempPath,
}

impl OutputDir {
    /// Checks, before any work, that `target` (given as `flag`) may be written: a new or empty
    /// folder, or with `force` a folder holding only files named in `outputs`.
    pub fn check(flag: &str, target: &Path, force: bool, outputs: &[String]) -> Result<()> {
        if target.file_name().is_none() {
            return Err(Error::invalid(
                flag,
                target.display(),
                "name a folder to create or replace, e.g. results/run-1",
            ));
        }
        if !target.exists() {
            return Ok(());
        }
        if !target.is_dir() {
            return Err(Error::invalid(
                flag,
                target.display(),
                "exists and is not a folder; give a folder path",
            ));
        }
        let entries = std::fs::read_dir(target).map_err(|e| Error::io(target, e))?;
        let mut empty = true;
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(target, e))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if !outputs.contains(&name) {
                return Err(Error::invalid(
                    flag,
                    target.display(),
                    format!(
                        "holds '{name}', which this command does not write; the output replaces \
                         the whole folder, so give a new or empty folder, or one holding only \
                         this command's outputs"
                    ),
                ));
            }
            empty = false;
        }
        if !empty && !force {
            return Err(Error::OutputExists(target.to_path_buf()));
        }
        Ok(())
    }

    /// Checks `target` as [`OutputDir::check`] does, then creates its staging folder (and the
    /// parent folders of `target`); removes stale temporaries of killed processes first.
    pub fn begin(flag: &str, target: &Path, force: bool, outputs: &[String]) -> Result<Self> {
        Self::check(flag, target, force, outputs)?;
        if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
        remove_stale(target);
        let staging = TempPath::remove_on_failure(temp_sibling(target, "staging"));
        if staging.path().exists() {
            std::fs::remove_dir_all(staging.path()).map_err(|e| Error::io(staging.path(), e))?;
        }
        std::fs::create_dir(staging.path()).map_err(|e| Error::io(staging.path(), e))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
        })
    }

    /// Writes a command's whole set of `outputs` through a staging folder ([`OutputDir::begin`])
    /// and swaps it in as `target` once `write` has written them all into the folder it is given.
    pub fn write_with(
        flag: &str,
        target: &Path,
        force: bool,
        outputs: &[String],
        write: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<PathBuf> {
        let out = Self::begin(flag, target, force, outputs)?;
        write(out.staging())?;
        out.commit()
    }

    /// The staging folder, where the set is written now.
    pub fn staging(&self) -> &Path {
        self.staging.path()
    }

    /// Where the file `name` is written now (inside the staging folder).
    pub fn staged(&self, name: &str) -> PathBuf {
        self.staging.path().join(name)
    }

    /// Where the file `name` will be after [`OutputDir::commit`].
    pub fn final_path(&self, name: &str) -> PathBuf {
        self.target.join(name)
    }

    /// Swaps the complete set in; the previous folder is deleted only after the new one is in place.
    pub fn commit(self) -> Result<PathBuf> {
        let Self { target, staging } = self;
        let old = if target.exists() {
            let old = temp_sibling(&target, "old");
            std::fs::rename(&target, &old).map_err(|e| Error::io(&target, e))?;
            Some(TempPath::restore_on_failure(old, target.clone()))
        } else {
            None
        };
        std::fs::rename(staging.path(), &target).map_err(|e| Error::io(&target, e))?;
        staging.release();
        drop(old); // the target now exists, so the old folder is deleted
        Ok(target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["a.parquet".into(), "b.parquet".into()]
    }

    #[test]
    fn new_folder_appears_complete_and_replaces_the_old_one_only_at_commit() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("nested").join("run");
        let out = OutputDir::begin("--out", &target, false, &names()).unwrap();
        std::fs::write(out.staged("a.parquet"), b"1").unwrap();
        assert!(!target.exists());
        out.commit().unwrap();
        assert_eq!(std::fs::read(target.join("a.parquet")).unwrap(), b"1");

        assert!(matches!(
            OutputDir::begin("--out", &target, false, &names()),
            Err(Error::OutputExists(_))
        ));
        let out = OutputDir::begin("--out", &target, true, &names()).unwrap();
        std::fs::write(out.staged("b.parquet"), b"2").unwrap();
        drop(out); // failure: the old folder is untouched, no staging folder left
        assert!(target.join("a.parquet").exists() && !target.join("b.parquet").exists());
        assert_eq!(
            std::fs::read_dir(target.parent().unwrap()).unwrap().count(),
            1
        );

        let out = OutputDir::begin("--out", &target, true, &names()).unwrap();
        std::fs::write(out.staged("b.parquet"), b"2").unwrap();
        out.commit().unwrap();
        assert!(!target.join("a.parquet").exists() && target.join("b.parquet").exists());
        assert_eq!(
            std::fs::read_dir(target.parent().unwrap()).unwrap().count(),
            1
        );
    }

    #[test]
    fn foreign_files_and_non_folders_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("notes.txt"), b"mine").unwrap();
        assert!(OutputDir::check("--out", &dir.path().join("new"), false, &names()).is_ok());
        let other = tempfile::tempdir().unwrap();
        assert!(OutputDir::check("--out", other.path(), false, &names()).is_ok());
        let e = OutputDir::check("--out", dir.path(), true, &names()).unwrap_err();
        assert!(e.to_string().contains("notes.txt"), "{e}");
        assert_eq!(e.exit_code(), 2);
        let e = OutputDir::check("--out", &dir.path().join("notes.txt"), true, &names());
        assert!(e.unwrap_err().to_string().contains("not a folder"));
        assert!(OutputDir::check("--out", Path::new("."), true, &names()).is_err());
    }
}

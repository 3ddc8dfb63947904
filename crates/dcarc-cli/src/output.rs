//! Output directories that never look complete unless they are: everything
//! is written into a temporary sibling directory which is renamed into place
//! only when the command has finished writing.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// A directory being written; [`OutputDir::commit`] moves it into place.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    tmp: PathBuf,
    force: bool,
    committed: bool,
}

impl OutputDir {
    /// Prepares to write `target`. Refuses a non-empty existing directory
    /// (or an existing file) unless `force`.
    pub fn create(target: &Path, force: bool) -> Result<Self> {
        if target.exists() {
            if !target.is_dir() {
                crate::usage!("--out {}: exists and is not a directory", target.display());
            }
            let non_empty = std::fs::read_dir(target)
                .with_context(|| format!("--out {}: cannot read directory", target.display()))?
                .next()
                .is_some();
            if non_empty && !force {
                crate::usage!(
                    "--out {}: directory exists and is not empty; pass --force to replace it",
                    target.display()
                );
            }
        }
        let name = target
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).ok();
        }
        std::fs::create_dir(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        Ok(Self {
            target: target.to_path_buf(),
            tmp,
            force,
            committed: false,
        })
    }

    /// Path of a file inside the (temporary) directory.
    pub fn file(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// Final location.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the finished directory into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.target.exists() {
            if !self.force && std::fs::read_dir(&self.target)?.next().is_some() {
                bail!(
                    "--out {}: became non-empty while writing",
                    self.target.display()
                );
            }
            std::fs::remove_dir_all(&self.target)
                .with_context(|| format!("cannot replace {}", self.target.display()))?;
        }
        std::fs::rename(&self.tmp, &self.target)
            .with_context(|| format!("cannot move output into {}", self.target.display()))?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            std::fs::remove_dir_all(&self.tmp).ok();
        }
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

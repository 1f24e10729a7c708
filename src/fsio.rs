//! Durable file output: every file is written to a temporary sibling and renamed into
//! place, so a reader never sees a half-written file and an earlier good file survives
//! any failure before the rename.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result};

/// A temporary path in the same folder as `path` (same file system, so `rename` is atomic),
/// ending in `path`'s own name so that writers which go by the extension (PNG) still can.
fn temp_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    // Unique per write: the pid tells processes apart, the counter the threads of one.
    static WRITES: AtomicU64 = AtomicU64::new(0);
    let n = WRITES.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".tmp-{}-{n}.{name}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temp file in the same folder, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |file| file.write_all(bytes).map_err(Into::into))
}

/// Writes `value` as pretty JSON to `path`, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
}

/// Like [`write_atomic`], with the content produced by `fill` writing into the temp file.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut fs::File) -> Result<()>,
) -> Result<()> {
    write_atomic_at(path, |tmp| {
        let mut file = fs::File::create(tmp)?;
        fill(&mut file)
    })
}

/// Like [`write_atomic`], with `fill` creating the temp file at the path it is given (for
/// writers that open their own file); the file is then synced and renamed to `path`.
pub fn write_atomic_at(path: &Path, fill: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent)
            .with_context(|| format!("cannot create folder {}", parent.display()))?;
    }
    let tmp = temp_sibling(path);
    let result = (|| -> Result<()> {
        fill(&tmp)?;
        fs::File::open(&tmp)?.sync_all()?;
        fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// Replaces the folder `dest` by `staged` (a fully written sibling folder). On Linux the two
/// are exchanged by one renameat2(RENAME_EXCHANGE), so at every instant `dest` is either the
/// old complete folder or the new one; elsewhere the old folder is renamed aside first, which
/// leaves a moment without `dest` (never a partial one).
pub fn replace_dir(staged: &Path, dest: &Path) -> Result<()> {
    if dest.exists() {
        swap_into_place(staged, dest)
    } else {
        fs::rename(staged, dest)
            .with_context(|| format!("cannot move {} into place", dest.display()))
    }
}

/// Exchanges `staged` and `dest` atomically, then removes the old folder (now at `staged`).
#[cfg(target_os = "linux")]
fn swap_into_place(staged: &Path, dest: &Path) -> Result<()> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    renameat_with(CWD, staged, CWD, dest, RenameFlags::EXCHANGE)
        .with_context(|| format!("cannot exchange {} with its new version", dest.display()))?;
    fs::remove_dir_all(staged)
        .with_context(|| format!("cannot remove the previous {}", staged.display()))
}

/// Renames the old folder aside, moves `staged` in, then removes the old one.
#[cfg(not(target_os = "linux"))]
fn swap_into_place(staged: &Path, dest: &Path) -> Result<()> {
    let old = dest.with_file_name(format!(
        ".{}.old-{}",
        dest.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        std::process::id()
    ));
    fs::rename(dest, &old)
        .with_context(|| format!("cannot move the previous {} aside", dest.display()))?;
    if let Err(err) = fs::rename(staged, dest) {
        let _ = fs::rename(&old, dest);
        return Err(err).with_context(|| format!("cannot move {} into place", dest.display()));
    }
    fs::remove_dir_all(&old).with_context(|| format!("cannot remove {}", old.display()))
}

/// A fresh staging folder beside `dest`, removed again if it is dropped before [`replace_dir`].
pub struct StagingDir {
    path: PathBuf,
    keep: bool,
}

impl StagingDir {
    pub fn beside(dest: &Path) -> Result<Self> {
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".to_string());
        // One fixed name: a run killed before committing leaves it behind, the next one clears it.
        let path = dest.with_file_name(format!(".{name}.staging"));
        if path.exists() {
            fs::remove_dir_all(&path)?;
        }
        fs::create_dir_all(&path)
            .with_context(|| format!("cannot create staging folder {}", path.display()))?;
        Ok(Self { path, keep: false })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Moves the staged folder to `dest`, replacing what was there.
    pub fn commit(mut self, dest: &Path) -> Result<()> {
        replace_dir(&self.path, dest)?;
        self.keep = true;
        Ok(())
    }
}

impl Drop for StagingDir {
    fn drop(&mut self) {
        if !self.keep {
            let _ = fs::remove_dir_all(&self.path);
        }
    }
}

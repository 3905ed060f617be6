//! Output sets written all or nothing: a command writes its files into a staging
//! directory beside its output directory and, once everything is written, swaps the two
//! in one rename (Linux `renameat2(RENAME_EXCHANGE)`). A run killed at any point leaves
//! either the complete earlier result or the complete new one; the next run removes what
//! a killed one left behind.
//!
//! Files of the earlier result that the new run does not write (an `evaluate` adding to a
//! `reconstruct` directory, a user's own notes) are carried over as hard links.

use crate::error::{Error, Result};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// An output directory being written: write into [`OutputSet::dir`], then
/// [`OutputSet::commit`]. Dropped without a commit, the staging directory is removed and
/// the output directory is left as it was.
pub struct OutputSet {
    out: PathBuf,
    stage: PathBuf,
    committed: bool,
}

/// `.NAME.staging-PID` beside `out`.
fn staging_name(out: &Path, pid: u32) -> OsString {
    let mut n = OsString::from(".");
    n.push(out.file_name().unwrap_or_default());
    n.push(format!(".staging-{pid}"));
    n
}

fn parent_of(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Whether process `pid` is alive (signal 0 reaches it, or it exists under another user).
fn alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: kill with signal 0 only checks that the process exists.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// Remove the staging directories beside `out` that runs no longer alive left.
fn remove_stale(out: &Path, parent: &Path) {
    let mut prefix = OsString::from(".");
    prefix.push(out.file_name().unwrap_or_default());
    prefix.push(".staging-");
    let prefix = prefix.to_string_lossy().into_owned();
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.strip_prefix(&prefix) else {
            continue;
        };
        match pid.parse::<u32>() {
            Ok(p) if p != std::process::id() && alive(p) => {}
            _ => {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
}

/// Check that `out` can be an output directory (a command calls it before its work): it
/// has a name and is not an existing file.
pub fn check(out: &Path) -> Result<()> {
    if out.file_name().is_none() {
        return Err(Error::invalid(format!(
            "{}: an output directory needs a name (not '/', '.' or '..')",
            out.display()
        )));
    }
    if out.exists() && !out.is_dir() {
        return Err(Error::parse(
            out,
            0,
            "exists and is not a directory: the output must be a directory",
        ));
    }
    Ok(())
}

impl OutputSet {
    /// Start writing `out`: [`check`] it, create its parent, remove what killed runs left
    /// beside it, and make an empty staging directory.
    pub fn begin(out: &Path) -> Result<OutputSet> {
        check(out)?;
        let parent = parent_of(out);
        std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
        remove_stale(out, &parent);
        let stage = parent.join(staging_name(out, std::process::id()));
        if stage.exists() {
            std::fs::remove_dir_all(&stage).map_err(|e| Error::io(&stage, e))?;
        }
        std::fs::create_dir(&stage).map_err(|e| Error::io(&stage, e))?;
        Ok(OutputSet {
            out: out.to_path_buf(),
            stage,
            committed: false,
        })
    }

    /// The directory to write into.
    pub fn dir(&self) -> &Path {
        &self.stage
    }

    /// Put the written set in place of `out` in one step.
    pub fn commit(mut self) -> Result<()> {
        if self.out.is_dir() {
            carry_over(&self.out, &self.stage)?;
            exchange(&self.stage, &self.out)?;
            // The staging path now holds the earlier result.
            let _ = std::fs::remove_dir_all(&self.stage);
        } else {
            std::fs::rename(&self.stage, &self.out).map_err(|e| Error::io(&self.out, e))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

/// Hard-link into `new` every file of `old` that `new` does not have (recursively), so
/// that the swap keeps them.
fn carry_over(old: &Path, new: &Path) -> Result<()> {
    for e in std::fs::read_dir(old).map_err(|e| Error::io(old, e))? {
        let e = e.map_err(|err| Error::io(old, err))?;
        let (src, dst) = (e.path(), new.join(e.file_name()));
        let kind = e.file_type().map_err(|err| Error::io(&src, err))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.ends_with(".tmp") {
            continue; // a killed atomic write's leftover
        }
        if kind.is_dir() {
            if !dst.exists() {
                std::fs::create_dir(&dst).map_err(|err| Error::io(&dst, err))?;
            }
            if dst.is_dir() {
                carry_over(&src, &dst)?;
            }
        } else if !dst.exists() && dst.symlink_metadata().is_err() {
            std::fs::hard_link(&src, &dst)
                .or_else(|_| std::fs::copy(&src, &dst).map(|_| ()))
                .map_err(|err| Error::io(&dst, err))?;
        }
    }
    Ok(())
}

/// Swap two directories in one step (Linux), else by two renames.
fn exchange(a: &Path, b: &Path) -> Result<()> {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::ffi::OsStrExt;
        let ca = std::ffi::CString::new(a.as_os_str().as_bytes())
            .map_err(|_| Error::invalid(format!("{}: path holds a NUL byte", a.display())))?;
        let cb = std::ffi::CString::new(b.as_os_str().as_bytes())
            .map_err(|_| Error::invalid(format!("{}: path holds a NUL byte", b.display())))?;
        // SAFETY: two valid NUL-terminated paths; renameat2 only reads them.
        let r = unsafe {
            libc::renameat2(
                libc::AT_FDCWD,
                ca.as_ptr(),
                libc::AT_FDCWD,
                cb.as_ptr(),
                libc::RENAME_EXCHANGE,
            )
        };
        if r == 0 {
            return Ok(());
        }
        let err = std::io::Error::last_os_error();
        if !matches!(err.raw_os_error(), Some(libc::EINVAL) | Some(libc::ENOSYS)) {
            return Err(Error::io(b, err));
        }
    }
    // No atomic exchange (another system, or a file system without it): the earlier
    // result steps aside, the new one takes its name.
    let aside = a.with_extension("old");
    std::fs::rename(b, &aside).map_err(|e| Error::io(b, e))?;
    std::fs::rename(a, b).map_err(|e| Error::io(b, e))?;
    std::fs::rename(&aside, a).map_err(|e| Error::io(a, e))
}

//! Output sets written all or nothing: a command writes its files into a staging
//! directory beside its output directory and, once everything is written, swaps the two
//! in one rename (Linux `renameat2(RENAME_EXCHANGE)`). A run killed at any point leaves
//! either the complete earlier result or the complete new one; the next run removes what
//! a killed one left behind.
//!
//! Files of the earlier result that the new run does not write (an `evaluate` adding to a
//! `reconstruct` directory, a user's own notes) are carried over as hard links.
//!
//! An output directory that cannot be renamed (a mount point: a Docker volume's root, a
//! mounted disk) is written from inside: the staging directory is `OUT/.bodyfit-staging-PID`,
//! and the commit moves its entries into `OUT` one by one under a marker file,
//! [`INCOMPLETE_MARKER`], removed once the last is in place: a reader that finds the marker
//! knows the set is incomplete. The same happens when the swap itself is refused (`EBUSY`,
//! `EXDEV`: a bind mount the device numbers do not show).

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
    /// The staging directory lies inside `out` (a mount point, see the module doc).
    inside: bool,
}

/// The staging directories of this process's output sets that are neither committed nor
/// dropped: what [`remove_live_staging`] removes when the process is interrupted.
static LIVE: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Remove the staging directories of every output set of this process still being written:
/// for an interrupt (SIGINT, SIGTERM) handler, so that a run stopped by the user leaves no
/// staging directory behind (the output directories stay as they were; one being moved in
/// from inside keeps its [`INCOMPLETE_MARKER`]).
pub fn remove_live_staging() {
    for stage in live().drain(..) {
        let _ = std::fs::remove_dir_all(&stage);
    }
}

/// The file an output directory written from inside holds while its entries are moved in.
pub const INCOMPLETE_MARKER: &str = ".bodyfit-incomplete";

/// The prefix of a staging directory inside its output directory.
const INSIDE_PREFIX: &str = ".bodyfit-staging-";

/// Whether `out` is an existing directory on another device than its parent: a mount point,
/// which cannot be renamed.
fn is_mount_point(out: &Path, parent: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(out), std::fs::metadata(parent)) {
        (Ok(o), Ok(p)) => o.is_dir() && o.dev() != p.dev(),
        _ => false,
    }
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
    remove_stale_in(parent, &prefix.to_string_lossy());
    remove_stale_in(out, INSIDE_PREFIX);
}

/// Remove the directories in `dir` named `PREFIX` + the pid of a run no longer alive.
fn remove_stale_in(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.strip_prefix(prefix) else {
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
        let inside = is_mount_point(out, &parent);
        Self::begin_with(out, &parent, inside)
    }

    /// [`OutputSet::begin`] with the staging directory inside `out` (created if need be),
    /// as for a mount point; the commit moves the entries in under [`INCOMPLETE_MARKER`].
    pub fn begin_inside(out: &Path) -> Result<OutputSet> {
        check(out)?;
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        Self::begin_with(out, &parent_of(out), true)
    }

    fn begin_with(out: &Path, parent: &Path, inside: bool) -> Result<OutputSet> {
        remove_stale(out, parent);
        let stage = if inside {
            out.join(format!("{INSIDE_PREFIX}{}", std::process::id()))
        } else {
            parent.join(staging_name(out, std::process::id()))
        };
        if stage.exists() {
            std::fs::remove_dir_all(&stage).map_err(|e| Error::io(&stage, e))?;
        }
        std::fs::create_dir(&stage).map_err(|e| Error::io(&stage, e))?;
        live().push(stage.clone());
        Ok(OutputSet {
            out: out.to_path_buf(),
            stage,
            committed: false,
            inside,
        })
    }

    /// The directory to write into.
    pub fn dir(&self) -> &Path {
        &self.stage
    }

    /// Put the written set in place of `out` in one step.
    pub fn commit(mut self) -> Result<()> {
        if self.inside {
            move_in(&self.stage, &self.out)?;
        } else if self.out.is_dir() {
            carry_over(&self.out, &self.stage)?;
            match exchange(&self.stage, &self.out) {
                Ok(()) => {
                    // The staging path now holds the earlier result.
                    let _ = std::fs::remove_dir_all(&self.stage);
                }
                // `out` cannot be renamed (a mount point the device numbers did not show):
                // the entries are moved in instead.
                Err(e) if unmovable(&e) => move_in(&self.stage, &self.out)?,
                Err(e) => return Err(e),
            }
        } else {
            std::fs::rename(&self.stage, &self.out).map_err(|e| Error::io(&self.out, e))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        live().retain(|p| p != &self.stage);
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.stage);
        }
    }
}

/// Whether an I/O error says the directory cannot be renamed where it is (`EBUSY`: a mount
/// point; `EXDEV`: another file system).
fn unmovable(e: &Error) -> bool {
    match e {
        Error::Io { source, .. } => {
            matches!(source.raw_os_error(), Some(libc::EBUSY) | Some(libc::EXDEV))
        }
        _ => false,
    }
}

/// Move every entry of `stage` into `out` (replacing what is there) under
/// [`INCOMPLETE_MARKER`], then remove `stage` and the marker. Entries are renamed where
/// `stage` lies on `out`'s file system, copied where it does not.
fn move_in(stage: &Path, out: &Path) -> Result<()> {
    let marker = out.join(INCOMPLETE_MARKER);
    std::fs::write(&marker, b"bodyfit is writing this directory\n")
        .map_err(|e| Error::io(&marker, e))?;
    merge_into(stage, out)?;
    let _ = std::fs::remove_dir_all(stage);
    std::fs::remove_file(&marker).map_err(|e| Error::io(&marker, e))
}

/// Put every entry of `src` into `dst`: folders merged (what `dst` has and `src` does not
/// stays, as [`carry_over`] keeps it in a swap), files replaced.
fn merge_into(src: &Path, dst: &Path) -> Result<()> {
    for e in std::fs::read_dir(src).map_err(|e| Error::io(src, e))? {
        let e = e.map_err(|err| Error::io(src, err))?;
        let (from, to) = (e.path(), dst.join(e.file_name()));
        let to_dir = to.is_dir() && !to.is_symlink();
        if from.is_dir() && to_dir {
            merge_into(&from, &to)?;
            continue;
        }
        if to_dir {
            std::fs::remove_dir_all(&to).map_err(|err| Error::io(&to, err))?;
        }
        if std::fs::rename(&from, &to).is_err() {
            copy_tree(&from, &to)?;
        }
    }
    Ok(())
}

/// Copy a file or a directory tree.
fn copy_tree(src: &Path, dst: &Path) -> Result<()> {
    if src.is_dir() {
        std::fs::create_dir_all(dst).map_err(|e| Error::io(dst, e))?;
        for e in std::fs::read_dir(src).map_err(|e| Error::io(src, e))? {
            let e = e.map_err(|err| Error::io(src, err))?;
            copy_tree(&e.path(), &dst.join(e.file_name()))?;
        }
        Ok(())
    } else {
        std::fs::copy(src, dst)
            .map(|_| ())
            .map_err(|e| Error::io(dst, e))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Written from inside (as at a mount point): the new files replace the old, the files
    /// it does not write stay, no staging directory or marker is left; dropped uncommitted,
    /// the directory is as it was.
    #[test]
    fn an_output_written_from_inside_replaces_its_files_and_keeps_the_others() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("vol");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        std::fs::write(out.join("report.json"), "old").unwrap();
        std::fs::create_dir(out.join("sub")).unwrap();
        std::fs::write(out.join("sub/old.txt"), "old").unwrap();
        let set = OutputSet::begin_inside(&out).unwrap();
        assert!(set.dir().starts_with(&out));
        std::fs::write(set.dir().join("report.json"), "new").unwrap();
        std::fs::create_dir(set.dir().join("sub")).unwrap();
        std::fs::write(set.dir().join("sub/new.txt"), "new").unwrap();
        set.commit().unwrap();
        let read = |p: &str| std::fs::read_to_string(out.join(p)).unwrap();
        assert_eq!(read("report.json"), "new");
        assert_eq!(read("notes.txt"), "mine");
        assert_eq!(read("sub/new.txt"), "new");
        assert_eq!(read("sub/old.txt"), "old");
        let names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            names.iter().all(|n| !n.starts_with(".bodyfit")),
            "{names:?}"
        );
        let set = OutputSet::begin_inside(&out).unwrap();
        std::fs::write(set.dir().join("report.json"), "newer").unwrap();
        drop(set);
        assert_eq!(read("report.json"), "new");
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 3);
    }

    /// A copy across file systems keeps the tree.
    #[test]
    fn copy_tree_copies_files_and_folders() {
        let tmp = tempfile::tempdir().unwrap();
        let a = tmp.path().join("a");
        std::fs::create_dir_all(a.join("x/y")).unwrap();
        std::fs::write(a.join("x/y/f"), "1").unwrap();
        copy_tree(&a, &tmp.path().join("b")).unwrap();
        assert_eq!(
            std::fs::read_to_string(tmp.path().join("b/x/y/f")).unwrap(),
            "1"
        );
    }
}

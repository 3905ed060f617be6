//! Atomic file output: write to a temporary file in the destination's directory, flush and
//! sync it, then rename it over the destination. A crash or kill leaves either the old file
//! or the new one, never a half-written file.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn temp_path(path: &Path) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Write `path` atomically; `write` receives a buffered writer on the temporary file.
///
/// On any error the temporary file is removed and the destination is left untouched.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<()>,
{
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() && !dir.exists() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
    }
    let tmp = temp_path(path);
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        w.flush().map_err(|e| Error::io(&tmp, e))?;
        let file = w
            .into_inner()
            .map_err(|e| Error::io(&tmp, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Write the bytes `data` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, data: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(data).map_err(|e| Error::io(path, e)))
}

/// Read a whole file, refusing files larger than `max_bytes`.
pub fn read_limited(path: &Path, max_bytes: u64) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.len() > max_bytes {
        return Err(Error::parse(
            path,
            0,
            format!(
                "file is {} bytes, more than the limit of {max_bytes}",
                meta.len()
            ),
        ));
    }
    // The reported length is 0 for a FIFO or a device (`/dev/zero`): read at most one byte
    // past the limit whatever it says.
    let mut buf = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(max_bytes + 1).read_to_end(&mut buf))
        .map_err(|e| Error::io(path, e))?;
    if buf.len() as u64 > max_bytes {
        return Err(Error::parse(
            path,
            0,
            format!("more than the limit of {max_bytes} bytes (a device or a pipe?)"),
        ));
    }
    Ok(buf)
}

/// Read JSON of type `T` from `path` (at most `max_bytes`); a parse error names the file
/// and the line.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path, max_bytes: u64) -> Result<T> {
    let bytes = read_limited(path, max_bytes)?;
    serde_json::from_slice(&bytes).map_err(|e| Error::parse(path, e.line(), format!("{e}")))
}

/// Write `value` as pretty-printed JSON to `path`, atomically.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::invalid(format!("{}: {e}", path.display())))?;
    write_bytes_atomic(path, text.as_bytes())
}

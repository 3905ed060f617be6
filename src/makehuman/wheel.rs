//! Finding and opening the pinned `anny` wheel.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The wheel version bodyfit reads.
pub const ANNY_VERSION: &str = "0.6.2";
/// Its file name.
pub const ANNY_WHEEL: &str = "anny-0.6.2-py3-none-any.whl";
/// Its sha256 (checked by `scripts/fetch_anny.sh`).
pub const ANNY_SHA256: &str = "bad70bdc2be0dfa9880d60129c3a1339678f08f493184f637dc2825c3e27b8d2";
/// Environment variable naming the wheel's path.
pub const ENV_VAR: &str = "BODYFIT_ANNY_WHEEL";

/// Where to look for the wheel when no path is given: `$BODYFIT_ANNY_WHEEL`, else
/// `target/anny/anny-0.6.2-py3-none-any.whl` under the current directory, else the same
/// under the source checkout this binary was built from.
pub fn default_wheel_path() -> PathBuf {
    if let Some(p) = std::env::var_os(ENV_VAR) {
        return PathBuf::from(p);
    }
    let local = Path::new("target/anny").join(ANNY_WHEEL);
    if local.exists() {
        return local;
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/anny")
        .join(ANNY_WHEEL);
    if built.exists() {
        return built;
    }
    local
}

/// An opened wheel.
pub struct Wheel {
    pub path: PathBuf,
    zip: zip::ZipArchive<std::io::BufReader<std::fs::File>>,
}

/// Largest member read from the wheel (bytes, decompressed).
const MAX_MEMBER: u64 = 256 << 20;

impl Wheel {
    /// Open the wheel at `path` and check that it is anny 0.6.2.
    pub fn open(path: &Path) -> Result<Wheel> {
        let f = std::fs::File::open(path).map_err(|e| {
            Error::parse(
                path,
                0,
                format!("cannot open the anny wheel ({e}); fetch it with `bash scripts/fetch_anny.sh` or set {ENV_VAR}"),
            )
        })?;
        let zip = zip::ZipArchive::new(std::io::BufReader::new(f))
            .map_err(|e| Error::parse(path, 0, format!("not a valid wheel (zip): {e}")))?;
        let mut w = Wheel {
            path: path.to_path_buf(),
            zip,
        };
        let meta_name = format!("anny-{ANNY_VERSION}.dist-info/METADATA");
        let meta = match w.read(&meta_name) {
            Ok(m) => String::from_utf8_lossy(&m).into_owned(),
            Err(_) => {
                let found = w
                    .names()
                    .into_iter()
                    .find(|n| n.ends_with(".dist-info/METADATA"))
                    .unwrap_or_else(|| "no dist-info".into());
                return Err(Error::parse(
                    path,
                    0,
                    format!("wrong wheel: bodyfit needs anny {ANNY_VERSION}, this one has {found}"),
                ));
            }
        };
        if !meta
            .lines()
            .any(|l| l.trim() == format!("Version: {ANNY_VERSION}"))
        {
            return Err(Error::parse(
                path,
                0,
                format!("wrong wheel version: METADATA does not say Version: {ANNY_VERSION}"),
            ));
        }
        Ok(w)
    }

    /// The bytes of member `name`.
    pub fn read(&mut self, name: &str) -> Result<Vec<u8>> {
        let path = self.path.clone();
        let mut f = self
            .zip
            .by_name(name)
            .map_err(|e| Error::parse(&path, 0, format!("member {name}: {e}")))?;
        if f.size() > MAX_MEMBER {
            return Err(Error::parse(
                &path,
                0,
                format!("member {name} is too large ({} bytes)", f.size()),
            ));
        }
        let mut buf = Vec::with_capacity(f.size() as usize);
        (&mut f)
            .take(MAX_MEMBER + 1)
            .read_to_end(&mut buf)
            .map_err(|e| Error::parse(&path, 0, format!("member {name}: corrupt data: {e}")))?;
        Ok(buf)
    }

    /// The text of a gzip-compressed member (a `.target.gz`).
    pub fn read_gz_text(&mut self, name: &str) -> Result<String> {
        let raw = self.read(name)?;
        let mut s = String::new();
        flate2::read::GzDecoder::new(&raw[..])
            .take(MAX_MEMBER)
            .read_to_string(&mut s)
            .map_err(|e| {
                Error::parse(&self.path, 0, format!("member {name}: corrupt gzip: {e}"))
            })?;
        Ok(s)
    }

    /// Names of all members.
    pub fn names(&self) -> Vec<String> {
        self.zip
            .file_names()
            .filter_map(|s| s.ok())
            .map(|s| s.into_owned())
            .collect()
    }
}

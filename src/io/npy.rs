//! NumPy `.npy` arrays and `.npz` archives (a zip of `.npy` members), readable by
//! `numpy.load`.
//!
//! Reads the dtypes `f4 f8 i1 i2 i4 i8 u1 u2 u4 u8 b1` and `U<n>` (fixed-width UTF-32
//! strings), little- or big-endian, in C or Fortran order (Fortran-order data is reordered
//! to C order on read; `b1` reads as `u8` 0/1). Writes little-endian C order. Other members
//! of an `.npz` (e.g. `meta.json`) are plain bytes.

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::io::{Read, Seek, Write};
use std::path::Path;

/// Largest single member read from an archive (bytes, decompressed).
pub const MAX_MEMBER_BYTES: u64 = 2 << 30;
/// Largest total of an `.npz` archive's members, decompressed.
pub const MAX_TOTAL_BYTES: u64 = 4 << 30;

/// The data of an array, by element type.
#[derive(Clone, Debug, PartialEq)]
pub enum NpyData {
    F32(Vec<f32>),
    F64(Vec<f64>),
    I64(Vec<i64>),
    U8(Vec<u8>),
    Str(Vec<String>),
}

/// An n-dimensional array in C (row-major) order.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    pub shape: Vec<usize>,
    pub data: NpyData,
}

impl NpyArray {
    /// A float32 array of `shape` (C order).
    pub fn f32(shape: &[usize], data: Vec<f32>) -> NpyArray {
        NpyArray {
            shape: shape.to_vec(),
            data: NpyData::F32(data),
        }
    }
    /// A float64 array.
    pub fn f64(shape: &[usize], data: Vec<f64>) -> NpyArray {
        NpyArray {
            shape: shape.to_vec(),
            data: NpyData::F64(data),
        }
    }
    /// An int64 array.
    pub fn i64(shape: &[usize], data: Vec<i64>) -> NpyArray {
        NpyArray {
            shape: shape.to_vec(),
            data: NpyData::I64(data),
        }
    }
    /// A uint8 array.
    pub fn u8(shape: &[usize], data: Vec<u8>) -> NpyArray {
        NpyArray {
            shape: shape.to_vec(),
            data: NpyData::U8(data),
        }
    }
    /// A 1-D string array.
    pub fn strings(data: Vec<String>) -> NpyArray {
        NpyArray {
            shape: vec![data.len()],
            data: NpyData::Str(data),
        }
    }
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }
    /// True when the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The numbers as f64 (None for strings).
    pub fn to_f64(&self) -> Option<Vec<f64>> {
        Some(match &self.data {
            NpyData::F32(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::F64(v) => v.clone(),
            NpyData::I64(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::U8(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::Str(_) => return None,
        })
    }
    /// The numbers as i64 if they are integers (None for floats and strings).
    pub fn to_i64(&self) -> Option<Vec<i64>> {
        match &self.data {
            NpyData::I64(v) => Some(v.clone()),
            NpyData::U8(v) => Some(v.iter().map(|&x| x as i64).collect()),
            _ => None,
        }
    }
    fn dtype(&self) -> String {
        match &self.data {
            NpyData::F32(_) => "<f4".into(),
            NpyData::F64(_) => "<f8".into(),
            NpyData::I64(_) => "<i8".into(),
            NpyData::U8(_) => "|u1".into(),
            NpyData::Str(s) => format!(
                "<U{}",
                s.iter()
                    .map(|s| s.chars().count())
                    .max()
                    .unwrap_or(0)
                    .max(1)
            ),
        }
    }
}

/// Encode an array as `.npy` bytes (format version 1.0).
pub fn encode_npy(a: &NpyArray) -> Vec<u8> {
    let shape = match a.shape.len() {
        1 => format!("({},)", a.shape[0]),
        _ => format!(
            "({})",
            a.shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
        a.dtype(),
        shape
    );
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + a.len() * 8);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    match &a.data {
        NpyData::F32(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::F64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::I64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::U8(v) => out.extend_from_slice(v),
        NpyData::Str(v) => {
            let width = v
                .iter()
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
                .max(1);
            for s in v {
                let mut n = 0;
                for c in s.chars() {
                    out.extend_from_slice(&(c as u32).to_le_bytes());
                    n += 1;
                }
                for _ in n..width {
                    out.extend_from_slice(&0u32.to_le_bytes());
                }
            }
        }
    }
    out
}

/// Decode `.npy` bytes; `what` names the array in errors (e.g. `model.npz:mean.npy`).
pub fn decode_npy(path: &Path, what: &str, data: &[u8]) -> Result<NpyArray> {
    let err = |m: String| Error::parse(path, 0, format!("{what}: {m}"));
    if data.len() < 10 || &data[..6] != b"\x93NUMPY" {
        return Err(err("not a .npy array (bad magic)".into()));
    }
    let (hlen, start) = match data[6] {
        1 => (u16::from_le_bytes([data[8], data[9]]) as usize, 10usize),
        2 | 3 => {
            if data.len() < 12 {
                return Err(err("truncated header".into()));
            }
            (
                u32::from_le_bytes([data[8], data[9], data[10], data[11]]) as usize,
                12,
            )
        }
        v => return Err(err(format!("unsupported .npy version {v}"))),
    };
    let header = data
        .get(start..start.saturating_add(hlen))
        .ok_or_else(|| err("truncated header".into()))?;
    let header = std::str::from_utf8(header).map_err(|_| err("header is not text".into()))?;
    let descr = dict_value(header, "descr").ok_or_else(|| err("header lacks 'descr'".into()))?;
    let descr = descr.trim_matches(|c| c == '\'' || c == '"');
    let fortran = dict_value(header, "fortran_order")
        .ok_or_else(|| err("header lacks 'fortran_order'".into()))?;
    let shape_s = dict_value(header, "shape").ok_or_else(|| err("header lacks 'shape'".into()))?;
    let mut shape = Vec::new();
    for t in shape_s.trim_matches(|c| c == '(' || c == ')').split(',') {
        let t = t.trim();
        if t.is_empty() {
            continue;
        }
        shape.push(
            t.parse::<usize>()
                .map_err(|_| err(format!("bad shape {shape_s:?}")))?,
        );
    }
    let n = shape
        .iter()
        .try_fold(1usize, |a, &b| a.checked_mul(b))
        .ok_or_else(|| err(format!("shape {shape_s} overflows")))?;
    let body = &data[start + hlen..];
    let fortran = match fortran.trim() {
        "False" => false,
        "True" => true,
        f => return Err(err(format!("bad 'fortran_order' {f:?}"))),
    };
    let (kind, size, big) =
        parse_descr(descr).ok_or_else(|| err(format!("unsupported dtype {descr:?}")))?;
    let need = n
        .checked_mul(size)
        .ok_or_else(|| err("size overflows".into()))?;
    if body.len() < need {
        return Err(err(format!(
            "data has {} bytes, shape {shape_s} of {descr} needs {need}",
            body.len()
        )));
    }
    let data = decode_elements(&body[..need], kind, size, big, n, &err)
        .and_then(|d| d.ok_or_else(|| err(format!("unsupported dtype {descr:?}"))))?;
    let data = if fortran {
        data.fortran_to_c(&shape)
    } else {
        data
    };
    Ok(NpyArray { shape, data })
}

/// The `n` elements of `body` of dtype kind `kind` (`f`, `i`, `u`, `b`, `U`), `size` bytes
/// each (big-endian when `big`); `None` for a dtype not read.
fn decode_elements(
    body: &[u8],
    kind: char,
    size: usize,
    big: bool,
    n: usize,
    err: &dyn Fn(String) -> Error,
) -> Result<Option<NpyData>> {
    // Each element's bytes in little-endian order, whatever the file's byte order.
    let le = |c: &[u8]| -> [u8; 8] {
        let mut b = [0u8; 8];
        b[..c.len()].copy_from_slice(c);
        if big {
            b[..c.len()].reverse();
        }
        b
    };
    let chunks = |k: usize| body.chunks_exact(k);
    Ok(Some(match kind {
        'f' if size == 4 => NpyData::F32(
            chunks(4)
                .map(|c| f32::from_le_bytes(le(c)[..4].try_into().unwrap()))
                .collect(),
        ),
        'f' => NpyData::F64(chunks(8).map(|c| f64::from_le_bytes(le(c))).collect()),
        'b' => NpyData::U8(body.iter().map(|&b| u8::from(b != 0)).collect()),
        'i' => NpyData::I64(match size {
            1 => body.iter().map(|&b| b as i8 as i64).collect(),
            2 => chunks(2)
                .map(|c| i16::from_le_bytes(le(c)[..2].try_into().unwrap()) as i64)
                .collect(),
            4 => chunks(4)
                .map(|c| i32::from_le_bytes(le(c)[..4].try_into().unwrap()) as i64)
                .collect(),
            _ => chunks(8).map(|c| i64::from_le_bytes(le(c))).collect(),
        }),
        'u' if size == 1 => NpyData::U8(body.to_vec()),
        'u' => NpyData::I64(match size {
            2 => chunks(2)
                .map(|c| u16::from_le_bytes(le(c)[..2].try_into().unwrap()) as i64)
                .collect(),
            4 => chunks(4)
                .map(|c| u32::from_le_bytes(le(c)[..4].try_into().unwrap()) as i64)
                .collect(),
            _ => {
                let mut v = Vec::with_capacity(n);
                for c in chunks(8) {
                    let x = u64::from_le_bytes(le(c));
                    v.push(i64::try_from(x).map_err(|_| err("uint64 value too large".into()))?);
                }
                v
            }
        }),
        'U' => {
            let width = size / 4;
            let mut v = Vec::with_capacity(n);
            for c in chunks(size.max(1)) {
                let mut s = String::with_capacity(width);
                for k in 0..width {
                    let u = u32::from_le_bytes(le(&c[4 * k..4 * k + 4])[..4].try_into().unwrap());
                    if u == 0 {
                        break;
                    }
                    s.push(
                        char::from_u32(u)
                            .ok_or_else(|| err("invalid character in string array".into()))?,
                    );
                }
                v.push(s);
            }
            NpyData::Str(v)
        }
        _ => return Ok(None),
    }))
}

/// `(kind, bytes per element, big-endian)` of a dtype string such as `<f8`, `>i4`, `|b1`,
/// `<U12` (for strings the size is 4 bytes per character).
fn parse_descr(d: &str) -> Option<(char, usize, bool)> {
    let (endian, rest) = d.split_at(1.min(d.len()));
    let big = match endian {
        "<" | "|" | "=" => false,
        ">" => true,
        _ => return None,
    };
    let kind = rest.chars().next()?;
    let n: usize = rest[1..].parse().ok()?;
    match kind {
        'f' if n == 4 || n == 8 => Some(('f', n, big)),
        'i' | 'u' if [1, 2, 4, 8].contains(&n) => Some((kind, n, big)),
        'b' if n == 1 => Some(('b', 1, big)),
        'U' if n > 0 && n <= 4096 => Some(('U', 4 * n, big)),
        _ => None,
    }
}

/// The index permutation from Fortran (column-major) storage to C order: element `i` of
/// the C-order array is element `order[i]` of the Fortran-order data.
fn fortran_order(shape: &[usize]) -> Vec<usize> {
    let n: usize = shape.iter().product();
    // Fortran strides: the first axis varies fastest.
    let mut strides = vec![1usize; shape.len()];
    for a in 1..shape.len() {
        strides[a] = strides[a - 1] * shape[a - 1];
    }
    let mut order = Vec::with_capacity(n);
    let mut idx = vec![0usize; shape.len()];
    for _ in 0..n {
        order.push(idx.iter().zip(&strides).map(|(i, s)| i * s).sum());
        // Advance the C-order multi-index (the last axis fastest).
        for a in (0..shape.len()).rev() {
            idx[a] += 1;
            if idx[a] < shape[a] {
                break;
            }
            idx[a] = 0;
        }
    }
    order
}

impl NpyData {
    /// The same elements reordered from Fortran storage of `shape` to C order.
    fn fortran_to_c(self, shape: &[usize]) -> NpyData {
        if shape.iter().filter(|&&s| s > 1).count() < 2 {
            return self;
        }
        let order = fortran_order(shape);
        fn pick<T: Clone>(v: Vec<T>, order: &[usize]) -> Vec<T> {
            order.iter().map(|&i| v[i].clone()).collect()
        }
        match self {
            NpyData::F32(v) => NpyData::F32(pick(v, &order)),
            NpyData::F64(v) => NpyData::F64(pick(v, &order)),
            NpyData::I64(v) => NpyData::I64(pick(v, &order)),
            NpyData::U8(v) => NpyData::U8(pick(v, &order)),
            NpyData::Str(v) => NpyData::Str(pick(v, &order)),
        }
    }
}

/// The text of `key`'s value in a Python dict literal (up to the next top-level comma).
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let pat1 = format!("'{key}'");
    let pat2 = format!("\"{key}\"");
    let at = header.find(&pat1).or_else(|| header.find(&pat2))? + pat1.len();
    let rest = header[at..].trim_start().strip_prefix(':')?.trim_start();
    let mut depth = 0i32;
    for (i, c) in rest.char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => {
                depth -= 1;
                if depth < 0 {
                    return Some(rest[..i].trim());
                }
            }
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    None
}

/// An `.npz` archive in memory: array members by name (without `.npy`) and other members
/// as bytes.
#[derive(Clone, Debug, Default)]
pub struct Npz {
    pub arrays: BTreeMap<String, NpyArray>,
    pub files: BTreeMap<String, Vec<u8>>,
}

impl Npz {
    /// Add an array member.
    pub fn insert(&mut self, name: &str, a: NpyArray) {
        self.arrays.insert(name.to_string(), a);
    }

    /// The bytes of a zip archive holding every member (deflate-compressed).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut cur = std::io::Cursor::new(Vec::new());
        {
            let mut zw = zip::ZipWriter::new(&mut cur);
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated)
                .last_modified_time(zip::DateTime::default())
                .large_file(false);
            let zerr = |e: zip::result::ZipError| Error::invalid(format!("writing zip: {e}"));
            for (name, a) in &self.arrays {
                zw.start_file(format!("{name}.npy"), opts).map_err(zerr)?;
                zw.write_all(&encode_npy(a))
                    .map_err(|e| Error::invalid(format!("writing zip: {e}")))?;
            }
            for (name, b) in &self.files {
                zw.start_file(name.as_str(), opts).map_err(zerr)?;
                zw.write_all(b)
                    .map_err(|e| Error::invalid(format!("writing zip: {e}")))?;
            }
            zw.finish().map_err(zerr)?;
        }
        Ok(cur.into_inner())
    }

    /// Write the archive to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes()?;
        crate::io::atomic::write_bytes_atomic(path, &bytes)
    }

    /// Read an archive from `path`.
    pub fn read(path: &Path) -> Result<Npz> {
        Npz::read_keeping(path, |_| true)
    }

    /// Read the members of the archive at `path` whose names `keep` accepts; the others
    /// are skipped without being decompressed or decoded.
    pub fn read_keeping(path: &Path, keep: impl Fn(&str) -> bool) -> Result<Npz> {
        let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        Npz::from_reader_keeping(path, std::io::BufReader::new(f), keep)
    }

    /// Read an archive from any seekable reader; `path` names it in errors.
    pub fn from_reader<R: Read + Seek>(path: &Path, r: R) -> Result<Npz> {
        Npz::from_reader_keeping(path, r, |_| true)
    }

    /// [`Npz::read_keeping`] from any seekable reader. Each member may hold at most
    /// [`MAX_MEMBER_BYTES`] and all together [`MAX_TOTAL_BYTES`], decompressed (counted
    /// as they are read, whatever sizes the archive claims).
    pub fn from_reader_keeping<R: Read + Seek>(
        path: &Path,
        r: R,
        keep: impl Fn(&str) -> bool,
    ) -> Result<Npz> {
        let mut total = 0u64;
        let mut z = zip::ZipArchive::new(r)
            .map_err(|e| Error::parse(path, 0, format!("not a valid .npz (zip) archive: {e}")))?;
        let mut out = Npz::default();
        for i in 0..z.len() {
            let mut f = z
                .by_index(i)
                .map_err(|e| Error::parse(path, 0, format!("zip member {i}: {e}")))?;
            let name = f
                .name()
                .map_err(|e| Error::parse(path, 0, format!("zip member {i}: bad name: {e}")))?
                .to_string();
            if f.is_dir() || !keep(&name) {
                continue;
            }
            if f.size() > MAX_MEMBER_BYTES {
                return Err(Error::parse(
                    path,
                    0,
                    format!("member {name} is {} bytes, over the limit", f.size()),
                ));
            }
            let room = MAX_MEMBER_BYTES.min(MAX_TOTAL_BYTES - total);
            let mut buf = Vec::with_capacity(f.size().min(room) as usize);
            (&mut f)
                .take(room + 1)
                .read_to_end(&mut buf)
                .map_err(|e| Error::parse(path, 0, format!("member {name}: {e}")))?;
            if buf.len() as u64 > room {
                return Err(Error::parse(
                    path,
                    0,
                    format!(
                        "member {name} decompresses past the limit ({MAX_MEMBER_BYTES} bytes a member, {MAX_TOTAL_BYTES} in all)"
                    ),
                ));
            }
            total += buf.len() as u64;
            if let Some(stem) = name.strip_suffix(".npy") {
                let a = decode_npy(path, &name, &buf)?;
                out.arrays.insert(stem.to_string(), a);
            } else {
                out.files.insert(name, buf);
            }
        }
        Ok(out)
    }

    /// The array `name`, or an error naming the archive and the missing member.
    pub fn get(&self, path: &Path, name: &str) -> Result<&NpyArray> {
        self.arrays
            .get(name)
            .ok_or_else(|| Error::parse(path, 0, format!("missing array '{name}.npy'")))
    }
}

//! The `tensor_file` container of the RGL-EPFL database (Dupuy & Jakob 2018; the authors'
//! `powitacq` reader): the magic `tensor_file\0`, version 1.0, a u32 field count, then per field a
//! u16 name length and name, a u16 rank, a u8 dtype, a u64 offset and `rank` u64 extents, each
//! field's data at its offset, little-endian. Every count, extent and offset is judged against the
//! file before anything is read at it.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};

/// Largest tensor file read (the database's files are under 2 MB; its anisotropic ones ~50 MB).
pub const MAX_TENSOR_BYTES: u64 = 256 << 20;

/// A field's element type, as the format numbers them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// 1.
    UInt8,
    /// 2.
    Int8,
    /// 3.
    UInt16,
    /// 4.
    Int16,
    /// 5.
    UInt32,
    /// 6.
    Int32,
    /// 7.
    UInt64,
    /// 8.
    Int64,
    /// 9.
    Float16,
    /// 10.
    Float32,
    /// 11.
    Float64,
}

impl Dtype {
    fn of(code: u8) -> Option<Dtype> {
        use Dtype::*;
        Some(match code {
            1 => UInt8,
            2 => Int8,
            3 => UInt16,
            4 => Int16,
            5 => UInt32,
            6 => Int32,
            7 => UInt64,
            8 => Int64,
            9 => Float16,
            10 => Float32,
            11 => Float64,
            _ => return None,
        })
    }

    /// Bytes per element.
    pub fn size(self) -> usize {
        use Dtype::*;
        match self {
            UInt8 | Int8 => 1,
            UInt16 | Int16 | Float16 => 2,
            UInt32 | Int32 | Float32 => 4,
            UInt64 | Int64 | Float64 => 8,
        }
    }
}

impl std::fmt::Display for Dtype {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// One field: its type, extents and bytes.
#[derive(Clone, Debug)]
pub struct Field {
    /// Element type.
    pub dtype: Dtype,
    /// Extents, slowest first.
    pub shape: Vec<usize>,
    /// The data, `shape`'s product × the element size.
    pub bytes: Vec<u8>,
}

impl Field {
    /// The elements as f32 (a Float32 field).
    pub fn f32s(&self) -> Vec<f32> {
        self.bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }
}

/// A parsed tensor file: its fields by name.
#[derive(Clone, Debug)]
pub struct TensorFile {
    /// Fields by name.
    pub fields: BTreeMap<String, Field>,
}

/// Reads `n` bytes at `at` of `b`, or says which part is cut short.
fn take<'a>(
    b: &'a [u8],
    at: &mut usize,
    n: usize,
    what: &str,
) -> std::result::Result<&'a [u8], String> {
    let end = at
        .checked_add(n)
        .filter(|&e| e <= b.len())
        .ok_or_else(|| format!("truncated: the file ends inside {what}"))?;
    let s = &b[*at..end];
    *at = end;
    Ok(s)
}

impl TensorFile {
    /// Reads and parses a file, its size judged first.
    pub fn read(path: &Path) -> Result<TensorFile> {
        let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
        if !meta.is_file() {
            return Err(Error::io(path, "not a regular file"));
        }
        if meta.len() > MAX_TENSOR_BYTES {
            return Err(Error::io(
                path,
                format!(
                    "{} bytes is over the {} MiB a tensor file may have",
                    meta.len(),
                    MAX_TENSOR_BYTES >> 20
                ),
            ));
        }
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        TensorFile::parse(&bytes)
            .map_err(|m| Error::io(path, format!("not a valid tensor file: {m}")))
    }

    /// Parses the bytes of a tensor file.
    ///
    /// ```
    /// let mut b = b"tensor_file\0".to_vec();
    /// b.extend([1, 0]);
    /// b.extend(0u32.to_le_bytes());
    /// assert!(vkbrdf::measured::tensor::TensorFile::parse(&b).unwrap().fields.is_empty());
    /// assert!(vkbrdf::measured::tensor::TensorFile::parse(&b[..10]).is_err());
    /// ```
    pub fn parse(b: &[u8]) -> std::result::Result<TensorFile, String> {
        let mut at = 0;
        if take(b, &mut at, 12, "the magic")? != b"tensor_file\0" {
            return Err("it does not start with `tensor_file`".into());
        }
        let v = take(b, &mut at, 2, "the version")?;
        if v != [1, 0] {
            return Err(format!("version {}.{}, only 1.0 is read", v[0], v[1]));
        }
        let n = u32::from_le_bytes(take(b, &mut at, 4, "the field count")?.try_into().unwrap());
        // Each field takes at least 13 header bytes.
        if n as usize > b.len() / 13 {
            return Err(format!("{n} fields cannot fit in {} bytes", b.len()));
        }
        let mut fields = BTreeMap::new();
        for i in 0..n {
            let what = format!("the header of field {i}");
            let len = u16::from_le_bytes(take(b, &mut at, 2, &what)?.try_into().unwrap());
            let name = std::str::from_utf8(take(b, &mut at, len as usize, &what)?)
                .map_err(|_| format!("field {i}'s name is not UTF-8"))?
                .to_string();
            if name.is_empty() || name.chars().any(|c| c.is_control()) {
                return Err(format!(
                    "field {i}'s name {name:?} is empty or has control characters"
                ));
            }
            let what = format!("the header of field `{name}`");
            let rank = u16::from_le_bytes(take(b, &mut at, 2, &what)?.try_into().unwrap()) as usize;
            let code = take(b, &mut at, 1, &what)?[0];
            let dtype = Dtype::of(code)
                .ok_or_else(|| format!("field `{name}` has dtype code {code}, not 1..=11"))?;
            let offset = u64::from_le_bytes(take(b, &mut at, 8, &what)?.try_into().unwrap());
            if rank > 8 {
                return Err(format!("field `{name}` has rank {rank}, at most 8 is read"));
            }
            let mut shape = Vec::with_capacity(rank);
            let mut count: u64 = 1;
            for _ in 0..rank {
                let e = u64::from_le_bytes(take(b, &mut at, 8, &what)?.try_into().unwrap());
                count = count.saturating_mul(e);
                shape.push(e);
            }
            let size = count.saturating_mul(dtype.size() as u64);
            let end = offset.saturating_add(size);
            if end > b.len() as u64 {
                return Err(format!(
                    "field `{name}` ({dtype} {shape:?}) at offset {offset} runs past the file's {} bytes",
                    b.len()
                ));
            }
            if fields.contains_key(&name) {
                return Err(format!("field `{name}` appears twice"));
            }
            let bytes = b[offset as usize..end as usize].to_vec();
            let shape = shape.into_iter().map(|e| e as usize).collect();
            fields.insert(
                name,
                Field {
                    dtype,
                    shape,
                    bytes,
                },
            );
        }
        Ok(TensorFile { fields })
    }

    /// The field `name`, checked to be of `dtype` and rank `rank`.
    pub fn field(
        &self,
        name: &str,
        dtype: Dtype,
        rank: usize,
    ) -> std::result::Result<&Field, String> {
        let f = self
            .fields
            .get(name)
            .ok_or_else(|| format!("it has no `{name}` field"))?;
        if f.dtype != dtype || f.shape.len() != rank {
            return Err(format!(
                "field `{name}` is {} {:?}, expected {dtype} of rank {rank}",
                f.dtype, f.shape
            ));
        }
        Ok(f)
    }
}

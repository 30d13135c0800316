//! MATLAB `.mat` files, level 5 (written by MATLAB's `save -v6` / `-v7`, scipy's `savemat`):
//! numeric arrays, compressed or not, either byte order.
//!
//! Format reference: The MathWorks, "MAT-File Format" (document matfile_format.pdf, the level 5
//! chapter): a 128-byte header (text, subsystem offset, version `0x0100`, endian indicator `IM`),
//! then data elements, each an 8-byte tag (type, byte count; or the 4-byte "small element"
//! form) and data padded to 8 bytes. `miMATRIX` elements hold the array flags (class), the
//! dimensions, the name and the real part; `miCOMPRESSED` elements hold one zlib-deflated
//! element.
//!
//! Version 7.3 files are HDF5 containers; they are refused with a message saying how to save a
//! v7 file (`save(f, '-v7')`): no maintained pure-Rust HDF5 reader exists to read them with.
//!
//! How variables become channels: scalars named `fs`, `Fs`, `fs_hz`, `sample_rate_hz`,
//! `sample_rate` or `sr` give the sampling rate; every other real numeric array of at most two
//! non-unit dimensions gives channels: a vector one channel named after the variable, a matrix
//! its columns (`name(:,1)`, `name(:,2)`, …), or its rows when it is `(k, N)` with `k ≤ 8`,
//! `N ≥ 1024` (channel-major, noted). Cell, struct, char, sparse and complex arrays are skipped
//! with a note.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};
use crate::io::{Table, escape, npy};

/// Variable names read as the sampling rate (Hz).
pub const RATE_NAMES: [&str; 6] = ["fs", "Fs", "fs_hz", "sample_rate_hz", "sample_rate", "sr"];

const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

/// One numeric variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name.
    pub name: String,
    /// Its dimensions (MATLAB order: rows, columns, …).
    pub dims: Vec<usize>,
    /// Its values in MATLAB (column-major) order.
    pub data: Vec<f64>,
}

struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    big: bool,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> std::result::Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| {
                format!(
                    "truncated: {n} bytes needed at offset {}, {} left",
                    self.pos,
                    self.b.len() - self.pos
                )
            })?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u32(&mut self) -> std::result::Result<u32, String> {
        let s = self.take(4)?;
        let a = [s[0], s[1], s[2], s[3]];
        Ok(if self.big {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }
    fn at_end(&self) -> bool {
        self.pos >= self.b.len()
    }
    /// The next element: (type, data); the cursor moves past its padding.
    fn element(&mut self) -> std::result::Result<(u32, &'a [u8]), String> {
        let first = self.u32()?;
        if first >> 16 != 0 {
            // small data element: type in the low, size in the high 16 bits, data in 4 bytes
            let (ty, n) = (first & 0xffff, (first >> 16) as usize);
            if n > 4 {
                return Err(format!("small data element of {n} bytes (at most 4)"));
            }
            let d = self.take(4)?;
            return Ok((ty, &d[..n]));
        }
        let n = self.u32()? as usize;
        let d = self.take(n)?;
        // padding to 8 bytes (tolerated missing at the end)
        let pad = (8 - n % 8) % 8;
        self.pos = (self.pos + pad).min(self.b.len());
        Ok((first, d))
    }
}

/// The values of numeric data of MAT type `ty`.
fn numbers(ty: u32, d: &[u8], big: bool) -> std::result::Result<Vec<f64>, String> {
    macro_rules! conv {
        ($t:ty, $n:expr) => {{
            let mut v = Vec::new();
            v.try_reserve_exact(d.len() / $n)
                .map_err(|e| e.to_string())?;
            for c in d.chunks_exact($n) {
                let mut a = [0u8; $n];
                a.copy_from_slice(c);
                v.push(if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                } as f64);
            }
            v
        }};
    }
    Ok(match ty {
        1 => conv!(i8, 1),
        2 => conv!(u8, 1),
        3 => conv!(i16, 2),
        4 => conv!(u16, 2),
        5 => conv!(i32, 4),
        6 => conv!(u32, 4),
        7 => conv!(f32, 4),
        9 => conv!(f64, 8),
        12 => conv!(i64, 8),
        13 => conv!(u64, 8),
        t => return Err(format!("numeric data of unsupported type {t}")),
    })
}

/// Parses one `miMATRIX` element; `Ok(None)` for arrays that are not real numeric ones (with a
/// note why).
fn matrix(
    d: &[u8],
    big: bool,
    notes: &mut Vec<String>,
) -> std::result::Result<Option<Variable>, String> {
    if d.is_empty() {
        return Ok(None); // an empty placeholder element
    }
    let mut c = Cursor { b: d, pos: 0, big };
    let (_, flags) = c.element()?;
    if flags.len() < 4 {
        return Err("array flags too short".into());
    }
    let f = Cursor {
        b: flags,
        pos: 0,
        big,
    }
    .u32()?;
    let class = f & 0xff;
    let complex = f & 0x0800 != 0;
    let (dty, dims_raw) = c.element()?;
    if dty != 5 {
        return Err(format!("dimensions of type {dty}, expected miINT32 (5)"));
    }
    let dims: Vec<usize> = numbers(5, dims_raw, big)?
        .into_iter()
        .map(|v| if v < 0.0 { usize::MAX } else { v as usize })
        .collect();
    let (_, name_raw) = c.element()?;
    let name = escape(name_raw, 64);
    // 6 double, 7 single, 8..15 integers
    if !(6..=15).contains(&class) {
        let kind = match class {
            1 => "cell array",
            2 => "struct",
            3 => "object",
            4 => "char array",
            5 => "sparse array",
            _ => "array of unknown class",
        };
        notes.push(format!(
            "variable '{name}' skipped: a {kind}, not a numeric array"
        ));
        return Ok(None);
    }
    if complex {
        notes.push(format!("variable '{name}' skipped: complex"));
        return Ok(None);
    }
    let n = dims
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or_else(|| format!("variable '{name}': dimensions {dims:?} overflow"))?;
    let (rty, real) = c.element()?;
    let data = numbers(rty, real, big)?;
    if data.len() != n {
        return Err(format!(
            "variable '{name}': dimensions {dims:?} need {n} values, the data holds {}",
            data.len()
        ));
    }
    Ok(Some(Variable { name, dims, data }))
}

/// Inflates a zlib stream, refusing more than `max` bytes.
fn inflate(d: &[u8], max: u64) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::new();
    flate2::read::ZlibDecoder::new(d)
        .take(max.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|e| format!("compressed element: {e}"))?;
    if out.len() as u64 > max {
        return Err(format!(
            "a compressed element inflates to more than {max} bytes (the limit; raise it with \
             GEARLAB_MAX_INPUT_BYTES)"
        ));
    }
    Ok(out)
}

/// Every numeric variable of a level-5 file's bytes, with notes on what was skipped;
/// `max_inflated` caps the bytes one compressed element may inflate to.
pub fn parse(
    bytes: &[u8],
    max_inflated: u64,
) -> std::result::Result<(Vec<Variable>, Vec<String>), String> {
    if bytes.len() < 128 {
        return Err("too short for a MAT-file header (128 bytes)".into());
    }
    let text = &bytes[..116];
    if text.starts_with(b"MATLAB 7.3") || bytes.get(512..516) == Some(b"\x89HDF") {
        return Err(
            "MAT v7.3 files are HDF5 containers and are not supported; save the data \
                    with save(file, vars, '-v7') (or scipy.io.savemat) and read that"
                .into(),
        );
    }
    if !text.starts_with(b"MATLAB 5.0") && !text.starts_with(b"MATLAB") {
        return Err(format!(
            "not a MAT v5 file (header starts '{}'; level 4 files are not read)",
            escape(&text[..text.len().min(24)], 24)
        ));
    }
    let big = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        e => {
            return Err(format!(
                "bad endian indicator '{}' (expected IM or MI)",
                escape(e, 4)
            ));
        }
    };
    let mut c = Cursor {
        b: &bytes[128..],
        pos: 0,
        big,
    };
    let mut vars = Vec::new();
    let mut notes = Vec::new();
    while !c.at_end() {
        // a compressed element is not padded: read its tag by hand
        let ty = c.u32()?;
        let d = if ty >> 16 == 0 && ty == MI_COMPRESSED {
            let n = c.u32()? as usize;
            c.take(n)?
        } else {
            c.pos -= 4;
            let (ty2, d) = c.element()?;
            if ty2 != MI_MATRIX {
                continue; // other top-level elements carry no arrays
            }
            if let Some(v) = matrix(d, big, &mut notes)? {
                vars.push(v);
            }
            continue;
        };
        let inner = inflate(d, max_inflated)?;
        let mut ic = Cursor {
            b: &inner,
            pos: 0,
            big,
        };
        let (ity, idata) = ic.element()?;
        if ity == MI_MATRIX
            && let Some(v) = matrix(idata, big, &mut notes)?
        {
            vars.push(v);
        }
    }
    Ok((vars, notes))
}

/// The variables of a file as a [`Table`] (see the module docs).
pub fn to_table(vars: Vec<Variable>, mut notes: Vec<String>) -> std::result::Result<Table, String> {
    let mut fs_hz = None;
    let mut columns = Vec::new();
    let mut names = Vec::new();
    for v in vars {
        if v.data.len() == 1 && RATE_NAMES.contains(&v.name.as_str()) {
            fs_hz = Some(v.data[0]);
            continue;
        }
        if v.data.len() <= 1 {
            notes.push(format!("variable '{}' skipped: a scalar", v.name));
            continue;
        }
        // MATLAB stores column-major: a (r, c) array is, in C order, its transpose (c, r)
        let a = npy::Array {
            shape: v.dims.iter().rev().copied().collect(),
            data: v.data,
        };
        let dims: Vec<usize> = v.dims.iter().copied().filter(|&d| d != 1).collect();
        if dims.len() == 1 {
            columns.push(a.data);
            names.push(v.name);
            continue;
        }
        if dims.len() > 2 {
            notes.push(format!(
                "variable '{}' skipped: {}-D (dimensions {:?})",
                v.name,
                dims.len(),
                v.dims
            ));
            continue;
        }
        // view as (rows, cols) in C order: transpose back
        let (r, cc) = (dims[0], dims[1]);
        let mut c_order = Vec::new();
        c_order
            .try_reserve_exact(r * cc)
            .map_err(|e| e.to_string())?;
        for i in 0..r {
            c_order.extend((0..cc).map(|j| a.data[j * r + i]));
        }
        let (cols, n) = npy::array_to_columns(&npy::Array {
            shape: vec![r, cc],
            data: c_order,
        })?;
        let channel_major = !n.is_empty();
        for note in n {
            notes.push(format!("variable '{}': {note}", v.name));
        }
        for (j, col) in cols.into_iter().enumerate() {
            names.push(if channel_major {
                format!("{}({},:)", v.name, j + 1)
            } else {
                format!("{}(:,{})", v.name, j + 1)
            });
            columns.push(col);
        }
    }
    if columns.is_empty() {
        return Err(format!(
            "no numeric array to read{}",
            if notes.is_empty() {
                String::new()
            } else {
                format!(" ({})", notes.join("; "))
            }
        ));
    }
    Ok(Table {
        columns,
        names,
        fs_hz,
        notes,
    })
}

/// Reads a `.mat` file as a [`Table`]; `max_inflated` caps what a compressed element may
/// inflate to.
pub fn read(path: &Path, max_inflated: u64) -> Result<Table> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let merr = |message: String| Error::Mat {
        path: path.to_path_buf(),
        message,
    };
    let (vars, notes) = parse(&bytes, max_inflated).map_err(merr)?;
    to_table(vars, notes).map_err(merr)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A level-5 file built by hand from the format document: header, one uncompressed
    /// `miMATRIX` of class double.
    fn file(name: &str, rows: u32, cols: u32, data: &[f64], big: bool) -> Vec<u8> {
        let w32 = |v: u32| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        let mut out = vec![b' '; 116];
        out[..19].copy_from_slice(b"MATLAB 5.0 MAT-file");
        out.extend_from_slice(&[0; 8]);
        if big {
            out.extend_from_slice(&[0x01, 0x00]);
            out.extend_from_slice(b"MI");
        } else {
            out.extend_from_slice(&[0x00, 0x01]);
            out.extend_from_slice(b"IM");
        }
        let mut m = Vec::new();
        let el = |m: &mut Vec<u8>, ty: u32, d: &[u8]| {
            m.extend_from_slice(&w32(ty));
            m.extend_from_slice(&w32(d.len() as u32));
            m.extend_from_slice(d);
            m.extend(std::iter::repeat_n(0, (8 - d.len() % 8) % 8));
        };
        let mut flags = Vec::new();
        flags.extend_from_slice(&w32(6));
        flags.extend_from_slice(&w32(0));
        el(&mut m, 6, &flags);
        let mut dims = Vec::new();
        dims.extend_from_slice(&w32(rows));
        dims.extend_from_slice(&w32(cols));
        el(&mut m, 5, &dims);
        el(&mut m, 1, name.as_bytes());
        let d: Vec<u8> = data
            .iter()
            .flat_map(|v| {
                if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                }
            })
            .collect();
        el(&mut m, 9, &d);
        el(&mut out, MI_MATRIX, &m);
        out
    }

    #[test]
    fn a_hand_built_matrix_reads_as_its_columns_in_either_byte_order() {
        // [[1, 2], [3, 4], [5, 6]] stored column-major
        for big in [false, true] {
            let b = file("x", 3, 2, &[1.0, 3.0, 5.0, 2.0, 4.0, 6.0], big);
            let (vars, _) = parse(&b, 1 << 20).unwrap();
            let t = to_table(vars, vec![]).unwrap();
            assert_eq!(t.columns, vec![vec![1.0, 3.0, 5.0], vec![2.0, 4.0, 6.0]]);
            assert_eq!(t.names, vec!["x(:,1)", "x(:,2)"]);
        }
    }

    #[test]
    fn v73_and_garbage_are_clear_errors() {
        let mut b = vec![b' '; 128];
        b[..19].copy_from_slice(b"MATLAB 7.3 MAT-file");
        assert!(parse(&b, 1 << 20).unwrap_err().contains("HDF5"));
        assert!(parse(b"hello", 1 << 20).unwrap_err().contains("too short"));
        let mut b = file("x", 3, 2, &[1.0; 6], false);
        b.truncate(b.len() - 9);
        assert!(parse(&b, 1 << 20).unwrap_err().contains("truncated"));
        // a dims element claiming more values than the data holds
        let b = file("x", 1000, 2, &[1.0; 6], false);
        assert!(parse(&b, 1 << 20).unwrap_err().contains("need 2000 values"));
    }
}

//! NumPy `.npy` arrays, through the [`npyz`] crate.
//!
//! Format reference: NumPy Enhancement Proposal 1, "A simple file format for NumPy arrays":
//! magic `\x93NUMPY`, major/minor version, a little-endian header length (u16 in v1, u32 in
//! v2/v3), a Python dict literal with the keys `descr`, `fortran_order` and `shape`, then the raw
//! data.
//!
//! Read: any number of dimensions whose non-unit axes are at most two, C or Fortran order,
//! floats (`f4`, `f8`) and integers (`i1`…`i8`, `u1`…`u8`) of either byte order, converted to
//! `f64`. A 2-D array is a table of columns; a `(k, N)` array with `k ≤ 8` rows and `N ≥ 1024`
//! columns is read channel-major (each row a channel, as MATLAB and many DAQ exports give), with
//! a note saying so. A malformed header (`'fortran_order': Flase`), a header or data length that
//! disagrees with the file size, and trailing bytes after the data are errors.
//!
//! Written: `<f8` arrays, 1-D ([`encode_f64`], [`write_f64`]) and 2-D in C order
//! ([`encode_f64_2d`], [`write_f64_2d`], e.g. blocks × samples).

use std::io::Cursor;
use std::path::Path;

use npyz::WriterBuilder;

use crate::error::{Error, Result};

const MAGIC: &[u8] = b"\x93NUMPY";

/// A `(k, N)` array with at most this many rows…
pub const CHANNEL_MAJOR_MAX_ROWS: usize = 8;
/// …and at least this many columns is read with its rows as channels.
pub const CHANNEL_MAJOR_MIN_COLUMNS: usize = 1024;

fn encode(shape: &[u64], data: &[f64]) -> std::io::Result<Vec<u8>> {
    let mut buf = Cursor::new(Vec::with_capacity(128 + 8 * data.len()));
    let mut w = npyz::WriteOptions::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut buf)
        .begin_nd()?;
    w.extend(data.iter().copied())?;
    w.finish()?;
    Ok(buf.into_inner())
}

/// The bytes of a `.npy` file holding `data` as a 1-D `<f8` array.
pub fn encode_f64(data: &[f64]) -> Vec<u8> {
    // Writing `f64` values as `<f8` into a `Vec` has no failure mode: the dtype matches the
    // element type and a `Vec` writer never fails.
    encode(&[data.len() as u64], data).unwrap_or_default()
}

/// The bytes of a `.npy` file holding a `rows × cols` `<f8` array in C order (`data[r * cols + c]`
/// is row `r`, column `c`), e.g. the synchronous averages of `rows` blocks of `cols` samples.
pub fn encode_f64_2d(rows: usize, cols: usize, data: &[f64]) -> Result<Vec<u8>> {
    let bad = |message: String| Error::InvalidParameter {
        name: "npy shape",
        value: format!("({rows}, {cols})"),
        message,
    };
    match rows.checked_mul(cols) {
        Some(n) if n == data.len() => {}
        _ => {
            return Err(bad(format!(
                "{} values do not fill {rows} rows × {cols} columns",
                data.len()
            )));
        }
    }
    encode(&[rows as u64, cols as u64], data).map_err(|e| bad(e.to_string()))
}

/// Writes `data` as a 1-D `<f8` array; the whole file is built in memory and written with one
/// call.
pub fn write_f64(path: impl AsRef<Path>, data: &[f64]) -> Result<()> {
    let path = path.as_ref();
    std::fs::write(path, encode_f64(data)).map_err(|e| Error::io(path, e))
}

/// Writes a `rows × cols` `<f8` array in C order (see [`encode_f64_2d`]).
pub fn write_f64_2d(path: impl AsRef<Path>, rows: usize, cols: usize, data: &[f64]) -> Result<()> {
    let path = path.as_ref();
    let bytes = encode_f64_2d(rows, cols, data).map_err(|e| e.in_file(path))?;
    std::fs::write(path, bytes).map_err(|e| Error::io(path, e))
}

/// A decoded array: its shape, in the file's axis order, and the values in C order.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// The shape as written in the file.
    pub shape: Vec<usize>,
    /// All values in C (row-major) order, whatever the file's order.
    pub data: Vec<f64>,
}

/// Reads a 1-D array as `f64` (integer and float32 data are converted exactly).
///
/// Any array with a single non-unit axis is accepted too (a `(1, m)` row or `(m, 1)` column);
/// other 2-D arrays are an error here (use [`read_columns`] or [`read_array`]).
pub fn read_f64(path: impl AsRef<Path>) -> Result<Vec<f64>> {
    let path = path.as_ref();
    let a = read_array(path)?;
    let non_unit = a.shape.iter().filter(|&&d| d != 1).count();
    if non_unit > 1 {
        return Err(Error::Npy {
            path: path.to_path_buf(),
            message: format!("expected a 1-D array, found shape {:?}", a.shape),
        });
    }
    Ok(a.data)
}

/// Reads an array of any supported kind (see the module docs).
pub fn read_array(path: impl AsRef<Path>) -> Result<Array> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode(&bytes).map_err(|message| Error::Npy {
        path: path.to_path_buf(),
        message,
    })
}

/// Reads a 1-D array (one column) or a 2-D array as its columns (channel-major `(k, N)` arrays
/// as their rows, see the module docs).
pub fn read_columns(path: impl AsRef<Path>) -> Result<Vec<Vec<f64>>> {
    read_columns_noted(path).map(|(c, _)| c)
}

/// As [`read_columns`], with the notes on how the array was read (e.g. channel-major).
pub fn read_columns_noted(path: impl AsRef<Path>) -> Result<(Vec<Vec<f64>>, Vec<String>)> {
    let path = path.as_ref();
    let a = read_array(path)?;
    array_to_columns(&a).map_err(|message| Error::Npy {
        path: path.to_path_buf(),
        message,
    })
}

/// The columns of a decoded array (a 2-D `(k, N)` array with `k ≤ 8`, `N ≥ 1024` as its rows),
/// with a note when it was read channel-major.
pub fn array_to_columns(a: &Array) -> std::result::Result<(Vec<Vec<f64>>, Vec<String>), String> {
    let dims: Vec<usize> = a.shape.iter().copied().filter(|&d| d != 1).collect();
    let (rows, cols) = match dims.as_slice() {
        [] => (usize::from(!a.data.is_empty()), 1),
        [n] => (*n, 1),
        [r, c] => (*r, *c),
        _ => {
            return Err(format!(
                "shape {:?}: only arrays with at most two non-unit axes are read (samples × channels)",
                a.shape
            ));
        }
    };
    let mut notes = Vec::new();
    if rows <= CHANNEL_MAJOR_MAX_ROWS && cols >= CHANNEL_MAJOR_MIN_COLUMNS && rows > 1 {
        notes.push(format!(
            "array of {rows} rows × {cols} columns read channel-major: each row is a channel of \
             {cols} samples (store it as ({cols}, {rows}) to have columns as channels)"
        ));
        let out = a.data.chunks(cols.max(1)).map(<[f64]>::to_vec).collect();
        return Ok((out, notes));
    }
    let mut out = Vec::new();
    out.try_reserve_exact(cols).map_err(|e| e.to_string())?;
    for c in 0..cols {
        let mut col = Vec::new();
        col.try_reserve_exact(rows).map_err(|e| e.to_string())?;
        col.extend(a.data.iter().skip(c).step_by(cols).copied());
        out.push(col);
    }
    Ok((out, notes))
}

/// The deepest bracket nesting a header may have: the dict, the shape tuple, and room for a
/// list-valued `descr` one level down (structured dtypes, refused later with their own message).
const MAX_HEADER_DEPTH: usize = 4;

/// Maximum depth of `()`, `[]` and `{}` outside quoted strings (either quote, no escapes
/// needed for a header's contents).
fn nesting_depth(text: &str) -> usize {
    let (mut depth, mut max, mut quote) = (0usize, 0usize, None::<char>);
    for c in text.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '\'' | '"') => quote = Some(c),
            (None, '(' | '[' | '{') => {
                depth += 1;
                max = max.max(depth);
            }
            (None, ')' | ']' | '}') => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    max
}

/// Checks the parts of the header that [`npyz`] would trust (header length against the file,
/// a well-formed dict, the shape's element count) before handing it the bytes.
fn precheck(bytes: &[u8]) -> std::result::Result<(usize, Vec<usize>), String> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err("not a .npy file (missing \\x93NUMPY magic)".into());
    }
    let (header_len, start): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        2 | 3 => return Err("truncated header".into()),
        v => return Err(format!("unsupported .npy format version {v}")),
    };
    let end = start
        .checked_add(header_len)
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| {
            format!(
                "truncated header: {header_len} bytes announced, {} present",
                bytes.len() - start
            )
        })?;
    let text = std::str::from_utf8(&bytes[start..end])
        .map_err(|_| "header is not text".to_string())?
        .trim_end();
    // The dict literal's parser backtracks on deep nesting (a 241-byte header opening ~200
    // brackets took > 10 s, fuzz target `file_readers`); a header of a plain numeric dtype
    // nests two levels (dict, shape tuple), so anything deeper is refused before parsing.
    let depth = nesting_depth(text);
    if depth > MAX_HEADER_DEPTH {
        return Err(format!(
            "malformed header: nested {depth} levels deep (a plain numeric array's header nests \
             {MAX_HEADER_DEPTH} at most)"
        ));
    }
    let value: py_literal::Value = text.parse().map_err(|_| {
        // name the usual culprit: a misspelt boolean
        let flag = text
            .split_once("'fortran_order':")
            .map(|(_, r)| r.trim_start())
            .and_then(|r| r.split([',', '}']).next())
            .map(str::trim)
            .filter(|v| *v != "True" && *v != "False");
        match flag {
            Some(v) => format!(
                "malformed header: 'fortran_order' must be True or False, got '{}'",
                super::escape(v.as_bytes(), 20)
            ),
            None => format!("malformed header {}", super::escape(text.as_bytes(), 120)),
        }
    })?;
    let py_literal::Value::Dict(items) = value else {
        return Err(format!(
            "header is not a dict: {}",
            super::escape(text.as_bytes(), 120)
        ));
    };
    let get = |key: &str| {
        items
            .iter()
            .find(|(k, _)| k.as_string().is_some_and(|s| s == key))
            .map(|(_, v)| v)
            .ok_or_else(|| {
                format!(
                    "header has no '{key}': {}",
                    super::escape(text.as_bytes(), 120)
                )
            })
    };
    match get("fortran_order")? {
        py_literal::Value::Boolean(_) => {}
        v => return Err(format!("'fortran_order' must be True or False, got {v}")),
    }
    let shape_v = get("shape")?;
    let dims = match shape_v {
        py_literal::Value::Tuple(d) | py_literal::Value::List(d) => d,
        v => return Err(format!("'shape' must be a tuple, got {v}")),
    };
    let mut shape = Vec::with_capacity(dims.len().min(32));
    for d in dims {
        let n = match d {
            py_literal::Value::Integer(i) => usize::try_from(i.clone()).ok(),
            _ => None,
        }
        .ok_or_else(|| format!("bad shape {shape_v}"))?;
        shape.push(n);
    }
    shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .and_then(|n| n.checked_mul(16))
        .ok_or_else(|| format!("shape {shape_v} overflows"))?;
    Ok((end, shape))
}

macro_rules! try_read {
    ($npy:expr, $expected:expr, $($t:ty),+) => {{
        let npy = $npy;
        $(
            let npy = match npy.try_data::<$t>() {
                Ok(r) => {
                    let mut v = Vec::new();
                    v.try_reserve_exact($expected).map_err(|e| e.to_string())?;
                    for x in r {
                        v.push(x.map_err(|e| e.to_string())? as f64);
                    }
                    return Ok(v);
                }
                Err(npy) => npy,
            };
        )+
        npy
    }};
}

fn read_values(npy: npyz::NpyFile<&[u8]>, n: usize) -> std::result::Result<Vec<f64>, String> {
    let descr = npy.dtype().descr();
    let _ = try_read!(npy, n, f64, f32, i64, i32, i16, i8, u64, u32, u16, u8);
    Err(format!(
        "unsupported dtype '{descr}' (supported: float f4/f8 and integers i1..i8/u1..u8 of either \
         byte order; complex, structured and object data are not)"
    ))
}

/// Decodes the bytes of a `.npy` file (see the module docs).
pub fn decode(bytes: &[u8]) -> std::result::Result<Array, String> {
    let (data_start, shape) = precheck(bytes)?;
    let npy = npyz::NpyFile::new(bytes).map_err(|e| format!("malformed header: {e}"))?;
    let n: usize = shape.iter().product();
    let item = npy.dtype().num_bytes().unwrap_or(0);
    let need = n.saturating_mul(item);
    let have = bytes.len() - data_start;
    if have < need {
        return Err(format!(
            "truncated data: shape {shape:?} of {} needs {need} bytes, file has {have}",
            npy.dtype().descr()
        ));
    }
    if have > need {
        return Err(format!(
            "{} trailing byte(s) after the data of shape {shape:?} ({need} bytes)",
            have - need
        ));
    }
    let fortran = npy.order() == npyz::Order::Fortran;
    let flat = read_values(npy, n)?;
    let data = if fortran && shape.len() > 1 {
        fortran_to_c(&shape, &flat)?
    } else {
        flat
    };
    Ok(Array { shape, data })
}

/// Reorders Fortran-order (first axis fastest) values into C order (last axis fastest).
fn fortran_to_c(shape: &[usize], f: &[f64]) -> std::result::Result<Vec<f64>, String> {
    let mut out = Vec::new();
    out.try_reserve_exact(f.len()).map_err(|e| e.to_string())?;
    // Fortran strides: axis 0 has stride 1
    let mut fstride = vec![1usize; shape.len()];
    for k in 1..shape.len() {
        fstride[k] = fstride[k - 1] * shape[k - 1];
    }
    let mut idx = vec![0usize; shape.len()];
    for _ in 0..f.len() {
        let off: usize = idx.iter().zip(&fstride).map(|(i, s)| i * s).sum();
        out.push(f[off]);
        // advance the C-order multi-index (last axis fastest)
        for k in (0..shape.len()).rev() {
            idx[k] += 1;
            if idx[k] < shape[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(descr: &str, fortran: &str, shape: &str) -> Vec<u8> {
        let dict =
            format!("{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {shape}, }}");
        let unpadded = 10 + dict.len() + 1;
        let pad = (64 - unpadded % 64) % 64;
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&((dict.len() + pad + 1) as u16).to_le_bytes());
        out.extend_from_slice(dict.as_bytes());
        out.extend(std::iter::repeat_n(b' ', pad));
        out.push(b'\n');
        out
    }

    #[test]
    fn one_d_round_trips_with_an_aligned_header() {
        for n in [0usize, 1, 7, 1000, 123_456] {
            let x: Vec<f64> = (0..n).map(|i| (i as f64).sin() * 1e3).collect();
            let b = encode_f64(&x);
            let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
            // NEP 1: the data starts on a multiple of 16 (numpy ≥ 1.? writes 64)
            assert_eq!((10 + hl) % 16, 0);
            assert_eq!(b[10 + hl - 1], b'\n');
            let a = decode(&b).unwrap();
            assert_eq!(a.shape, vec![n]);
            assert_eq!(a.data, x);
        }
    }

    #[test]
    fn two_d_round_trips_in_c_order() {
        let x: Vec<f64> = (0..12).map(f64::from).collect();
        let b = encode_f64_2d(3, 4, &x).unwrap();
        let a = decode(&b).unwrap();
        assert_eq!(a.shape, vec![3, 4]);
        assert_eq!(a.data, x);
        assert!(encode_f64_2d(3, 5, &x).is_err());
    }

    #[test]
    fn fortran_order_and_big_endian_read_like_c_order() {
        // [[1, 2, 3], [4, 5, 6]] stored column by column, big-endian f8
        let mut b = header(">f8", "True", "(2, 3)");
        for v in [1.0f64, 4.0, 2.0, 5.0, 3.0, 6.0] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        let a = decode(&b).unwrap();
        assert_eq!(a.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let (c, notes) = array_to_columns(&a).unwrap();
        assert_eq!(c, vec![vec![1.0, 4.0], vec![2.0, 5.0], vec![3.0, 6.0]]);
        assert!(notes.is_empty());
    }

    #[test]
    fn other_dtypes_convert_exactly() {
        let mut b = header("<i2", "False", "(3, 2)");
        for v in [1i16, -2, 3, -4, 5, -6] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let (c, _) = array_to_columns(&decode(&b).unwrap()).unwrap();
        assert_eq!(c, vec![vec![1.0, 3.0, 5.0], vec![-2.0, -4.0, -6.0]]);
        let mut b = header("<f4", "False", "(2,)");
        for v in [0.5f32, -1.25] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(decode(&b).unwrap().data, vec![0.5, -1.25]);
        let mut b = header(">u4", "False", "(1,)");
        b.extend_from_slice(&70000u32.to_be_bytes());
        assert_eq!(decode(&b).unwrap().data, vec![70000.0]);
    }

    #[test]
    fn broken_files_are_clear_errors() {
        assert!(decode(b"hello world").is_err());
        let b = header("<c16", "False", "(1,)");
        let e = decode(&b).unwrap_err();
        assert!(e.contains("c16"), "{e}");
        let b = header("<f8", "Flase", "(1,)");
        let e = decode(&b).unwrap_err();
        assert!(e.contains("Flase"), "{e}");
        let mut b = header("<f8", "False", "(4,)");
        b.extend_from_slice(&1.0f64.to_le_bytes());
        assert!(decode(&b).unwrap_err().contains("truncated"));
        let mut b = header("<f8", "False", "(1,)");
        b.extend_from_slice(&[0u8; 9]);
        let e = decode(&b).unwrap_err();
        assert!(e.contains("1 trailing byte"), "{e}");
        let b = header("<f8", "False", "(4294967296, 4294967296)");
        assert!(decode(&b).unwrap_err().contains("overflows"));
    }

    #[test]
    fn channel_major_rows_are_channels_with_a_note() {
        let n = 2000;
        let a = Array {
            shape: vec![3, n],
            data: (0..3 * n).map(|i| i as f64).collect(),
        };
        let (c, notes) = array_to_columns(&a).unwrap();
        assert_eq!(c.len(), 3);
        assert_eq!(c[1][0], n as f64);
        assert_eq!(notes.len(), 1);
        assert!(notes[0].contains("channel-major"), "{}", notes[0]);
        // (N, 3) is the usual layout: columns, no note
        let a = Array {
            shape: vec![n, 3],
            data: (0..3 * n).map(|i| i as f64).collect(),
        };
        let (c, notes) = array_to_columns(&a).unwrap();
        assert_eq!((c.len(), c[0].len(), c[1][1]), (3, n, 4.0));
        assert!(notes.is_empty());
    }
}

//! Text tables of numbers: whitespace-, comma-, semicolon- or tab-separated columns, CRLF, LF or
//! CR-only line ends, any float syntax Rust parses (`2.7313000e-002`, `-1E+3`, `nan` is rejected
//! later as non-finite), an optional header line, `#` comment lines. Also the single text member
//! of a zip archive, as the PHM09 data are distributed. Decimal commas (`0,0273 0,0026` or
//! `0,0273;0,0026`) are refused with a message saying so, rather than read as more columns.

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::io::{DEFAULT_MAX_INPUT_BYTES, escape};

/// The lines of `text` with their 1-based numbers; `\r\n`, `\n` and a lone `\r` each end a line.
fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut rest = text;
    let mut no = 0usize;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        no += 1;
        let (line, next) = match rest.find(['\n', '\r']) {
            None => (rest, ""),
            Some(i) => {
                let skip = if rest[i..].starts_with("\r\n") { 2 } else { 1 };
                (&rest[..i], &rest[i + skip..])
            }
        };
        rest = next;
        Some((no, line))
    })
}

/// A field like `0,0273` or `-1,5e-3`: digits, one comma, digits (a decimal comma).
fn is_decimal_comma(field: &str) -> bool {
    let f = field.trim_start_matches(['-', '+']);
    let Some((a, b)) = f.split_once(',') else {
        return false;
    };
    let b = b.split(['e', 'E']).next().unwrap_or(b);
    !a.is_empty()
        && !b.is_empty()
        && a.bytes().all(|c| c.is_ascii_digit())
        && b.bytes().all(|c| c.is_ascii_digit())
}

/// True when a line separated by whitespace or semicolons holds decimal-comma numbers and no
/// decimal point.
fn has_decimal_commas(line: &str) -> bool {
    if line.contains('.') {
        return false;
    }
    let fields: Vec<&str> = line
        .split(|c: char| c == ';' || c.is_whitespace())
        .filter(|f| !f.is_empty())
        .collect();
    fields.len() >= 2 && fields.iter().all(|f| is_decimal_comma(f))
        || line.contains(';') && fields.iter().any(|f| is_decimal_comma(f))
}

/// The fields of a line. A line holding `,` or `;` is delimited: its fields lie between the
/// separators (whitespace around them is trimmed, and whitespace inside one splits it further,
/// as in `1, 2 3`); an empty field there is `None`, except trailing ones (`1;2;3;`, an export
/// habit), which are dropped. Other lines are split on whitespace.
fn fields(line: &str) -> Vec<Option<&str>> {
    if !line.contains([',', ';']) {
        return line.split_whitespace().map(Some).collect();
    }
    let mut out: Vec<Option<&str>> = Vec::new();
    for part in line.split([',', ';']) {
        let part = part.trim();
        if part.is_empty() {
            out.push(None);
        } else {
            out.extend(part.split_whitespace().map(Some));
        }
    }
    while out.last() == Some(&None) {
        out.pop();
    }
    out
}

/// The names of a header line (every field, empty ones as `""`), split like a data row but
/// keeping spaces inside a delimited field (`acc [g],tach [V]`).
fn header_names(line: &str) -> Vec<String> {
    let mut names: Vec<String> = if line.contains([',', ';']) {
        line.split([',', ';'])
            .map(|f| f.trim().to_string())
            .collect()
    } else {
        line.split_whitespace().map(str::to_string).collect()
    };
    while names.last().is_some_and(String::is_empty) {
        names.pop();
    }
    names
}

/// Parses a table; `origin` names the source in errors. Returns the columns.
pub fn parse_table(origin: &Path, text: &str) -> Result<Vec<Vec<f64>>> {
    parse_table_named(origin, text).map(|(_, cols)| cols)
}

/// Parses a table and its header: the header's names when the file has a header line with one
/// name per column (else none), and the columns. An empty field between two separators of a
/// delimited row (`1,,3`) is an error naming the line and the column: read as nothing, it
/// would shift every later column onto the wrong channel.
pub fn parse_table_named(origin: &Path, text: &str) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    // A byte-order mark ("CSV UTF-8" of a spreadsheet) would make the first row's first field
    // unparseable: the first data row taken for a header and dropped, or a header's first name
    // `\u{feff}time`.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut cols: Vec<Vec<f64>> = Vec::new();
    let mut seen_data = false;
    let mut header_allowed = true;
    let mut header: Vec<String> = Vec::new();
    let mut row: Vec<f64> = Vec::new();
    for (line_no, raw) in lines(text) {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if has_decimal_commas(line) {
            return Err(Error::Parse {
                path: origin.to_path_buf(),
                line: line_no,
                message: format!(
                    "'{}' uses decimal commas; gearlab reads '.' as the decimal separator \
                     (export with '.' decimals, or replace ',' by '.' and ';' by a space)",
                    escape(line.as_bytes(), 60)
                ),
            });
        }
        row.clear();
        let mut bad_field: Option<&str> = None;
        let mut empty_at: Option<usize> = None;
        for (i, field) in fields(line).into_iter().enumerate() {
            let Some(field) = field else {
                empty_at.get_or_insert(i);
                continue;
            };
            match field.parse::<f64>() {
                Ok(v) => row.push(v),
                Err(_) => {
                    bad_field = Some(field);
                    break;
                }
            }
        }
        if let Some(field) = bad_field {
            if header_allowed && !seen_data {
                header_allowed = false;
                header = header_names(line);
                continue;
            }
            return Err(Error::Parse {
                path: origin.to_path_buf(),
                line: line_no,
                message: format!("'{}' is not a number", escape(field.as_bytes(), 40)),
            });
        }
        if let Some(i) = empty_at {
            return Err(Error::Parse {
                path: origin.to_path_buf(),
                line: line_no,
                message: format!(
                    "field {} is empty ('{}'): an empty column would shift every later column \
                     onto another channel; fill it or remove the column",
                    i + 1,
                    escape(line.as_bytes(), 60)
                ),
            });
        }
        header_allowed = false;
        if !seen_data {
            cols = vec![Vec::new(); row.len()];
            seen_data = true;
        } else if row.len() != cols.len() {
            return Err(Error::Parse {
                path: origin.to_path_buf(),
                line: line_no,
                message: format!("{} column(s), earlier rows have {}", row.len(), cols.len()),
            });
        }
        for (c, v) in cols.iter_mut().zip(&row) {
            c.push(*v);
        }
    }
    if !seen_data {
        return Err(Error::Empty {
            path: origin.to_path_buf(),
        });
    }
    if header.len() != cols.len() || header.iter().any(String::is_empty) {
        header.clear();
    }
    Ok((header, cols))
}

/// Reads a text table from a file (at most [`DEFAULT_MAX_INPUT_BYTES`]).
pub fn read_table(path: &Path) -> Result<Vec<Vec<f64>>> {
    read_table_limited(path, DEFAULT_MAX_INPUT_BYTES)
}

/// Reads a text table from a file of at most `max_bytes` bytes.
pub fn read_table_limited(path: &Path, max_bytes: u64) -> Result<Vec<Vec<f64>>> {
    read_table_named_limited(path, max_bytes).map(|(_, cols)| cols)
}

/// [`read_table_limited`] with the header's column names ([`parse_table_named`]).
pub fn read_table_named_limited(
    path: &Path,
    max_bytes: u64,
) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let bytes = read_capped(f, path, max_bytes, 0).map_err(|e| match e {
        Capped::Io(e) => Error::io(path, e),
        Capped::Over(e) => e,
    })?;
    let text = String::from_utf8_lossy(&bytes);
    parse_table_named(path, &text)
}

enum Capped {
    Io(std::io::Error),
    Over(Error),
}

/// Reads `r` to its end, refusing more than `max` bytes; `hint` sizes the first reservation
/// (at most 64 MiB, whatever a header claims).
fn read_capped(
    r: impl Read,
    origin: &Path,
    max: u64,
    hint: u64,
) -> std::result::Result<Vec<u8>, Capped> {
    let mut bytes = Vec::new();
    bytes
        .try_reserve(hint.min(max).min(1 << 26) as usize)
        .map_err(|e| Capped::Io(std::io::Error::other(e.to_string())))?;
    r.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(Capped::Io)?;
    if bytes.len() as u64 > max {
        return Err(Capped::Over(Error::TooLarge {
            path: origin.to_path_buf(),
            what: "bytes of text".into(),
            found: bytes.len() as u64,
            limit: max,
            knob: "GEARLAB_MAX_INPUT_BYTES",
        }));
    }
    Ok(bytes)
}

/// Reads the single text member of a zip archive as a table (errors name `archive!member`),
/// at most [`DEFAULT_MAX_INPUT_BYTES`] of it.
pub fn read_zip_table(path: &Path) -> Result<Vec<Vec<f64>>> {
    read_zip_table_limited(path, DEFAULT_MAX_INPUT_BYTES)
}

/// [`read_zip_table`] reading at most `max_bytes` decompressed bytes of the member: a small
/// archive that inflates to gigabytes stops at the cap with [`Error::TooLarge`].
pub fn read_zip_table_limited(path: &Path, max_bytes: u64) -> Result<Vec<Vec<f64>>> {
    read_zip_table_named_limited(path, max_bytes).map(|(_, cols)| cols)
}

/// [`read_zip_table_limited`] with the header's column names ([`parse_table_named`]).
pub fn read_zip_table_named_limited(
    path: &Path,
    max_bytes: u64,
) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let zerr = |m: String| Error::Zip {
        path: path.to_path_buf(),
        message: m,
    };
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut z = zip::ZipArchive::new(f).map_err(|e| zerr(e.to_string()))?;
    let files: Vec<usize> = (0..z.len())
        .filter(|&i| z.by_index(i).map(|e| e.is_file()).unwrap_or(false))
        .collect();
    let [idx] = files.as_slice() else {
        return Err(zerr(format!(
            "expected exactly one file in the archive, found {}",
            files.len()
        )));
    };
    let entry = z.by_index(*idx).map_err(|e| zerr(e.to_string()))?;
    let name = entry
        .name()
        .map(|n| escape(n.as_bytes(), 120))
        .unwrap_or_else(|_| "?".into());
    let origin = PathBuf::from(format!("{}!{name}", path.display()));
    // the member's declared size is not trusted: it only sizes the first reservation
    let hint = entry.size();
    let bytes = read_capped(entry, &origin, max_bytes, hint).map_err(|e| match e {
        Capped::Io(e) => zerr(format!("{name}: {e}")),
        Capped::Over(e) => e,
    })?;
    let text = String::from_utf8_lossy(&bytes);
    parse_table_named(&origin, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phm09_style_rows_with_crlf_and_exponents() {
        let t = "   2.7313000e-002   2.5940000e-003   6.3477000e-002\r\n   \
                 2.7008000e-002   2.1362000e-003   5.2490000e-002\r\n";
        let c = parse_table(Path::new("x.txt"), t).unwrap();
        assert_eq!(c.len(), 3);
        assert_eq!(c[0], vec![0.027313, 0.027008]);
        assert_eq!(c[2], vec![0.063477, 0.05249]);
    }

    #[test]
    fn csv_with_header_and_comments() {
        let t = "# made by hand\ntime,acc,tach\n0,1.5,0\n0.1,-2e3,5\n\n";
        let c = parse_table(Path::new("x.csv"), t).unwrap();
        assert_eq!(c, vec![vec![0.0, 0.1], vec![1.5, -2000.0], vec![0.0, 5.0]]);
    }

    #[test]
    fn errors_name_file_and_line() {
        let e = parse_table(Path::new("bad.csv"), "1,2\n3,4\n5,x\n").unwrap_err();
        assert_eq!(e.to_string(), "bad.csv:3: 'x' is not a number");
        let e = parse_table(Path::new("rag.txt"), "1 2\n3\n").unwrap_err();
        assert!(e.to_string().starts_with("rag.txt:2:"), "{e}");
        let e = parse_table(Path::new("empty.txt"), "\r\n\r\n").unwrap_err();
        assert!(matches!(e, Error::Empty { .. }));
        // a second non-numeric line is not a header
        let e = parse_table(Path::new("h.txt"), "a b\nc d\n1 2\n").unwrap_err();
        assert!(e.to_string().starts_with("h.txt:2:"), "{e}");
    }

    #[test]
    fn cr_only_line_ends_are_lines() {
        let c = parse_table(Path::new("mac.txt"), "1 2\r3 4\r5 6\r").unwrap();
        assert_eq!(c, vec![vec![1.0, 3.0, 5.0], vec![2.0, 4.0, 6.0]]);
        // CRLF counts one line end, so line numbers stay right
        let e = parse_table(Path::new("w.txt"), "1 2\r\n3 4\r\n5 x\r\n").unwrap_err();
        assert!(e.to_string().starts_with("w.txt:3:"), "{e}");
    }

    #[test]
    fn decimal_commas_are_named() {
        for t in ["0,027 0,0026\n0,028 0,0027\n", "0,027;0,0026\n", "1;2,5\n"] {
            let e = parse_table(Path::new("eu.csv"), t).unwrap_err().to_string();
            assert!(
                e.starts_with("eu.csv:1:") && e.contains("decimal commas"),
                "{e}"
            );
        }
        // a plain CSV of integers is not mistaken for decimal commas
        let c = parse_table(Path::new("ok.csv"), "1,5\n2,6\n").unwrap();
        assert_eq!(c, vec![vec![1.0, 2.0], vec![5.0, 6.0]]);
    }

    #[test]
    fn binary_fields_are_escaped() {
        let e = parse_table(Path::new("b.txt"), "1 2\n3 \u{7}\u{1b}[2J\n").unwrap_err();
        let msg = e.to_string();
        assert!(!msg.contains('\u{1b}') && msg.contains("\\x1b"), "{msg}");
    }
}

//! Universal file format, dataset 58 (function at nodal DOF), ASCII and binary (58b): the time
//! functions of modal / NVH front ends, one channel per dataset.
//!
//! Format reference: the I-DEAS universal file format description of dataset 58 (records 1–12)
//! and of its binary variant 58b (as published by SDRC / Siemens and reproduced in the UFF
//! documentation of the test-data community): a dataset is enclosed in lines `    -1`; its
//! second line is `    58` (ASCII) or `    58b` followed by the byte order (1 little, 2 big),
//! the float format (2 IEEE 754), the number of ASCII lines (11) and of data bytes. Records 1–5
//! are ID lines (record 1 names the function), record 6 the function type and the response
//! node and direction, record 7 `(I10, I10, I10, E13.5, E13.5, E13.5)` the ordinate data type
//! (2 real single, 4 real double, 5/6 complex), the number of values, the abscissa spacing
//! (1 even, 0 uneven), the abscissa minimum and increment; records 8–11 the axis labels;
//! record 12 the data: ASCII single precision `6E13.5`, double precision `4E20.12` (even) or
//! `2(E13.5, E20.12)` (uneven: abscissa, ordinate pairs), or raw bytes in 58b.
//!
//! Read: real functions with even spacing, or uneven spacing whose steps are uniform to 1e-6;
//! the channel is named by record 1 (or `node N dir D` when it is blank); the rate is
//! 1 / increment. Other datasets (units, nodes, …) are skipped; complex functions are refused.

use std::path::Path;

use crate::error::{Error, Result};
use crate::io::{Table, escape};

/// One dataset-58 function.
#[derive(Debug, Clone, PartialEq)]
pub struct Function {
    /// Record 1 (trimmed), or `node N dir D`.
    pub name: String,
    /// The abscissa increment (s for time functions).
    pub increment: f64,
    /// The ordinate values.
    pub data: Vec<f64>,
}

/// The lines of `b` from `pos`, as (start, end-of-text, next-start) byte offsets.
fn next_line(b: &[u8], pos: usize) -> Option<(usize, usize, usize)> {
    if pos >= b.len() {
        return None;
    }
    let rel = b[pos..].iter().position(|&c| c == b'\n');
    let (end, next) = match rel {
        Some(i) => (pos + i, pos + i + 1),
        None => (b.len(), b.len()),
    };
    let text_end = if end > pos && b[end - 1] == b'\r' {
        end - 1
    } else {
        end
    };
    Some((pos, text_end, next))
}

fn field(line: &str, from: usize, width: usize) -> &str {
    let s = from.min(line.len());
    let e = (from + width).min(line.len());
    line.get(s..e).unwrap_or("").trim()
}

fn num<T: std::str::FromStr>(s: &str, what: &str) -> std::result::Result<T, String> {
    s.trim()
        .replace(['D', 'd'], "e")
        .parse::<T>()
        .map_err(|_| format!("{what}: '{}' is not a number", escape(s.as_bytes(), 24)))
}

/// Every dataset-58 function of a file's bytes, with notes on skipped datasets.
pub fn parse(b: &[u8]) -> std::result::Result<(Vec<Function>, Vec<String>), String> {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    let mut pos = 0usize;
    let mut lineno = 0usize;
    let mut skipped: std::collections::BTreeMap<String, usize> = Default::default();
    // find the next "-1" delimiter
    while let Some((s, e, n)) = next_line(b, pos) {
        lineno += 1;
        pos = n;
        let l = String::from_utf8_lossy(&b[s..e]);
        if l.trim() != "-1" {
            if l.trim().is_empty() {
                continue;
            }
            return Err(format!(
                "line {lineno}: expected a '    -1' dataset delimiter, found '{}'",
                escape(l.as_bytes(), 40)
            ));
        }
        let Some((s, e, n)) = next_line(b, pos) else {
            break;
        };
        lineno += 1;
        pos = n;
        let head = String::from_utf8_lossy(&b[s..e]).into_owned();
        let kind = head.split_whitespace().next().unwrap_or("").to_string();
        if kind == "58" || kind == "58b" {
            let (f, np, nl) = function(b, pos, &head, kind == "58b", lineno)?;
            out.push(f);
            pos = np;
            lineno = nl;
            continue;
        }
        // skip another dataset up to its closing -1
        *skipped.entry(escape(kind.as_bytes(), 8)).or_default() += 1;
        loop {
            let Some((s, e, n)) = next_line(b, pos) else {
                return Err(format!("dataset {kind} is not closed by '    -1'"));
            };
            lineno += 1;
            pos = n;
            if b[s..e]
                .iter()
                .filter(|c| !c.is_ascii_whitespace())
                .eq(b"-1".iter())
            {
                break;
            }
        }
    }
    for (k, n) in skipped {
        notes.push(format!("{n} dataset(s) {k} skipped (only 58 is read)"));
    }
    if out.is_empty() {
        return Err("no dataset 58 (function) in the file".into());
    }
    Ok((out, notes))
}

/// Parses one dataset 58 whose header line (`58` / `58b …`) was read; `pos` is after it.
fn function(
    b: &[u8],
    mut pos: usize,
    head: &str,
    binary: bool,
    mut lineno: usize,
) -> std::result::Result<(Function, usize, usize), String> {
    let mut rec = Vec::with_capacity(11);
    for _ in 0..11 {
        let (s, e, n) = next_line(b, pos).ok_or("dataset 58 ends inside its header")?;
        lineno += 1;
        pos = n;
        rec.push(String::from_utf8_lossy(&b[s..e]).into_owned());
    }
    let header_end = lineno;
    let ctx = |m: String| format!("dataset 58 with its header ending at line {header_end}: {m}");
    let r6 = &rec[5];
    let r7 = &rec[6];
    let ord_type: u32 = num(field(r7, 0, 10), "ordinate data type").map_err(ctx)?;
    let count: usize = num(field(r7, 10, 10), "number of values").map_err(ctx)?;
    let even: u32 = num(field(r7, 20, 10), "abscissa spacing").map_err(ctx)?;
    let increment: f64 = num(field(r7, 43, 13), "abscissa increment").map_err(ctx)?;
    let (double, width) = match ord_type {
        2 => (false, 13),
        4 => (true, 20),
        5 | 6 => return Err(ctx("complex functions are not read".into())),
        t => return Err(ctx(format!("ordinate data type {t} (expected 2 or 4)"))),
    };
    let per_value = if even == 1 { 1 } else { 2 };
    let total = count
        .checked_mul(per_value)
        .ok_or_else(|| ctx(format!("{count} values overflow")))?;
    let name = {
        let n = rec[0].trim();
        if n.is_empty() || n.eq_ignore_ascii_case("NONE") {
            format!("node {} dir {}", field(r6, 41, 10), field(r6, 51, 4))
        } else {
            escape(n.as_bytes(), 80)
        }
    };
    let mut vals: Vec<f64> = Vec::new();
    if binary {
        // (I6, A1, I6, I6, I12, I12, …): after "58b", the byte order, the float format, the
        // number of ASCII lines and of data bytes
        let tok: Vec<&str> = head.split_whitespace().skip(1).collect();
        let tok_at = |i: usize| tok.get(i).copied().unwrap_or("");
        let order: u32 = num(tok_at(0), "58b byte ordering").map_err(ctx)?;
        let fp: u32 = num(tok_at(1), "58b float format").map_err(ctx)?;
        let nbytes: usize = num(tok_at(3), "58b byte count").map_err(ctx)?;
        if fp != 2 {
            return Err(ctx(format!(
                "58b float format {fp} (only 2, IEEE 754, is read)"
            )));
        }
        let big = match order {
            1 => false,
            2 => true,
            o => return Err(ctx(format!("58b byte ordering {o} (expected 1 or 2)"))),
        };
        let size = if double { 8 } else { 4 };
        let need = total
            .checked_mul(size)
            .ok_or_else(|| ctx(format!("{count} values overflow")))?;
        if nbytes != need || pos + need > b.len() {
            return Err(ctx(format!(
                "58b header says {nbytes} data bytes, {count} values need {need}, the file has {} left",
                b.len() - pos
            )));
        }
        vals.try_reserve_exact(total)
            .map_err(|e| ctx(e.to_string()))?;
        for c in b[pos..pos + need].chunks_exact(size) {
            let v = if double {
                let mut a = [0u8; 8];
                a.copy_from_slice(c);
                if big {
                    f64::from_be_bytes(a)
                } else {
                    f64::from_le_bytes(a)
                }
            } else {
                let a = [c[0], c[1], c[2], c[3]];
                (if big {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                }) as f64
            };
            vals.push(v);
        }
        pos += need;
        // the closing -1 follows the data (after an optional line end)
        while pos < b.len() && (b[pos] == b'\n' || b[pos] == b'\r') {
            pos += 1;
        }
        let (s, e, n) = next_line(b, pos).ok_or_else(|| ctx("no closing '    -1'".into()))?;
        if String::from_utf8_lossy(&b[s..e]).trim() != "-1" {
            return Err(ctx("the binary data is not followed by '    -1'".into()));
        }
        pos = n;
        lineno += 1;
    } else {
        // values can be at most one per 13 characters of the remaining file
        let cap = total.min((b.len() - pos) / 13 + 1);
        vals.try_reserve_exact(cap)
            .map_err(|e| ctx(e.to_string()))?;
        loop {
            let (s, e, n) = next_line(b, pos).ok_or_else(|| ctx("no closing '    -1'".into()))?;
            lineno += 1;
            pos = n;
            let line = String::from_utf8_lossy(&b[s..e]);
            if line.trim() == "-1" {
                break;
            }
            // fixed-width fields (they may touch); uneven data alternates 13 and 20 wide
            let mut at = 0;
            while at < line.len() {
                let w = if even == 1 || !double {
                    width
                } else if vals.len() % 2 == 0 {
                    13
                } else {
                    20
                };
                let f = field(&line, at, w);
                at += w;
                if f.is_empty() {
                    continue;
                }
                if vals.len() >= total {
                    return Err(format!(
                        "line {lineno}: more than the {count} values record 7 announces"
                    ));
                }
                vals.push(num(f, &format!("line {lineno}"))?);
            }
        }
        if vals.len() != total {
            return Err(ctx(format!(
                "{} values, record 7 announces {count}",
                vals.len() / per_value
            )));
        }
    }
    let (data, increment) = if even == 1 {
        (vals, increment)
    } else {
        let x: Vec<f64> = vals.iter().step_by(2).copied().collect();
        let y: Vec<f64> = vals.iter().skip(1).step_by(2).copied().collect();
        let dx = if x.len() > 1 {
            (x[x.len() - 1] - x[0]) / (x.len() - 1) as f64
        } else {
            0.0
        };
        if x.windows(2)
            .any(|w| ((w[1] - w[0]) - dx).abs() > 1e-6 * dx.abs())
        {
            return Err(ctx(
                "unevenly spaced abscissa: only uniformly sampled functions are read".into(),
            ));
        }
        (y, dx)
    };
    Ok((
        Function {
            name,
            increment,
            data,
        },
        pos,
        lineno,
    ))
}

/// Reads a universal file as a [`Table`]: one channel per dataset 58, the rate from the first
/// function's increment.
pub fn read(path: &Path) -> Result<Table> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let uerr = |message: String| Error::Uff {
        path: path.to_path_buf(),
        message,
    };
    let (funcs, mut notes) = parse(&bytes).map_err(uerr)?;
    let inc = funcs[0].increment;
    for f in &funcs[1..] {
        if (f.increment - inc).abs() > 1e-9 * inc.abs() {
            notes.push(format!(
                "function '{}' has increment {:e}, unlike the first's {inc:e}; the first is used",
                f.name, f.increment
            ));
        }
    }
    let fs_hz = (inc > 0.0).then(|| 1.0 / inc);
    let (names, columns) = funcs.into_iter().map(|f| (f.name, f.data)).unzip();
    Ok(Table {
        columns,
        names,
        fs_hz,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ascii(name: &str, data: &[f64]) -> String {
        let mut s = String::from("    -1\n    58\n");
        s.push_str(&format!("{name}\nNONE\nNONE\nNONE\nNONE\n"));
        s.push_str(
            "    1         0    0         0       NONE         1   3       NONE         0   0\n",
        );
        s.push_str(&format!(
            "{:10}{:10}{:10}{:13.5e}{:13.5e}{:13.5e}\n",
            4,
            data.len(),
            1,
            0.0,
            1e-3,
            0.0
        ));
        for _ in 0..4 {
            s.push_str("         0    0    0    0 NONE                 NONE\n");
        }
        for c in data.chunks(4) {
            for v in c {
                s.push_str(&format!("{v:20.11e}"));
            }
            s.push('\n');
        }
        s.push_str("    -1\n");
        s
    }

    #[test]
    fn hand_written_ascii_functions_read_back() {
        let a = [1.0, -2.5, 3.25, 4.0, 5.5];
        let f = ascii("acc", &a) + &ascii("", &a);
        let (fs, notes) = parse(f.as_bytes()).unwrap();
        assert!(notes.is_empty());
        assert_eq!(fs.len(), 2);
        assert_eq!(fs[0].name, "acc");
        assert_eq!(fs[1].name, "node 1 dir 3");
        assert_eq!(fs[0].data, a);
        assert!((fs[0].increment - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn wrong_counts_and_garbage_are_errors() {
        let f = ascii("acc", &[1.0, 2.0]).replace("         2         1", "         3         1");
        let e = parse(f.as_bytes()).unwrap_err();
        assert!(e.contains("announces 3"), "{e}");
        assert!(parse(b"hello\n").is_err());
        assert!(parse(b"    -1\n    58\n").is_err());
        let f = ascii("acc", &[1.0, 2.0]).replace("    4    ", "    6    ");
        assert!(parse(f.as_bytes()).is_err());
    }
}

//! NI TDMS files (LabVIEW, DIAdem, nptdms): the numeric channels, named `group/channel`, with
//! the sampling rate from the channels' `wf_increment` property.
//!
//! Format reference: National Instruments, "TDMS File Format Internal Structure" (white paper
//! 5696): a file is a sequence of segments, each a 28-byte lead-in (`TDSm`, table-of-contents
//! flags, version, next-segment offset, raw-data offset), metadata (objects by path
//! `/'group'/'channel'`, each with a raw-data index and properties) and raw data: chunks holding
//! each active channel's values of the segment, channel after channel or interleaved. The
//! object list carries over from segment to segment unless a segment says "new object list";
//! a raw-data index of `0` means "as in the previous segment".
//!
//! Read: integer and floating-point channels (i8…i64, u8…u64, f32, f64, either byte order),
//! contiguous or interleaved. DAQmx raw data, string and timestamp channels with data are
//! refused with a message. Every size is checked against the file before anything is
//! allocated.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::io::{Table, escape};

const TOC_META: u32 = 1 << 1;
const TOC_NEW_OBJ_LIST: u32 = 1 << 2;
const TOC_RAW: u32 = 1 << 3;
const TOC_INTERLEAVED: u32 = 1 << 5;
const TOC_BIG_ENDIAN: u32 = 1 << 6;
const TOC_DAQMX: u32 = 1 << 7;

struct Cur<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Cur<'a> {
    fn take(&mut self, n: usize) -> std::result::Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| format!("truncated: {n} bytes needed at offset {}", self.pos))?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u32(&mut self) -> std::result::Result<u32, String> {
        let s = self.take(4)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn u64(&mut self) -> std::result::Result<u64, String> {
        let s = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        Ok(u64::from_le_bytes(a))
    }
    fn string(&mut self) -> std::result::Result<String, String> {
        let n = self.u32()? as usize;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
}

/// Byte size of a fixed-size TDMS data type; `None` for strings and unknown types.
fn type_size(ty: u32) -> Option<usize> {
    Some(match ty {
        0x01 | 0x05 | 0x21 => 1,
        0x02 | 0x06 => 2,
        0x03 | 0x07 | 0x09 | 0x19 => 4,
        0x04 | 0x08 | 0x0A | 0x1A => 8,
        0x44 => 16,
        0x08000C => 8,
        0x10000D => 16,
        _ => return None,
    })
}

fn value(ty: u32, b: &[u8], big: bool) -> Option<f64> {
    let mut a = [0u8; 8];
    let n = b.len().min(8);
    a[..n].copy_from_slice(&b[..n]);
    if big {
        a[..n].reverse();
    }
    let a4 = [a[0], a[1], a[2], a[3]];
    Some(match ty {
        0x01 => a[0] as i8 as f64,
        0x02 => i16::from_le_bytes([a[0], a[1]]) as f64,
        0x03 => i32::from_le_bytes(a4) as f64,
        0x04 => i64::from_le_bytes(a) as f64,
        0x05 => a[0] as f64,
        0x06 => u16::from_le_bytes([a[0], a[1]]) as f64,
        0x07 => u32::from_le_bytes(a4) as f64,
        0x08 => u64::from_le_bytes(a) as f64,
        0x09 | 0x19 => f32::from_le_bytes(a4) as f64,
        0x0A | 0x1A => f64::from_le_bytes(a),
        _ => return None,
    })
}

/// Skips (or reads, for numbers) one property value of type `ty`.
fn property(c: &mut Cur<'_>, ty: u32) -> std::result::Result<Option<f64>, String> {
    if ty == 0x20 {
        let n = c.u32()? as usize;
        c.take(n)?;
        return Ok(None);
    }
    let n = type_size(ty).ok_or_else(|| format!("property of unknown type {ty:#x}"))?;
    let b = c.take(n)?;
    Ok(value(ty, b, false))
}

#[derive(Debug, Clone)]
struct Channel {
    path: String,
    ty: u32,
    /// values per chunk in the current segment
    count: u64,
    data: Vec<f64>,
    increment_s: Option<f64>,
}

/// The numeric channels of a TDMS file's bytes: (`group/channel` names, data, `wf_increment` of
/// each), in the order the file first lists them.
#[allow(clippy::type_complexity)]
pub fn parse(bytes: &[u8]) -> std::result::Result<Vec<(String, Vec<f64>, Option<f64>)>, String> {
    let mut chans: Vec<Channel> = Vec::new();
    let mut by_path: BTreeMap<String, usize> = BTreeMap::new();
    // indices into `chans` of the objects with raw data, in this segment's order
    let mut active: Vec<usize> = Vec::new();
    let mut at = 0usize;
    let mut segment = 0usize;
    if bytes.len() < 28 || &bytes[..4] != b"TDSm" {
        return Err("not a TDMS file (no TDSm lead-in)".into());
    }
    while at < bytes.len() {
        segment += 1;
        let mut c = Cur { b: bytes, pos: at };
        let tag = c.take(4)?;
        if tag != b"TDSm" {
            return Err(format!(
                "segment {segment} at offset {at}: lead-in '{}' is not TDSm",
                escape(tag, 4)
            ));
        }
        let toc = c.u32()?;
        let _version = c.u32()?;
        let next = c.u64()?;
        let raw_off = c.u64()?;
        let body = at + 28;
        let seg_end = if next == u64::MAX {
            bytes.len() // an unfinished last segment runs to the end of the file
        } else {
            usize::try_from(next)
                .ok()
                .and_then(|n| body.checked_add(n))
                .filter(|&e| e <= bytes.len())
                .ok_or_else(|| {
                    format!(
                        "segment {segment}: next-segment offset {next} is past the end of the file"
                    )
                })?
        };
        let raw_start = usize::try_from(raw_off)
            .ok()
            .and_then(|n| body.checked_add(n))
            .filter(|&e| e <= seg_end)
            .ok_or_else(|| {
                format!("segment {segment}: raw-data offset {raw_off} is past the segment")
            })?;
        if toc & TOC_DAQMX != 0 {
            return Err(format!(
                "segment {segment}: DAQmx raw data is not supported"
            ));
        }
        let big = toc & TOC_BIG_ENDIAN != 0;
        if toc & TOC_NEW_OBJ_LIST != 0 {
            active.clear();
        }
        if toc & TOC_META != 0 {
            let mut m = Cur {
                b: &bytes[..raw_start],
                pos: body,
            };
            let nobj = m.u32()?;
            for _ in 0..nobj {
                let path = m.string()?;
                let index = m.u32()?;
                let slot = match by_path.get(&path) {
                    Some(&i) => i,
                    None => {
                        chans.push(Channel {
                            path: path.clone(),
                            ty: 0,
                            count: 0,
                            data: Vec::new(),
                            increment_s: None,
                        });
                        by_path.insert(path.clone(), chans.len() - 1);
                        chans.len() - 1
                    }
                };
                match index {
                    0xFFFF_FFFF => active.retain(|&i| i != slot),
                    0 => {
                        // same index as before: stays (or becomes) active with it
                        if chans[slot].count > 0 && !active.contains(&slot) {
                            active.push(slot);
                        }
                    }
                    0x6912_0000 | 0x6913_0000 => {
                        return Err(format!(
                            "'{}': DAQmx raw data is not supported",
                            escape(path.as_bytes(), 80)
                        ));
                    }
                    _ => {
                        let ty = m.u32()?;
                        let _dim = m.u32()?;
                        let count = m.u64()?;
                        if ty == 0x20 {
                            m.u64()?; // total size of the strings
                        }
                        chans[slot].ty = ty;
                        chans[slot].count = count;
                        if !active.contains(&slot) {
                            active.push(slot);
                        }
                    }
                }
                let nprop = m.u32()?;
                for _ in 0..nprop {
                    let name = m.string()?;
                    let ty = m.u32()?;
                    let v = property(&mut m, ty)?;
                    if name == "wf_increment" {
                        chans[slot].increment_s = v;
                    }
                }
            }
        }
        if toc & TOC_RAW != 0 && !active.is_empty() {
            read_raw(
                &bytes[raw_start..seg_end],
                &mut chans,
                &active,
                toc & TOC_INTERLEAVED != 0,
                big,
                segment,
            )?;
        }
        if seg_end <= at {
            break;
        }
        at = seg_end;
    }
    Ok(chans
        .into_iter()
        .filter(|c| !c.data.is_empty() || c.count > 0)
        .map(|c| (display_path(&c.path), c.data, c.increment_s))
        .collect())
}

fn read_raw(
    raw: &[u8],
    chans: &mut [Channel],
    active: &[usize],
    interleaved: bool,
    big: bool,
    segment: usize,
) -> std::result::Result<(), String> {
    let mut sizes = Vec::with_capacity(active.len());
    let mut chunk = 0usize;
    for &i in active {
        let ch = &chans[i];
        let sz = match type_size(ch.ty) {
            Some(s) if value(ch.ty, &[0; 8][..s.min(8)], false).is_some() => s,
            _ => {
                return Err(format!(
                    "channel '{}' has data of type {:#x}; only integer and float channels are read",
                    escape(display_path(&ch.path).as_bytes(), 80),
                    ch.ty
                ));
            }
        };
        let n = usize::try_from(ch.count)
            .ok()
            .and_then(|n| n.checked_mul(sz))
            .ok_or_else(|| format!("segment {segment}: value count {} overflows", ch.count))?;
        chunk = chunk
            .checked_add(n)
            .ok_or_else(|| format!("segment {segment}: chunk size overflows"))?;
        sizes.push(sz);
    }
    if chunk == 0 {
        return Ok(());
    }
    if raw.len() < chunk {
        return Err(format!(
            "segment {segment}: the channels need {chunk} bytes of raw data, the segment holds {}",
            raw.len()
        ));
    }
    if interleaved {
        let first = chans[active[0]].count;
        if active.iter().any(|&i| chans[i].count != first) {
            return Err(format!(
                "segment {segment}: interleaved channels of different lengths"
            ));
        }
    }
    let chunks = raw.len() / chunk;
    for &i in active {
        // bounded by the segment's bytes: count × size × chunks ≤ raw.len()
        let add = (chans[i].count as usize).saturating_mul(chunks);
        chans[i]
            .data
            .try_reserve(add)
            .map_err(|e| format!("segment {segment}: {e}"))?;
    }
    for ci in 0..chunks {
        let base = ci * chunk;
        if interleaved {
            // every active channel has the same count when interleaved
            let count = chans[active[0]].count as usize;
            let stride: usize = sizes.iter().sum();
            for r in 0..count {
                let mut off = base + r * stride;
                for (k, &i) in active.iter().enumerate() {
                    let sz = sizes[k];
                    let v = value(chans[i].ty, &raw[off..off + sz], big).unwrap_or(f64::NAN);
                    chans[i].data.push(v);
                    off += sz;
                }
            }
        } else {
            let mut off = base;
            for (k, &i) in active.iter().enumerate() {
                let sz = sizes[k];
                let ty = chans[i].ty;
                let n = chans[i].count as usize;
                for v in raw[off..off + n * sz].chunks_exact(sz) {
                    chans[i].data.push(value(ty, v, big).unwrap_or(f64::NAN));
                }
                off += n * sz;
            }
        }
    }
    Ok(())
}

/// `/'group'/'channel'` as `group/channel` (quotes doubled inside names undone).
fn display_path(p: &str) -> String {
    let mut parts = Vec::new();
    let mut rest = p;
    while let Some(r) = rest.strip_prefix("/'") {
        let mut name = String::new();
        let mut chars = r.char_indices().peekable();
        let mut end = r.len();
        while let Some((i, ch)) = chars.next() {
            if ch == '\'' {
                if chars.peek().map(|x| x.1) == Some('\'') {
                    name.push('\'');
                    chars.next();
                } else {
                    end = i + 1;
                    break;
                }
            } else {
                name.push(ch);
            }
        }
        parts.push(name);
        rest = &r[end.min(r.len())..];
    }
    if parts.is_empty() {
        p.to_string()
    } else {
        parts.join("/")
    }
}

/// Reads a TDMS file as a [`Table`]: its numeric channels named `group/channel`, the rate from
/// `wf_increment` (all channels must agree).
pub fn read(path: &Path) -> Result<Table> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let terr = |message: String| Error::Tdms {
        path: path.to_path_buf(),
        message,
    };
    let chans = parse(&bytes).map_err(terr)?;
    if chans.is_empty() {
        return Err(terr("no channel with data".into()));
    }
    let mut fs_hz = None;
    let mut notes = Vec::new();
    for (name, _, inc) in &chans {
        if let Some(dt) = inc {
            let fs = 1.0 / dt;
            match fs_hz {
                None => fs_hz = Some(fs),
                Some(f) if (f - fs).abs() > 1e-9 * f.abs() => {
                    notes.push(format!(
                        "channel '{}' has wf_increment {dt:e} s, unlike the first channel's; the first is used",
                        escape(name.as_bytes(), 80)
                    ));
                }
                Some(_) => {}
            }
        }
    }
    let (names, columns): (Vec<String>, Vec<Vec<f64>>) =
        chans.into_iter().map(|(n, d, _)| (n, d)).unzip();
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

    /// One segment with two f64 channels written by hand from the format document.
    fn segment(interleaved: bool, a: &[f64], b: &[f64]) -> Vec<u8> {
        let mut meta = Vec::new();
        let s = |m: &mut Vec<u8>, t: &str| {
            m.extend_from_slice(&(t.len() as u32).to_le_bytes());
            m.extend_from_slice(t.as_bytes());
        };
        meta.extend_from_slice(&2u32.to_le_bytes());
        for (p, n) in [("/'g'/'a'", a.len()), ("/'g'/'b'", b.len())] {
            s(&mut meta, p);
            meta.extend_from_slice(&20u32.to_le_bytes());
            meta.extend_from_slice(&0x0Au32.to_le_bytes());
            meta.extend_from_slice(&1u32.to_le_bytes());
            meta.extend_from_slice(&(n as u64).to_le_bytes());
            meta.extend_from_slice(&1u32.to_le_bytes());
            s(&mut meta, "wf_increment");
            meta.extend_from_slice(&0x0Au32.to_le_bytes());
            meta.extend_from_slice(&0.001f64.to_le_bytes());
        }
        let mut raw = Vec::new();
        if interleaved {
            for (x, y) in a.iter().zip(b) {
                raw.extend_from_slice(&x.to_le_bytes());
                raw.extend_from_slice(&y.to_le_bytes());
            }
        } else {
            for x in a.iter().chain(b) {
                raw.extend_from_slice(&x.to_le_bytes());
            }
        }
        let toc =
            TOC_META | TOC_RAW | TOC_NEW_OBJ_LIST | if interleaved { TOC_INTERLEAVED } else { 0 };
        let mut out = b"TDSm".to_vec();
        out.extend_from_slice(&toc.to_le_bytes());
        out.extend_from_slice(&4713u32.to_le_bytes());
        out.extend_from_slice(&((meta.len() + raw.len()) as u64).to_le_bytes());
        out.extend_from_slice(&(meta.len() as u64).to_le_bytes());
        out.extend_from_slice(&meta);
        out.extend_from_slice(&raw);
        out
    }

    #[test]
    fn contiguous_and_interleaved_segments_read_the_same() {
        let a = [1.0, 2.0, 3.0];
        let b = [-1.0, -2.0, -3.0];
        for inter in [false, true] {
            let mut f = segment(inter, &a, &b);
            f.extend(segment(inter, &a, &b));
            let c = parse(&f).unwrap();
            assert_eq!(c.len(), 2);
            assert_eq!(c[0].0, "g/a");
            assert_eq!(c[0].1, [a, a].concat());
            assert_eq!(c[1].1, [b, b].concat());
            assert_eq!(c[1].2, Some(0.001));
        }
    }

    #[test]
    fn lying_sizes_are_errors_not_allocations() {
        let mut f = segment(false, &[1.0; 4], &[2.0; 4]);
        // claim 2^40 values for channel a
        let at = f
            .windows(8)
            .position(|w| w == "/'g'/'a'".as_bytes())
            .unwrap()
            + 8
            + 12;
        f[at..at + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
        let e = parse(&f).unwrap_err();
        assert!(e.contains("raw data") || e.contains("overflows"), "{e}");
        assert!(parse(b"TDSm").is_err());
        let mut f = segment(false, &[1.0; 4], &[2.0; 4]);
        f.truncate(40);
        assert!(parse(&f).is_err());
    }
}

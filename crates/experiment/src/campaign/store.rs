//! Case results on disk: `cases/<key>.json` (scalars, metadata, the hash, the checksum of the
//! arrays) and `cases/<key>.sa.npy` (the synchronous averages of its blocks, concatenated).
//! Both are written atomically, the `.npy` first: the `.json` is the completion marker, so an
//! interrupted case is simply computed again. A result whose hash differs from the current
//! case (a changed config) is never read as a result, and one whose arrays do not match the
//! checksum in its JSON (a flipped bit, a file copied from elsewhere) is reported as corrupt.
//!
//! [`Lock`] keeps two gearlab processes out of one campaign folder.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::plan::Case;
use crate::error::{Error, Result};
use crate::hash::fnv1a;
use crate::write::OutDir;

/// Format tag of a case file.
pub const CASE_FORMAT: &str = "gearlab-case";
/// Version of the case file format (2: checksum of the arrays).
pub const CASE_VERSION: u32 = 2;

/// The stored result of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseResult {
    /// Always [`CASE_FORMAT`].
    pub format: String,
    /// Always [`CASE_VERSION`].
    pub version: u32,
    /// Case key (`v0/45rps/CT2/r003`).
    pub key: String,
    /// Hash of what the result depends on.
    pub hash: String,
    /// Variant index.
    pub variant: usize,
    /// Input speed, rev/s.
    pub speed_rps: f64,
    /// Health state.
    pub state: String,
    /// Record number.
    pub record: usize,
    /// Seed used.
    pub seed: u64,
    /// Mean GMS of this state's mesh, N/m.
    pub gms_mean_n_per_m: f64,
    /// Measured speed of the analysed (gear) shaft, Hz.
    pub gear_speed_hz: f64,
    /// Gear revolutions averaged, per block.
    pub revolutions: Vec<usize>,
    /// Samples per revolution of each SA.
    pub samples_per_rev: usize,
    /// Pulse problems the tachometer check reported (should be none on simulated records).
    pub pulse_problems: Vec<String>,
    /// Simulation wall time, s.
    pub simulate_wall_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
    /// FNV-1a 64 of the `.sa.npy` file's bytes (hex).
    #[serde(default)]
    pub sa_checksum: String,
    /// Files of the kept record (`keep_records = true`), relative to the campaign folder.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub record_files: Vec<String>,
    /// The record's own mesh stiffness, order-tracked exactly like the vibration (same pulses,
    /// same resampling, first block), N/m: the GMS in the SA's angle frame, so a figure can put
    /// the damaged tooth's passage and its vibration on one angle axis. Kept for record 0 of
    /// each state only; empty in cases stored before it existed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gms_sa_n_per_m: Vec<f64>,
    /// The SAs (not serialised; read from the `.npy` beside the JSON).
    #[serde(skip)]
    pub sa: Vec<Vec<f64>>,
}

/// Relative paths of a case's two files.
pub fn rel_paths(key: &str) -> (String, String) {
    (format!("cases/{key}.json"), format!("cases/{key}.sa.npy"))
}

/// Writes a case result (`.npy` first, then the `.json` completion marker with the checksum).
pub fn write(out: &OutDir, r: &CaseResult) -> Result<()> {
    let (json, npy) = rel_paths(&r.key);
    // 2-D, one block per row (blocks × samples per block), C order
    let flat: Vec<f64> = r.sa.iter().flatten().copied().collect();
    let cols = r.sa.first().map_or(0, Vec::len);
    let bytes = order_tracking::io::npy::encode_f64_2d(r.sa.len(), cols, &flat).map_err(|e| {
        Error::Store {
            path: npy.clone().into(),
            message: format!("the blocks' SAs are not equally long: {e}"),
        }
    })?;
    out.write(&npy, &bytes)?;
    let mut stored = r.clone();
    stored.sa_checksum = format!("{:016x}", fnv1a(&bytes));
    let text = serde_json::to_string_pretty(&stored).map_err(|e| Error::Parse {
        origin: json.clone(),
        message: e.to_string(),
    })?;
    out.write(&json, text.as_bytes())?;
    Ok(())
}

/// What was found for a case on disk.
#[derive(Debug)]
pub enum Found {
    /// A complete, current, intact result.
    Current(Box<CaseResult>),
    /// Nothing (or an interrupted case: the `.json` marker is missing).
    Absent,
    /// A result of another config (hash differs): to be recomputed.
    Stale,
    /// A damaged result: unreadable JSON, missing or corrupt arrays.
    Corrupt(Error),
}

/// Looks for the result of `case` in `dir`.
pub fn find(dir: &Path, case: &Case) -> Found {
    let json = dir.join("cases").join(format!("{}.json", case.key()));
    if !json.exists() {
        return Found::Absent;
    }
    match read_file(&json) {
        Ok(r) if r.hash == case.hash => {
            // A kept record's files must all be there too.
            if let Some(missing) = r.record_files.iter().find(|f| !dir.join(f).is_file()) {
                return Found::Corrupt(Error::Store {
                    path: dir.join(missing),
                    message: "kept record file missing".into(),
                });
            }
            Found::Current(Box::new(r))
        }
        Ok(_) => Found::Stale,
        Err(e) => Found::Corrupt(e),
    }
}

/// The completion marker of a case only: its `.json` exists, is a case file of this format and
/// holds the case's current hash. Neither the arrays nor their checksum are read (that is
/// [`find`]'s job when a case is reused or evaluated); this is enough to count what a campaign
/// still misses after a run, without re-reading every case of every shard.
pub fn is_marked_current(dir: &Path, case: &Case) -> bool {
    /// The fields of a case file the marker needs (the rest is skipped unread).
    #[derive(Deserialize)]
    struct Marker {
        format: String,
        version: u32,
        hash: String,
    }
    let json = dir.join("cases").join(format!("{}.json", case.key()));
    let Ok(text) = std::fs::read_to_string(&json) else {
        return false;
    };
    serde_json::from_str::<Marker>(&text)
        .is_ok_and(|m| m.format == CASE_FORMAT && m.version == CASE_VERSION && m.hash == case.hash)
}

/// Reads one case result file without its SAs (`sa` is empty, nothing is verified beyond
/// the format): the scalars and block counts.
pub fn read_meta(json: &Path) -> Result<CaseResult> {
    let text = std::fs::read_to_string(json).map_err(|e| Error::io("reading", json, e))?;
    let r: CaseResult = serde_json::from_str(&text).map_err(|e| Error::Store {
        path: json.to_path_buf(),
        message: format!("not a gearlab case file: {e}"),
    })?;
    if r.format != CASE_FORMAT || r.version != CASE_VERSION {
        return Err(Error::Store {
            path: json.to_path_buf(),
            message: format!(
                "format {} v{} (expected {CASE_FORMAT} v{CASE_VERSION})",
                r.format, r.version
            ),
        });
    }
    Ok(r)
}

/// Reads one case result file and its SAs, verifying the arrays' checksum.
pub fn read_file(json: &Path) -> Result<CaseResult> {
    let mut r = read_meta(json)?;
    let npy = npy_of(json);
    let bytes = std::fs::read(&npy).map_err(|e| Error::io("reading", &npy, e))?;
    let sum = format!("{:016x}", fnv1a(&bytes));
    if sum != r.sa_checksum {
        return Err(Error::Store {
            path: npy,
            message: format!(
                "checksum {sum} does not match {} recorded in {} (damaged or copied from another case)",
                r.sa_checksum,
                json.display()
            ),
        });
    }
    let a = order_tracking::io::npy::read_array(&npy).map_err(|e| Error::Store {
        path: npy.clone(),
        message: e.to_string(),
    })?;
    let n = r.samples_per_rev;
    // 2-D (blocks × samples per block), or 1-D concatenated blocks as written before
    let shape_ok = match a.shape.as_slice() {
        [_] => true,
        [rows, cols] => *rows == r.revolutions.len() && *cols == n,
        _ => false,
    };
    if !shape_ok {
        return Err(Error::Store {
            path: npy,
            message: format!(
                "shape {:?}, expected ({}, {n}) (blocks × samples per revolution)",
                a.shape,
                r.revolutions.len()
            ),
        });
    }
    let flat = a.data;
    if n == 0 || flat.len() != n * r.revolutions.len() {
        return Err(Error::Store {
            path: npy,
            message: format!(
                "{} samples do not make {} blocks of {n}",
                flat.len(),
                r.revolutions.len()
            ),
        });
    }
    r.sa = flat.chunks(n).map(<[f64]>::to_vec).collect();
    Ok(r)
}

fn npy_of(json: &Path) -> PathBuf {
    json.with_extension("sa.npy")
}

/// An exclusive lock on a campaign folder: `DIR/.gearlab.lock` created with `create_new`,
/// holding the owner's pid and host. A lock whose owner is gone (same host, no such process:
/// a killed run) is taken over; otherwise the second campaign fails with a message naming the
/// owner. The file is removed when the lock is dropped.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

/// Name of the lock file.
pub const LOCK_FILE: &str = ".gearlab.lock";

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown-host".into())
}

fn alive(pid: u32) -> bool {
    // Linux: a live process has /proc/<pid>. Elsewhere, assume alive (never steal a lock).
    if Path::new("/proc/self").exists() {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        true
    }
}

impl Lock {
    /// Takes the lock of `dir`.
    pub fn acquire(dir: &Path) -> Result<Self> {
        let path = dir.join(LOCK_FILE);
        let me = format!("{} {}\n", std::process::id(), host());
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write as _;
                    f.write_all(me.as_bytes())
                        .map_err(|e| Error::io("writing", &path, e))?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let owner = std::fs::read_to_string(&path).unwrap_or_default();
                    let mut parts = owner.split_whitespace();
                    let pid: Option<u32> = parts.next().and_then(|p| p.parse().ok());
                    let their_host = parts.next().unwrap_or("");
                    let stale = match pid {
                        Some(p) => their_host == host() && !alive(p),
                        // An empty lock: its writer died between create and write.
                        None => owner.trim().is_empty(),
                    };
                    if stale {
                        let _ = std::fs::remove_file(&path);
                        continue;
                    }
                    return Err(Error::Store {
                        path: dir.to_path_buf(),
                        message: format!(
                            "another gearlab campaign is running in this folder (pid {} on {}, lock {}); wait for it, or use another --out",
                            pid.map_or("?".into(), |p| p.to_string()),
                            if their_host.is_empty() {
                                "?"
                            } else {
                                their_host
                            },
                            path.display()
                        ),
                    });
                }
                Err(e) => return Err(Error::io("creating", &path, e)),
            }
        }
        Err(Error::Store {
            path: path.clone(),
            message: "could not take the campaign lock".into(),
        })
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Reference: the marker's definition (the JSON exists, of this format and version, with
    /// the case's hash) on constructed cases; the arrays are `find`'s business, not the
    /// marker's.
    #[test]
    fn the_marker_reads_the_json_only() -> Result<()> {
        let dir = std::env::temp_dir().join(format!("gearlab-marker-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = OutDir::create(&dir)?;
        let case = Case {
            index: 0,
            variant: 0,
            speed_rps: 45.0,
            state: "BT3".into(),
            record: 2,
            seed: 9,
            hash: "00ff".into(),
        };
        assert!(!is_marked_current(&dir, &case), "no JSON yet");
        let result = CaseResult {
            format: CASE_FORMAT.into(),
            version: CASE_VERSION,
            key: case.key(),
            hash: case.hash.clone(),
            variant: 0,
            speed_rps: 45.0,
            state: "BT3".into(),
            record: 2,
            seed: 9,
            gms_mean_n_per_m: 4.4e8,
            gear_speed_hz: 23.0,
            revolutions: vec![2, 2],
            samples_per_rev: 4,
            pulse_problems: Vec::new(),
            simulate_wall_s: 0.1,
            realtime_factor: 10.0,
            sa_checksum: String::new(),
            record_files: Vec::new(),
            gms_sa_n_per_m: Vec::new(),
            sa: vec![vec![1.0, 2.0, 3.0, 4.0], vec![5.0, 6.0, 7.0, 8.0]],
        };
        write(&out, &result)?;
        assert!(is_marked_current(&dir, &case));
        let other = Case {
            hash: "00fe".into(),
            ..case.clone()
        };
        assert!(!is_marked_current(&dir, &other), "another config's hash");
        // A flipped bit in the arrays: the marker still stands, `find` reports the damage.
        let (json, npy) = rel_paths(&case.key());
        let mut bytes = std::fs::read(dir.join(&npy)).map_err(|e| Error::io("reading", &npy, e))?;
        if let Some(b) = bytes.last_mut() {
            *b ^= 1;
        }
        std::fs::write(dir.join(&npy), &bytes).map_err(|e| Error::io("writing", &npy, e))?;
        assert!(is_marked_current(&dir, &case));
        assert!(matches!(find(&dir, &case), Found::Corrupt(_)));
        // A JSON that is not a case file of this format.
        std::fs::write(
            dir.join(&json),
            "{\"format\": \"other\", \"version\": 2, \"hash\": \"00ff\"}",
        )
        .map_err(|e| Error::io("writing", &json, e))?;
        assert!(!is_marked_current(&dir, &case));
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    }

    fn case(sa: Vec<Vec<f64>>) -> CaseResult {
        CaseResult {
            format: CASE_FORMAT.into(),
            version: CASE_VERSION,
            key: "v0/45rps/healthy/r000".into(),
            hash: "h".into(),
            variant: 0,
            speed_rps: 45.0,
            state: "healthy".into(),
            record: 0,
            seed: 1,
            gms_mean_n_per_m: 1e8,
            gear_speed_hz: 45.0,
            revolutions: vec![4; sa.len()],
            samples_per_rev: sa.first().map_or(0, Vec::len),
            pulse_problems: Vec::new(),
            simulate_wall_s: 0.0,
            realtime_factor: 1.0,
            sa_checksum: String::new(),
            record_files: Vec::new(),
            gms_sa_n_per_m: Vec::new(),
            sa,
        }
    }

    /// The SAs are stored 2-D, one block per row; the file of an older campaign (1-D, the
    /// blocks concatenated) still reads. Reference: the values written, and the `.npy` header's
    /// shape as numpy writes it for a (3, 4) C-order array.
    #[test]
    fn sas_are_stored_one_block_per_row_and_old_flat_files_still_read() {
        let dir = std::env::temp_dir().join(format!("gearlab-store-{}", std::process::id()));
        let out = OutDir::create(&dir).unwrap();
        let sa: Vec<Vec<f64>> = (0..3)
            .map(|b| (0..4).map(|i| f64::from(b * 10 + i)).collect())
            .collect();
        let r = case(sa.clone());
        write(&out, &r).unwrap();
        let (json, npy) = rel_paths(&r.key);
        let a = order_tracking::io::npy::read_array(dir.join(&npy)).unwrap();
        assert_eq!(a.shape, vec![3, 4]);
        assert_eq!(read_file(&dir.join(&json)).unwrap().sa, sa);
        // an older 1-D file with its checksum
        let flat: Vec<f64> = sa.iter().flatten().copied().collect();
        let bytes = order_tracking::io::npy::encode_f64(&flat);
        out.write(&npy, &bytes).unwrap();
        let mut old = r.clone();
        old.sa_checksum = format!("{:016x}", fnv1a(&bytes));
        out.write(&json, serde_json::to_string(&old).unwrap().as_bytes())
            .unwrap();
        assert_eq!(read_file(&dir.join(&json)).unwrap().sa, sa);
        std::fs::remove_dir_all(&dir).ok();
    }
}

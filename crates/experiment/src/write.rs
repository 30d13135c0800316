//! Every file gearlab writes goes through this module.
//!
//! - [`OutDir`] confines writes below an output folder: a relative name derived from input
//!   (a file stem, a case key, a state name) is refused when it is empty, absolute, or holds
//!   `.`/`..` components, and the folder a file lands in must resolve inside the root (a
//!   symlinked subfolder pointing elsewhere is refused).
//! - Writes are atomic: the bytes go to a temporary file created exclusively (`create_new`, so a
//!   planted file or symlink at that name is never followed) with a random suffix in the
//!   target folder, are synced, then renamed over the final name. On any error the temporary
//!   file is removed; a killed process leaves only `*.gearlab-tmp` files, which
//!   [`clean_stale_temps`] removes on the next run.

use std::io::Write as _;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// Suffix of every temporary file.
pub const TEMP_SUFFIX: &str = ".gearlab-tmp";

/// An output folder: every write below it is confined and atomic.
#[derive(Debug, Clone)]
pub struct OutDir {
    root: PathBuf,
}

impl OutDir {
    /// The folder `root` (created when absent). An empty path is refused.
    pub fn create(root: impl Into<PathBuf>) -> Result<Self> {
        let root = root.into();
        if root.as_os_str().is_empty() {
            return Err(Error::UnsafePath {
                path: root,
                reason: "the output folder is an empty path".into(),
            });
        }
        // Checked first: `create_dir_all` on an existing file fails with the bare "File
        // exists (os error 17)", which does not say that a folder was expected.
        let not_a_folder = |root: PathBuf| Error::UnsafePath {
            path: root,
            reason: "exists and is not a folder: give a folder (absent or one of gearlab's)".into(),
        };
        if root.exists() && !root.is_dir() {
            return Err(not_a_folder(root));
        }
        std::fs::create_dir_all(&root).map_err(|e| Error::io("creating", &root, e))?;
        if !root.is_dir() {
            return Err(not_a_folder(root));
        }
        Ok(Self { root })
    }

    /// The root folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The path of `rel` below the root, after checking that `rel` stays inside it.
    pub fn path(&self, rel: impl AsRef<Path>) -> Result<PathBuf> {
        let rel = rel.as_ref();
        check_relative(rel)?;
        Ok(self.root.join(rel))
    }

    /// A sub-folder (created), itself an [`OutDir`].
    pub fn sub(&self, rel: impl AsRef<Path>) -> Result<OutDir> {
        let p = self.path(rel)?;
        std::fs::create_dir_all(&p).map_err(|e| Error::io("creating", &p, e))?;
        self.check_inside(&p)?;
        Ok(OutDir { root: p })
    }

    /// Writes `bytes` to `rel` atomically; returns the final path.
    pub fn write(&self, rel: impl AsRef<Path>, bytes: &[u8]) -> Result<PathBuf> {
        let p = self.path(rel)?;
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io("creating", dir, e))?;
            self.check_inside(dir)?;
        }
        write_atomic(&p, bytes)?;
        Ok(p)
    }

    /// Writes a JSON value, pretty-printed.
    pub fn write_json(&self, rel: impl AsRef<Path>, value: &serde_json::Value) -> Result<PathBuf> {
        let text = serde_json::to_string_pretty(value).map_err(|e| Error::Parse {
            origin: rel.as_ref().display().to_string(),
            message: e.to_string(),
        })?;
        self.write(rel, text.as_bytes())
    }

    /// Opens `rel` for writing piece by piece; it appears atomically on commit.
    pub fn stream(&self, rel: impl AsRef<Path>) -> Result<AtomicFile> {
        let p = self.path(rel)?;
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io("creating", dir, e))?;
            self.check_inside(dir)?;
        }
        AtomicFile::create(&p)
    }

    fn check_inside(&self, dir: &Path) -> Result<()> {
        let root = self
            .root
            .canonicalize()
            .map_err(|e| Error::io("resolving", &self.root, e))?;
        let d = dir
            .canonicalize()
            .map_err(|e| Error::io("resolving", dir, e))?;
        if d.starts_with(&root) {
            Ok(())
        } else {
            Err(Error::UnsafePath {
                path: dir.to_path_buf(),
                reason: format!("resolves to {} outside {}", d.display(), root.display()),
            })
        }
    }
}

/// A file being written atomically piece by piece ([`OutDir::stream`]): it appears under its
/// final name only on [`AtomicFile::commit`]; dropped uncommitted (an error on the way), its
/// temporary file is removed.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: PathBuf,
    path: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    /// Creates the exclusive temporary file for `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
        if let Some(dir) = dir {
            std::fs::create_dir_all(dir).map_err(|e| Error::io("creating", dir, e))?;
        }
        let name = path.file_name().ok_or_else(|| Error::UnsafePath {
            path: path.to_path_buf(),
            reason: "has no file name".into(),
        })?;
        let mut last_err = None;
        for _ in 0..16 {
            let mut tmp_name = std::ffi::OsString::from(".");
            tmp_name.push(name);
            tmp_name.push(format!(".{:016x}{TEMP_SUFFIX}", random_suffix()));
            let tmp = match dir {
                Some(d) => d.join(&tmp_name),
                None => PathBuf::from(&tmp_name),
            };
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
            {
                Ok(f) => {
                    return Ok(Self {
                        tmp,
                        path: path.to_path_buf(),
                        file: Some(std::io::BufWriter::new(f)),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    last_err = Some(Error::io("creating", &tmp, e));
                }
                Err(e) => return Err(Error::io("creating", &tmp, e)),
            }
        }
        Err(last_err.unwrap_or_else(|| Error::UnsafePath {
            path: path.to_path_buf(),
            reason: "could not create a unique temporary file".into(),
        }))
    }

    /// Appends bytes.
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<()> {
        match self.file.as_mut() {
            Some(f) => f
                .write_all(bytes)
                .map_err(|e| Error::io("writing", &self.tmp, e)),
            None => Ok(()),
        }
    }

    /// Syncs and renames the file to its final name.
    pub fn commit(mut self) -> Result<PathBuf> {
        if let Some(f) = self.file.take() {
            let f = f
                .into_inner()
                .map_err(|e| Error::io("writing", &self.tmp, e.into_error()))?;
            f.sync_all()
                .map_err(|e| Error::io("writing", &self.tmp, e))?;
        }
        std::fs::rename(&self.tmp, &self.path).map_err(|e| {
            Error::io(
                &format!("renaming {} to", self.tmp.display()),
                &self.path,
                e,
            )
        })?;
        Ok(self.path.clone())
    }
}

impl std::io::Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.file.as_mut() {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("file already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.file.as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.is_some() || self.tmp.exists() {
            self.file = None;
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Refuses a relative path that is empty, absolute, or holds `.`, `..` or a prefix.
pub fn check_relative(rel: &Path) -> Result<()> {
    let bad = |reason: &str| {
        Err(Error::UnsafePath {
            path: rel.to_path_buf(),
            reason: reason.to_string(),
        })
    };
    if rel.as_os_str().is_empty() {
        return bad("empty name");
    }
    let mut normal = 0usize;
    for c in rel.components() {
        match c {
            Component::Normal(_) => normal += 1,
            Component::CurDir => return bad("`.` component"),
            Component::ParentDir => return bad("`..` would leave the output folder"),
            Component::RootDir | Component::Prefix(_) => {
                return bad("absolute path: names below --out must be relative");
            }
        }
    }
    if normal == 0 {
        return bad("no file name");
    }
    // `Path::components` silently drops interior `.`; look at the text too.
    let text = rel.to_string_lossy();
    if text.split(['/', '\\']).any(|p| p == "." || p == "..") {
        return bad("`.` or `..` component");
    }
    Ok(())
}

/// Why `name` cannot be used as it stands as one component of a path below the output folder
/// (`None` when it can): empty, `.` or `..`, a leading dot (a hidden file), a path separator
/// (`/`, `\`), a drive colon `:`, a control character, or more than 200 bytes. Exactly the
/// names [`safe_name`] would rewrite.
pub fn unsafe_name_reason(name: &str) -> Option<&'static str> {
    if name.is_empty() {
        Some("it is empty")
    } else if name == "." || name == ".." {
        Some("`.` and `..` name folders, not a file")
    } else if name.starts_with('.') {
        Some("a leading dot makes a hidden file")
    } else if name.contains(['/', '\\']) {
        Some("a path separator (`/`, `\\`) would make it a path")
    } else if name.contains(':') {
        Some("`:` is a drive or stream separator on some systems")
    } else if name.chars().any(char::is_control) {
        Some("it holds a control character")
    } else if name.len() > 200 {
        Some("it is longer than 200 bytes")
    } else {
        None
    }
}

/// A single file-name component made safe from an arbitrary label (a file stem, a state name):
/// path separators, control characters and leading dots are replaced by `_`; an empty result
/// becomes `_`. Distinct inputs may map to the same name: callers that need uniqueness check it.
pub fn safe_name(label: &str) -> String {
    let mut s: String = label
        .chars()
        .map(|c| {
            if c == '/' || c == '\\' || c.is_control() || c == ':' {
                '_'
            } else {
                c
            }
        })
        .collect();
    while s.starts_with('.') {
        s.replace_range(0..1, "_");
    }
    if s.is_empty() {
        s.push('_');
    }
    if s.len() > 200 {
        let mut cut = 200;
        while !s.is_char_boundary(cut) {
            cut -= 1;
        }
        s.truncate(cut);
    }
    s
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn random_suffix() -> u64 {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    let mut z = nanos
        ^ (u64::from(std::process::id()) << 32)
        ^ COUNTER
            .fetch_add(1, Ordering::Relaxed)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15);
    // SplitMix64 finaliser.
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Writes `bytes` to `path` atomically (exclusive random temporary file in the same folder,
/// sync, rename). The folder must exist or is created. The temporary file is removed on every
/// error path. Use [`OutDir::write`] for names derived from input; this function is for paths
/// a user named explicitly (`fit --out MODEL.json`).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if path.is_dir() {
        return Err(Error::UnsafePath {
            path: path.to_path_buf(),
            reason: "is a folder; give a file name".into(),
        });
    }
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()?;
    Ok(())
}

/// Reserves an exclusive temporary file beside `path` for a writer that must open the file by
/// name and needs its extension (a plot backend): `.<stem>.<random>.gearlab-tmp.<ext>`,
/// created with `create_new` (a planted file or symlink at that name is never followed).
/// The caller renames it over `path` or removes it.
pub fn reserve_temp(path: &Path, ext: &str) -> Result<PathBuf> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("file");
    let mut last = None;
    for _ in 0..16 {
        let tmp = path.with_file_name(format!(
            ".{stem}.{:016x}{TEMP_SUFFIX}.{ext}",
            random_suffix()
        ));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(_) => return Ok(tmp),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                last = Some(Error::io("creating", &tmp, e));
            }
            Err(e) => return Err(Error::io("creating", &tmp, e)),
        }
    }
    Err(last.unwrap_or_else(|| Error::UnsafePath {
        path: path.to_path_buf(),
        reason: "could not create a unique temporary file".into(),
    }))
}

/// Removes every `*.gearlab-tmp` file below `dir` (left by a killed or failed earlier run);
/// returns how many. Call it only while holding the folder's lock (or on a folder no other
/// gearlab process writes to).
pub fn clean_stale_temps(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let p = entry.path();
            let Ok(ft) = entry.file_type() else { continue };
            if ft.is_dir() {
                stack.push(p);
            } else if ft.is_file()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.ends_with(TEMP_SUFFIX) || n.contains(".gearlab-tmp."))
            {
                std::fs::remove_file(&p).map_err(|e| Error::io("removing", &p, e))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_names_are_confined() {
        for bad in ["", ".", "..", "../x", "a/../../x", "/etc/passwd", "a/./b"] {
            assert!(check_relative(Path::new(bad)).is_err(), "{bad:?} accepted");
        }
        for good in ["a", "a/b.json", "cases/v0/45rps/CT2/r003.json", "...txt"] {
            assert!(check_relative(Path::new(good)).is_ok(), "{good:?} refused");
        }
    }

    #[test]
    fn safe_names_are_single_components() {
        for label in [
            "..",
            ".",
            "",
            "../../x",
            "/abs",
            "a\\b",
            "\u{7}bell",
            ".hidden",
        ] {
            let s = safe_name(label);
            assert!(check_relative(Path::new(&s)).is_ok(), "{label:?} -> {s:?}");
            assert!(
                !s.contains('/') && !s.starts_with('.'),
                "{label:?} -> {s:?}"
            );
        }
        assert_eq!(safe_name("healthy-45rps"), "healthy-45rps");
    }
}

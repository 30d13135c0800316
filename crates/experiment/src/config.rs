//! Model configs: the TOML file with one section per crate, the fault catalogue it names, and
//! the embedded defaults. [`LoadedModel`] is a config after loading: parsed, with its origin,
//! its text (for line numbers in errors) and its catalogue resolved.

use std::path::{Path, PathBuf};

use gear_geom::{FaultCatalogue, GearPair, GeomError};
use serde::de::DeserializeOwned;

use crate::error::{Error, Problem, Result};

/// The embedded default model configuration: the paper's helical rig (name, text).
pub const DEFAULT_MODEL: (&str, &str) = (
    "paper-helical.toml (embedded)",
    include_str!("../configs/paper-helical.toml"),
);

/// Largest config, catalogue or campaign file read (16 MiB; the shipped ones are a few kB).
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// Reads a text file (a config, catalogue or campaign), naming it in the error. Only regular
/// files of at most [`MAX_CONFIG_BYTES`] are read: a folder, a device (`/dev/zero`) or a
/// huge file is refused before it is read.
pub fn read_text(path: &Path) -> Result<String> {
    use std::io::Read as _;
    let file = std::fs::File::open(path).map_err(|e| Error::io("reading", path, e))?;
    let meta = file.metadata().map_err(|e| Error::io("reading", path, e))?;
    let refuse = |reason: String| Error::Store {
        path: path.to_path_buf(),
        message: reason,
    };
    if !meta.is_file() {
        return Err(refuse(
            "not a regular file (a folder or a device): give a config file".into(),
        ));
    }
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(refuse(format!(
            "{} bytes: a config file holds at most {MAX_CONFIG_BYTES} bytes",
            meta.len()
        )));
    }
    let mut text = String::new();
    file.take(MAX_CONFIG_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| Error::io("reading", path, e))?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(refuse(format!(
            "more than {MAX_CONFIG_BYTES} bytes: a config file holds at most that"
        )));
    }
    Ok(text)
}

/// Parses `text` (named `origin` in errors) as `T`; toml's messages carry line, column and key.
pub fn parse<T: DeserializeOwned>(origin: &str, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| Error::Parse {
        origin: origin.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Reads and parses `path` as `T`.
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = read_text(path)?;
    parse(&path.display().to_string(), &text)
}

/// Loads `path`, or the embedded `default` (name, text) when `path` is `None`. Returns the
/// parsed value and where it came from.
pub fn load_or_default<T: DeserializeOwned>(
    path: Option<&Path>,
    default: (&str, &str),
) -> Result<(T, String)> {
    match path {
        Some(p) => Ok((load(p)?, p.display().to_string())),
        None => Ok((parse(default.0, default.1)?, default.0.to_string())),
    }
}

/// A model configuration file (`configs/paper-helical.toml`, `configs/spur-18-35.toml`): one
/// section per crate. Unknown sections and keys are errors.
#[derive(Debug, Clone, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Fault catalogue file, relative to this config; absent: the catalogue shipped in
    /// gear-geom (healthy, CT1–CT4, BT1–BT6, MT).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<PathBuf>,
    /// Gear-pair geometry (gear-geom).
    pub gear: gear_geom::GearPairParams,
    /// Mesh-stiffness model (mesh-stiffness).
    #[serde(default)]
    pub stiffness: mesh_stiffness::StiffnessParams,
    /// Dynamic model: bodies, bearings, shafts, damping (gear-dynamics).
    #[serde(default)]
    pub dynamics: gear_dynamics::DynamicsParams,
    /// Simulation run: speed, load, duration, sampling, noise, solver (gear-dynamics).
    #[serde(default)]
    pub simulation: gear_dynamics::SimulationParams,
}

impl ModelConfig {
    /// Every problem of every section (geometry, stiffness, dynamics, simulation), keyed by
    /// section. `text` (the file's text, when known) adds line numbers to geometry problems.
    pub fn problems(&self, text: Option<&str>) -> Vec<Problem> {
        let mut problems = Vec::new();
        match self.gear.check() {
            Ok(_) => {}
            Err(GeomError::Invalid(list)) => {
                for p in list {
                    let line = text.and_then(|t| key_line(t, "gear", &p.field));
                    let key = match line {
                        Some(l) => format!("gear.{} (line {l})", p.field),
                        None => format!("gear.{}", p.field),
                    };
                    problems.push(Problem::new(key, p.message.clone()));
                }
            }
            Err(e) => problems.push(Problem::new("gear", e.to_string())),
        }
        if let Err(e) = self.stiffness.validate() {
            problems.push(Problem::new("stiffness", e.to_string()));
        }
        if let Err(e) = gear_dynamics::params::validate_all(&self.dynamics, &self.simulation) {
            problems.push(Problem::new("dynamics/simulation", e.to_string()));
        }
        problems
    }

    /// Checks every section; every problem is listed in the error.
    pub fn check(&self, origin: &str) -> Result<()> {
        let problems = self.problems(None);
        if problems.is_empty() {
            Ok(())
        } else {
            Err(Error::Config {
                origin: origin.to_string(),
                problems,
            })
        }
    }
}

/// 1-based line of `key = …` inside the `[section]` table of a TOML text, if written there.
pub fn key_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let header = format!("[{section}]");
    let mut inside = false;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') {
            inside = l == header;
            continue;
        }
        if inside
            && let Some(rest) = l.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return Some(i + 1);
        }
    }
    None
}

/// Where a fault catalogue came from, and its text (hashed into every case).
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogueSource {
    /// File name, or the embedded catalogue's name.
    pub origin: String,
    /// The TOML text.
    pub text: String,
}

impl CatalogueSource {
    /// The catalogue shipped in gear-geom.
    pub fn embedded() -> Self {
        Self {
            origin: "faults.toml (embedded in gear-geom)".into(),
            text: gear_geom::catalogue::EMBEDDED_FAULTS.to_string(),
        }
    }

    /// A catalogue file.
    pub fn file(path: &Path) -> Result<Self> {
        Ok(Self {
            origin: path.display().to_string(),
            text: read_text(path)?,
        })
    }

    /// Parses it.
    pub fn parse(&self) -> Result<FaultCatalogue> {
        Ok(FaultCatalogue::from_toml_str(&self.origin, &self.text)?)
    }

    /// A stable hash of the catalogue's content (hex): gear-geom's canonical content hash, so
    /// comments and layout do not count and every value does (FNV-1a of the text for a text
    /// that does not parse).
    pub fn hash(&self) -> String {
        match self.parse() {
            Ok(c) => format!("{:016x}", c.content_hash()),
            Err(_) => format!("{:016x}", crate::hash::fnv1a(self.text.as_bytes())),
        }
    }
}

/// A model config after loading: parsed and checked, with its catalogue.
#[derive(Debug, Clone)]
pub struct LoadedModel {
    /// The config.
    pub config: ModelConfig,
    /// Where it came from.
    pub origin: String,
    /// Its TOML text.
    pub text: String,
    /// The catalogue's source (the config's `catalogue` key, a `--catalogue` override, or
    /// the embedded one).
    pub catalogue_source: CatalogueSource,
    /// The parsed catalogue.
    pub catalogue: FaultCatalogue,
}

impl LoadedModel {
    /// Loads `path`, or the embedded paper rig when `None`; `catalogue` (a `--catalogue FILE`)
    /// overrides the config's own `catalogue` key. Every problem of the config is listed.
    pub fn load(path: Option<&Path>, catalogue: Option<&Path>) -> Result<Self> {
        let (origin, text, base) = match path {
            Some(p) => (
                p.display().to_string(),
                read_text(p)?,
                p.parent().map(Path::to_path_buf),
            ),
            None => (
                DEFAULT_MODEL.0.to_string(),
                DEFAULT_MODEL.1.to_string(),
                None,
            ),
        };
        Self::from_text(&origin, &text, base.as_deref(), catalogue)
    }

    /// From a config's text; a relative `catalogue` key is resolved against `base_dir`.
    pub fn from_text(
        origin: &str,
        text: &str,
        base_dir: Option<&Path>,
        catalogue: Option<&Path>,
    ) -> Result<Self> {
        let mut config: ModelConfig = parse(origin, text)?;
        attach_frf(&mut config, base_dir)
            .map_err(|e| e.context(format!("{origin}: [simulation.transmission]")))?;
        let catalogue_source = match (catalogue, &config.catalogue) {
            (Some(p), _) => CatalogueSource::file(p)?,
            (None, Some(rel)) => {
                let full = match base_dir {
                    Some(d) if rel.is_relative() => d.join(rel),
                    _ => rel.clone(),
                };
                CatalogueSource::file(&full)
                    .map_err(|e| e.context(format!("{origin}: catalogue")))?
            }
            (None, None) => CatalogueSource::embedded(),
        };
        Self::with_catalogue(origin, text, config, catalogue_source)
    }

    /// From a parsed config and a catalogue source.
    pub fn with_catalogue(
        origin: &str,
        text: &str,
        mut config: ModelConfig,
        catalogue_source: CatalogueSource,
    ) -> Result<Self> {
        attach_frf(&mut config, None)
            .map_err(|e| e.context(format!("{origin}: [simulation.transmission]")))?;
        let problems = config.problems(Some(text));
        if !problems.is_empty() {
            return Err(Error::Config {
                origin: origin.to_string(),
                problems,
            });
        }
        let catalogue = catalogue_source.parse()?;
        let pair = config.gear.check()?;
        catalogue.check_pair(&pair)?;
        Ok(Self {
            config,
            origin: origin.to_string(),
            text: text.to_string(),
            catalogue_source,
            catalogue,
        })
    }

    /// The checked gear pair.
    pub fn pair(&self) -> Result<GearPair> {
        Ok(self.config.gear.check()?)
    }
}

/// Reads the measured FRF file of an enabled transmission path
/// (`simulation.transmission.frf_file`, relative to `base_dir`) and attaches it to the config
/// (the file keeps its name as written). Nothing to do when the path is off, has no file, or
/// the FRF is attached already. The error names the file and the line.
pub fn attach_frf(config: &mut ModelConfig, base_dir: Option<&Path>) -> Result<()> {
    let t = &mut config.simulation.transmission;
    let Some(rel) = &t.frf_file else {
        return Ok(());
    };
    if !t.enabled || t.frf.is_some() || rel.as_os_str().is_empty() {
        return Ok(());
    }
    let full = match base_dir {
        Some(d) if rel.is_relative() => d.join(rel),
        _ => rel.clone(),
    };
    let text = read_text(&full)?;
    let frf = gear_dynamics::sensor::MeasuredFrf::parse(&full.display().to_string(), &text)?;
    t.frf = Some(std::sync::Arc::new(frf));
    Ok(())
}

/// A stable hash (hex) of the attached measured FRF's values, for config hashes (the config
/// names the file, not its content); `None` without one.
pub fn frf_hash(config: &ModelConfig) -> Option<String> {
    let t = &config.simulation.transmission;
    let frf = t.frf.as_ref().filter(|_| t.enabled)?;
    let mut bytes = Vec::new();
    for (k, f) in frf.frequency_hz.iter().enumerate() {
        bytes.extend_from_slice(&f.to_bits().to_le_bytes());
        for h in &frf.h {
            let v = h
                .as_ref()
                .and_then(|h| h.get(k))
                .copied()
                .unwrap_or((0.0, 0.0));
            bytes.extend_from_slice(&v.0.to_bits().to_le_bytes());
            bytes.extend_from_slice(&v.1.to_bits().to_le_bytes());
        }
    }
    for h in &frf.h {
        bytes.push(u8::from(h.is_some()));
    }
    Some(crate::hash::hash_hex_bytes(&bytes))
}

/// Loads the `[gear]` section of `path` (or the embedded default) and checks it, without
/// requiring the rest of the config to be valid (for `gearlab geometry`). Problems carry the
/// line of their key.
pub fn load_pair(path: Option<&Path>) -> Result<(GearPair, String)> {
    let (origin, text) = match path {
        Some(p) => (p.display().to_string(), read_text(p)?),
        None => (DEFAULT_MODEL.0.to_string(), DEFAULT_MODEL.1.to_string()),
    };
    let cfg: ModelConfig = parse(&origin, &text)?;
    match cfg.gear.check() {
        Ok(pair) => Ok((pair, origin)),
        Err(GeomError::Invalid(list)) => Err(Error::Config {
            origin,
            problems: list
                .iter()
                .map(|p| {
                    let key = match key_line(&text, "gear", &p.field) {
                        Some(l) => format!("gear.{} (line {l})", p.field),
                        None => format!("gear.{}", p.field),
                    };
                    Problem::new(key, p.message.clone())
                })
                .collect(),
        }),
        Err(e) => Err(Error::from(e).context(format!("{origin}: [gear]"))),
    }
}

/// Warnings about a gear pair that is legal but questionable (each names the key): a face
/// width below one normal module (real gears have several; `simulate` refuses a pair whose
/// mesh stiffness cannot hold the load, and `geometry`/`stiffness` say so up front).
pub fn pair_warnings(pair: &GearPair) -> Vec<String> {
    let mut w = Vec::new();
    let (b, m) = (pair.face_width_m(), pair.normal_module_m());
    if b < m {
        w.push(format!(
            "gear.face_width_mm = {:e} mm is less than one normal module ({} mm): an implausibly thin tooth; its mesh stiffness scales with the face width, and `simulate` refuses a pair whose stiffness cannot carry the load",
            b * 1e3,
            m * 1e3
        ));
    }
    w
}

/// Warnings of the full model: [`pair_warnings`], and whether the dynamic model accepts the
/// healthy mesh (`simulate` refuses what it refuses; `stiffness` only warns).
pub fn model_warnings(
    loaded: &LoadedModel,
    pair: &GearPair,
    healthy: &mesh_stiffness::TabulatedMesh,
) -> Vec<String> {
    let mut w = pair_warnings(pair);
    let model = gear_dynamics::PairGeometry::from_pair(pair)
        .map_err(|e| e.to_string())
        .and_then(|g| {
            gear_dynamics::Model::new(&loaded.config.dynamics, g, healthy)
                .map_err(|e| e.to_string())
        });
    if let Err(e) = model {
        w.push(format!(
            "{}: `simulate` would refuse this model: [dynamics]: {e}",
            loaded.origin
        ));
    }
    w
}

//! The campaign config (`configs/paper-campaign.toml`): one TOML file describes a whole
//! controlled-degradation experiment. [`CampaignConfig::resolve`] lists every problem before
//! any work starts.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::{CatalogueSource, DEFAULT_MODEL, LoadedModel, ModelConfig};
use crate::error::{Error, Problem, Result};

/// The embedded default campaign (name, text).
pub const DEFAULT_CAMPAIGN: (&str, &str) = (
    "paper-campaign.toml (embedded)",
    include_str!("../../configs/paper-campaign.toml"),
);

/// A campaign file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignConfig {
    /// What to run.
    pub campaign: CampaignSection,
    /// Single values set in the model config for every case: a dotted key of the model config
    /// (`simulation.snr_db = 20.0`) mapped to its value.
    #[serde(default)]
    pub overrides: BTreeMap<String, toml::Value>,
    /// Values to sweep: a dotted key of the model config (`simulation.snr_db`,
    /// `stiffness.slices`, `gear.face_width_mm`, …) mapped to the list of values it takes. The
    /// cases are the Cartesian product of all lists (each combination is a *variant*).
    #[serde(default)]
    pub sweep: BTreeMap<String, Vec<toml::Value>>,
}

/// The `[campaign]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSection {
    /// Name, used in the summary.
    pub name: String,
    /// Model config file, relative to the campaign file; absent: the embedded paper rig.
    #[serde(default)]
    pub model_config: Option<PathBuf>,
    /// Fault catalogue file, relative to the campaign file; absent: the model config's
    /// `catalogue`, else the catalogue shipped in gear-geom.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<PathBuf>,
    /// Input (pinion) shaft speeds, rev/s.
    pub speeds_rps: Vec<f64>,
    /// Health states from the fault catalogue; absent: every state of the catalogue.
    #[serde(default)]
    pub states: Option<Vec<String>>,
    /// Records simulated per faulty state and speed.
    pub records_per_state: usize,
    /// Healthy records per speed (split into training and test).
    pub healthy_records: usize,
    /// Simulated duration of each record after the discarded transient, s.
    pub seconds_per_record: f64,
    /// Gear revolutions per synchronous-average block (the paper segments records into
    /// intervals); absent: one SA per record.
    #[serde(default)]
    pub revs_per_block: Option<usize>,
    /// Master seed: noise and speed fluctuation of every record derive from it.
    pub seed: u64,
    /// Fraction of the healthy records used for training (the paper: 0.9).
    #[serde(default = "default_train_fraction")]
    pub train_fraction: f64,
    /// Channel analysed: `vertical`, `horizontal`, `axial` (wheel-centre accelerations), or
    /// the name of the model's transmission-path sensor (`simulation.transmission.sensor`,
    /// the path enabled).
    #[serde(default = "default_channel")]
    pub channel: String,
    /// Detectors evaluated. The traditional and the sensitive HI are always evaluated (the
    /// paper's comparison); any other name is a single-feature detector over that condition
    /// indicator (`diff.fm4`, `diff.m6a`, `sa.fm0`, `diff.kurtosis`, … any canonical feature
    /// name of health-indicator), z-scored and calibrated like the HIs.
    #[serde(default = "default_detectors")]
    pub detectors: Vec<String>,
    /// Keep every record's channels and tachometer (`records/<key>.<channel>.npy`) and write
    /// `manifest.csv` (one row per record: variant, speed, state, seed, paths, features): a
    /// labelled data set for machine learning.
    #[serde(default)]
    pub keep_records: bool,
}

fn default_train_fraction() -> f64 {
    0.9
}
fn default_channel() -> String {
    "vertical".to_string()
}
fn default_detectors() -> Vec<String> {
    vec!["traditional".into(), "sensitive".into()]
}

/// The canonical feature names health-indicator computes for a gear of `teeth` (from a
/// synthetic SA): what a single-feature detector may name.
pub fn feature_names(teeth: u32) -> Vec<String> {
    let n = 1024usize;
    let sa: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            (std::f64::consts::TAU * f64::from(teeth) * t).sin()
                + 0.1 * (std::f64::consts::TAU * 3.0 * t).sin()
                + 0.01 * ((i * 7919 % 1013) as f64 / 1013.0 - 0.5)
        })
        .collect();
    let gear = health_indicator::GearRef::new("check", "output", "gear", teeth);
    health_indicator::Features::compute(
        &sa,
        &gear,
        &[teeth],
        &health_indicator::FeatureParams::default(),
    )
    .map(|f| f.names)
    .unwrap_or_default()
}

/// A variant of the model: one combination of the swept values.
#[derive(Debug, Clone)]
pub struct Variant {
    /// Index in the Cartesian product.
    pub index: usize,
    /// `key=value` pairs, empty for a campaign without sweeps.
    pub assignments: Vec<(String, toml::Value)>,
    /// The model config with the assignments applied.
    pub model: ModelConfig,
    /// The model config as TOML text (resolved), for the output folder and the hash.
    pub model_toml: String,
}

impl Variant {
    /// A short label: `snr_db=20,slices=40` or `base`.
    pub fn label(&self) -> String {
        if self.assignments.is_empty() {
            return "base".to_string();
        }
        self.assignments
            .iter()
            .map(|(k, v)| {
                let short = k.rsplit('.').next().unwrap_or(k);
                format!("{short}={}", v.to_string().trim_matches('"'))
            })
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The variant's model as a [`LoadedModel`] with the campaign's catalogue.
    pub fn loaded(&self, origin: &str, catalogue: &CatalogueSource) -> Result<LoadedModel> {
        LoadedModel::with_catalogue(
            &format!("variant {} of {origin}", self.index),
            &self.model_toml,
            self.model.clone(),
            catalogue.clone(),
        )
    }
}

/// A campaign after loading: the config, where it came from, the catalogue, the states and
/// the model's variants.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The campaign config as parsed.
    pub config: CampaignConfig,
    /// Where it came from (file path or the embedded name).
    pub origin: String,
    /// The fault catalogue (its text is part of every case's hash).
    pub catalogue: CatalogueSource,
    /// Health states in catalogue order.
    pub states: Vec<String>,
    /// Every variant of the model.
    pub variants: Vec<Variant>,
}

impl Resolved {
    /// Questionable but legal choices of the campaign, one message each: a fault state without
    /// damage (a second healthy state), and a variant without any
    /// per-record randomness (no `simulation.snr_db`, no `simulation.speed_fluctuation_percent`,
    /// no sensor noise on the analysed sensor channel) simulates every record of a state and
    /// speed identically: the records differ only by a seed that changes nothing, so the healthy
    /// test records repeat the training records and every σ is in-sample.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        // A fault state without damage is a second healthy state under a fault's name (its
        // records are healthy records; its AUC is chance).
        if let Ok(cat) = self.catalogue.parse() {
            for name in &self.states {
                if name.eq_ignore_ascii_case("healthy") {
                    continue;
                }
                if let Some(st) = cat.get(name) {
                    if st.damaged_teeth().is_empty() {
                        out.push(format!(
                            "state {name:?} of {} has no damage: its records are healthy \
                             records under a fault's name",
                            self.catalogue.origin
                        ));
                    }
                }
            }
        }
        for v in &self.variants {
            let sim = &v.model.simulation;
            let sensor_noise = sim.transmission.enabled
                && sim.transmission.noise_rms_g > 0.0
                && self.config.campaign.channel == sim.transmission.sensor;
            if sim.snr_db.is_none() && sim.speed_fluctuation_percent == 0.0 && !sensor_noise {
                out.push(format!(
                    "variant {}: every record of a state and speed is the same: the model has no \
                     measurement noise (simulation.snr_db unset) and no speed fluctuation \
                     (simulation.speed_fluctuation_percent = 0), so the {} healthy records per \
                     speed differ only by a seed that changes nothing; the healthy test records \
                     repeat the training records and every σ is in-sample. Set one in \
                     [overrides] (the default campaign sets snr_db = 20 and \
                     speed_fluctuation_percent = 0.3)",
                    v.label(),
                    self.config.campaign.healthy_records
                ));
            }
        }
        out
    }
}

/// Keys of the model config that the campaign itself sets per case: sweeping or overriding
/// them would be silently ignored, so they are refused with the campaign key to use instead.
const CAMPAIGN_OWNED: [(&str, &str); 4] = [
    ("simulation.speed_rps", "campaign.speeds_rps"),
    ("simulation.duration_s", "campaign.seconds_per_record"),
    ("simulation.seed", "campaign.seed"),
    ("catalogue", "campaign.catalogue"),
];

impl CampaignConfig {
    /// Loads a campaign from `path` or the embedded default, resolves the model, catalogue
    /// and sweep, and checks everything; every problem is listed in the error.
    pub fn resolve(path: Option<&Path>) -> Result<Resolved> {
        let (config, origin): (CampaignConfig, String) =
            crate::config::load_or_default(path, DEFAULT_CAMPAIGN)?;
        let base_dir = path.and_then(Path::parent).map(Path::to_path_buf);
        config.resolve_with(&origin, base_dir.as_deref())
    }

    /// Resolves a parsed campaign; relative paths are taken from `base_dir`.
    pub fn resolve_with(self, origin: &str, base_dir: Option<&Path>) -> Result<Resolved> {
        let config = self;
        let join = |p: &Path| match base_dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p.to_path_buf(),
        };
        let mut problems = Vec::new();
        let (model_text, model_origin, model_dir) = match &config.campaign.model_config {
            Some(p) => {
                let full = join(p);
                let dir = full.parent().map(Path::to_path_buf);
                match crate::config::read_text(&full) {
                    Ok(t) => (t, full.display().to_string(), dir),
                    Err(e) => {
                        problems.push(Problem::new("campaign.model_config", e.to_string()));
                        (String::new(), full.display().to_string(), dir)
                    }
                }
            }
            None => (
                DEFAULT_MODEL.1.to_string(),
                DEFAULT_MODEL.0.to_string(),
                None,
            ),
        };
        let c = &config.campaign;
        if c.name.trim().is_empty() {
            problems.push(Problem::new("campaign.name", "must not be empty"));
        }
        if c.speeds_rps.is_empty() {
            problems.push(Problem::new(
                "campaign.speeds_rps",
                "needs at least one speed",
            ));
        }
        for (i, s) in c.speeds_rps.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                problems.push(Problem::new(
                    format!("campaign.speeds_rps[{i}]"),
                    format!("speed {s} must be positive"),
                ));
            }
            // Speeds name the case folders (`45rps`): two speeds with one folder would share
            // (and overwrite) their records.
            if let Some(j) = c.speeds_rps[..i]
                .iter()
                .position(|o| super::plan::fmt_speed(*o) == super::plan::fmt_speed(*s))
            {
                problems.push(Problem::new(
                    format!("campaign.speeds_rps[{i}]"),
                    format!(
                        "speed {s} duplicates speeds_rps[{j}] = {} (both are folder {}rps)",
                        c.speeds_rps[j],
                        super::plan::fmt_speed(*s)
                    ),
                ));
            }
        }
        if c.records_per_state == 0 {
            problems.push(Problem::new(
                "campaign.records_per_state",
                "must be at least 1",
            ));
        }
        if c.healthy_records < 3 {
            problems.push(Problem::new(
                "campaign.healthy_records",
                "needs at least 3 (2 to train a standardisation, 1 to test)",
            ));
        }
        if !(c.seconds_per_record.is_finite() && c.seconds_per_record > 0.0) {
            problems.push(Problem::new(
                "campaign.seconds_per_record",
                "must be positive",
            ));
        }
        if c.revs_per_block == Some(0) {
            problems.push(Problem::new(
                "campaign.revs_per_block",
                "must be at least 1",
            ));
        }
        if !(c.train_fraction > 0.0 && c.train_fraction < 1.0) {
            problems.push(Problem::new(
                "campaign.train_fraction",
                "must lie strictly between 0 and 1",
            ));
        } else if c.healthy_records >= 3 {
            // The evaluation splits the healthy records exactly so (`split_groups`): a
            // standardisation needs two training records, whatever the fraction says.
            let (train, test) = health_indicator::eval::group_split_sizes(
                c.healthy_records,
                1.0 - c.train_fraction,
            );
            if train < 2 {
                problems.push(Problem::new(
                    "campaign.train_fraction",
                    format!(
                        "train_fraction = {} of healthy_records = {} leaves {train} healthy \
                         record(s) to train on ({test} to test): the standardisation needs at \
                         least 2; raise train_fraction or healthy_records",
                        c.train_fraction, c.healthy_records
                    ),
                ));
            }
        }
        let mut seen = Vec::new();
        for (i, d) in c.detectors.iter().enumerate() {
            if seen.contains(d) {
                problems.push(Problem::new(
                    format!("campaign.detectors[{i}]"),
                    format!("detector {d:?} is listed twice"),
                ));
            }
            seen.push(d.clone());
        }
        if !c.detectors.is_empty() {
            let known = feature_names(35);
            for (i, d) in c.detectors.iter().enumerate() {
                let classic = known.contains(d) && !d.starts_with("seg");
                if d != "traditional" && d != "sensitive" && !classic {
                    let classic: Vec<&str> = known
                        .iter()
                        .filter(|n| !n.starts_with("seg"))
                        .map(String::as_str)
                        .collect();
                    problems.push(Problem::new(
                        format!("campaign.detectors[{i}]"),
                        format!(
                            "unknown detector {d:?}: traditional, sensitive, or a condition indicator ({})",
                            classic.join(", ")
                        ),
                    ));
                }
            }
        }
        let base: toml::Table = match toml::from_str(&model_text) {
            Ok(t) => t,
            Err(e) => {
                problems.push(Problem::new(
                    "campaign.model_config",
                    format!("{model_origin}: {}", e.to_string().trim_end()),
                ));
                toml::Table::new()
            }
        };
        // The catalogue: the campaign's, else the model config's, else the shipped one.
        let catalogue = match (&c.catalogue, base.get("catalogue").and_then(|v| v.as_str())) {
            (Some(p), _) => CatalogueSource::file(&join(p)).map_err(|e| ("campaign.catalogue", e)),
            (None, Some(rel)) => {
                let p = PathBuf::from(rel);
                let full = match &model_dir {
                    Some(d) if p.is_relative() => d.join(p),
                    _ => p,
                };
                CatalogueSource::file(&full).map_err(|e| ("catalogue (model config)", e))
            }
            (None, None) => Ok(CatalogueSource::embedded()),
        };
        let (catalogue, parsed) = match catalogue {
            Ok(src) => match src.parse() {
                Ok(cat) => (src, Some(cat)),
                Err(e) => {
                    problems.push(Problem::new("campaign.catalogue", e.to_string()));
                    (src, None)
                }
            },
            Err((key, e)) => {
                problems.push(Problem::new(key, e.to_string()));
                (CatalogueSource::embedded(), None)
            }
        };
        let mut states = Vec::new();
        if let Some(cat) = &parsed {
            let all: Vec<String> = cat.states().iter().map(|s| s.name.clone()).collect();
            match &c.states {
                None => states = all.clone(),
                Some(list) => {
                    if list.is_empty() {
                        problems.push(Problem::new("campaign.states", "needs at least one state"));
                    }
                    for (i, name) in list.iter().enumerate() {
                        match cat.get(name) {
                            Some(s) => {
                                if states.iter().any(|o: &String| o == &s.name) {
                                    problems.push(Problem::new(
                                        format!("campaign.states[{i}]"),
                                        format!("state {name:?} is listed twice"),
                                    ));
                                } else {
                                    states.push(s.name.clone());
                                }
                            }
                            None => problems.push(Problem::new(
                                format!("campaign.states[{i}]"),
                                format!(
                                    "unknown fault {name:?}; {} has {}",
                                    catalogue.origin,
                                    all.join(", ")
                                ),
                            )),
                        }
                    }
                }
            }
            // State names become folders of the case keys (`v0/45rps/<state>/r000`): a name
            // that is not one safe path component is refused here, before any work, not at
            // the first write.
            for (i, name) in states.iter().enumerate() {
                if let Some(why) = crate::write::unsafe_name_reason(name) {
                    let key = match &c.states {
                        Some(list) => format!(
                            "campaign.states[{}]",
                            list.iter()
                                .position(|n| n.eq_ignore_ascii_case(name))
                                .unwrap_or(i)
                        ),
                        None => "campaign.states".to_string(),
                    };
                    problems.push(Problem::new(
                        key,
                        format!(
                            "state {name:?} of {} cannot name a case folder: {why}; rename it in the catalogue (letters, digits, `-`, `_`)",
                            catalogue.origin
                        ),
                    ));
                }
            }
            if !states.iter().any(|s| s.eq_ignore_ascii_case("healthy")) {
                problems.push(Problem::new(
                    "campaign.states",
                    "must include \"healthy\" (the detectors train on it)",
                ));
            }
        }
        for (key, section) in config
            .overrides
            .keys()
            .map(|k| (k, "overrides"))
            .chain(config.sweep.keys().map(|k| (k, "sweep")))
        {
            if let Some((_, instead)) = CAMPAIGN_OWNED.iter().find(|(k, _)| k == key) {
                problems.push(Problem::new(
                    format!("{section}.{key}"),
                    format!(
                        "set per case by the campaign (it would be ignored): use {instead} instead"
                    ),
                ));
            }
        }
        // A key may be overridden or swept when setting it gives a valid model config: the
        // model's `deny_unknown_fields` rejects keys that do not exist, and wrong types.
        let try_key = |table: &toml::Table, key: &str, value: &toml::Value| -> Option<String> {
            let mut t = table.clone();
            set_key(&mut t, key, value.clone());
            let text = toml::to_string(&t).ok()?;
            match toml::from_str::<ModelConfig>(&text) {
                Ok(_) => None,
                Err(e) if e.to_string().contains("unknown field") => Some(
                    "no such key in the model config (dotted model keys, e.g. simulation.snr_db)"
                        .to_string(),
                ),
                Err(e) => Some(format!("value {value} does not fit: {}", e.message())),
            }
        };
        let mut base = base;
        let base_ok = toml::to_string(&base)
            .ok()
            .is_some_and(|t| toml::from_str::<ModelConfig>(&t).is_ok());
        for (key, value) in &config.overrides {
            match try_key(&base, key, value) {
                Some(msg) if base_ok => {
                    problems.push(Problem::new(format!("overrides.{key}"), msg))
                }
                _ => set_key(&mut base, key, value.clone()),
            }
        }
        for (key, values) in &config.sweep {
            if values.is_empty() {
                problems.push(Problem::new(
                    format!("sweep.{key}"),
                    "empty list: nothing to sweep",
                ));
            }
            for (i, v) in values.iter().enumerate() {
                if values[..i].contains(v) {
                    problems.push(Problem::new(
                        format!("sweep.{key}[{i}]"),
                        format!("value {v} is listed twice"),
                    ));
                }
                if let Some(msg) = try_key(&base, key, v)
                    && base_ok
                {
                    problems.push(Problem::new(format!("sweep.{key}"), msg));
                    break;
                }
            }
        }
        // The channel: a wheel-centre direction, or the model's transmission-path sensor
        // (checked per variant below when a sweep touches the path).
        if !config
            .sweep
            .keys()
            .any(|k| k.starts_with("simulation.transmission"))
        {
            let tr = base.get("simulation").and_then(|s| s.get("transmission"));
            let enabled = tr
                .and_then(|t| t.get("enabled"))
                .and_then(toml::Value::as_bool)
                .unwrap_or(false);
            let default_sensor = gear_dynamics::TransmissionParams::default().sensor;
            let sensor = tr
                .and_then(|t| t.get("sensor"))
                .and_then(toml::Value::as_str)
                .unwrap_or(default_sensor.as_str());
            if let Some(msg) = channel_problem(&c.channel, enabled, sensor) {
                problems.push(Problem::new("campaign.channel", msg));
            }
        }
        // The base model itself, with the first speed the campaign will use; listed with the
        // campaign's own problems (it used to wait until they were fixed: "every problem at
        // once" then took several rounds).
        if base_ok {
            let text = toml::to_string(&base).unwrap_or_default();
            if let Ok(m) = toml::from_str::<ModelConfig>(&text) {
                for p in m.problems(None) {
                    problems.push(Problem::new(format!("model.{}", p.key), p.message));
                }
            }
        } else if !base_ok && problems.is_empty() {
            let text = toml::to_string(&base).unwrap_or_default();
            if let Err(e) = toml::from_str::<ModelConfig>(&text) {
                problems.push(Problem::new(
                    "campaign.model_config",
                    format!("{model_origin}: {}", e.to_string().trim_end()),
                ));
            }
        }
        let mut variants = Vec::new();
        if problems.is_empty() {
            let keys: Vec<&String> = config.sweep.keys().collect();
            let lists: Vec<&Vec<toml::Value>> = config.sweep.values().collect();
            let total = lists
                .iter()
                .try_fold(1usize, |a, l| a.checked_mul(l.len()))
                .unwrap_or(usize::MAX);
            if total > MAX_VARIANTS {
                problems.push(Problem::new(
                    "sweep",
                    if total == usize::MAX {
                        format!(
                            "more than {} variants: at most {MAX_VARIANTS} per campaign",
                            usize::MAX
                        )
                    } else {
                        format!("{total} variants: at most {MAX_VARIANTS} per campaign")
                    },
                ));
            } else {
                for index in 0..total {
                    let mut rem = index;
                    let mut assignments = Vec::new();
                    let mut table = base.clone();
                    for (k, list) in keys.iter().zip(&lists).rev() {
                        let v = list[rem % list.len()].clone();
                        rem /= list.len();
                        set_key(&mut table, k, v.clone());
                        assignments.push(((*k).clone(), v));
                    }
                    assignments.reverse();
                    let text = toml::to_string(&table).map_err(|e| Error::Parse {
                        origin: model_origin.clone(),
                        message: e.to_string(),
                    })?;
                    match crate::config::parse::<ModelConfig>(&model_origin, &text) {
                        Ok(mut model) => {
                            // A measured FRF file: relative to the model config (to the
                            // campaign for the embedded model), its values in the hash.
                            let mut ps = Vec::new();
                            let frf_dir = model_dir.as_deref().or(base_dir);
                            if let Err(e) = crate::config::attach_frf(&mut model, frf_dir) {
                                ps.push(Problem::new(
                                    "simulation.transmission.frf_file",
                                    e.to_string(),
                                ));
                            }
                            ps.extend(model.problems(None));
                            // The catalogue's teeth against this variant's wheels (a sweep of
                            // `gear.teeth_gear` can drop a damaged tooth off the wheel); the
                            // run's model load checks the same, but only after the folder
                            // exists and the dry run has said yes.
                            if let (Some(cat), Ok(pair)) = (&parsed, model.gear.check()) {
                                if let Err(e) = cat.check_pair(&pair) {
                                    ps.push(Problem::new("catalogue", e.to_string()));
                                }
                            }
                            let tr = &model.simulation.transmission;
                            if let Some(msg) = channel_problem(&c.channel, tr.enabled, &tr.sensor) {
                                ps.push(Problem::new("campaign.channel", msg));
                            }
                            let text = match crate::config::frf_hash(&model) {
                                Some(h) => format!(
                                    "{text}\n# simulation.transmission.frf_file values: fnv1a {h}\n"
                                ),
                                None => text,
                            };
                            if ps.is_empty() {
                                variants.push(Variant {
                                    index,
                                    assignments,
                                    model,
                                    model_toml: text,
                                });
                            } else {
                                for p in ps {
                                    if assignments.is_empty() {
                                        // no sweep: the key alone (was `variant 0 (): key`)
                                        problems.push(p);
                                    } else {
                                        problems.push(Problem::new(
                                            format!("variant {index} ({})", label_of(&assignments)),
                                            p.to_string(),
                                        ));
                                    }
                                }
                            }
                        }
                        Err(e) => {
                            problems.push(Problem::new(format!("variant {index}"), e.to_string()))
                        }
                    }
                }
            }
        }
        if problems.is_empty() {
            for v in &variants {
                problems.extend(work_problems(&config.campaign, v));
            }
        }
        if !problems.is_empty() {
            return Err(Error::Config {
                origin: format!("{origin}: campaign config"),
                problems,
            });
        }
        Ok(Resolved {
            config,
            origin: origin.to_string(),
            catalogue,
            states,
            variants,
        })
    }
}

pub use crate::bounds::{MAX_SAMPLES_PER_RECORD, MAX_STEPS_PER_RECORD as MAX_STEPS_PER_CASE};

/// The work of one case of each speed of a variant, against the bounds of
/// [`crate::bounds::work_problems`] (samples, integrator steps, gearmesh and tachometer
/// against the Nyquist frequency: the same rule as `simulate`), and the revolutions per block.
fn work_problems(c: &CampaignSection, v: &Variant) -> Vec<Problem> {
    use crate::bounds::Bound;
    let mut out: Vec<Problem> = Vec::new();
    let tag = if v.assignments.is_empty() {
        String::new()
    } else {
        format!(" (variant {})", v.label())
    };
    let Ok(pair) = v.model.gear.check() else {
        return out;
    };
    let teeth = (pair.pinion().teeth, pair.gear().teeth);
    let (zp, zg) = (f64::from(teeth.0), f64::from(teeth.1));
    for (i, &speed) in c.speeds_rps.iter().enumerate() {
        let mut sim = v.model.simulation.clone();
        sim.speed_rps = speed;
        sim.duration_s = c.seconds_per_record;
        for p in crate::bounds::work_problems(&sim, teeth) {
            let key = match p.bound {
                Bound::MeshNyquist => format!("campaign.speeds_rps[{i}]"),
                Bound::TachNyquist => format!("campaign.speeds_rps[{i}] / {}", p.key),
                _ if p.key == "simulation.duration_s" => "campaign.seconds_per_record".into(),
                _ => p.key.to_string(),
            };
            // Samples and steps hardly depend on the speed: one problem per key.
            if matches!(p.bound, Bound::Samples | Bound::Steps | Bound::TooShort)
                && out.iter().any(|o| o.key == key)
            {
                continue;
            }
            out.push(Problem::new(key, format!("{}{tag}", p.message)));
        }
        let revs = c.seconds_per_record * speed * zp / zg;
        let need = c.revs_per_block.unwrap_or(1).max(1) as f64;
        if revs < need {
            out.push(Problem::new(
                format!("campaign.speeds_rps[{i}]"),
                format!(
                    "a {} s record at {} rps holds {} gear revolutions{tag}, fewer than one block of {need} (campaign.revs_per_block)",
                    order_tracking::io::compact(c.seconds_per_record),
                    order_tracking::io::compact(speed),
                    if revs >= 1e-3 {
                        format!("{revs:.3}")
                    } else {
                        format!("{revs:.3e}")
                    }
                ),
            ));
        } else if c.train_fraction > 0.0 && c.train_fraction < 1.0 && c.healthy_records >= 3 {
            // The detectors are fitted on the training records' blocks and need 3
            // (`StreamingFit`: leave-one-out needs 2 per left-out fit); counted optimistically
            // (every whole block of the record), so a plan refused here could never fit.
            let (train, _) = health_indicator::eval::group_split_sizes(
                c.healthy_records,
                1.0 - c.train_fraction,
            );
            let per_record = match c.revs_per_block {
                Some(k) => (revs / k.max(1) as f64).floor() as usize,
                None => 1,
            };
            let blocks = train.saturating_mul(per_record);
            if blocks < 3 {
                let key = if c.revs_per_block.is_none() {
                    "campaign.revs_per_block".to_string()
                } else {
                    format!("campaign.speeds_rps[{i}]")
                };
                out.push(Problem::new(
                    key,
                    format!(
                        "at {} rps{tag} the {train} training record(s) give at most {blocks} \
                         block(s) ({}), and the detectors are fitted on at least 3: {}",
                        order_tracking::io::compact(speed),
                        match c.revs_per_block {
                            Some(k) =>
                                format!("{per_record} per record of {k} gear revolutions each"),
                            None => "revs_per_block absent: one block per record".to_string(),
                        },
                        match c.revs_per_block {
                            Some(_) =>
                                "raise healthy_records, train_fraction or \
                                        seconds_per_record, or set fewer revs_per_block",
                            None =>
                                "set revs_per_block (the default campaign: 2), or raise \
                                     healthy_records or train_fraction",
                        }
                    ),
                ));
            }
        }
    }
    out
}

/// Why `channel` cannot be analysed, if it cannot: a wheel-centre direction always can, the
/// transmission path's sensor when the path is on and has that name.
fn channel_problem(channel: &str, path_enabled: bool, sensor: &str) -> Option<String> {
    if ["vertical", "horizontal", "axial"].contains(&channel) || (path_enabled && channel == sensor)
    {
        return None;
    }
    Some(if path_enabled {
        format!(
            "unknown channel {channel:?} (vertical, horizontal, axial, or the model's sensor {sensor:?})"
        )
    } else {
        format!(
            "unknown channel {channel:?} (vertical, horizontal, axial; a sensor channel needs simulation.transmission.enabled = true and sensor = {channel:?})"
        )
    })
}

/// Most variants a sweep may expand into.
pub const MAX_VARIANTS: usize = 10_000;

fn label_of(assignments: &[(String, toml::Value)]) -> String {
    assignments
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Sets a dotted `key` in a TOML table, creating tables on the way.
pub fn set_key(t: &mut toml::Table, key: &str, value: toml::Value) {
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = t;
    for part in &parts[..parts.len() - 1] {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        match entry {
            toml::Value::Table(next) => cur = next,
            _ => return,
        }
    }
    if let Some(last) = parts.last() {
        cur.insert((*last).to_string(), value);
    }
}

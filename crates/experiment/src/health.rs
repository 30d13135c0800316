//! Health models on measured files, as `gearlab fit`, `gearlab score` and `gearlab evaluate`
//! run them, and as the Python bindings' `HealthModel` runs them: one implementation for all.
//!
//! - **Analysis**: every file goes through the order-tracking pipeline once per shaft
//!   (tachometer → angular resampling → synchronous averages of `revs_per_block` revolutions,
//!   [`analyse_file`]); every block of every shaft gives one feature record per gear on that
//!   shaft ([`file_records`]).
//! - **Fit** ([`fit_analysed`], or [`fit_inputs`] from files): one healthy reference per
//!   condition label and speed group (health-indicator's [`fit_set`]), and the [`Provenance`]
//!   needed to score new files the same way: the rig, the channel, the block length, and per
//!   shaft the samples per revolution and the bandwidth in orders ([`ShaftSetup`]).
//! - **Score** ([`score_file`], [`score_rows`]): a file against the reference of its label and
//!   nearest trained speed, with its localisation.
//!
//! Errors are typed ([`Error`]); nothing here prints. Questionable but legal inputs are
//! returned as warnings ([`rig_warnings`], [`ShaftBlocks::notes`], [`Scored::warnings`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use health_indicator::condition::DEFAULT_CONDITION;
use health_indicator::localise::shaft_order_features;
use health_indicator::{
    EnsembleBaseline, Expect, FeatureParams, Features, FileDiagnosis, FileRecords, GearRef,
    ManifestNeeds, ModelSet, Role, ShaftRecords, diagnose, fit_set, image_periods, parse_manifest,
};
use order_tracking::{AnalysisOptions, Measurement, Rig, analyze, read_measurement};
use serde::{Deserialize, Serialize};

pub use health_indicator::CalibrationMethod;

use crate::error::{Error, Problem, Result, ResultExt};

/// How one shaft was analysed, so that new files are analysed the same way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShaftSetup {
    /// Samples per revolution of the SA.
    pub samples_per_rev: usize,
    /// Bandwidth of the sensitive HI in orders.
    pub bandwidth_orders: u32,
    /// Teeth of the gears on the shaft.
    pub gear_teeth: Vec<u32>,
    /// Lowest and highest mean speed of the shaft over the healthy training files, rev/s
    /// (absent in models written before it was recorded).
    #[serde(default)]
    pub training_speed_hz: Option<[f64; 2]>,
}

/// What a fit records in the model file besides the models (`provenance`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The rig as loaded.
    pub rig: Rig,
    /// The rig file.
    pub rig_path: String,
    /// Vibration channel.
    pub channel: String,
    /// Revolutions per block.
    pub revs_per_block: usize,
    /// Per shaft: how it was analysed.
    pub shafts: BTreeMap<String, ShaftSetup>,
    /// The healthy training files.
    pub healthy_files: Vec<String>,
    /// The condition label of each training file (same order; absent in older models).
    #[serde(default)]
    pub conditions: Vec<String>,
    /// NA4/NB4 ensemble baselines per gear (`shaft/gear`).
    pub baselines: BTreeMap<String, EnsembleBaseline>,
}

impl Provenance {
    /// The provenance of a model set written by a fit of this module (`gearlab fit`).
    pub fn of(set: &ModelSet, origin: &str) -> Result<Self> {
        serde_json::from_value(set.provenance.clone()).map_err(|e| Error::Parse {
            origin: origin.to_string(),
            message: format!(
                "no fit provenance (rig, channel, shafts: {e}); was it written by `gearlab fit`?"
            ),
        })
    }
}

/// Loads a model set and its provenance.
pub fn load_model(path: &Path) -> Result<(ModelSet, Provenance)> {
    let set = ModelSet::load(path)?;
    let origin = path.display().to_string();
    check_model(&set, &origin)?;
    let prov = Provenance::of(&set, &origin)?;
    Ok((set, prov))
}

/// The SAs of one file on one shaft.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftBlocks {
    /// File name (for reports and group splits).
    pub file: String,
    /// Mean shaft speed (rev/s).
    pub speed_hz: f64,
    /// Highest order with measured content (anti-alias cut-off or Nyquist over speed).
    pub top_order: u32,
    /// Samples per revolution.
    pub samples_per_rev: usize,
    /// One SA per block.
    pub blocks: Vec<Vec<f64>>,
    /// How the file was read, when a reader had to decide ([`Measurement::notes`]).
    pub notes: Vec<String>,
}

/// Gear name used in models and reports: `z<teeth>`.
pub fn gear_name(teeth: u32) -> String {
    format!("z{teeth}")
}

/// The gear reference of a gear of `teeth` teeth on `shaft` of `rig`.
pub fn gear_ref(rig: &Rig, shaft: &str, teeth: u32) -> GearRef {
    GearRef::new(&rig.name, shaft, &gear_name(teeth), teeth)
}

/// File name used in reports and as the file's identity in a fit.
pub fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// The calibration method named as on the command line (`leave-one-out`, `in-sample`,
/// `leave-one-file-out`).
pub fn calibration(name: &str) -> Result<CalibrationMethod> {
    match name {
        "leave-one-out" => Ok(CalibrationMethod::LeaveOneOut),
        "in-sample" => Ok(CalibrationMethod::InSample),
        "leave-one-file-out" => Ok(CalibrationMethod::LeaveOneGroupOut),
        other => Err(Error::Input {
            key: "calibration".into(),
            message: format!(
                "must be leave-one-out, in-sample or leave-one-file-out, got {other:?}"
            ),
        }),
    }
}

/// The pipeline on one already read measurement for one shaft.
pub fn measurement_blocks(
    m: &Measurement,
    rig: &Rig,
    shaft: &str,
    channel: Option<&str>,
    revs_per_block: usize,
    samples_per_rev: Option<usize>,
) -> Result<ShaftBlocks> {
    let opts = AnalysisOptions {
        shaft: Some(shaft.to_string()),
        channel: channel.map(String::from),
        revs_per_block: Some(revs_per_block),
        samples_per_rev,
        ..AnalysisOptions::default()
    };
    let a = analyze(m, rig, &opts)
        .ctx(|| format!("analysing {} on shaft {shaft}", m.source.display()))?;
    let nyq = 0.5 * m.fs_hz;
    let top_hz = a.anti_alias_cutoff_hz.unwrap_or(nyq).min(nyq);
    Ok(ShaftBlocks {
        file: file_name(&m.source),
        speed_hz: a.speed_hz,
        top_order: ((top_hz / a.speed_hz).floor() as u32)
            .min((a.samples_per_rev / 2).saturating_sub(1) as u32),
        samples_per_rev: a.samples_per_rev,
        blocks: a.blocks.into_iter().map(|b| b.sa).collect(),
        notes: m.notes.clone(),
    })
}

/// Reads a file with `rig` (the path in errors).
pub fn read_file(path: &Path, rig: &Rig) -> Result<Measurement> {
    // The reader's errors name the file already; a second `reading FILE: ` in front only
    // repeated it (`reading a.zip: a.zip: No such file or directory`).
    read_measurement(path, rig).map_err(|e| {
        let e = Error::from(e);
        if e.to_string().starts_with(&path.display().to_string()) {
            e
        } else {
            e.context(format!("reading {}", path.display()))
        }
    })
}

/// Runs the pipeline on one file for one shaft.
pub fn shaft_blocks(
    path: &Path,
    rig: &Rig,
    shaft: &str,
    channel: Option<&str>,
    revs_per_block: usize,
    samples_per_rev: Option<usize>,
) -> Result<ShaftBlocks> {
    let m = read_file(path, rig)?;
    measurement_blocks(&m, rig, shaft, channel, revs_per_block, samples_per_rev)
}

/// Feature records of every block of `sb` for one gear.
pub fn block_features(
    sb: &ShaftBlocks,
    gear: &GearRef,
    shaft_teeth: &[u32],
    params: &FeatureParams,
) -> Result<Vec<Features>> {
    sb.blocks
        .iter()
        .enumerate()
        .map(|(i, sa)| {
            Features::compute(sa, gear, shaft_teeth, params)
                .ctx(|| format!("{} block {i}, gear {gear}", sb.file))
        })
        .collect()
}

/// Loads a rig, with the file name in errors.
pub fn load_rig(path: &Path) -> Result<Rig> {
    Rig::load(path).ctx(|| format!("loading rig {}", path.display()))
}

/// The rig's questionable but legal choices as `field: message` lines (`Rig::warnings`).
pub fn rig_warnings(rig: &Rig, origin: &str) -> Vec<String> {
    rig.warnings()
        .iter()
        .map(|p| format!("rig {origin}, {}: {}", p.field, p.message))
        .collect()
}

/// The shafts to use: `wanted` (checked against the rig) or every shaft.
pub fn shafts_of(rig: &Rig, wanted: &[String]) -> Result<Vec<String>> {
    if wanted.is_empty() {
        return Ok(rig.shafts.keys().cloned().collect());
    }
    for s in wanted {
        if !rig.shafts.contains_key(s) {
            return Err(Error::NotFound {
                what: format!("shaft of rig {}", rig.name),
                name: s.clone(),
                hint: format!(
                    "; shafts: {}",
                    rig.shafts.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            });
        }
    }
    Ok(wanted.to_vec())
}

/// The channel to use: `wanted` or the rig's default. The tachometer channel is refused: the
/// health indicators of its "synchronous average" describe the pulse train, not a gear (a
/// model fitted on it scored files without complaint).
pub fn channel_of(rig: &Rig, wanted: Option<&str>) -> Result<String> {
    let c = match wanted {
        Some(c) => c.to_string(),
        None => rig
            .default_channel_name()
            .ok_or_else(|| Error::Input {
                key: "channel".into(),
                message: format!("rig {} has no default channel: give one", rig.name),
            })?
            .to_string(),
    };
    if c == rig.tach.channel {
        let vibration: Vec<&str> = rig
            .channels
            .keys()
            .chain(rig.channel_names.keys())
            .map(String::as_str)
            .filter(|n| *n != rig.tach.channel)
            .collect();
        return Err(Error::Input {
            key: "channel".into(),
            message: format!(
                "'{c}' is the tachometer channel of rig {}{}: the health indicators need a \
                 vibration channel ({})",
                rig.name,
                if wanted.is_none() {
                    " (its default_channel)"
                } else {
                    ""
                },
                if vibration.is_empty() {
                    "the rig has none".to_string()
                } else {
                    vibration.join(", ")
                }
            ),
        });
    }
    Ok(c)
}

/// A file to analyse, with its manifest labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// The file (resolved against the manifest's folder).
    pub path: PathBuf,
    /// Condition label.
    pub label: String,
    /// Health state (manifests with a `state` column).
    pub state: Option<String>,
    /// Training or test (manifests with a `split` column).
    pub role: Option<Role>,
    /// Expected diagnosis (manifests with an `expect` column).
    pub expect: Option<Expect>,
}

/// Files given by path: label [`DEFAULT_CONDITION`].
pub fn plain_inputs(files: &[PathBuf]) -> Vec<Input> {
    files
        .iter()
        .map(|p| Input {
            path: p.clone(),
            label: DEFAULT_CONDITION.to_string(),
            state: None,
            role: None,
            expect: None,
        })
        .collect()
}

/// Reads a manifest; paths are resolved against its folder; a file listed twice is refused.
pub fn manifest_inputs(path: &Path, needs: ManifestNeeds) -> Result<Vec<Input>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io("reading manifest", path, e))?;
    let rows = parse_manifest(&text, needs).ctx(|| format!("manifest {}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out: Vec<Input> = Vec::with_capacity(rows.len());
    let lines: Vec<usize> = rows.iter().map(|r| r.line).collect();
    for r in rows {
        let p = base.join(&r.path);
        if out.iter().any(|i| i.path == p) {
            return Err(Error::Input {
                key: format!("manifest {} row {}, column `path`", path.display(), r.line),
                message: format!("{} is listed twice", p.display()),
            });
        }
        out.push(Input {
            path: p,
            label: r.condition,
            state: r.state,
            role: r.role,
            expect: r.expect,
        });
    }
    // Every listed file must exist before any is analysed (a missing row 50 used to fail
    // after 49 files were read), and the message says where it was looked for.
    let missing: Vec<(usize, &Input)> = lines
        .iter()
        .copied()
        .zip(&out)
        .filter(|(_, i)| !i.path.exists())
        .collect();
    if let Some(&(line, first)) = missing.first() {
        return Err(Error::Input {
            key: format!("manifest {}", path.display()),
            message: format!(
                "{} listed file(s) do not exist, first on line {line}: {} (paths are \
                 relative to the manifest's folder {})",
                missing.len(),
                first.path.display(),
                base.display()
            ),
        });
    }
    Ok(out)
}

/// Refuses files that do not exist, before any is read: every one counted, the first named;
/// `key` names the argument (`healthy`, `files`).
pub fn check_exist(files: &[PathBuf], key: &str) -> Result<()> {
    let missing: Vec<&PathBuf> = files.iter().filter(|p| !p.exists()).collect();
    match missing.first() {
        None => Ok(()),
        Some(first) => Err(Error::Input {
            key: key.to_string(),
            message: format!(
                "{} of {} file(s) do not exist, first {}",
                missing.len(),
                files.len(),
                first.display()
            ),
        }),
    }
}

/// Every shaft of one file, analysed once (the file is read once); `spr` fixes (or, when
/// absent, records) the samples per revolution of each shaft.
pub fn analyse_file(
    path: &Path,
    rig: &Rig,
    shafts: &[String],
    channel: &str,
    revs_per_block: usize,
    spr: &mut BTreeMap<String, usize>,
) -> Result<Vec<(String, ShaftBlocks)>> {
    let m = read_file(path, rig)?;
    let mut out = Vec::with_capacity(shafts.len());
    for shaft in shafts {
        let sb = measurement_blocks(
            &m,
            rig,
            shaft,
            Some(channel),
            revs_per_block,
            spr.get(shaft).copied(),
        )?;
        spr.entry(shaft.clone()).or_insert(sb.samples_per_rev);
        out.push((shaft.clone(), sb));
    }
    Ok(out)
}

/// The feature records of one analysed file: per shaft, every gear's block features and the
/// shaft-order features, with the bandwidth `bw[shaft]`.
pub fn file_records(
    label: &str,
    analysed: &[(String, ShaftBlocks)],
    rig: &Rig,
    bw: &BTreeMap<String, u32>,
) -> Result<FileRecords> {
    let mut shafts = Vec::with_capacity(analysed.len());
    let mut file = String::new();
    for (shaft, sb) in analysed {
        file.clone_from(&sb.file);
        let s = rig.shafts.get(shaft).ok_or_else(|| Error::NotFound {
            what: format!("shaft of rig {}", rig.name),
            name: shaft.clone(),
            hint: String::new(),
        })?;
        let teeth = s.gear_teeth.clone();
        let params = FeatureParams {
            bandwidth_orders: bw.get(shaft).copied(),
            ..FeatureParams::default()
        };
        let mut gears = Vec::with_capacity(teeth.len());
        for &z in &teeth {
            let gear = gear_ref(rig, shaft, z);
            gears.push((z, block_features(sb, &gear, &teeth, &params)?));
        }
        let orders = sb
            .blocks
            .iter()
            .map(|sa| shaft_order_features(sa, &rig.name, shaft))
            .collect::<std::result::Result<Vec<_>, _>>()
            .ctx(|| format!("{}: shaft orders on {shaft}", sb.file))?;
        let others: Vec<f64> = rig
            .shafts
            .iter()
            .filter(|(k, _)| *k != shaft)
            .map(|(_, s)| s.ratio_to_tach)
            .collect();
        shafts.push(ShaftRecords {
            shaft: shaft.clone(),
            speed_hz: sb.speed_hz,
            gears,
            orders,
            image_periods: image_periods(s.ratio_to_tach, &others),
        });
    }
    Ok(FileRecords {
        file,
        label: label.to_string(),
        shafts,
    })
}

/// Lowest top order per shaft over analysed files (the default bandwidth).
pub fn top_orders<'a>(
    analysed: impl IntoIterator<Item = &'a Vec<(String, ShaftBlocks)>>,
) -> BTreeMap<String, u32> {
    let mut bw: BTreeMap<String, u32> = BTreeMap::new();
    for a in analysed {
        for (shaft, sb) in a {
            let e = bw.entry(shaft.clone()).or_insert(sb.top_order);
            *e = (*e).min(sb.top_order);
        }
    }
    bw
}

/// Fits the model set on analysed healthy files (`analysed[k]` is `inputs[k]`, label per
/// file) and builds its provenance, which is also stored in the set.
#[allow(clippy::too_many_arguments)]
pub fn fit_analysed(
    rig: &Rig,
    rig_path: &Path,
    channel: &str,
    revs_per_block: usize,
    inputs: &[Input],
    analysed: &[Vec<(String, ShaftBlocks)>],
    bandwidth_orders: Option<u32>,
    calibration: CalibrationMethod,
) -> Result<(ModelSet, Provenance)> {
    check_bandwidth(analysed, bandwidth_orders)?;
    let mut bw = top_orders(analysed);
    if let Some(b) = bandwidth_orders {
        bw.values_mut().for_each(|v| *v = b);
    }
    let files = inputs
        .iter()
        .zip(analysed)
        .map(|(i, a)| file_records(&i.label, a, rig, &bw))
        .collect::<Result<Vec<_>>>()?;
    let mut names: Vec<&String> = files.iter().map(|f| &f.file).collect();
    names.sort();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(Error::Input {
            key: "healthy files".into(),
            message: format!(
                "two training files are named {} (file names identify files in the model)",
                w[0]
            ),
        });
    }
    let mut set = match fit_set(&files, calibration) {
        Ok(set) => set,
        Err(e) => {
            let too_few = matches!(&e, health_indicator::Error::Fitting { source, .. }
                if matches!(**source, health_indicator::Error::TooFewRecords { .. }));
            if !too_few {
                return Err(Error::from(e).context("fitting the healthy references"));
            }
            // Too few blocks: say which knobs give more (the CLI spells the key as its option).
            return Err(Error::Input {
                key: "revs_per_block".into(),
                message: format!(
                    "fitting the healthy references: {e}; each file gives one block per \
                     {revs_per_block} revolutions of the shaft: give longer or more healthy \
                     files per reference, fewer revolutions per block, or fit other shafts only"
                ),
            });
        }
    };
    let mut setups = BTreeMap::new();
    let mut baselines = BTreeMap::new();
    for (si, (shaft, sb0)) in analysed
        .first()
        .map(Vec::as_slice)
        .unwrap_or(&[])
        .iter()
        .enumerate()
    {
        let teeth = rig
            .shafts
            .get(shaft)
            .map(|s| s.gear_teeth.clone())
            .unwrap_or_default();
        for (gi, &z) in teeth.iter().enumerate() {
            let recs: Vec<Features> = files
                .iter()
                .filter_map(|f| f.shafts.get(si))
                .filter_map(|s| s.gears.get(gi))
                .flat_map(|g| g.1.iter().cloned())
                .collect();
            baselines.insert(
                format!("{shaft}/{}", gear_name(z)),
                EnsembleBaseline::fit(&recs)?,
            );
        }
        let speeds = analysed
            .iter()
            .filter_map(|a| a.get(si))
            .map(|(_, s)| s.speed_hz);
        setups.insert(
            shaft.clone(),
            ShaftSetup {
                samples_per_rev: sb0.samples_per_rev,
                bandwidth_orders: bw.get(shaft).copied().unwrap_or(0),
                gear_teeth: teeth,
                training_speed_hz: speeds.fold(None, |r, v| {
                    Some(r.map_or([v, v], |[lo, hi]: [f64; 2]| [lo.min(v), hi.max(v)]))
                }),
            },
        );
    }
    let prov = Provenance {
        rig: rig.clone(),
        rig_path: rig_path.display().to_string(),
        channel: channel.to_string(),
        revs_per_block,
        shafts: setups,
        healthy_files: inputs
            .iter()
            .map(|i| i.path.display().to_string())
            .collect(),
        conditions: inputs.iter().map(|i| i.label.clone()).collect(),
        baselines,
    };
    set.provenance = serde_json::to_value(&prov).map_err(|e| Error::Parse {
        origin: "provenance".into(),
        message: e.to_string(),
    })?;
    Ok((set, prov))
}

/// What to fit (the options of `gearlab fit`).
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Vibration channel (`None`: the rig's default).
    pub channel: Option<String>,
    /// Shafts to fit (empty: every shaft of the rig).
    pub shafts: Vec<String>,
    /// Revolutions per synchronous average.
    pub revs_per_block: usize,
    /// Calibration of the σ scale.
    pub calibration: CalibrationMethod,
    /// Highest order of the sensitive HI (`None`: the measured content's top).
    pub bandwidth_orders: Option<u32>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            channel: None,
            shafts: Vec::new(),
            revs_per_block: 4,
            calibration: CalibrationMethod::LeaveOneOut,
            bandwidth_orders: None,
        }
    }
}

/// A fitted set, its provenance, and the warnings of the fit (the rig's, how files were read,
/// a bandwidth above the measured content).
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The models (provenance included).
    pub set: ModelSet,
    /// The provenance.
    pub provenance: Provenance,
    /// Questionable but legal inputs, one line each.
    pub warnings: Vec<String>,
}

/// Reads, analyses and fits healthy files, as `gearlab fit` does; `rig_path` is recorded in
/// the provenance; `progress` is called before each file is analysed. A file given twice is
/// refused before any analysis (key `healthy`).
pub fn fit_inputs(
    rig: &Rig,
    rig_path: &Path,
    inputs: &[Input],
    o: &FitOptions,
    mut progress: impl FnMut(&Input),
) -> Result<Fitted> {
    if o.revs_per_block == 0 {
        return Err(Error::Input {
            key: "revs_per_block".into(),
            message: "must be at least 1".into(),
        });
    }
    if inputs.is_empty() {
        return Err(Error::Input {
            key: "healthy files".into(),
            message: "none given".into(),
        });
    }
    let paths: Vec<PathBuf> = inputs.iter().map(|i| i.path.clone()).collect();
    check_distinct(&paths, "healthy")?;
    let shafts = shafts_of(rig, &o.shafts)?;
    let channel = channel_of(rig, o.channel.as_deref())?;
    let mut warnings = rig_warnings(rig, &rig_path.display().to_string());
    let mut spr = BTreeMap::new();
    let mut analysed = Vec::with_capacity(inputs.len());
    for i in inputs {
        progress(i);
        analysed.push(analyse_file(
            &i.path,
            rig,
            &shafts,
            &channel,
            o.revs_per_block,
            &mut spr,
        )?);
    }
    for (i, a) in inputs.iter().zip(&analysed) {
        warnings.extend(notes_of(&i.path, a));
    }
    warnings.extend(check_bandwidth(&analysed, o.bandwidth_orders)?);
    let (set, provenance) = fit_analysed(
        rig,
        rig_path,
        &channel,
        o.revs_per_block,
        inputs,
        &analysed,
        o.bandwidth_orders,
        o.calibration,
    )?;
    warnings.extend(calibration_warnings(&set, o.calibration));
    warnings.extend(small_training_warnings(&set));
    Ok(Fitted {
        set,
        provenance,
        warnings,
    })
}

/// Fewest leave-one-out training blocks for a σ scale with a finite spread: each left-out
/// block's z-scores use a spread of `n − 1` blocks, a Student t with `n − 2` degrees of freedom,
/// whose variance is finite only above 2 (n ≥ 5).
pub const MIN_STABLE_TRAINING_BLOCKS: usize = 5;

/// A warning per shaft and reference whose leave-one-out models were fitted on fewer than
/// [`MIN_STABLE_TRAINING_BLOCKS`] blocks: the fit runs (3 are enough to compute it), but its σ
/// scale is dominated by the spread estimates of 2–3 blocks (a clip of 3 blocks gave every
/// healthy block −0.50 ± 0.05σ and a chipped gear −0.6σ).
pub fn small_training_warnings(set: &health_indicator::ModelSet) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for m in &set.models {
        if m.calibration.method != health_indicator::CalibrationMethod::LeaveOneOut
            || m.n_train >= MIN_STABLE_TRAINING_BLOCKS
        {
            continue;
        }
        let reference = match &m.condition {
            Some(c) => format!("reference `{}` at {:.3} Hz", c.label, c.speed_hz),
            None => "the reference".to_string(),
        };
        let w = format!(
            "shaft {}: {reference}: {} training block(s): each leave-one-out z-score uses the \
             spread of {} block(s), a t distribution with {} degree(s) of freedom and no finite \
             variance, so its σ scale is unreliable below {MIN_STABLE_TRAINING_BLOCKS} blocks; \
             give longer or more healthy files, or fewer revolutions per block",
            m.gear.shaft,
            m.n_train,
            m.n_train.saturating_sub(1),
            m.n_train.saturating_sub(2)
        );
        if !out.contains(&w) {
            out.push(w);
        }
    }
    out
}

/// A warning per reference whose models were calibrated otherwise than asked: a reference of
/// one training file cannot be calibrated leave-one-file-out, and the fit falls back to
/// leave-one-out (recorded in each model, but said nowhere else).
pub fn calibration_warnings(
    set: &health_indicator::ModelSet,
    asked: health_indicator::CalibrationMethod,
) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for m in &set.models {
        if m.calibration.method == asked {
            continue;
        }
        let reference = match &m.condition {
            Some(c) => format!(
                "reference `{}` at {:.3} Hz ({} training file(s))",
                c.label, c.speed_hz, c.n_files
            ),
            None => "the reference".to_string(),
        };
        let w = format!(
            "shaft {}: {reference}: calibrated {} instead of the requested {} (it needs at \
             least 2 training files per reference)",
            m.gear.shaft,
            m.calibration.method.name(),
            asked.name()
        );
        if !out.contains(&w) {
            out.push(w);
        }
    }
    out
}

/// How a file was read (its reader's notes), once per file, prefixed with the path.
pub fn notes_of(path: &Path, analysed: &[(String, ShaftBlocks)]) -> Vec<String> {
    let mut w: Vec<String> = Vec::new();
    for (_, sb) in analysed {
        for n in &sb.notes {
            let line = format!("{}: {n}", path.display());
            if !w.contains(&line) {
                w.push(line);
            }
        }
    }
    w
}

/// Relative margin around the training speeds of a version-1 model (no conditions) within
/// which a file's speed raises no warning.
pub const SPEED_MARGIN: f64 = health_indicator::condition::SPEED_MARGIN;

/// A warning when the file's shaft speed lies outside the training speeds (± [`SPEED_MARGIN`])
/// of a model without operating conditions.
pub fn speed_warning(sb: &ShaftBlocks, shaft: &str, training: Option<[f64; 2]>) -> Option<String> {
    let [lo, hi] = training?;
    let v = sb.speed_hz;
    (v < lo * (1.0 - SPEED_MARGIN) || v > hi * (1.0 + SPEED_MARGIN)).then(|| {
        format!(
            "{}: shaft {shaft} runs at {v:.3} Hz, outside the training speeds {lo:.3}..{hi:.3} Hz \
             (± {:.0} %); its σ values compare against a calibration made at another speed",
            sb.file,
            SPEED_MARGIN * 100.0
        )
    })
}

/// The label of files given without a manifest: the model's only label, else `default`.
pub fn plain_label(set: &ModelSet) -> Result<String> {
    let labels = set.labels();
    match labels.len() {
        0 => Ok(DEFAULT_CONDITION.to_string()),
        1 => Ok(labels[0].clone()),
        _ => Err(Error::Input {
            key: "condition".into(),
            message: format!(
                "the model holds references for conditions {}: give the files' conditions \
                 with a manifest",
                labels.join(", ")
            ),
        }),
    }
}

/// One analysed and diagnosed file.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The input.
    pub input: Input,
    /// Its analysis (per shaft).
    pub analysed: Vec<(String, ShaftBlocks)>,
    /// Its records.
    pub records: FileRecords,
    /// Its diagnosis (with the speed warnings).
    pub diagnosis: FileDiagnosis,
}

impl Scored {
    /// The file's warnings: how it was read (once per file) and its speed warnings.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = notes_of(&self.input.path, &self.analysed);
        w.extend(self.diagnosis.warnings.iter().cloned());
        w
    }
}

/// Analyses (unless `analysed` is given) and diagnoses one file with a fitted set.
pub fn score_file(
    set: &ModelSet,
    prov: &Provenance,
    rig: &Rig,
    input: &Input,
    analysed: Option<&[(String, ShaftBlocks)]>,
) -> Result<Scored> {
    let shafts: Vec<String> = prov.shafts.keys().cloned().collect();
    let analysed = match analysed {
        Some(a) => a.to_vec(),
        None => {
            let mut spr = prov
                .shafts
                .iter()
                .map(|(k, s)| (k.clone(), s.samples_per_rev))
                .collect();
            analyse_file(
                &input.path,
                rig,
                &shafts,
                &prov.channel,
                prov.revs_per_block,
                &mut spr,
            )?
        }
    };
    let bw = prov
        .shafts
        .iter()
        .map(|(k, s)| (k.clone(), s.bandwidth_orders))
        .collect();
    let records = file_records(&input.label, &analysed, rig, &bw)?;
    let mut diagnosis =
        diagnose(set, &records).ctx(|| format!("scoring {}", input.path.display()))?;
    for i in &diagnosis.indicators {
        if !(i.indicator.sigma.is_finite() && i.block_sigmas.iter().all(|v| v.is_finite())) {
            return Err(Error::Input {
                key: format!(
                    "{}: shaft {}{} {} HI",
                    input.path.display(),
                    i.indicator.shaft,
                    i.indicator
                        .teeth
                        .map_or(String::new(), |z| format!(" gear z{z}")),
                    i.indicator.hi
                ),
                message: "the σ is not finite: the model's reference cannot score this file \
                          (check the model's means and spreads)"
                    .into(),
            });
        }
    }
    let name = file_name(&input.path);
    if let Some(t) = prov
        .healthy_files
        .iter()
        .find(|t| file_name(Path::new(t)) == name)
    {
        diagnosis.warnings.push(format!(
            "{}: a training file: the model was trained on a file of this name ({t}); its σ \
             are in-sample, smaller than a new file's, and say nothing about detection",
            input.path.display()
        ));
    }
    if set.labels().is_empty() {
        for (shaft, sb) in &analysed {
            let setup = prov.shafts.get(shaft).and_then(|s| s.training_speed_hz);
            if let Some(w) = speed_warning(sb, shaft, setup) {
                diagnosis.warnings.push(w);
            }
        }
    }
    Ok(Scored {
        input: input.clone(),
        analysed,
        records,
        diagnosis,
    })
}

/// Whether feature `name` is shown per block: every feature with `all`, else all but the
/// segments' spectral energies (each segment keeps its RMS).
pub fn is_shown(name: &str, all: bool) -> bool {
    all || !name.starts_with("seg") || name.ends_with(".rms")
}

/// The features shown per block (every feature with `all`, else all but the segments'
/// spectral energies), with NA4 and NB4 against `baseline` when there is one.
pub fn shown_features(
    f: &Features,
    baseline: Option<&EnsembleBaseline>,
    all: bool,
) -> BTreeMap<String, f64> {
    let mut feats: BTreeMap<String, f64> = f
        .names
        .iter()
        .zip(&f.values)
        .filter(|(n, _)| is_shown(n, all))
        .map(|(n, v)| (n.clone(), *v))
        .collect();
    if let Some(base) = baseline {
        if let Ok(v) = base.na4(f) {
            feats.insert("res.na4".into(), v);
        }
        if let Ok(v) = base.nb4(f) {
            feats.insert("nb.nb4".into(), v);
        }
    }
    feats
}

/// One scored block of one gear (a row of `gearlab score`'s `results`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreRow {
    /// The file, as given.
    pub file: String,
    /// Block index.
    pub block: usize,
    /// Shaft name.
    pub shaft: String,
    /// Gear name (`z<teeth>`).
    pub gear: String,
    /// Teeth of the gear.
    pub teeth: u32,
    /// Traditional HI, σ of the block calibration.
    pub traditional_hi_sigma: Option<f64>,
    /// Sensitive HI, σ of the block calibration.
    pub sensitive_hi_sigma: Option<f64>,
    /// Own-orders HI, σ of the block calibration (absent in version-1 models).
    pub own_hi_sigma: Option<f64>,
    /// Block calibration of those σ.
    pub calibration: Option<String>,
    /// The features shown ([`shown_features`]).
    pub features: BTreeMap<String, f64>,
    /// Mean shaft speed of the file, rev/s.
    pub speed_hz: f64,
}

/// The rows of one scored file, in order shaft, gear, block.
pub fn score_rows(s: &Scored, prov: &Provenance, all_features: bool) -> Vec<ScoreRow> {
    let d = &s.diagnosis;
    let file = s.input.path.display().to_string();
    let mut rows = Vec::new();
    for sr in &s.records.shafts {
        for (z, recs) in &sr.gears {
            let find = |hi: &str| d.gear_indicator(&sr.shaft, *z, hi);
            let (trad, sens, own) = (find("traditional"), find("sensitive"), find("own"));
            let gear = recs
                .first()
                .map(|r| r.gear.gear.clone())
                .unwrap_or_default();
            let baseline = prov.baselines.get(&format!("{}/{gear}", sr.shaft));
            for (b, f) in recs.iter().enumerate() {
                let at = |i: Option<&health_indicator::FileIndicator>| {
                    i.and_then(|i| i.block_sigmas.get(b).copied())
                };
                rows.push(ScoreRow {
                    file: file.clone(),
                    block: b,
                    shaft: sr.shaft.clone(),
                    gear: gear.clone(),
                    teeth: *z,
                    traditional_hi_sigma: at(trad),
                    sensitive_hi_sigma: at(sens),
                    own_hi_sigma: at(own),
                    calibration: trad.or(sens).map(|i| i.block_calibration.clone()),
                    features: shown_features(f, baseline, all_features),
                    speed_hz: sr.speed_hz,
                });
            }
        }
    }
    rows
}

/// Scores files by path with a model set, as `gearlab score FILE…` does (`rig`: read the files
/// with this rig instead of the model's): every file with the model's only label.
pub fn score_paths(
    set: &ModelSet,
    prov: &Provenance,
    files: &[PathBuf],
    rig: Option<&Rig>,
) -> Result<Vec<Scored>> {
    if let Some(r) = rig {
        let shafts: Vec<String> = prov.shafts.keys().cloned().collect();
        check_same_gearbox(&prov.rig, r, &shafts, "the rig given")?;
    }
    let rig = rig.unwrap_or(&prov.rig);
    let label = plain_label(set)?;
    let mut inputs = plain_inputs(files);
    inputs.iter_mut().for_each(|i| i.label.clone_from(&label));
    inputs
        .iter()
        .map(|i| score_file(set, prov, rig, i, None))
        .collect()
}

/// The inputs of `gearlab score`: the manifest's rows (`path,condition`), or the plain files
/// with the model's only label ([`plain_label`]). Exactly one of the two must be given.
pub fn score_inputs(
    set: &ModelSet,
    files: &[PathBuf],
    manifest: Option<&Path>,
) -> Result<Vec<Input>> {
    match (manifest, files.is_empty()) {
        (Some(m), true) => manifest_inputs(m, ManifestNeeds::default()),
        (None, false) => {
            let label = plain_label(set)?;
            let mut v = plain_inputs(files);
            v.iter_mut().for_each(|i| i.label.clone_from(&label));
            Ok(v)
        }
        (Some(_), false) => Err(Error::Input {
            key: "files, manifest".into(),
            message: "give the files or a manifest, not both".into(),
        }),
        (None, true) => Err(Error::Input {
            key: "files".into(),
            message: "none given (give files or a manifest)".into(),
        }),
    }
}

/// Relative tolerance on shaft speed ratios when a rig given for scoring is compared with the
/// model's (ratios are written with about 16 digits, `0.3333333333333333`).
const RATIO_TOL: f64 = 1e-9;

/// Checks that `rig` (given to score files with instead of the rig recorded in the model,
/// `origin` its file) describes the same gearbox for the model's `shafts`: each shaft exists
/// with the same gear teeth, and the same speed ratios (to the tachometer shaft when both rigs
/// put the tachometer on the same shaft, else between the shafts both rigs name). Channels,
/// sampling rate and the tachometer's pulses may differ (another file layout). A wrong ratio
/// would resample every file at the wrong shaft speed and score garbage in σ; every problem is
/// listed before any file is read.
pub fn check_same_gearbox(
    model_rig: &Rig,
    rig: &Rig,
    shafts: &[String],
    origin: &str,
) -> Result<()> {
    let mut problems = Vec::new();
    let near = |a: f64, b: f64| (a - b).abs() <= RATIO_TOL * a.abs().max(b.abs());
    for s in shafts {
        let Some(m) = model_rig.shafts.get(s) else {
            continue;
        };
        let Some(r) = rig.shafts.get(s) else {
            problems.push(Problem::new(
                format!("shafts.{s}"),
                "missing: the model was fitted on this shaft",
            ));
            continue;
        };
        if m.gear_teeth != r.gear_teeth {
            problems.push(Problem::new(
                format!("shafts.{s}.gear_teeth"),
                format!("{:?}, the model's rig has {:?}", r.gear_teeth, m.gear_teeth),
            ));
        }
        if model_rig.tach.shaft == rig.tach.shaft && !near(m.ratio_to_tach, r.ratio_to_tach) {
            problems.push(Problem::new(
                format!("shafts.{s}.ratio_to_tach"),
                format!(
                    "{}, the model's rig has {} (tachometer on shaft {} in both)",
                    r.ratio_to_tach, m.ratio_to_tach, rig.tach.shaft
                ),
            ));
        }
    }
    if model_rig.tach.shaft != rig.tach.shaft {
        // speeds relative to one shaft both rigs name: the model's tachometer shaft if the
        // given rig has it, else the first in common
        let mut common: Vec<&String> = model_rig
            .shafts
            .keys()
            .filter(|k| rig.shafts.contains_key(*k))
            .collect();
        if let Some(t) = common.iter().position(|k| **k == model_rig.tach.shaft) {
            common.swap(0, t);
        }
        if let Some((base, rest)) = common.split_first() {
            let mb = model_rig.shafts[*base].ratio_to_tach;
            let rb = rig.shafts[*base].ratio_to_tach;
            for s in rest {
                let m = model_rig.shafts[*s].ratio_to_tach / mb;
                let r = rig.shafts[*s].ratio_to_tach / rb;
                if !near(m, r) {
                    problems.push(Problem::new(
                        format!("shafts.{s}.ratio_to_tach"),
                        format!(
                            "gives shaft {s} {r} times the speed of shaft {base}, the model's \
                             rig {m} times"
                        ),
                    ));
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Error::Config {
            origin: format!("{origin} (the rig to score with, against the model's rig)"),
            problems,
        })
    }
}

/// One channel's scored files ([`score_channels`]).
#[derive(Debug, Clone)]
pub struct ChannelScores {
    /// The channel the model was fitted on.
    pub channel: String,
    /// Its provenance.
    pub provenance: Provenance,
    /// One scored file per input, in input order.
    pub scored: Vec<Scored>,
    /// The rig's warnings for this model (`rig_warnings`).
    pub rig_warnings: Vec<String>,
}

/// Scores every input with each model (one per channel, as `gearlab score --model A --model
/// B`): each channel on its own, with `rig` or the rig recorded in its model. A second model
/// of one channel is refused (key `models`) before any file is read; `progress` is called
/// before each file and channel.
pub fn score_channels(
    models: &[(&ModelSet, &Provenance)],
    rig: Option<(&Rig, &str)>,
    inputs: &[Input],
    mut progress: impl FnMut(&Input, &str),
) -> Result<Vec<ChannelScores>> {
    if models.is_empty() {
        return Err(Error::Input {
            key: "models".into(),
            message: "none given".into(),
        });
    }
    for (k, (_, p)) in models.iter().enumerate() {
        if models[..k].iter().any(|(_, q)| q.channel == p.channel) {
            return Err(Error::Input {
                key: "models".into(),
                message: format!(
                    "model {} is a second model of channel {} (give one model per channel)",
                    k + 1,
                    p.channel
                ),
            });
        }
    }
    // One verdict per recording compares the channels indicator by indicator: every model
    // must cover the same shafts and gears (checked before any file is read).
    let covered = |set: &ModelSet| {
        let mut g: Vec<String> = set
            .gears()
            .iter()
            .map(|g| format!("{}/{}", g.shaft, g.gear))
            .collect();
        g.sort();
        g.dedup();
        g
    };
    let first = covered(models[0].0);
    for (k, (set, p)) in models.iter().enumerate().skip(1) {
        let this = covered(set);
        if this != first {
            return Err(Error::Input {
                key: "models".into(),
                message: format!(
                    "model {} (channel {}) covers {}, model 1 (channel {}) covers {}: one \
                     verdict per recording needs the same shafts and gears on every channel \
                     (fit each channel with the same --shaft)",
                    k + 1,
                    p.channel,
                    this.join(", "),
                    models[0].1.channel,
                    first.join(", ")
                ),
            });
        }
    }
    for (k, (set, p)) in models.iter().enumerate() {
        check_model_labels(inputs, set).map_err(|e| match e {
            Error::Input { message, .. } => Error::Input {
                key: format!("model {} (channel {})", k + 1, p.channel),
                message,
            },
            other => other,
        })?;
        if let Some((r, o)) = rig {
            let shafts: Vec<String> = p.shafts.keys().cloned().collect();
            check_same_gearbox(&p.rig, r, &shafts, o)?;
        }
    }
    let mut out = Vec::with_capacity(models.len());
    for (set, prov) in models {
        let (rig, origin) = match rig {
            Some((r, o)) => (r, o.to_string()),
            None => (
                &prov.rig,
                format!("{} (recorded in the model)", prov.rig_path),
            ),
        };
        let mut scored = Vec::with_capacity(inputs.len());
        for i in inputs {
            progress(i, &prov.channel);
            scored.push(score_file(set, prov, rig, i, None)?);
        }
        out.push(ChannelScores {
            channel: prov.channel.clone(),
            provenance: (*prov).clone(),
            scored,
            rig_warnings: rig_warnings(rig, &origin),
        });
    }
    Ok(out)
}

/// One verdict per input from every channel's diagnosis ([`health_indicator::diagnose_recording`],
/// `docs/detector.md` §10), in input order; each verdict's file is the input's path.
pub fn recording_verdicts(
    channels: &[ChannelScores],
    inputs: &[Input],
) -> Result<Vec<health_indicator::RecordingLocalisation>> {
    inputs
        .iter()
        .enumerate()
        .map(|(k, input)| {
            let diag: Vec<(String, &FileDiagnosis)> = channels
                .iter()
                .filter_map(|c| c.scored.get(k).map(|s| (c.channel.clone(), &s.diagnosis)))
                .collect();
            let file = input.path.display().to_string();
            Ok(health_indicator::diagnose_recording(&file, &diag)?)
        })
        .collect()
}

/// Rows, indicators and localisation of scored files, as `gearlab score --json` prints them
/// (`results`, `indicators`, `localisation`, `warnings`, `false_alarm_rate`), and as text.
pub fn score_report(
    scored: &[Scored],
    prov: &Provenance,
    all_features: bool,
) -> (serde_json::Value, String) {
    let mut rows = Vec::new();
    let mut indicators = Vec::new();
    let mut localisation = Vec::new();
    let mut warnings = Vec::new();
    let mut text =
        String::from("file                           block shaft    gear   trad σ    sens σ\n");
    for s in scored {
        let d = &s.diagnosis;
        let file = s.input.path.display().to_string();
        for r in score_rows(s, prov, all_features) {
            rows.push(serde_json::json!({
                "file": r.file, "block": r.block, "shaft": r.shaft, "gear": r.gear,
                "teeth": r.teeth, "traditional_hi_sigma": r.traditional_hi_sigma,
                "sensitive_hi_sigma": r.sensitive_hi_sigma, "own_hi_sigma": r.own_hi_sigma,
                "calibration": r.calibration, "features": r.features,
            }));
            text.push_str(&format!(
                "{:30} {:5} {:8} {:5} {:8.2}  {:8.2}\n",
                s.records.file,
                r.block,
                r.shaft,
                r.gear,
                r.traditional_hi_sigma.unwrap_or(f64::NAN),
                r.sensitive_hi_sigma.unwrap_or(f64::NAN)
            ));
        }
        for sr in &s.records.shafts {
            for (z, recs) in &sr.gears {
                let find = |hi: &str| d.gear_indicator(&sr.shaft, *z, hi);
                let gear = recs
                    .first()
                    .map(|r| r.gear.gear.clone())
                    .unwrap_or_default();
                let mut entry =
                    serde_json::json!({"file": file, "shaft": sr.shaft, "gear": gear, "teeth": z});
                for i in ["traditional", "sensitive", "own", "images"]
                    .into_iter()
                    .filter_map(find)
                {
                    entry[i.indicator.hi.as_str()] = serde_json::json!({
                        "sigma": i.indicator.sigma, "calibration": i.calibration,
                        "n_training_files": i.n_training_files,
                        "reference_speed_hz": i.reference_speed_hz,
                    });
                }
                indicators.push(entry);
            }
            if let Some(i) = d
                .indicators
                .iter()
                .find(|i| i.indicator.shaft == sr.shaft && i.indicator.hi == "shaft_orders")
            {
                indicators.push(serde_json::json!({
                    "file": file, "shaft": sr.shaft, "gear": "shaft_orders",
                    "shaft_orders": {
                        "sigma": i.indicator.sigma, "calibration": i.calibration,
                        "n_training_files": i.n_training_files,
                        "reference_speed_hz": i.reference_speed_hz,
                    }
                }));
            }
        }
        let l = &d.localisation;
        let mut lj = localisation_json(l, &s.input.label);
        lj["file"] = serde_json::json!(file);
        localisation.push(lj);
        let named = match (&l.shaft, l.teeth) {
            (Some(sh), Some(z)) => format!(" {sh}/{z}"),
            _ => String::new(),
        };
        let also = if l.other_anomalies.is_empty() {
            String::new()
        } else {
            let list: Vec<String> = l
                .other_anomalies
                .iter()
                .map(|i| match i.teeth {
                    Some(z) => format!("{}/{z} {} {:.1}σ", i.shaft, i.hi, i.sigma),
                    None => format!("{} {} {:.1}σ", i.shaft, i.hi, i.sigma),
                })
                .collect();
            format!("; other anomalies: {}", list.join(", "))
        };
        text.push_str(&format!(
            "{}: alarm {} kind {}{named} (largest {:.2}σ; gear evidence {}; other {:.2}σ{also})\n",
            s.records.file,
            l.alarm,
            l.kind.name(),
            l.sigma,
            l.gear_sigma.map_or("-".into(), |g| format!("{g:.2}σ")),
            l.other_sigma
        ));
        warnings.extend(s.warnings());
    }
    (
        serde_json::json!({
            "results": rows, "indicators": indicators, "localisation": localisation,
            "warnings": warnings, "false_alarm_rate": health_indicator::FALSE_ALARM_RATE,
        }),
        text,
    )
}

/// The JSON of one localisation, as `gearlab score --json` prints it in `localisation`.
pub fn localisation_json(l: &health_indicator::Localisation, condition: &str) -> serde_json::Value {
    serde_json::json!({
        "file": l.file, "alarm": l.alarm, "kind": l.kind.name(), "shaft": l.shaft,
        "teeth": l.teeth, "sigma": l.sigma, "threshold": l.threshold,
        "gear_sigma": l.gear_sigma, "other_sigma": l.other_sigma,
        "evidence_ratio": l.evidence_ratio,
        "other_anomalies": l.other_anomalies.iter().map(|i| serde_json::json!({
            "shaft": i.shaft, "teeth": i.teeth, "hi": i.hi, "sigma": i.sigma,
        })).collect::<Vec<_>>(),
        "candidate_shaft": l.candidate.as_ref().map(|c| c.0.clone()),
        "candidate_teeth": l.candidate.as_ref().map(|c| c.1),
        "condition": condition,
    })
}

/// The JSON of one per-recording verdict: the verdict's localisation, the deciding channel
/// and every channel's localisation under the recording's threshold.
pub fn recording_json(
    r: &health_indicator::RecordingLocalisation,
    condition: &str,
) -> serde_json::Value {
    let mut j = localisation_json(&r.verdict, condition);
    j["deciding_channel"] = serde_json::json!(r.channel);
    j["channels"] = serde_json::json!(
        r.channels
            .iter()
            .map(|c| {
                let mut cj = localisation_json(&c.localisation, condition);
                cj["channel"] = serde_json::json!(c.channel);
                cj
            })
            .collect::<Vec<_>>()
    );
    j
}

/// Largest magnitude of a model statistic (feature means and spreads, calibration means and
/// spreads) that a fit of measured data can give, and its inverse the smallest spread. A
/// statistic beyond it cannot come from a training set of float64 samples in SI units, and the
/// z-score of a measured value against it overflows when squared (|z| > 1.3e154).
pub const MODEL_STAT_LIMIT: f64 = 1e100;

fn stat_problem(value: f64, spread: bool) -> Option<String> {
    let lim = MODEL_STAT_LIMIT;
    if !value.is_finite() {
        return Some(format!("{value} is not finite"));
    }
    if spread && !(1.0 / lim..=lim).contains(&value) {
        return Some(format!(
            "{value:e} lies outside [{:e}, {lim:e}]: no measured training set gives it, and \
             scoring against it overflows",
            1.0 / lim
        ));
    }
    if !spread && value.abs() > lim {
        return Some(format!(
            "{value:e} exceeds {lim:e} in magnitude: no measured training set gives it, and \
             scoring against it overflows"
        ));
    }
    None
}

/// Checks that every model of `set` can give finite HIs: each feature's training mean and
/// spread, and the block and file calibrations, within [`MODEL_STAT_LIMIT`]. Every problem is
/// listed with its model (index, gear, HI), field and feature.
pub fn check_model(set: &ModelSet, origin: &str) -> Result<()> {
    let mut problems = Vec::new();
    for (k, m) in set.models.iter().enumerate() {
        let who = format!(
            "models[{k}] ({}/{}, {} HI)",
            m.gear.shaft,
            m.gear.gear,
            m.hi.name()
        );
        for (field, values, spread) in [("mean", &m.mean, false), ("std", &m.std, true)] {
            for (j, v) in values.iter().enumerate() {
                if let Some(msg) = stat_problem(*v, spread) {
                    let name = m.layout.names.get(j).map_or("?", String::as_str);
                    problems.push(Problem::new(format!("{who}.{field}[{j}] (`{name}`)"), msg));
                }
            }
        }
        let cals = [
            ("calibration", Some((m.calibration.mean, m.calibration.std))),
            (
                "file_calibration",
                m.file_calibration.as_ref().map(|c| (c.mean, c.std)),
            ),
        ];
        for (field, c) in cals {
            let Some((mean, std)) = c else { continue };
            if let Some(msg) = stat_problem(mean, false) {
                problems.push(Problem::new(format!("{who}.{field}.mean"), msg));
            }
            if let Some(msg) = stat_problem(std, true) {
                problems.push(Problem::new(format!("{who}.{field}.std"), msg));
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Error::Config {
            origin: origin.to_string(),
            problems,
        })
    }
}

/// Checks a bandwidth asked for against the analysed files: at least 1 and at most the SA's
/// highest order on every shaft (half the samples per revolution, less one). Returns a warning
/// per shaft where it exceeds the measured content's top order (the anti-alias cut-off or the
/// Nyquist frequency over the shaft speed), whose energies are then noise or filter roll-off.
pub fn check_bandwidth(
    analysed: &[Vec<(String, ShaftBlocks)>],
    bandwidth_orders: Option<u32>,
) -> Result<Vec<String>> {
    let Some(b) = bandwidth_orders else {
        return Ok(Vec::new());
    };
    if b == 0 {
        return Err(Error::Input {
            key: "bandwidth_orders".into(),
            message: "must be at least 1 order".into(),
        });
    }
    let mut warnings = Vec::new();
    let mut highest: BTreeMap<&str, (u32, u32)> = BTreeMap::new();
    for a in analysed {
        for (shaft, sb) in a {
            let nyq = (sb.samples_per_rev / 2).saturating_sub(1) as u32;
            let e = highest.entry(shaft).or_insert((nyq, sb.top_order));
            e.0 = e.0.min(nyq);
            e.1 = e.1.min(sb.top_order);
        }
    }
    for (shaft, (nyq, top)) in highest {
        if b > nyq {
            return Err(Error::Input {
                key: "bandwidth_orders".into(),
                message: format!(
                    "{b} orders exceeds the highest order of the synchronous average on shaft \
                     {shaft} ({nyq}, half its samples per revolution less one)"
                ),
            });
        }
        if b > top {
            warnings.push(format!(
                "bandwidth_orders {b} exceeds the measured content of shaft {shaft} (top order \
                 {top}: anti-alias cut-off or Nyquist over the shaft speed); the orders above are \
                 noise or filter roll-off"
            ));
        }
    }
    Ok(warnings)
}

/// Refuses a file given twice among `files` (same path, or two paths to one file), naming it;
/// `key` names the argument (`healthy`).
pub fn check_distinct(files: &[PathBuf], key: &str) -> Result<()> {
    let id = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let ids: Vec<PathBuf> = files.iter().map(|p| id(p)).collect();
    for (i, a) in ids.iter().enumerate() {
        if let Some(j) = ids[..i].iter().position(|b| b == a) {
            return Err(Error::Input {
                key: key.to_string(),
                message: format!(
                    "{} is given twice (as file {} and {}); each training file counts once",
                    files[i].display(),
                    j + 1,
                    i + 1
                ),
            });
        }
    }
    Ok(())
}

/// Refuses healthy files that run at more than one speed (speed groups of
/// [`health_indicator::condition::speed_groups`], a gap above 10 %) when they are pooled into
/// one healthy reference, as a block-level evaluation without a manifest does: a reference of
/// mixed speeds makes a healthy file at either speed look faulty and a faulty one healthy.
/// `shaft` names the shaft whose speeds are compared.
pub fn check_one_speed(healthy: &[ShaftBlocks], shaft: &str) -> Result<()> {
    let speeds: Vec<f64> = healthy.iter().map(|sb| sb.speed_hz).collect();
    let groups = health_indicator::condition::speed_groups(&speeds);
    let n = groups.iter().copied().max().map_or(0, |m| m + 1);
    if n < 2 {
        return Ok(());
    }
    let listed = (0..n)
        .map(|g| {
            let files: Vec<String> = healthy
                .iter()
                .zip(&groups)
                .filter(|(_, k)| **k == g)
                .map(|(sb, _)| format!("{} ({:.3} Hz)", sb.file, sb.speed_hz))
                .collect();
            files.join(", ")
        })
        .collect::<Vec<_>>()
        .join("; ");
    Err(Error::Input {
        key: "healthy".into(),
        message: format!(
            "the healthy files run at {n} speeds of shaft {shaft} ({listed}): one healthy \
             reference of mixed speeds makes a healthy file look faulty and a faulty one \
             healthy; evaluate one speed at a time, or give a manifest (one reference per \
             condition and speed)"
        ),
    })
}

/// Warnings for labelled files whose shaft speed lies outside the healthy files' speeds
/// (± [`SPEED_MARGIN`]): their σ compare against a reference made at another speed.
pub fn state_speed_warnings(
    healthy: &[ShaftBlocks],
    states: &[(String, Vec<ShaftBlocks>)],
    shaft: &str,
) -> Vec<String> {
    let lo = healthy
        .iter()
        .map(|s| s.speed_hz)
        .fold(f64::INFINITY, f64::min);
    let hi = healthy.iter().map(|s| s.speed_hz).fold(0.0, f64::max);
    if !(lo.is_finite() && hi > 0.0) {
        return Vec::new();
    }
    states
        .iter()
        .flat_map(|(name, v)| {
            v.iter().filter_map(move |sb| {
                speed_warning(sb, shaft, Some([lo, hi])).map(|w| format!("state {name}: {w}"))
            })
        })
        .collect()
}

/// Refuses a file-level evaluation whose split holds no healthy test file (`train`: the
/// indices of the training files in `inputs`): the false-alarm rate and the AUC are measured
/// on held-out healthy files, and without one the evaluation failed only after every file was
/// analysed, as `0 records, need at least 1`.
pub fn check_held_out_healthy(inputs: &[Input], train: &[usize]) -> Result<()> {
    let healthy = |i: &Input| i.state.as_deref() == Some("healthy");
    let held_out = (0..inputs.len()).any(|k| !train.contains(&k) && healthy(&inputs[k]));
    if held_out {
        return Ok(());
    }
    let has_roles = inputs.iter().any(|i| i.role.is_some());
    Err(Error::Input {
        key: "manifest".into(),
        message: format!(
            "no held-out healthy file: {} of {} healthy row(s) train the model{}; the \
             false-alarm rate and the AUC need at least one healthy test file",
            train.iter().filter(|&&k| healthy(&inputs[k])).count(),
            inputs.iter().filter(|i| healthy(i)).count(),
            if has_roles {
                " (split = train): mark at least one healthy row split = test"
            } else {
                ""
            }
        ),
    })
}

/// Refuses test files whose condition label no training file has (`train`: the indices of
/// the training files in `inputs`): such a file has no healthy reference to be scored
/// against, and the evaluation failed on it only after every file was analysed.
pub fn check_test_labels(inputs: &[Input], train: &[usize]) -> Result<()> {
    let mut known: Vec<&str> = train.iter().map(|&k| inputs[k].label.as_str()).collect();
    known.sort_unstable();
    known.dedup();
    let orphans: Vec<&Input> = (0..inputs.len())
        .filter(|k| !train.contains(k))
        .map(|k| &inputs[k])
        .filter(|i| !known.contains(&i.label.as_str()))
        .collect();
    match orphans.first() {
        None => Ok(()),
        Some(first) => Err(Error::Input {
            key: "manifest".into(),
            message: format!(
                "{} test file(s) have a condition no training file has, first {} (condition \
                 `{}`; the training files have {}): each test file is scored against the \
                 healthy reference of its own condition",
                orphans.len(),
                first.path.display(),
                first.label,
                quoted_labels(known.iter().map(|l| l.as_ref()))
            ),
        }),
    }
}

/// Condition labels as "`High`, `Low`".
fn quoted_labels<'a>(labels: impl Iterator<Item = &'a str>) -> String {
    labels
        .map(|l| format!("`{l}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Refuses files to score whose condition label the model has no reference for, before any
/// is read (a model without conditions takes every label). Each used to fail when its turn
/// came, after the files before it were analysed.
pub fn check_model_labels(inputs: &[Input], set: &health_indicator::ModelSet) -> Result<()> {
    let known = set.labels();
    if known.is_empty() {
        return Ok(());
    }
    let orphans: Vec<&Input> = inputs
        .iter()
        .filter(|i| !known.contains(&i.label))
        .collect();
    match orphans.first() {
        None => Ok(()),
        Some(first) => Err(Error::Input {
            key: "manifest".into(),
            message: format!(
                "{} file(s) have a condition the model has no healthy reference for, first {} \
                 (condition `{}`; the model has {})",
                orphans.len(),
                first.path.display(),
                first.label,
                quoted_labels(known.iter().map(|l| l.as_ref()))
            ),
        }),
    }
}

/// Refuses labelled states that repeat a name, and files given in two roles (healthy and a
/// state, or two states): a record cannot be both. `states`: (name, files) as given.
pub fn check_states(healthy: &[PathBuf], states: &[(String, Vec<PathBuf>)]) -> Result<()> {
    let id = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    for (i, (name, _)) in states.iter().enumerate() {
        if states[..i].iter().any(|(n, _)| n == name) {
            return Err(Error::Input {
                key: "state".into(),
                message: format!(
                    "state {name:?} is given twice: give its files once, comma-separated"
                ),
            });
        }
    }
    let healthy_ids: Vec<PathBuf> = healthy.iter().map(|p| id(p)).collect();
    let mut seen: Vec<(PathBuf, &str)> = Vec::new();
    for (name, files) in states {
        for f in files {
            let fid = id(f);
            if healthy_ids.contains(&fid) {
                return Err(Error::Input {
                    key: "state".into(),
                    message: format!(
                        "{name}: {} is also a healthy training file (--healthy); a record cannot \
                         be both",
                        f.display()
                    ),
                });
            }
            if let Some((_, other)) = seen.iter().find(|(s, _)| *s == fid) {
                return Err(Error::Input {
                    key: "state".into(),
                    message: format!(
                        "{} is given for both state {other:?} and state {name:?}",
                        f.display()
                    ),
                });
            }
            seen.push((fid, name));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_names_are_the_cli_ones() {
        // Reference: the names of `gearlab fit --calibration`.
        assert_eq!(
            calibration("leave-one-file-out").unwrap(),
            CalibrationMethod::LeaveOneGroupOut
        );
        assert_eq!(
            calibration("in-sample").unwrap(),
            CalibrationMethod::InSample
        );
        assert!(calibration("loo").is_err());
        assert_eq!(gear_name(24), "z24");
    }
}

//! The campaign's evaluation, streamed: for each variant and speed, the features of every SA
//! block, both HIs fitted on the healthy training records with a record-level split (blocks of
//! one record never sit on both sides) and leave-one-out calibration, and every state scored
//! in σ. Case results are read from disk one at a time and per-block features are written to
//! `features.csv` as they are computed, so memory does not grow with the number of faulty
//! records; AUC is computed by sorting.

use std::path::Path;

use std::collections::BTreeMap;

use health_indicator::eval::split_groups;
use health_indicator::{
    FeatureSetHi, Features, GearRef, HealthIndicator, SensitiveHi, TraditionalHi,
};
use mesh_stiffness::MeshModel;
use serde::Serialize;

use super::config::Resolved;
use super::fit::StreamingFit;
use super::plan::{Case, Plan, fmt_speed};
use super::store::{self, CaseResult};
use crate::error::{Error, Result, ResultExt};
use crate::write::OutDir;

/// One HI's figures for one state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HiRow {
    /// Median standardised HI, σ.
    pub median_sigma: f64,
    /// Mean standardised HI, σ.
    pub mean_sigma: f64,
    /// Spread (sample standard deviation) of the standardised HI, σ.
    pub std_sigma: f64,
    /// ROC AUC against the healthy test blocks (None for the healthy row).
    pub auc: Option<f64>,
    /// Fraction of blocks above 3σ.
    pub detect_3sigma: f64,
    /// Fraction of blocks above 6σ.
    pub detect_6sigma: f64,
}

impl HiRow {
    /// Summary of `sigmas`, with the AUC against `healthy` (sorted ascending) when given.
    pub fn of(sigmas: &[f64], healthy_sorted: Option<&[f64]>) -> Self {
        let n = sigmas.len().max(1) as f64;
        let mean = sigmas.iter().sum::<f64>() / n;
        let std = if sigmas.len() > 1 {
            (sigmas.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Self {
            median_sigma: median(sigmas),
            mean_sigma: mean,
            std_sigma: std,
            auc: healthy_sorted.map(|h| auc_sorted(h, sigmas)),
            detect_3sigma: sigmas.iter().filter(|v| **v > 3.0).count() as f64 / n,
            detect_6sigma: sigmas.iter().filter(|v| **v > 6.0).count() as f64 / n,
        }
    }
}

pub use health_indicator::eval::median;

/// ROC AUC of `faulty` against `healthy_sorted` (ascending) by the Mann–Whitney statistic,
/// `(1/(n_h n_f)) Σ_j (#{h < f_j} + ½ #{h = f_j})`, with two binary searches per faulty value:
/// O((n_h + n_f) log n_h) instead of the pairwise O(n_h n_f).
pub fn auc_sorted(healthy_sorted: &[f64], faulty: &[f64]) -> f64 {
    if healthy_sorted.is_empty() || faulty.is_empty() {
        return f64::NAN;
    }
    let mut s = 0.0;
    for f in faulty {
        let below = healthy_sorted.partition_point(|h| h < f);
        let not_above = healthy_sorted.partition_point(|h| h <= f);
        s += below as f64 + 0.5 * (not_above - below) as f64;
    }
    s / (healthy_sorted.len() * faulty.len()) as f64
}

/// One row of the evaluation table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Variant label (`base` without sweeps).
    pub variant: String,
    /// Input speed, rev/s.
    pub speed_rps: f64,
    /// Health state (`healthy` = the healthy test records).
    pub state: String,
    /// Blocks scored.
    pub blocks: usize,
    /// Mean GMS of the state, N/m.
    pub gms_mean_n_per_m: f64,
    /// Mean RMS of the difference signal, g.
    pub diff_rms: f64,
    /// Mean kurtosis of the difference signal.
    pub diff_kurtosis: f64,
    /// Traditional HI.
    pub traditional: HiRow,
    /// Sensitive HI.
    pub sensitive: HiRow,
    /// The campaign's further detectors (`detectors = ["diff.fm4", …]`), by name.
    #[serde(flatten)]
    pub extra: BTreeMap<String, HiRow>,
}

/// What the figures of one (variant, speed) group need, per state.
#[derive(Debug, Clone)]
pub struct StateData {
    /// State name.
    pub state: String,
    /// GMS over one gear revolution (16 points per mesh cycle), N/m.
    pub gms_curve: Vec<f64>,
    /// First SA block of the first record.
    pub first_sa: Option<Vec<f64>>,
    /// The GMS of the same record order-tracked like the SA (the same angle frame as
    /// `first_sa`), N/m; `None` for cases stored without it.
    pub first_gms_sa: Option<Vec<f64>>,
    /// Where the damaged tooth (tooth 0, whose engagement starts mesh cycle 0 of `gms_curve`)
    /// enters in the frame of `first_sa`, as a fraction of a gear revolution in [0, 1): the
    /// circular shift that best aligns `gms_curve` with `first_gms_sa` (least squares).
    /// `None` without `first_gms_sa`. For the healthy state the teeth are identical, so it is
    /// only defined to within one mesh cycle.
    pub damaged_tooth_rev: Option<f64>,
    /// Mean amplitude spectrum of the SA blocks, orders 0..=max_order.
    pub mean_spectrum: Vec<f64>,
    /// Difference-signal RMS per block.
    pub diff_rms: Vec<f64>,
    /// Difference-signal kurtosis per block.
    pub diff_kurtosis: Vec<f64>,
    /// Traditional HI in σ per block (healthy: the test blocks).
    pub traditional_sigma: Vec<f64>,
    /// Sensitive HI in σ per block (healthy: the test blocks).
    pub sensitive_sigma: Vec<f64>,
    /// Further detectors' σ per block, by name.
    pub extra_sigma: BTreeMap<String, Vec<f64>>,
}

/// One (variant, speed) group's evaluation.
#[derive(Debug, Clone)]
pub struct Group {
    /// Variant label.
    pub label: String,
    /// Variant index.
    pub variant: usize,
    /// Input speed, rev/s.
    pub speed_rps: f64,
    /// Teeth of the gear (output) and pinion.
    pub teeth: (u32, u32),
    /// Sample rate of the records, Hz.
    pub fs_hz: f64,
    /// Nominal gear speed, Hz.
    pub nominal_gear_hz: f64,
    /// Highest order of `mean_spectrum`.
    pub max_order: usize,
    /// Rows, the healthy test set first.
    pub rows: Vec<Row>,
    /// Per-state data for figures, in the order of `rows`.
    pub states: Vec<StateData>,
    /// Training records and blocks behind the fit.
    pub n_train_blocks: usize,
    /// Samples per gear revolution of the SAs.
    pub samples_per_rev: usize,
}

/// The evaluation of a whole campaign.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Every group.
    pub groups: Vec<Group>,
    /// Calibration of the σ values.
    pub calibration: String,
}

impl Evaluation {
    /// Every row of every group.
    pub fn rows(&self) -> Vec<Row> {
        self.groups.iter().flat_map(|g| g.rows.clone()).collect()
    }
}

/// The detectors of a campaign: the traditional and sensitive HIs always (the paper's
/// comparison), then each further name of `detectors` as a single-feature detector
/// ([`FeatureSetHi`] over that one feature).
pub fn detectors(names: &[String]) -> Vec<(String, Box<dyn HealthIndicator>)> {
    let mut out: Vec<(String, Box<dyn HealthIndicator>)> = vec![
        ("traditional".into(), Box::new(TraditionalHi)),
        ("sensitive".into(), Box::new(SensitiveHi::default())),
    ];
    for n in names {
        if out.iter().any(|(o, _)| o == n) {
            continue;
        }
        out.push((
            n.clone(),
            Box::new(FeatureSetHi {
                names: vec![n.clone()],
            }),
        ));
    }
    out
}

/// Features of one SA block, (record, block, features).
type Block = (usize, usize, Features);

struct Ctx<'a> {
    r: &'a Resolved,
    dir: &'a Path,
    plan: Plan<'a>,
}

impl Ctx<'_> {
    fn cases(&self, variant: usize, speed_i: usize, state_i: usize) -> Vec<Case> {
        // Cases of one (variant, speed, state) are contiguous in the plan.
        let per_state = self.plan.records_per_state();
        let per_speed: usize = per_state.iter().sum();
        let n_speeds = self.r.config.campaign.speeds_rps.len();
        let start = variant * per_speed * n_speeds
            + speed_i * per_speed
            + per_state[..state_i].iter().sum::<usize>();
        (start..start + per_state[state_i])
            .filter_map(|i| self.plan.case(i))
            .collect()
    }

    /// The case's JSON only (scalars, block counts; no arrays, nothing verified beyond the
    /// hash): enough to plan the passes over the healthy records.
    fn read_meta(&self, case: &Case) -> Result<CaseResult> {
        let path = self.dir.join("cases").join(format!("{}.json", case.key()));
        let meta = store::read_meta(&path)?;
        if meta.hash != case.hash {
            return Err(Error::Store {
                path,
                message: "belongs to another config (hash differs)".into(),
            });
        }
        Ok(meta)
    }

    fn read(&self, case: &Case) -> Result<CaseResult> {
        match store::find(self.dir, case) {
            store::Found::Current(r) => Ok(*r),
            store::Found::Absent => Err(Error::Store {
                path: self.dir.join("cases").join(format!("{}.json", case.key())),
                message: "missing".into(),
            }),
            store::Found::Stale => Err(Error::Store {
                path: self.dir.join("cases").join(format!("{}.json", case.key())),
                message: "belongs to another config (hash differs)".into(),
            }),
            store::Found::Corrupt(e) => Err(e),
        }
    }
}

fn features_of(
    rec: &CaseResult,
    gear: &GearRef,
    fs: f64,
    nominal_gear_hz: f64,
) -> Result<Vec<Block>> {
    let zg = gear.teeth;
    rec.sa
        .iter()
        .enumerate()
        .map(|(b, sa)| {
            let params = crate::signal::feature_params(fs, nominal_gear_hz, sa.len());
            Features::compute(sa, gear, &[zg], &params)
                .map(|f| (rec.record, b, f))
                .ctx(|| format!("{}: block {b}", rec.key))
        })
        .collect()
}

/// Records read and featurised per parallel chunk: the evaluation holds at most this many
/// records at once, whatever the campaign's size.
const CHUNK: usize = 32;

/// Reads the records of `cases` and computes their block features, in parallel chunks of
/// [`CHUNK`], and hands each to `f` in the order of `cases` (so every sum is taken in the same
/// order as one record at a time, and the memory stays one chunk). The first error in that
/// order is returned.
fn for_each_record(
    ctx: &Ctx<'_>,
    cases: &[&Case],
    (gear, fs, nominal_gear_hz): (&GearRef, f64, f64),
    mut f: impl FnMut(usize, CaseResult, Vec<Block>) -> Result<()>,
) -> Result<()> {
    use rayon::prelude::*;
    for (ci, chunk) in cases.chunks(CHUNK).enumerate() {
        let done: Vec<Result<(CaseResult, Vec<Block>)>> = chunk
            .par_iter()
            .map(|case| {
                let rec = ctx.read(case)?;
                let blocks = features_of(&rec, gear, fs, nominal_gear_hz)?;
                Ok((rec, blocks))
            })
            .collect();
        for (k, r) in done.into_iter().enumerate() {
            let (rec, blocks) = r?;
            f(ci * CHUNK + k, rec, blocks)?;
        }
    }
    Ok(())
}

/// Raw HI of `f` under the standardisation of `fit` (before its calibration).
fn raw(hi: &dyn HealthIndicator, fit: &StreamingFit, f: &Features) -> Result<f64> {
    Ok(hi.raw(fit.standardised()?, f)?)
}

/// HI of `f` in σ of the calibrated `fit`.
fn sigma(hi: &dyn HealthIndicator, fit: &StreamingFit, f: &Features) -> Result<f64> {
    Ok(hi.score(fit.model()?, f)?)
}

/// Streams the evaluation of every group of the campaign stored in `dir`, writing
/// `features.csv` into `out`. Every case must be present and intact.
pub fn evaluate(r: &Resolved, dir: &Path, out: &OutDir) -> Result<Evaluation> {
    let ctx = Ctx {
        r,
        dir,
        plan: Plan::new(r),
    };
    let mut csv = csv::Writer::from_writer(out.stream("features.csv")?);
    let mut manifest = Manifest {
        w: csv::Writer::from_writer(out.stream("manifest.csv")?),
        header: None,
        columns: feature_columns(&ctx)?,
    };
    let mut header_written = false;
    let mut groups = Vec::new();
    for v in &r.variants {
        for (si, &speed) in r.config.campaign.speeds_rps.iter().enumerate() {
            groups.push(evaluate_group(
                &ctx,
                v.index,
                si,
                speed,
                &mut csv,
                &mut header_written,
                &mut manifest,
            )?);
        }
    }
    manifest
        .w
        .into_inner()
        .map_err(|e| Error::io("writing", out.root().join("manifest.csv"), e.into_error()))?
        .commit()?;
    let file = csv
        .into_inner()
        .map_err(|e| Error::io("writing", out.root().join("features.csv"), e.into_error()))?;
    file.commit()?;
    Ok(Evaluation {
        groups,
        calibration: "leave-one-out".into(),
    })
}

/// The feature columns of `features.csv` and `manifest.csv`: every feature except the
/// per-order segment energies, the union over every (variant, speed) group (sorted by name),
/// from the first healthy record of each group.
fn feature_columns(ctx: &Ctx<'_>) -> Result<Vec<String>> {
    let r = ctx.r;
    let healthy_i = r
        .states
        .iter()
        .position(|s| s.eq_ignore_ascii_case("healthy"))
        .unwrap_or(0);
    let mut set = std::collections::BTreeSet::new();
    for v in &r.variants {
        let pair = v.model.gear.check()?;
        let zg = pair.gear().teeth;
        let gear = GearRef::new("simulated", "output", "gear", zg);
        for (si, &speed) in r.config.campaign.speeds_rps.iter().enumerate() {
            let Some(case) = ctx.cases(v.index, si, healthy_i).into_iter().next() else {
                continue;
            };
            let rec = ctx.read(&case)?;
            let nominal = speed * f64::from(pair.pinion().teeth) / f64::from(zg);
            for (_, _, f) in features_of(&rec, &gear, v.model.simulation.sample_rate_hz, nominal)?
                .iter()
                .take(1)
            {
                set.extend(
                    f.names
                        .iter()
                        .filter(|k| !k.starts_with("seg") || k.ends_with(".rms"))
                        .cloned(),
                );
            }
        }
    }
    Ok(set.into_iter().collect())
}

/// `manifest.csv`: one row per record, for pandas (`pd.read_csv`) without glue.
struct Manifest {
    w: csv::Writer<crate::write::AtomicFile>,
    header: Option<Vec<String>>,
    /// Feature columns: the union over every group (speeds differ in their segments).
    columns: Vec<String>,
}

/// Files of a kept record, in manifest column order.
const RECORD_COLUMNS: [&str; 5] = ["vertical", "horizontal", "axial", "tach", "pulses"];

impl Manifest {
    fn row(&mut self, rec: &CaseResult, label: &str, blocks: &[Block]) -> Result<()> {
        if blocks.is_empty() {
            return Ok(());
        }
        if self.header.is_none() {
            let mut h: Vec<String> = [
                "case",
                "variant",
                "speed_rps",
                "state",
                "record",
                "seed",
                "blocks",
                "sa_npy",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect();
            h.extend(RECORD_COLUMNS.iter().map(|c| format!("{c}_npy")));
            h.extend(self.columns.iter().cloned());
            self.w.write_record(&h).map_err(csv_err)?;
            self.header = Some(h);
        }
        let mut row = vec![
            rec.key.clone(),
            label.to_string(),
            format!("{}", rec.speed_rps),
            rec.state.clone(),
            rec.record.to_string(),
            rec.seed.to_string(),
            blocks.len().to_string(),
            format!("cases/{}.sa.npy", rec.key),
        ];
        for c in RECORD_COLUMNS {
            let suffix = format!(".{c}.npy");
            row.push(
                rec.record_files
                    .iter()
                    .find(|f| f.ends_with(&suffix))
                    .cloned()
                    .unwrap_or_default(),
            );
        }
        // Features: the mean over the record's blocks.
        for n in &self.columns {
            // A feature this record's speed does not have (a segment beyond its bandwidth)
            // is an empty field.
            let vals: Vec<f64> = blocks.iter().filter_map(|(_, _, f)| f.get(n)).collect();
            if vals.is_empty() {
                row.push(String::new());
            } else {
                row.push(format!("{}", vals.iter().sum::<f64>() / vals.len() as f64));
            }
        }
        self.w.write_record(&row).map_err(csv_err)
    }
}

/// One revolution `reference` (any length m ≥ 1) linearly interpolated, periodically, at `n`
/// equally spaced points.
fn resample_periodic(reference: &[f64], n: usize) -> Vec<f64> {
    let m = reference.len();
    (0..n)
        .map(|i| {
            let x = i as f64 * m as f64 / n as f64;
            let i0 = x.floor() as usize % m;
            let fr = x - x.floor();
            reference[i0] * (1.0 - fr) + reference[(i0 + 1) % m] * fr
        })
        .collect()
}

/// The circular shift, as a fraction of a revolution in [0, 1), at which `reference` (one
/// revolution, any length) best matches `signal` (one revolution, any length) in the least
/// squares sense: both are resampled to `signal`'s length and compared after removing their
/// means. `None` when either is empty.
///
/// The shift maximises the circular cross-correlation `c_s = Σ_i a_i b_{(i+s) mod n}` of the
/// centred curves. Its `n` values come from one FFT product, `c = IDFT(conj(A)·B)`
/// (O(n log n)); the shifts whose FFT value is within rounding of the largest are then
/// evaluated directly (O(n) each) and the first largest is taken, so the result is the one
/// the direct O(n²) search over every shift gives.
pub fn align_rev(reference: &[f64], signal: &[f64]) -> Option<f64> {
    let n = signal.len();
    if n == 0 || reference.is_empty() {
        return None;
    }
    let rs = resample_periodic(reference, n);
    let mr = rs.iter().sum::<f64>() / n as f64;
    let ms = signal.iter().sum::<f64>() / n as f64;
    let a: Vec<f64> = rs.iter().map(|r| r - mr).collect();
    let b: Vec<f64> = signal.iter().map(|s| s - ms).collect();
    // Maximising the cross-correlation minimises the squared difference of equal-energy curves.
    let direct = |shift: usize| -> f64 { (0..n).map(|i| a[i] * b[(i + shift) % n]).sum() };
    let candidates: Vec<usize> = match circular_correlation(&a, &b) {
        Some(c) => {
            let top = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            // Both the FFT's and the direct sum's rounding are far below 1e-9 of the
            // Cauchy–Schwarz bound ‖a‖‖b‖ on |c_s|.
            let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
            let tol = 1e-9 * norm(&a) * norm(&b);
            let near: Vec<usize> = (0..n).filter(|&s| c[s] >= top - tol).collect();
            if near.is_empty() {
                (0..n).collect()
            } else {
                near
            }
        }
        None => (0..n).collect(),
    };
    let mut best = (f64::NEG_INFINITY, 0usize);
    for shift in candidates {
        let c = direct(shift);
        if c > best.0 {
            best = (c, shift);
        }
    }
    Some(best.1 as f64 / n as f64)
}

/// `c_s = Σ_i a_i b_{(i+s) mod n}` for every `s` by FFT (`a`, `b` of equal length); `None` if
/// the transform cannot be planned for these lengths.
fn circular_correlation(a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let n = a.len();
    if b.len() != n {
        return None;
    }
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let spectrum = |x: &[f64]| {
        let mut input = x.to_vec();
        let mut out = fwd.make_output_vec();
        fwd.process(&mut input, &mut out).ok().map(|()| out)
    };
    let fa = spectrum(a)?;
    let mut fb = spectrum(b)?;
    for (y, x) in fb.iter_mut().zip(&fa) {
        *y *= x.conj();
    }
    // The DC term (and the Nyquist term for even n) of a real signal's spectrum is real.
    if let Some(first) = fb.first_mut() {
        first.im = 0.0;
    }
    if n % 2 == 0
        && let Some(last) = fb.last_mut()
    {
        last.im = 0.0;
    }
    let mut c = inv.make_output_vec();
    inv.process(&mut fb, &mut c).ok()?;
    // realfft's inverse is unnormalised: it returns n times the IDFT.
    let scale = 1.0 / n as f64;
    c.iter_mut().for_each(|v| *v *= scale);
    Some(c)
}

fn csv_err(e: csv::Error) -> Error {
    Error::Store {
        path: "features.csv".into(),
        message: e.to_string(),
    }
}

fn evaluate_group(
    ctx: &Ctx<'_>,
    variant: usize,
    speed_i: usize,
    speed: f64,
    csv: &mut csv::Writer<crate::write::AtomicFile>,
    header_written: &mut bool,
    manifest: &mut Manifest,
) -> Result<Group> {
    let r = ctx.r;
    let c = &r.config.campaign;
    let v = &r.variants[variant];
    let label = v.label();
    let pair = v.model.gear.check()?;
    let zg = pair.gear().teeth;
    let zp = pair.pinion().teeth;
    let gear = GearRef::new("simulated", "output", "gear", zg);
    let fs = v.model.simulation.sample_rate_hz;
    // The bandwidth follows the nominal gear speed, so every record of a speed (with its own
    // small speed fluctuation) has the same features.
    let nominal_gear_hz = speed * f64::from(zp) / f64::from(zg);
    let healthy_i = r
        .states
        .iter()
        .position(|s| s.eq_ignore_ascii_case("healthy"))
        .ok_or_else(|| Error::NotFound {
            what: "state".into(),
            name: "healthy".into(),
            hint: format!(" in variant {label}"),
        })?;
    let loaded = v.loaded(&r.origin, &r.catalogue)?;
    let catalogue = &loaded.catalogue;

    // The split, by record, from the stored block counts (the case files' JSON only).
    let healthy_cases = ctx.cases(variant, speed_i, healthy_i);
    let mut max_order = usize::MAX;
    let mut samples_per_rev = 0usize;
    let mut with_blocks: Vec<(usize, usize)> = Vec::new(); // (case index, blocks)
    for (i, case) in healthy_cases.iter().enumerate() {
        let meta = ctx.read_meta(case)?;
        max_order = max_order.min(meta.samples_per_rev / 2);
        samples_per_rev = meta.samples_per_rev;
        if !meta.revolutions.is_empty() {
            with_blocks.push((i, meta.revolutions.len()));
        }
    }
    // One label per record with blocks: the same distinct groups, so the same split, as one
    // label per block (`split_groups` splits the distinct labels).
    let groups_of: Vec<String> = with_blocks
        .iter()
        .map(|&(i, _)| format!("r{}", healthy_cases[i].record))
        .collect();
    let split = split_groups(&groups_of, 1.0 - c.train_fraction, c.seed)?;
    let mut is_test = vec![false; healthy_cases.len()];
    for &t in &split.test {
        is_test[with_blocks[t].0] = true;
    }
    let n_train_blocks: usize = split.train.iter().map(|&t| with_blocks[t].1).sum();
    let train_cases: Vec<&Case> = split
        .train
        .iter()
        .map(|&t| &healthy_cases[with_blocks[t].0])
        .collect();
    drop(groups_of);
    let his = detectors(&c.detectors);
    let fit_ctx = |name: &str| {
        format!(
            "fitting the {name} detector on the healthy records of {label} at {} rps",
            fmt_speed(speed)
        )
    };
    // Mean and spread passes over the training records (the calibration pass is the healthy
    // state's pass below, which also writes their features).
    let mut fits: Vec<StreamingFit> = his.iter().map(|_| StreamingFit::new()).collect();
    let feat = (&gear, fs, nominal_gear_hz);
    for _pass in 0..2 {
        for_each_record(ctx, &train_cases, feat, |_, _, blocks| {
            for (_, _, f) in &blocks {
                for ((name, hi), fit) in his.iter().zip(&mut fits) {
                    fit.add(hi.as_ref(), f).ctx(|| fit_ctx(name))?;
                }
            }
            Ok(())
        })?;
        for ((name, _), fit) in his.iter().zip(&mut fits) {
            fit.next_pass().ctx(|| fit_ctx(name))?;
        }
    }

    let fig_max = ((0.45 * fs / nominal_gear_hz) as usize).min(max_order);
    let pts_per_cycle = 16usize;
    let gms_curve = |state: &str| -> Result<(f64, Vec<f64>)> {
        let st = catalogue.get(state).ok_or_else(|| Error::NotFound {
            what: "fault state".into(),
            name: state.to_string(),
            hint: String::new(),
        })?;
        let mesh = mesh_stiffness::TabulatedMesh::new(&pair, &v.model.stiffness, st)?;
        let n = zg as usize * pts_per_cycle;
        let curve = (0..n)
            .map(|i| mesh.stiffness(f64::from(zg) * i as f64 / n as f64))
            .collect();
        Ok((mesh.mean_stiffness(), curve))
    };

    let mut rows = Vec::new();
    let mut states = Vec::new();
    let mut healthy_sorted: Vec<Vec<f64>> = vec![Vec::new(); his.len()];
    // Healthy first (its test blocks), then every other state in catalogue order.
    let order: Vec<usize> = std::iter::once(healthy_i)
        .chain((0..r.states.len()).filter(|&i| i != healthy_i))
        .collect();
    for &state_i in &order {
        let state = &r.states[state_i];
        let is_healthy = state_i == healthy_i;
        let (gms_mean, curve) = gms_curve(state)?;
        let mut data = StateData {
            state: state.clone(),
            gms_curve: curve,
            first_sa: None,
            first_gms_sa: None,
            damaged_tooth_rev: None,
            mean_spectrum: vec![0.0; fig_max + 1],
            diff_rms: Vec::new(),
            diff_kurtosis: Vec::new(),
            traditional_sigma: Vec::new(),
            sensitive_sigma: Vec::new(),
            extra_sigma: BTreeMap::new(),
        };
        let mut sig: Vec<Vec<f64>> = vec![Vec::new(); his.len()];
        let mut spectra = 0usize;
        let mut all_rms = Vec::new();
        let mut all_kurt = Vec::new();
        let state_cases = if is_healthy {
            healthy_cases.clone()
        } else {
            ctx.cases(variant, speed_i, state_i)
        };
        let state_refs: Vec<&Case> = state_cases.iter().collect();
        for_each_record(ctx, &state_refs, feat, |case_i, rec, blocks| {
            if data.first_sa.is_none() {
                data.first_sa = rec.sa.first().cloned();
                if !rec.gms_sa_n_per_m.is_empty() {
                    data.damaged_tooth_rev = align_rev(&data.gms_curve, &rec.gms_sa_n_per_m);
                    data.first_gms_sa = Some(rec.gms_sa_n_per_m.clone());
                }
            }
            for sa in &rec.sa {
                if let Ok(s) = order_tracking::OrderSpectrum::of(sa) {
                    for (k, a) in data.mean_spectrum.iter_mut().enumerate() {
                        *a += s.amplitude(k);
                    }
                    spectra += 1;
                }
            }
            manifest.row(&rec, &label, &blocks)?;
            for (record, b, f) in &blocks {
                if !*header_written {
                    let mut h = vec![
                        "case".to_string(),
                        "variant".into(),
                        "speed_rps".into(),
                        "state".into(),
                        "record".into(),
                        "block".into(),
                    ];
                    h.extend(manifest.columns.iter().cloned());
                    csv.write_record(&h).map_err(csv_err)?;
                    *header_written = true;
                }
                let mut row = vec![
                    rec.key.clone(),
                    label.clone(),
                    format!("{speed}"),
                    state.clone(),
                    record.to_string(),
                    b.to_string(),
                ];
                row.extend(
                    manifest
                        .columns
                        .iter()
                        .map(|n| f.get(n).map(|v| format!("{v}")).unwrap_or_default()),
                );
                csv.write_record(&row).map_err(csv_err)?;
                all_rms.push(f.get("diff.rms").unwrap_or(f64::NAN));
                all_kurt.push(f.get("diff.kurtosis").unwrap_or(f64::NAN));
            }
            if !is_healthy {
                for (_, _, f) in &blocks {
                    for (k, ((_, hi), fit)) in his.iter().zip(&fits).enumerate() {
                        sig[k].push(sigma(hi.as_ref(), fit, f)?);
                    }
                }
            } else if is_test[case_i] {
                // Raw HIs: the calibration is known at the end of this pass.
                for (_, _, f) in &blocks {
                    for (k, ((_, hi), fit)) in his.iter().zip(&fits).enumerate() {
                        sig[k].push(raw(hi.as_ref(), fit, f)?);
                    }
                }
            } else {
                for (_, _, f) in &blocks {
                    for ((name, hi), fit) in his.iter().zip(&mut fits) {
                        fit.add(hi.as_ref(), f).ctx(|| fit_ctx(name))?;
                    }
                }
            }
            Ok(())
        })?;
        if is_healthy {
            for (k, ((name, _), fit)) in his.iter().zip(&mut fits).enumerate() {
                fit.next_pass().ctx(|| fit_ctx(name))?;
                let cal = &fit.model()?.calibration;
                // As `HealthIndicator::score`: (HI − μ_HI) / σ_HI.
                sig[k]
                    .iter_mut()
                    .for_each(|v| *v = (*v - cal.mean) / cal.std);
                healthy_sorted[k] = sig[k].clone();
                healthy_sorted[k].sort_by(f64::total_cmp);
            }
        }
        let hi_rows: Vec<HiRow> = sig
            .iter()
            .zip(&healthy_sorted)
            .map(|(s, h)| HiRow::of(s, (!is_healthy).then_some(h.as_slice())))
            .collect();
        let mut sig = sig.into_iter();
        data.traditional_sigma = sig.next().unwrap_or_default();
        data.sensitive_sigma = sig.next().unwrap_or_default();
        for ((name, _), s) in his.iter().skip(2).zip(sig) {
            data.extra_sigma.insert(name.clone(), s);
        }
        data.mean_spectrum
            .iter_mut()
            .for_each(|a| *a /= spectra.max(1) as f64);
        data.diff_rms = all_rms;
        data.diff_kurtosis = all_kurt;
        let mean = |x: &[f64]| {
            if x.is_empty() {
                f64::NAN
            } else {
                x.iter().sum::<f64>() / x.len() as f64
            }
        };
        let blocks = data.traditional_sigma.len();
        if blocks == 0 {
            return Err(Error::Store {
                path: ctx.dir.to_path_buf(),
                message: format!(
                    "no blocks to score for {state} in {label} at {} rps",
                    fmt_speed(speed)
                ),
            });
        }
        rows.push(Row {
            variant: label.clone(),
            speed_rps: speed,
            state: if is_healthy {
                "healthy".into()
            } else {
                state.clone()
            },
            blocks,
            gms_mean_n_per_m: gms_mean,
            diff_rms: mean(&data.diff_rms),
            diff_kurtosis: mean(&data.diff_kurtosis),
            traditional: hi_rows[0].clone(),
            sensitive: hi_rows[1].clone(),
            extra: his
                .iter()
                .skip(2)
                .zip(hi_rows.iter().skip(2))
                .map(|((n, _), r)| (n.clone(), r.clone()))
                .collect(),
        });
        states.push(data);
    }
    Ok(Group {
        label,
        variant,
        speed_rps: speed,
        teeth: (zg, zp),
        fs_hz: fs,
        nominal_gear_hz,
        max_order: fig_max,
        rows,
        states,
        n_train_blocks,
        samples_per_rev,
    })
}

/// Writes `evaluation.json` and `evaluation.csv` (RFC 4180 quoting: a variant label holding
/// commas stays one field).
pub fn write_tables(out: &OutDir, ev: &Evaluation) -> Result<()> {
    let rows = ev.rows();
    let json = serde_json::json!({
        "calibration": ev.calibration,
        "split": "record-level (blocks of one record stay together), seeded by campaign.seed",
        "rows": rows,
    });
    out.write_json("evaluation.json", &json)?;
    let mut w = csv::Writer::from_writer(out.stream("evaluation.csv")?);
    let extra: Vec<String> = rows
        .first()
        .map(|r| r.extra.keys().cloned().collect())
        .unwrap_or_default();
    let mut header: Vec<String> = [
        "variant",
        "speed_rps",
        "state",
        "blocks",
        "gms_mean_n_per_m",
        "diff_rms",
        "diff_kurtosis",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for p in ["trad", "sens"]
        .iter()
        .map(|s| s.to_string())
        .chain(extra.iter().cloned())
    {
        for m in ["median_sigma", "auc", "detect_3sigma", "detect_6sigma"] {
            header.push(format!("{p}_{m}"));
        }
    }
    w.write_record(&header).map_err(csv_err)?;
    let a = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for x in &rows {
        let mut rec = vec![
            x.variant.clone(),
            format!("{}", x.speed_rps),
            x.state.clone(),
            x.blocks.to_string(),
            format!("{}", x.gms_mean_n_per_m),
            format!("{}", x.diff_rms),
            format!("{}", x.diff_kurtosis),
        ];
        let his = [&x.traditional, &x.sensitive]
            .into_iter()
            .chain(extra.iter().filter_map(|n| x.extra.get(n)));
        for h in his {
            rec.push(format!("{}", h.median_sigma));
            rec.push(a(h.auc));
            rec.push(format!("{}", h.detect_3sigma));
            rec.push(format!("{}", h.detect_6sigma));
        }
        w.write_record(&rec).map_err(csv_err)?;
    }
    let f = w
        .into_inner()
        .map_err(|e| Error::io("writing", out.root().join("evaluation.csv"), e.into_error()))?;
    f.commit()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn align_rev_recovers_a_constructed_shift() {
        // Reference: a curve with one dip; the signal is the same dip shifted by 0.3 rev.
        let n = 400;
        let dip = |x: f64| if x.rem_euclid(1.0) < 0.05 { -1.0 } else { 0.0 };
        let reference: Vec<f64> = (0..160).map(|i| dip(i as f64 / 160.0)).collect();
        let signal: Vec<f64> = (0..n).map(|i| dip(i as f64 / n as f64 - 0.3)).collect();
        let s = align_rev(&reference, &signal).unwrap_or(f64::NAN);
        assert!((s - 0.3).abs() < 2.0 / n as f64, "shift {s}");
        assert_eq!(align_rev(&[], &signal), None);
    }

    /// The direct O(n²) search `align_rev` replaced: every shift's correlation summed in full,
    /// the first largest kept.
    fn align_rev_direct(reference: &[f64], signal: &[f64]) -> f64 {
        let n = signal.len();
        let rs = resample_periodic(reference, n);
        let mr = rs.iter().sum::<f64>() / n as f64;
        let ms = signal.iter().sum::<f64>() / n as f64;
        let mut best = (f64::NEG_INFINITY, 0usize);
        for shift in 0..n {
            let c: f64 = (0..n)
                .map(|i| (rs[i] - mr) * (signal[(i + shift) % n] - ms))
                .sum();
            if c > best.0 {
                best = (c, shift);
            }
        }
        best.1 as f64 / n as f64
    }

    #[test]
    fn align_rev_gives_the_direct_searchs_shift() {
        // Reference: the direct search above, on constructed curves: a GMS-like curve (one
        // value per mesh cycle's tooth pairs, a dip on one tooth) against noisy shifted copies
        // of itself at lengths 256, 400 and 1000 (FFT sizes power of two and not), a healthy
        // curve (every mesh cycle alike: near-ties between cycles), and a constant signal.
        let mut state = 99u64;
        let mut noise = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let z = 35.0;
        let gms = |x: f64, dip: bool| {
            let c = (z * x).rem_euclid(1.0);
            let mut k = if c < 0.6 { 4.4 } else { 3.1 };
            if dip && x.rem_euclid(1.0) < 1.0 / z {
                k -= 1.2;
            }
            k
        };
        for &(n, shift, dip) in &[
            (256usize, 0.3, true),
            (400, 0.71, true),
            (1000, 0.05, true),
            (512, 0.4, false),
        ] {
            let reference: Vec<f64> = (0..560).map(|i| gms(i as f64 / 560.0, dip)).collect();
            let signal: Vec<f64> = (0..n)
                .map(|i| gms(i as f64 / n as f64 - shift, dip) + 0.3 * noise())
                .collect();
            let fast = align_rev(&reference, &signal).unwrap_or(f64::NAN);
            assert_eq!(fast, align_rev_direct(&reference, &signal), "n {n}");
            if dip {
                assert!((fast - shift).abs() < 2.0 / z, "n {n}: {fast} vs {shift}");
            }
        }
        let flat = vec![2.0; 128];
        assert_eq!(
            align_rev(&flat, &flat),
            Some(align_rev_direct(&flat, &flat))
        );
    }

    #[test]
    fn sorted_auc_equals_the_pairwise_mann_whitney_statistic() {
        // Reference: the pairwise definition, ties counted half.
        let h = [0.1, 0.5, 0.5, 2.0, -1.0, 3.0];
        let f = [0.5, 2.5, 4.0, -2.0, 0.5];
        let mut pair = 0.0;
        for a in &h {
            for b in &f {
                pair += if b > a {
                    1.0
                } else if b == a {
                    0.5
                } else {
                    0.0
                };
            }
        }
        pair /= (h.len() * f.len()) as f64;
        let mut hs = h.to_vec();
        hs.sort_by(f64::total_cmp);
        assert!((auc_sorted(&hs, &f) - pair).abs() < 1e-15);
    }
}

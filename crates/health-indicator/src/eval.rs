//! Evaluation of an HI on labelled data: the paper's protocol and a group-level variant.
//!
//! The paper: healthy records split 90 % / 10 % between training and test (a seed fixes the
//! split); every test record, healthy or faulty, standardised with the training statistics; the
//! HI reported in σ of the training HIs. Here the σ comes from the model's calibration
//! (leave-one-out by default). With [`Split::Groups`] whole recordings go to one side, so blocks
//! of one file never sit in both training and test.
//!
//! Per health state: mean, spread and median of the HI in σ, detection rates at 3σ and 6σ, and
//! the ROC AUC against the healthy test records (Mann–Whitney: `P(faulty > healthy)`, ties
//! counted half; Hanley & McNeil 1982).

use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::error::{Error, ParamProblem, Result};
use crate::features::Features;
use crate::hi::{CalibrationMethod, HealthIndicator, Model};

/// How healthy records are split between training and test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Records drawn individually (the paper's protocol).
    Records,
    /// Whole groups (recordings) drawn, so blocks of one file stay on one side.
    #[default]
    Groups,
}

/// Evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalConfig {
    /// Fraction of healthy records (or groups) held out for testing (the paper: 0.1).
    #[serde(default = "tenth")]
    pub test_fraction: f64,
    /// Seed of the split.
    #[serde(default)]
    pub seed: u64,
    /// Record-level or group-level split.
    #[serde(default)]
    pub split: Split,
    /// Calibration of the σ scale.
    #[serde(default)]
    pub calibration: CalibrationMethod,
}

fn tenth() -> f64 {
    0.1
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            test_fraction: 0.1,
            seed: 0,
            split: Split::Groups,
            calibration: CalibrationMethod::LeaveOneOut,
        }
    }
}

impl EvalConfig {
    /// Checks the settings, reporting every problem.
    pub fn check(&self) -> Result<()> {
        let mut p = Vec::new();
        if !(self.test_fraction > 0.0 && self.test_fraction < 1.0) {
            p.push(ParamProblem {
                field: "test_fraction",
                message: format!("must lie in (0, 1), got {}", self.test_fraction),
            });
        }
        if p.is_empty() {
            Ok(())
        } else {
            Err(Error::InvalidParams(p))
        }
    }
}

/// Indices of the training and test records.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SplitIndices {
    /// Training records.
    pub train: Vec<usize>,
    /// Test records.
    pub test: Vec<usize>,
}

/// Splits `n` records: `max(1, round(f·n))` go to test, drawn with a ChaCha8 stream seeded by
/// `seed`. At least 3 records must remain for training (leave-one-out calibration).
pub fn split_records(n: usize, test_fraction: f64, seed: u64) -> Result<SplitIndices> {
    let n_test = ((test_fraction * n as f64).round() as usize).max(1);
    if n < n_test + 3 {
        return Err(Error::TooFewRecords {
            what: "a train/test split",
            n,
            min: n_test + 3,
        });
    }
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    idx.shuffle(&mut rng);
    let mut test = idx[..n_test].to_vec();
    let mut train = idx[n_test..].to_vec();
    test.sort_unstable();
    train.sort_unstable();
    Ok(SplitIndices { train, test })
}

/// How [`split_groups`] divides `n_groups` distinct groups: `(train, test)`, with
/// `test = max(1, round(f·G))`, at most `G − 1`. Lets a caller check a planned split (for
/// example that at least two groups remain for training) before any record exists.
pub fn group_split_sizes(n_groups: usize, test_fraction: f64) -> (usize, usize) {
    if n_groups < 2 {
        return (n_groups, 0);
    }
    let n_test = ((test_fraction * n_groups as f64).round() as usize)
        .max(1)
        .min(n_groups - 1);
    (n_groups - n_test, n_test)
}

/// Splits records by group label: `max(1, round(f·G))` of the `G` distinct groups go to test.
pub fn split_groups(groups: &[String], test_fraction: f64, seed: u64) -> Result<SplitIndices> {
    let mut names: Vec<&String> = groups.iter().collect();
    names.sort();
    names.dedup();
    if names.len() < 2 {
        return Err(Error::TooFewRecords {
            what: "a group split (distinct groups)",
            n: names.len(),
            min: 2,
        });
    }
    let (_, n_test) = group_split_sizes(names.len(), test_fraction);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    names.shuffle(&mut rng);
    let test_names = &names[..n_test];
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for (i, gname) in groups.iter().enumerate() {
        if test_names.contains(&gname) {
            test.push(i);
        } else {
            train.push(i);
        }
    }
    Ok(SplitIndices { train, test })
}

/// ROC AUC of `faulty` against `healthy` scores by the Mann–Whitney statistic:
/// `(1/(n_h n_f)) Σ_i Σ_j [f_j > h_i] + ½ [f_j = h_i]`.
pub fn auc(healthy: &[f64], faulty: &[f64]) -> Result<f64> {
    if healthy.is_empty() || faulty.is_empty() {
        return Err(Error::TooFewRecords {
            what: "ROC AUC (each side)",
            n: healthy.len().min(faulty.len()),
            min: 1,
        });
    }
    let mut s = 0.0;
    for h in healthy {
        for f in faulty {
            s += if f > h {
                1.0
            } else if f == h {
                0.5
            } else {
                0.0
            };
        }
    }
    Ok(s / (healthy.len() * faulty.len()) as f64)
}

/// Summary of one health state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateSummary {
    /// State label (`healthy` for the healthy test records).
    pub state: String,
    /// Number of records.
    pub n: usize,
    /// Mean HI in σ.
    pub mean_sigma: f64,
    /// Sample standard deviation of the HI in σ (0 for a single record).
    pub std_sigma: f64,
    /// Median HI in σ.
    pub median_sigma: f64,
    /// Fraction of records above 3σ.
    pub detect_3sigma: f64,
    /// Fraction of records above 6σ.
    pub detect_6sigma: f64,
    /// ROC AUC against the healthy test records (`None` for the healthy row).
    pub auc: Option<f64>,
}

/// The outcome of one evaluation of one HI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// HI name.
    pub hi: String,
    /// Calibration used for the σ values.
    pub calibration: CalibrationMethod,
    /// Split used.
    pub split: Split,
    /// Seed of the split.
    pub seed: u64,
    /// Training records.
    pub n_train: usize,
    /// One row per state, the healthy test records first.
    pub rows: Vec<StateSummary>,
    /// HI in σ of every test record, per state (same order as `rows`).
    pub sigmas: Vec<Vec<f64>>,
}

/// Median of finite values (sorted copy).
pub fn median(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Summarises HI values (in σ) of one state against the healthy test values.
pub fn summarise(
    state: &str,
    sigmas: &[f64],
    healthy_test: Option<&[f64]>,
) -> Result<StateSummary> {
    if sigmas.is_empty() {
        return Err(Error::TooFewRecords {
            what: "a state summary",
            n: 0,
            min: 1,
        });
    }
    let n = sigmas.len() as f64;
    let mean = sigmas.iter().sum::<f64>() / n;
    let std = if sigmas.len() > 1 {
        (sigmas.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    Ok(StateSummary {
        state: state.to_string(),
        n: sigmas.len(),
        mean_sigma: mean,
        std_sigma: std,
        median_sigma: median(sigmas),
        detect_3sigma: sigmas.iter().filter(|v| **v > 3.0).count() as f64 / n,
        detect_6sigma: sigmas.iter().filter(|v| **v > 6.0).count() as f64 / n,
        auc: match healthy_test {
            Some(h) => Some(auc(h, sigmas)?),
            None => None,
        },
    })
}

/// Runs the protocol for one HI: split the healthy records (by record or by `groups`, one label
/// per healthy record), fit on the training part, score the healthy test part and every state.
pub fn evaluate(
    hi: &dyn HealthIndicator,
    healthy: &[Features],
    groups: Option<&[String]>,
    states: &[(String, Vec<Features>)],
    cfg: &EvalConfig,
) -> Result<(Evaluation, Model)> {
    cfg.check()?;
    let split = match (cfg.split, groups) {
        (Split::Groups, Some(g)) => {
            if g.len() != healthy.len() {
                return Err(Error::InvalidParams(vec![ParamProblem {
                    field: "groups",
                    message: format!("{} labels for {} healthy records", g.len(), healthy.len()),
                }]));
            }
            split_groups(g, cfg.test_fraction, cfg.seed)?
        }
        (Split::Groups, None) => {
            return Err(Error::InvalidParams(vec![ParamProblem {
                field: "groups",
                message: "a group split needs one group label per healthy record".into(),
            }]));
        }
        (Split::Records, _) => split_records(healthy.len(), cfg.test_fraction, cfg.seed)?,
    };
    let (mut ev, model) = evaluate_split(hi, healthy, groups, &split, states, cfg.calibration)?;
    ev.split = cfg.split;
    ev.seed = cfg.seed;
    Ok((ev, model))
}

/// Leave-one-group-out folds: fold `g` tests on every record of group `g` (groups sorted by
/// name) and trains on the rest.
pub fn group_folds(groups: &[String]) -> Vec<SplitIndices> {
    let mut names: Vec<&String> = groups.iter().collect();
    names.sort();
    names.dedup();
    names
        .iter()
        .map(|g| {
            let (test, train): (Vec<usize>, Vec<usize>) =
                (0..groups.len()).partition(|&i| &groups[i] == *g);
            SplitIndices { train, test }
        })
        .collect()
}

/// The protocol on a given split of the healthy records: fit on `split.train`, score
/// `split.test` (the healthy row) and every state. `groups` (one label per healthy record) is
/// used by the leave-one-group-out calibration. `split` and `seed` of the result are left at
/// their defaults for the caller to fill in.
pub fn evaluate_split(
    hi: &dyn HealthIndicator,
    healthy: &[Features],
    groups: Option<&[String]>,
    split: &SplitIndices,
    states: &[(String, Vec<Features>)],
    calibration: CalibrationMethod,
) -> Result<(Evaluation, Model)> {
    if let Some(&bad) = split
        .train
        .iter()
        .chain(&split.test)
        .find(|&&i| i >= healthy.len())
    {
        return Err(Error::InvalidParams(vec![ParamProblem {
            field: "split",
            message: format!("index {bad} beyond {} healthy records", healthy.len()),
        }]));
    }
    let train: Vec<Features> = split.train.iter().map(|&i| healthy[i].clone()).collect();
    let train_groups: Option<Vec<String>> = groups.map(|g| {
        split
            .train
            .iter()
            .filter_map(|&i| g.get(i).cloned())
            .collect()
    });
    let model = hi.fit_grouped(&train, calibration, train_groups.as_deref())?;
    let score_all = |recs: &[Features]| -> Result<Vec<f64>> {
        recs.iter().map(|f| hi.score(&model, f)).collect()
    };
    let test: Vec<Features> = split.test.iter().map(|&i| healthy[i].clone()).collect();
    let h = score_all(&test)?;
    let mut rows = vec![summarise("healthy", &h, None)?];
    let mut sigmas = vec![h.clone()];
    for (name, recs) in states {
        let s = score_all(recs)?;
        rows.push(summarise(name, &s, Some(&h))?);
        sigmas.push(s);
    }
    Ok((
        Evaluation {
            hi: hi.name().to_string(),
            calibration,
            split: Split::Groups,
            seed: 0,
            n_train: train.len(),
            rows,
            sigmas,
        },
        model,
    ))
}

/// The outcome of one test file in a file-level evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileOutcome {
    /// File.
    pub file: String,
    /// Health state label (`healthy` for the held-out healthy files).
    pub state: String,
    /// Condition label.
    pub condition: String,
    /// Speed of the reference it was scored against (the evaluated gear's shaft), rev/s.
    pub reference_speed_hz: f64,
    /// Block σ of the evaluated HI.
    pub block_sigmas: Vec<f64>,
    /// File σ of the evaluated HI.
    pub file_sigma: f64,
    /// Alarm and localisation.
    pub localisation: crate::localise::Localisation,
    /// The expected diagnosis, when known.
    pub expect: Option<crate::condition::Expect>,
}

impl FileOutcome {
    /// The evidence ratio of the candidate gear against the other evidence
    /// ([`crate::localise::evidence_ratio`], positive exactly where the rule names the gear);
    /// `-∞` without a candidate gear.
    pub fn gear_margin(&self) -> f64 {
        self.localisation.evidence_ratio
    }
}

/// Per-state summary of a file-level evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileStateSummary {
    /// State label.
    pub state: String,
    /// Files.
    pub n_files: usize,
    /// ROC AUC of the state's blocks against the held-out healthy blocks (`None` for the
    /// healthy row).
    pub auc: Option<f64>,
    /// The AUC is below 0.5: the HI ranks this state *below* healthy.
    pub auc_below_half: bool,
    /// Median file σ.
    pub median_sigma: f64,
    /// Fraction of files that alarm (for the healthy row: the false-alarm rate).
    pub alarm_rate: f64,
    /// Fraction of files whose localisation matches the expectation (`None` without one).
    pub localisation_accuracy: Option<f64>,
}

/// One cell of a file-level evaluation: the files of one state, condition and reference speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// State label.
    pub state: String,
    /// Condition label.
    pub condition: String,
    /// Reference speed, rev/s.
    pub reference_speed_hz: f64,
    /// Files.
    pub files: Vec<String>,
    /// AUC of the cell's blocks against the held-out healthy blocks of the same condition and
    /// reference (all held-out healthy blocks when that cell is empty); `None` for healthy.
    pub auc: Option<f64>,
    /// Median file σ.
    pub median_sigma: f64,
    /// Alarms among the files.
    pub alarms: usize,
    /// Kind of each file.
    pub kinds: Vec<String>,
    /// Named gear of each file (`-` when none).
    pub gears: Vec<String>,
}

/// The summary of a file-level evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileEvaluation {
    /// One row per state, `healthy` first.
    pub states: Vec<FileStateSummary>,
    /// One row per state, condition and reference speed.
    pub cells: Vec<Cell>,
    /// AUC of the gear margin ([`FileOutcome::gear_margin`]) of files expected to be gear
    /// faults against files expected `other` (`None` when either is missing).
    pub gear_evidence_auc: Option<f64>,
}

fn same_cell(a: &FileOutcome, b: &FileOutcome) -> bool {
    a.condition == b.condition && (a.reference_speed_hz - b.reference_speed_hz).abs() < 1e-9
}

/// Summarises test-file outcomes: per state (healthy first), per cell, and the gear-evidence
/// AUC. Needs held-out healthy files (state `healthy`).
pub fn summarise_files(outcomes: &[FileOutcome]) -> Result<FileEvaluation> {
    let healthy: Vec<&FileOutcome> = outcomes.iter().filter(|o| o.state == "healthy").collect();
    if healthy.is_empty() {
        return Err(Error::TooFewRecords {
            what: "a file-level evaluation (held-out healthy files)",
            n: 0,
            min: 1,
        });
    }
    let h_blocks: Vec<f64> = healthy
        .iter()
        .flat_map(|o| o.block_sigmas.iter().copied())
        .collect();
    let mut names: Vec<&str> = vec!["healthy"];
    for o in outcomes {
        if !names.contains(&o.state.as_str()) {
            names.push(&o.state);
        }
    }
    let mut states = Vec::new();
    for name in &names {
        let mine: Vec<&FileOutcome> = outcomes.iter().filter(|o| o.state == *name).collect();
        let blocks: Vec<f64> = mine
            .iter()
            .flat_map(|o| o.block_sigmas.iter().copied())
            .collect();
        let auc_v = if *name == "healthy" || blocks.is_empty() {
            None
        } else {
            Some(auc(&h_blocks, &blocks)?)
        };
        let with_expect: Vec<&&FileOutcome> = mine.iter().filter(|o| o.expect.is_some()).collect();
        let n = mine.len().max(1) as f64;
        states.push(FileStateSummary {
            state: name.to_string(),
            n_files: mine.len(),
            auc: auc_v,
            auc_below_half: auc_v.is_some_and(|a| a < 0.5),
            median_sigma: median(&mine.iter().map(|o| o.file_sigma).collect::<Vec<_>>()),
            alarm_rate: mine.iter().filter(|o| o.localisation.alarm).count() as f64 / n,
            localisation_accuracy: (!with_expect.is_empty()).then(|| {
                with_expect
                    .iter()
                    .filter(|o| {
                        o.expect
                            .as_ref()
                            .is_some_and(|e| e.matches(&o.localisation))
                    })
                    .count() as f64
                    / with_expect.len() as f64
            }),
        });
    }
    let mut cells: Vec<Cell> = Vec::new();
    for o in outcomes {
        if cells.iter().any(|c| {
            c.state == o.state
                && c.condition == o.condition
                && (c.reference_speed_hz - o.reference_speed_hz).abs() < 1e-9
        }) {
            continue;
        }
        let mine: Vec<&FileOutcome> = outcomes
            .iter()
            .filter(|p| p.state == o.state && same_cell(p, o))
            .collect();
        let local: Vec<f64> = healthy
            .iter()
            .filter(|h| same_cell(h, o))
            .flat_map(|h| h.block_sigmas.iter().copied())
            .collect();
        let reference = if local.is_empty() { &h_blocks } else { &local };
        let blocks: Vec<f64> = mine
            .iter()
            .flat_map(|p| p.block_sigmas.iter().copied())
            .collect();
        cells.push(Cell {
            state: o.state.clone(),
            condition: o.condition.clone(),
            reference_speed_hz: o.reference_speed_hz,
            files: mine.iter().map(|p| p.file.clone()).collect(),
            auc: if o.state == "healthy" || blocks.is_empty() {
                None
            } else {
                Some(auc(reference, &blocks)?)
            },
            median_sigma: median(&mine.iter().map(|p| p.file_sigma).collect::<Vec<_>>()),
            alarms: mine.iter().filter(|p| p.localisation.alarm).count(),
            kinds: mine
                .iter()
                .map(|p| p.localisation.kind.name().to_string())
                .collect(),
            gears: mine
                .iter()
                .map(|p| match (&p.localisation.shaft, p.localisation.teeth) {
                    (Some(s), Some(z)) => format!("{s}/{z}"),
                    _ => "-".into(),
                })
                .collect(),
        });
    }
    let is_gear =
        |o: &&FileOutcome| matches!(o.expect, Some(crate::condition::Expect::Gear { .. }));
    let is_other = |o: &&FileOutcome| matches!(o.expect, Some(crate::condition::Expect::Other));
    let g: Vec<f64> = outcomes
        .iter()
        .filter(is_gear)
        .map(FileOutcome::gear_margin)
        .collect();
    let x: Vec<f64> = outcomes
        .iter()
        .filter(is_other)
        .map(FileOutcome::gear_margin)
        .collect();
    let gear_evidence_auc = if g.is_empty() || x.is_empty() {
        None
    } else {
        Some(auc(&x, &g)?)
    };
    Ok(FileEvaluation {
        states,
        cells,
        gear_evidence_auc,
    })
}

//! The file-level, condition-aware evaluation of a labelled manifest, as `gearlab evaluate
//! --manifest` runs it (`docs/detector.md` §10, "File-level evaluation"): one model set fitted
//! on the training files, every test file scored against its own condition and nearest speed
//! and localised, and per state the AUC against the held-out healthy files, the median file σ,
//! the alarm rate and the localisation accuracy; with several channels, one verdict per
//! recording from all of them. Everything is checked before any file is read
//! ([`plan_manifest`]); the results come back as the JSON and CSV the command writes, so a
//! Python or Rust caller gets exactly the command's numbers. Writing them is the caller's.

use std::collections::BTreeMap;
use std::path::Path;

use health_indicator::eval::{FileEvaluation, FileOutcome, split_groups, summarise_files};
use health_indicator::{Expect, FileDiagnosis, Localisation, ManifestNeeds, Role};
use order_tracking::Rig;
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::health::{
    CalibrationMethod, Input, Scored, ShaftBlocks, analyse_file, calibration_warnings, channel_of,
    check_held_out_healthy, check_test_labels, file_name, fit_analysed, localisation_json,
    manifest_inputs, recording_json, score_file, score_report, small_training_warnings,
};

/// What to evaluate (the options of `gearlab evaluate --manifest`).
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestEvalOptions {
    /// Shaft whose gear is evaluated (`None`: the rig's default shaft).
    pub shaft: Option<String>,
    /// Teeth of the evaluated gear (`None`: the shaft's first gear).
    pub gear: Option<u32>,
    /// Vibration channels, each evaluated on its own (empty: the rig's default channel);
    /// with several, one verdict per recording is added.
    pub channels: Vec<String>,
    /// HI evaluated per state (`sensitive`, `own`, `traditional`).
    pub hi: String,
    /// Revolutions per synchronous average.
    pub revs_per_block: usize,
    /// Highest order of the sensitive HI (`None`: the measured content's top).
    pub bandwidth_orders: Option<u32>,
    /// Calibration of the block σ scale.
    pub calibration: CalibrationMethod,
    /// Without a `split` column: the fraction of healthy files held out for testing.
    pub test_fraction: f64,
    /// Seed of that draw.
    pub seed: u64,
}

impl Default for ManifestEvalOptions {
    fn default() -> Self {
        Self {
            shaft: None,
            gear: None,
            channels: Vec::new(),
            hi: "sensitive".into(),
            revs_per_block: 4,
            bandwidth_orders: None,
            calibration: CalibrationMethod::LeaveOneOut,
            test_fraction: 0.1,
            seed: 0,
        }
    }
}

/// A checked evaluation: every choice made and every input read, no file analysed yet.
#[derive(Debug, Clone, PartialEq)]
pub struct ManifestPlan {
    /// The evaluated shaft.
    pub shaft: String,
    /// Teeth of the evaluated gear.
    pub gear: u32,
    /// The channels, in order.
    pub channels: Vec<String>,
    /// The manifest's rows.
    pub inputs: Vec<Input>,
    /// Indices of the training files in `inputs` (`split = train`, else a seeded draw of the
    /// healthy files); every other file is tested.
    pub train: Vec<usize>,
}

impl ManifestPlan {
    /// The training inputs.
    pub fn train_inputs(&self) -> Vec<Input> {
        self.train.iter().map(|&k| self.inputs[k].clone()).collect()
    }
}

fn input_error(key: &str, message: String) -> Error {
    Error::Input {
        key: key.into(),
        message,
    }
}

/// The evaluated shaft (`shaft`, else the rig's default) and the tooth counts of its gears.
pub fn shaft_and_teeth(rig: &Rig, shaft: Option<&str>) -> Result<(String, Vec<u32>)> {
    let shaft = shaft.map_or_else(|| rig.default_shaft_name().to_string(), str::to_string);
    let teeth = rig
        .shafts
        .get(&shaft)
        .map(|s| s.gear_teeth.clone())
        .ok_or_else(|| input_error("shaft", format!("rig {} has no shaft {shaft:?}", rig.name)))?;
    Ok((shaft, teeth))
}

/// Reads the manifest and checks everything before any file is read: the shaft and gear on
/// the rig, the channels (each once; with several, each must be able to name its own folder
/// below the output folder), the block length, a training set, and a training file for the
/// condition of every test file.
pub fn plan_manifest(rig: &Rig, manifest: &Path, o: &ManifestEvalOptions) -> Result<ManifestPlan> {
    let (shaft, teeth) = shaft_and_teeth(rig, o.shaft.as_deref())?;
    let gear = match o.gear {
        None => teeth.first().copied().unwrap_or(0),
        Some(z) if teeth.contains(&z) => z,
        Some(z) => {
            return Err(input_error(
                "gear",
                format!("shaft {shaft} carries gears {teeth:?}, not {z} teeth"),
            ));
        }
    };
    if o.revs_per_block == 0 {
        return Err(input_error("revs_per_block", "must be at least 1".into()));
    }
    let channels: Vec<String> = if o.channels.is_empty() {
        vec![channel_of(rig, None)?]
    } else {
        let mut v: Vec<String> = Vec::new();
        for c in &o.channels {
            if v.contains(c) {
                return Err(input_error("channel", format!("{c} given twice")));
            }
            v.push(channel_of(rig, Some(c))?);
        }
        // several channels: each is written to its own folder `OUT/CHANNEL/`
        if v.len() > 1 {
            for c in &v {
                if let Some(why) = crate::write::unsafe_name_reason(c) {
                    return Err(input_error(
                        "channel",
                        format!(
                            "{c:?}: the channel's name cannot name its folder below the output \
                             folder ({why}); rename the channel in the rig"
                        ),
                    ));
                }
            }
        }
        v
    };
    let inputs = manifest_inputs(manifest, ManifestNeeds { state: true })?;
    let state_of = |i: &Input| i.state.clone().unwrap_or_default();
    let train: Vec<usize> = if inputs.iter().any(|i| i.role.is_some()) {
        (0..inputs.len())
            .filter(|&k| inputs[k].role == Some(Role::Train))
            .collect()
    } else {
        let healthy: Vec<usize> = (0..inputs.len())
            .filter(|&k| state_of(&inputs[k]) == "healthy")
            .collect();
        let names: Vec<String> = healthy
            .iter()
            .map(|k| file_name(&inputs[*k].path))
            .collect();
        let split = split_groups(&names, o.test_fraction, o.seed).map_err(|e| {
            input_error(
                &format!("manifest {}", manifest.display()),
                format!(
                    "splitting its {} healthy file(s) into training and test files: {e}; give \
                     at least 2 healthy files, or a split column",
                    healthy.len()
                ),
            )
        })?;
        split.train.iter().map(|&j| healthy[j]).collect()
    };
    if train.is_empty() {
        return Err(input_error(
            &format!("manifest {}", manifest.display()),
            "no training files".into(),
        ));
    }
    // a held-out healthy file, and a training file of every test file's condition
    check_held_out_healthy(&inputs, &train)
        .and_then(|()| check_test_labels(&inputs, &train))
        .map_err(|e| match e {
            Error::Input { message, .. } => {
                input_error(&format!("manifest {}", manifest.display()), message)
            }
            other => other,
        })?;
    Ok(ManifestPlan {
        shaft,
        gear,
        channels,
        inputs,
        train,
    })
}

/// Adds an alarm threshold to the list of distinct ones (equal, or within 1e-12 relative;
/// infinite thresholds, with one training recording, are one).
fn push_threshold(list: &mut Vec<f64>, t: f64) {
    if !list
        .iter()
        .any(|x| *x == t || (x - t).abs() <= 1e-12 * t.abs())
    {
        list.push(t);
    }
}

/// The verdict's six cells shared by `files.csv` and `recordings.csv`: alarm, threshold, kind,
/// shaft, teeth, sigma.
fn verdict_cells(l: &Localisation) -> String {
    format!(
        "{},{},{},{},{},{}",
        l.alarm,
        l.threshold,
        l.kind.name(),
        l.shaft.clone().unwrap_or_default(),
        l.teeth.map(|z| z.to_string()).unwrap_or_default(),
        l.sigma
    )
}

/// One channel's file-level evaluation.
#[derive(Debug, Clone)]
pub struct ChannelEvaluation {
    /// The channel.
    pub channel: String,
    /// One outcome per test file, in manifest order.
    pub outcomes: Vec<FileOutcome>,
    /// The test files' analyses and diagnoses, in the same order.
    pub scored: Vec<Scored>,
    /// Per state and cell: AUC, median σ, alarm rate, localisation accuracy.
    pub evaluation: FileEvaluation,
    /// The distinct alarm thresholds in force.
    pub thresholds: Vec<f64>,
    /// The held-out healthy files.
    pub held_out_healthy: Vec<String>,
    /// `evaluation.json` of the channel.
    pub summary: Value,
    /// `files.csv` of the channel.
    pub files_csv: String,
    /// Warnings of the fit (a calibration fallback, too few training blocks) and of the
    /// scoring (speeds, training files, how files were read).
    pub warnings: Vec<String>,
}

/// Evaluates one channel of a plan: analyses every file once (training files first, so they
/// fix the samples per revolution), fits on the training files, scores and localises every
/// test file. `progress` is called before each file is analysed.
pub fn evaluate_channel(
    rig: &Rig,
    rig_path: &Path,
    manifest: &Path,
    plan: &ManifestPlan,
    channel: &str,
    o: &ManifestEvalOptions,
    mut progress: impl FnMut(&Input),
) -> Result<ChannelEvaluation> {
    let (inputs, train_idx, shaft, gear) = (&plan.inputs, &plan.train, &plan.shaft, plan.gear);
    let shafts: Vec<String> = rig.shafts.keys().cloned().collect();
    let state_of = |i: &Input| i.state.clone().unwrap_or_default();
    let mut spr = BTreeMap::new();
    let mut analysed: Vec<Option<Vec<(String, ShaftBlocks)>>> = vec![None; inputs.len()];
    let order: Vec<usize> = train_idx
        .iter()
        .copied()
        .chain((0..inputs.len()).filter(|k| !train_idx.contains(k)))
        .collect();
    for &k in &order {
        progress(&inputs[k]);
        analysed[k] = Some(analyse_file(
            &inputs[k].path,
            rig,
            &shafts,
            channel,
            o.revs_per_block,
            &mut spr,
        )?);
    }
    let train_inputs = plan.train_inputs();
    let train_analysed: Vec<Vec<(String, ShaftBlocks)>> = train_idx
        .iter()
        .filter_map(|&k| analysed[k].clone())
        .collect();
    let (set, prov) = fit_analysed(
        rig,
        rig_path,
        channel,
        o.revs_per_block,
        &train_inputs,
        &train_analysed,
        o.bandwidth_orders,
        o.calibration,
    )?;
    let mut scored = Vec::new();
    let mut outcomes = Vec::new();
    for k in (0..inputs.len()).filter(|k| !train_idx.contains(k)) {
        let input = &inputs[k];
        let sc = score_file(&set, &prov, rig, input, analysed[k].as_deref())?;
        let ind = sc
            .diagnosis
            .indicators
            .iter()
            .find(|i| {
                i.indicator.shaft == *shaft
                    && i.indicator.teeth == Some(gear)
                    && i.indicator.hi == o.hi
            })
            .ok_or_else(|| input_error("hi", format!("no {} HI for {shaft}/{gear}", o.hi)))?;
        outcomes.push(FileOutcome {
            file: input.path.display().to_string(),
            state: state_of(input),
            condition: input.label.clone(),
            reference_speed_hz: ind.reference_speed_hz.unwrap_or(0.0),
            block_sigmas: ind.block_sigmas.clone(),
            file_sigma: ind.indicator.sigma,
            localisation: sc.diagnosis.localisation.clone(),
            expect: input
                .expect
                .clone()
                .or_else(|| (state_of(input) == "healthy").then_some(Expect::Healthy)),
        });
        scored.push(sc);
    }
    let ev = summarise_files(&outcomes)?;
    let (score_json, _) = score_report(&scored, &prov, false);
    let held_out: Vec<String> = outcomes
        .iter()
        .filter(|o| o.state == "healthy")
        .map(|o| o.file.clone())
        .collect();
    let mut csv = String::from(
        "file,state,condition,reference_speed_hz,file_sigma,alarm,threshold,kind,shaft,teeth,largest_sigma,gear_sigma,other_sigma,evidence_ratio,expect,expect_ok\n",
    );
    let mut files_json = Vec::new();
    let mut thresholds: Vec<f64> = Vec::new();
    for (out, sc) in outcomes.iter().zip(&scored) {
        let l = &out.localisation;
        push_threshold(&mut thresholds, l.threshold);
        let ok = out.expect.as_ref().map(|e| e.matches(l));
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            out.file,
            out.state,
            out.condition,
            out.reference_speed_hz,
            out.file_sigma,
            verdict_cells(l),
            l.gear_sigma.map(|g| g.to_string()).unwrap_or_default(),
            l.other_sigma,
            out.gear_margin(),
            out.expect.as_ref().map(Expect::text).unwrap_or_default(),
            ok.map(|b| b.to_string()).unwrap_or_default()
        ));
        let mut j = localisation_json(l, &out.condition);
        j["file"] = json!(out.file);
        j["state"] = json!(out.state);
        j["reference_speed_hz"] = json!(out.reference_speed_hz);
        j["file_sigma"] = json!(out.file_sigma);
        j["indicators"] = json!(
            sc.diagnosis
                .indicators
                .iter()
                .map(
                    |i| json!({"shaft": i.indicator.shaft, "teeth": i.indicator.teeth,
                    "hi": i.indicator.hi, "sigma": i.indicator.sigma})
                )
                .collect::<Vec<_>>()
        );
        j["expect"] = json!(out.expect.as_ref().map(Expect::text));
        j["expect_ok"] = json!(ok);
        files_json.push(j);
    }
    // the fit's warnings (a calibration fallback, too few blocks), then the scoring's
    let mut warnings = calibration_warnings(&set, o.calibration);
    warnings.extend(small_training_warnings(&set));
    warnings.extend(
        score_json["warnings"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|w| w.as_str().map(String::from)),
    );
    let summary = json!({
        "rig": rig.name, "shaft": shaft, "teeth": gear, "hi": o.hi, "channel": channel,
        "manifest": manifest.display().to_string(), "revs_per_block": o.revs_per_block,
        "false_alarm_rate": health_indicator::FALSE_ALARM_RATE,
        "alarm_thresholds": thresholds,
        "training_files": train_inputs.iter().map(|i| i.path.display().to_string()).collect::<Vec<_>>(),
        "held_out_healthy_files": held_out,
        "states": ev.states, "cells": ev.cells, "gear_evidence_auc": ev.gear_evidence_auc,
        "files": files_json, "indicators": score_json["indicators"],
        "warnings": warnings,
    });
    Ok(ChannelEvaluation {
        channel: channel.to_string(),
        outcomes,
        scored,
        evaluation: ev,
        thresholds,
        held_out_healthy: held_out,
        summary,
        files_csv: csv,
        warnings,
    })
}

/// The per-recording evaluation of several channels.
#[derive(Debug, Clone)]
pub struct RecordingEvaluation {
    /// One outcome per test file: the verdict from every channel, the evaluated HI's blocks
    /// of every channel pooled, the largest file σ over the channels.
    pub outcomes: Vec<FileOutcome>,
    /// Per state and cell, as for one channel.
    pub evaluation: FileEvaluation,
    /// The distinct recording thresholds.
    pub thresholds: Vec<f64>,
    /// The top-level `evaluation.json` (every channel's summary under `channels`, the
    /// per-recording one under `recording`).
    pub summary: Value,
    /// `recordings.csv`.
    pub csv: String,
}

/// One verdict per recording from the channels' evaluations of one plan (the same test files
/// in the same order): `diagnose_recording` per file, summarised like a channel.
pub fn evaluate_recordings(
    rig: &Rig,
    manifest: &Path,
    plan: &ManifestPlan,
    o: &ManifestEvalOptions,
    runs: &[ChannelEvaluation],
) -> Result<RecordingEvaluation> {
    let first = runs
        .first()
        .ok_or_else(|| input_error("channel", "no channel evaluated".into()))?;
    let differ = |c: &str| input_error("channel", format!("channel {c}: test files differ"));
    let mut outcomes = Vec::new();
    let mut files_json = Vec::new();
    let mut csv = String::from(
        "file,state,condition,file_sigma,alarm,threshold,kind,shaft,teeth,largest_sigma,deciding_channel,evidence_ratio,expect,expect_ok\n",
    );
    let mut thresholds: Vec<f64> = Vec::new();
    for (k, o0) in first.outcomes.iter().enumerate() {
        let mut per = Vec::new();
        for r in runs {
            let out = r
                .outcomes
                .get(k)
                .filter(|x| x.file == o0.file)
                .ok_or_else(|| differ(&r.channel))?;
            let sc = r.scored.get(k).ok_or_else(|| differ(&r.channel))?;
            per.push((r.channel.clone(), out, &sc.diagnosis));
        }
        let diag: Vec<(String, &FileDiagnosis)> =
            per.iter().map(|(c, _, d)| (c.clone(), *d)).collect();
        let rec = health_indicator::diagnose_recording(&o0.file, &diag)?;
        push_threshold(&mut thresholds, rec.verdict.threshold);
        let outcome = FileOutcome {
            file: o0.file.clone(),
            state: o0.state.clone(),
            condition: o0.condition.clone(),
            reference_speed_hz: o0.reference_speed_hz,
            block_sigmas: per
                .iter()
                .flat_map(|(_, x, _)| x.block_sigmas.iter().copied())
                .collect(),
            file_sigma: per
                .iter()
                .map(|(_, x, _)| x.file_sigma)
                .fold(f64::NEG_INFINITY, f64::max),
            localisation: rec.verdict.clone(),
            expect: o0.expect.clone(),
        };
        let l = &rec.verdict;
        let ok = outcome.expect.as_ref().map(|e| e.matches(l));
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            outcome.file,
            outcome.state,
            outcome.condition,
            outcome.file_sigma,
            verdict_cells(l),
            rec.channel.clone().unwrap_or_default(),
            l.evidence_ratio,
            outcome
                .expect
                .as_ref()
                .map(Expect::text)
                .unwrap_or_default(),
            ok.map(|b| b.to_string()).unwrap_or_default()
        ));
        let mut j = recording_json(&rec, &outcome.condition);
        j["file"] = json!(outcome.file);
        j["state"] = json!(outcome.state);
        j["file_sigma"] = json!(outcome.file_sigma);
        j["expect"] = json!(outcome.expect.as_ref().map(Expect::text));
        j["expect_ok"] = json!(ok);
        files_json.push(j);
        outcomes.push(outcome);
    }
    let ev = summarise_files(&outcomes)?;
    let recording = json!({
        "channels": runs.iter().map(|r| r.channel.clone()).collect::<Vec<_>>(),
        "coexisting_weight": health_indicator::RECORDING_COEXISTING_WEIGHT,
        "alarm_thresholds": thresholds,
        "states": ev.states, "cells": ev.cells, "gear_evidence_auc": ev.gear_evidence_auc,
        "files": files_json,
    });
    let mut per_channel = serde_json::Map::new();
    for r in runs {
        per_channel.insert(r.channel.clone(), r.summary.clone());
    }
    let summary = json!({
        "rig": rig.name, "shaft": plan.shaft, "teeth": plan.gear, "hi": o.hi,
        "manifest": manifest.display().to_string(), "revs_per_block": o.revs_per_block,
        "false_alarm_rate": health_indicator::FALSE_ALARM_RATE,
        "channels": per_channel, "recording": recording,
    });
    Ok(RecordingEvaluation {
        outcomes,
        evaluation: ev,
        thresholds,
        summary,
        csv,
    })
}

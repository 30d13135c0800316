//! The PyO3 module `gearlab._gearlab`: thin wrappers over [`crate::chain`], [`crate::signal`],
//! [`crate::health`] and the library crates. Arrays come in as anything NumPy can turn into
//! float64 (lists, float32, non-contiguous views: copied and converted), go out as float64
//! NumPy arrays; NaN and infinite samples are refused. Library errors raise `OSError` when an
//! operating-system I/O error is their cause and `ValueError` otherwise, with the library's
//! message. Long calls release the GIL.

use std::path::{Path, PathBuf};

use health_indicator::{EnsembleBaseline, FeatureParams, GearRef, ModelSet};
use numpy::ndarray::{ArrayViewD, Axis};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn};
use order_tracking::io::{Measurement, record};
use order_tracking::{AnalysisOptions, Rig, read_measurement};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use serde_json::Value;

use crate::chain::{self, Chain, SimRequest};
use crate::error::Error;
use crate::health::{self, FitOptions};
use crate::signal::{self, Derived, TsaOptions};

/// A library error as the Python exception of its kind.
fn err(e: Error) -> PyErr {
    if e.is_io() {
        PyOSError::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

fn invalid(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// Array-like input converted to float64 by NumPy.
type Arr<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// 1-D or 2-D float input: one signal, or one signal per row.
enum Rows {
    One(Vec<f64>),
    Two(Vec<Vec<f64>>),
}

impl Rows {
    fn rows(&self) -> Vec<&[f64]> {
        match self {
            Rows::One(v) => vec![v.as_slice()],
            Rows::Two(r) => r.iter().map(Vec::as_slice).collect(),
        }
    }
}

fn finite(name: &str, v: Vec<f64>) -> PyResult<Vec<f64>> {
    signal::check_finite(name, &v).map_err(err)?;
    Ok(v)
}

fn view_vec1(name: &str, v: &ArrayViewD<'_, f64>) -> PyResult<Vec<f64>> {
    if v.ndim() != 1 {
        return Err(invalid(format!(
            "{name}: expected a 1-D array, got shape {:?}",
            v.shape()
        )));
    }
    finite(name, v.iter().copied().collect())
}

fn vec1(name: &str, a: &Arr<'_>) -> PyResult<Vec<f64>> {
    view_vec1(name, &a.as_array())
}

fn rows(name: &str, a: &Arr<'_>) -> PyResult<Rows> {
    let v = a.as_array();
    match v.ndim() {
        1 => Ok(Rows::One(view_vec1(name, &v)?)),
        2 => {
            let mut out = Vec::with_capacity(v.shape()[0]);
            for (i, r) in v.axis_iter(Axis(0)).enumerate() {
                out.push(finite(
                    &format!("{name} row {i}"),
                    r.iter().copied().collect(),
                )?);
            }
            Ok(Rows::Two(out))
        }
        _ => Err(invalid(format!(
            "{name}: expected a 1-D or 2-D array, got shape {:?}",
            v.shape()
        ))),
    }
}

fn arr1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v).into_any()
}

fn arr2<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> PyResult<Bound<'py, PyAny>> {
    PyArray2::from_vec2(py, rows)
        .map(Bound::into_any)
        .map_err(|e| invalid(e.to_string()))
}

/// `Rows` shaped output: a 1-D array for 1-D input, 2-D for 2-D.
fn shaped<'py>(py: Python<'py>, input: &Rows, out: Vec<Vec<f64>>) -> PyResult<Bound<'py, PyAny>> {
    match input {
        Rows::One(_) => Ok(arr1(py, out.into_iter().next().unwrap_or_default())),
        Rows::Two(_) => arr2(py, &out),
    }
}

/// Tooth counts: an int or a sequence of ints.
fn teeth_arg(ob: &Bound<'_, PyAny>) -> PyResult<Vec<u32>> {
    if let Ok(z) = ob.extract::<u32>() {
        return Ok(vec![z]);
    }
    let v: Vec<u32> = ob
        .extract()
        .map_err(|_| invalid("teeth must be a positive int or a sequence of ints"))?;
    if v.is_empty() {
        return Err(invalid("teeth must not be empty"));
    }
    Ok(v)
}

/// A JSON value as Python objects (dict, list, str, int, float, bool, None).
fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<Value> {
    serde_json::to_value(v).map_err(|e| invalid(e.to_string()))
}

fn rig_dict<'py>(py: Python<'py>, rig: &Rig) -> PyResult<Bound<'py, PyAny>> {
    json_to_py(py, &to_json(rig)?)
}

fn load_rig(path: &Path) -> PyResult<Rig> {
    Rig::load(path).map_err(|e| err(e.into()))
}

/// The rig a file is read with: the given TOML, or the record's own for a gearlab record.
fn rig_for(path: &Path, rig: Option<&Path>) -> PyResult<Rig> {
    if let Some(r) = rig {
        return load_rig(r);
    }
    let is_record = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if !is_record {
        return Err(invalid(format!(
            "{}: rig= is needed (only gearlab records describe their own rig)",
            path.display()
        )));
    }
    record::read(path)
        .and_then(|r| r.rig())
        .map_err(|e| err(e.into()))
}

/// Raises each warning as a Python `UserWarning`.
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    if warnings.is_empty() {
        return Ok(());
    }
    let w = py.import("warnings")?;
    for msg in warnings {
        w.call_method1("warn", (msg.as_str(),))?;
    }
    Ok(())
}

/// The files of `diagnose`: `data` (paths) or `manifest`, labelled as `gearlab score` does.
fn diagnose_inputs(
    set: &ModelSet,
    data: Option<&Bound<'_, PyAny>>,
    manifest: Option<&Path>,
) -> PyResult<Vec<health::Input>> {
    let files = match data {
        Some(d) => {
            paths_arg(d)?.ok_or_else(|| invalid("data must be a path or a list of paths"))?
        }
        None => Vec::new(),
    };
    health::score_inputs(set, &files, manifest).map_err(|e| err(e.into()))
}

/// Scores the files with each model (one per channel) and returns the `localisation`
/// entries `gearlab score --json` prints: per file with one model, per recording with several.
fn diagnose_files(
    py: Python<'_>,
    models: &[&HealthModel],
    data: Option<&Bound<'_, PyAny>>,
    manifest: Option<PathBuf>,
    rig: Option<PathBuf>,
) -> PyResult<Vec<Value>> {
    let first = models
        .first()
        .ok_or_else(|| invalid("models: none given"))?;
    let provs = models
        .iter()
        .map(|m| health::Provenance::of(&m.set, "the model").map_err(|e| err(e.into())))
        .collect::<PyResult<Vec<_>>>()?;
    let inputs = diagnose_inputs(&first.set, data, manifest.as_deref())?;
    let rig = match &rig {
        Some(p) => Some((load_rig(p)?, p.display().to_string())),
        None => None,
    };
    let pairs: Vec<(&ModelSet, &health::Provenance)> =
        models.iter().map(|m| &m.set).zip(&provs).collect();
    let (values, warnings) = py
        .detach(|| -> crate::Result<(Vec<Value>, Vec<String>)> {
            let per = health::score_channels(
                &pairs,
                rig.as_ref().map(|(r, o)| (r, o.as_str())),
                &inputs,
                |_, _| {},
            )?;
            // each channel's report as `gearlab score --json` builds it (its warnings, and with
            // one model its `localisation`)
            let several = per.len() > 1;
            let mut warnings: Vec<String> = per
                .iter()
                .flat_map(|c| c.rig_warnings.iter().cloned())
                .collect();
            let mut reports = Vec::with_capacity(per.len());
            for c in &per {
                let (report, _) = health::score_report(&c.scored, &c.provenance, false);
                for w in report["warnings"].as_array().into_iter().flatten() {
                    let w = w.as_str().unwrap_or_default();
                    warnings.push(if several {
                        format!("{}: {w}", c.channel)
                    } else {
                        w.to_string()
                    });
                }
                reports.push(report);
            }
            let values = if several {
                health::recording_verdicts(&per, &inputs)?
                    .iter()
                    .zip(&inputs)
                    .map(|(r, i)| health::recording_json(r, &i.label))
                    .collect()
            } else {
                reports[0]["localisation"]
                    .as_array()
                    .cloned()
                    .unwrap_or_default()
            };
            Ok((values, warnings))
        })
        .map_err(err)?;
    warn_all(py, &warnings)?;
    Ok(values)
}

/// One verdict per recording from several sensors, as `gearlab score --model A --model B
/// --json` gives them in `localisation` (`docs/detector.md` §10, "One verdict per recording"):
/// `models`, one `HealthModel` per channel (each fitted on its own channel); `data` (paths)
/// or `manifest` as for `HealthModel.diagnose`. One dict per file: the verdict's keys as
/// `HealthModel.diagnose` gives them, plus "deciding_channel" and "channels" (each channel's
/// localisation under the recording's threshold, with its "channel"). Warnings are raised as
/// `UserWarning`, prefixed with the channel. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (models, data=None, manifest=None, rig=None))]
fn diagnose_recordings<'py>(
    py: Python<'py>,
    models: Vec<PyRef<'py, HealthModel>>,
    data: Option<&Bound<'py, PyAny>>,
    manifest: Option<PathBuf>,
    rig: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let refs: Vec<&HealthModel> = models.iter().map(|m| &**m).collect();
    if refs.len() < 2 {
        return Err(invalid(
            "models: give one model per channel, at least two (one model: HealthModel.diagnose)",
        ));
    }
    let out = PyList::empty(py);
    for v in diagnose_files(py, &refs, data, manifest, rig)? {
        out.append(json_to_py(py, &v)?)?;
    }
    Ok(out)
}

/// The file-level, condition-aware evaluation of a labelled manifest, as `gearlab evaluate
/// --manifest MANIFEST --rig RIG` does (`docs/detector.md` §10): `manifest` a CSV with header
/// `path,condition,state` and optionally `split` (`train`/`test`) and `expect` (`healthy`,
/// `other`, `gear` or `SHAFT/TEETH`), paths relative to it. One model set is fitted on the
/// training files (`split = train`, else a seeded draw of `test_fraction` of the healthy files
/// held out), every test file is scored against its own condition and nearest speed and
/// localised; per state the AUC of the `hi` of gear `gear` (teeth) on `shaft` against the
/// held-out healthy files, median σ, alarm rate and localisation accuracy. `channels`: each
/// evaluated on its own; with several, one verdict per recording is added.
///
/// Returns the dict the command writes to `OUT/evaluation.json`: with one channel its
/// evaluation ({"states", "cells", "files", "gear_evidence_auc", "alarm_thresholds",
/// "held_out_healthy_files", "training_files", "indicators", …}); with several {"channels":
/// {name: that dict}, "recording": {"states", "cells", "files", "gear_evidence_auc", …}, …}.
/// Everything is checked before any file is read. Warnings are raised as `UserWarning`.
/// Releases the GIL.
#[pyfunction]
#[pyo3(signature = (manifest, rig, shaft=None, gear=None, channels=None, hi="sensitive", revs_per_block=4, bandwidth_orders=None, calibration="leave-one-out", test_fraction=0.1, seed=0))]
#[allow(clippy::too_many_arguments)]
fn evaluate_manifest<'py>(
    py: Python<'py>,
    manifest: PathBuf,
    rig: PathBuf,
    shaft: Option<String>,
    gear: Option<u32>,
    channels: Option<Vec<String>>,
    hi: &str,
    revs_per_block: usize,
    bandwidth_orders: Option<u32>,
    calibration: &str,
    test_fraction: f64,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    use gear_experiment::file_eval::{
        ManifestEvalOptions, evaluate_channel, evaluate_recordings, plan_manifest,
    };
    let r = load_rig(&rig)?;
    let o = ManifestEvalOptions {
        shaft,
        gear,
        channels: channels.unwrap_or_default(),
        hi: hi.to_string(),
        revs_per_block,
        bandwidth_orders,
        calibration: health::calibration(calibration).map_err(|e| err(e.into()))?,
        test_fraction,
        seed,
    };
    let (summary, warnings) = py
        .detach(|| -> gear_experiment::Result<(Value, Vec<String>)> {
            let plan = plan_manifest(&r, &manifest, &o)?;
            let mut runs = Vec::new();
            for c in &plan.channels {
                runs.push(evaluate_channel(&r, &rig, &manifest, &plan, c, &o, |_| {})?);
            }
            let several = runs.len() > 1;
            let warnings = runs
                .iter()
                .flat_map(|run| {
                    run.warnings.iter().map(move |w| {
                        if several {
                            format!("{}: {w}", run.channel)
                        } else {
                            w.clone()
                        }
                    })
                })
                .collect();
            let summary = match runs.as_slice() {
                [one] => one.summary.clone(),
                _ => evaluate_recordings(&r, &manifest, &plan, &o, &runs)?.summary,
            };
            Ok((summary, warnings))
        })
        .map_err(|e| err(e.into()))?;
    warn_all(py, &warnings)?;
    json_to_py(py, &summary)
}

/// Simulates one record of the 13-DOF gear-pair model, as `gearlab simulate` does.
///
/// config: model config TOML (None: the embedded paper helical rig); fault: a state of the
/// fault catalogue (healthy, CT1..CT4, BT1..BT6, MT); speed_rps: input shaft speed in rev/s;
/// seconds: recorded duration in s; seed: noise and speed-fluctuation seed; catalogue: fault
/// catalogue TOML (None: the embedded one); transient_s: discarded start-up in s. Each of
/// speed_rps, seconds, seed, transient_s may be None to keep the config's value.
///
/// Returns {"fs_hz": Hz, "channels": {"vertical", "horizontal", "axial": accelerations in g},
/// "tach": tachometer pulse train (V), "meta": {state, speed_rps, seed, config, config_hash,
/// pulse_times_s (s), speed_input_rps / speed_output_rps (rev/s), gms_n_per_m (N/m),
/// mesh_force_n (N), rig, units, wall_s, …}}. Releases the GIL while solving.
#[pyfunction]
#[pyo3(
    signature = (config=None, fault="healthy", speed_rps=Some(45.0), seconds=Some(1.0), seed=Some(0), catalogue=None, transient_s=None),
    text_signature = "(config=None, fault='healthy', speed_rps=45.0, seconds=1.0, seed=0, catalogue=None, transient_s=None)"
)]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    fault: &str,
    speed_rps: Option<f64>,
    seconds: Option<f64>,
    seed: Option<u64>,
    catalogue: Option<PathBuf>,
    transient_s: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let req = SimRequest {
        fault: fault.to_string(),
        speed_rps,
        seconds,
        transient_s,
        seed,
    };
    let sim = py
        .detach(|| {
            let c = Chain::load(config.as_deref(), catalogue.as_deref())?;
            chain::simulate(&c, &req)
        })
        .map_err(err)?;
    warn_all(py, &sim.warnings)?;
    let rec = sim.record;
    let rig = gear_experiment::bridge::rig_of(&rec);
    let out = PyDict::new(py);
    out.set_item("fs_hz", rec.fs_hz)?;
    let ch = PyDict::new(py);
    ch.set_item("vertical", arr1(py, rec.vertical_g))?;
    ch.set_item("horizontal", arr1(py, rec.horizontal_g))?;
    ch.set_item("axial", arr1(py, rec.axial_g))?;
    out.set_item("channels", ch)?;
    out.set_item("tach", arr1(py, rec.tach))?;
    let meta = json_to_py(py, &to_json(&rec.meta)?)?;
    let meta = meta.cast_into::<PyDict>()?;
    meta.set_item("config", &sim.origin)?;
    meta.set_item("config_hash", &sim.config_hash)?;
    meta.set_item("wall_s", sim.wall_s)?;
    meta.set_item("pulse_times_s", arr1(py, rec.pulse_times_s))?;
    meta.set_item("speed_input_rps", arr1(py, rec.speed_input_rps))?;
    meta.set_item("speed_output_rps", arr1(py, rec.speed_output_rps))?;
    meta.set_item("gms_n_per_m", arr1(py, rec.gms_n_per_m))?;
    meta.set_item("mesh_force_n", arr1(py, rec.mesh_force_n))?;
    meta.set_item("rig", rig_dict(py, &rig)?)?;
    let units = PyDict::new(py);
    for (k, u) in [
        ("vertical", "g"),
        ("horizontal", "g"),
        ("axial", "g"),
        ("tach", "V"),
    ] {
        units.set_item(k, u)?;
    }
    meta.set_item("units", units)?;
    out.set_item("meta", meta)?;
    Ok(out)
}

fn measurement_dict<'py>(
    py: Python<'py>,
    m: Measurement,
    rig: &Rig,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("fs_hz", m.fs_hz)?;
    let ch = PyDict::new(py);
    let mut tach = None;
    for c in m.channels {
        if c.name == rig.tach.channel {
            tach = Some(c.data);
        } else {
            ch.set_item(&c.name, arr1(py, c.data))?;
        }
    }
    out.set_item("channels", ch)?;
    match tach {
        Some(t) => out.set_item("tach", arr1(py, t))?,
        None => out.set_item("tach", py.None())?,
    }
    let meta = PyDict::new(py);
    meta.set_item("source", m.source.display().to_string())?;
    meta.set_item("rig", rig_dict(py, rig)?)?;
    match m.pulse_times_s {
        Some(p) => meta.set_item("pulse_times_s", arr1(py, p))?,
        None => meta.set_item("pulse_times_s", py.None())?,
    }
    out.set_item("meta", meta)?;
    Ok(out)
}

/// Reads a measured file (every format `gearlab analyze` reads: text/CSV columns, zipped text,
/// WAV, .npy, gearlab record sidecar .json) with a rig description (TOML; None only for a
/// gearlab record, which describes its own rig).
///
/// Returns {"fs_hz": Hz, "channels": {name: array in the file's unit, tachometer excluded},
/// "tach": the rig's tachometer channel (or None), "meta": {source, rig, pulse_times_s (s, when
/// the file carries them, else None)}}.
#[pyfunction]
#[pyo3(signature = (path, rig=None))]
fn read<'py>(py: Python<'py>, path: PathBuf, rig: Option<PathBuf>) -> PyResult<Bound<'py, PyDict>> {
    let rig = rig_for(&path, rig.as_deref())?;
    let m = py
        .detach(|| read_measurement(&path, &rig))
        .map_err(|e| err(e.into()))?;
    measurement_dict(py, m, &rig)
}

/// The image periods of a shaft turning at `ratio_to_tach` × the tachometer shaft, given the
/// ratios of the rig's other shafts: the block periods (in revolutions of this shaft) at which
/// another shaft's orders fold onto this shaft's SA, as `gearlab fit` computes them for the
/// own-orders HIs (pass them to `HealthModel.fit_sa(..., image_periods=)`).
#[pyfunction]
fn image_periods(ratio_to_tach: f64, other_ratios: Vec<f64>) -> PyResult<Vec<u32>> {
    if !(ratio_to_tach.is_finite() && ratio_to_tach > 0.0)
        || other_ratios.iter().any(|r| !(r.is_finite() && *r > 0.0))
    {
        return Err(invalid("the ratios must be positive numbers"));
    }
    Ok(health_indicator::image_periods(
        ratio_to_tach,
        &other_ratios,
    ))
}

/// Pulse times (s) of a raw tachometer signal sampled at fs_hz (Hz): a Schmitt trigger at
/// `threshold` (default: midway between the signal's 0.1 % and 99.9 % levels) with a
/// hysteresis of `hysteresis` × the low-to-high range; each time is interpolated linearly
/// between the two samples around the crossing.
#[pyfunction]
#[pyo3(signature = (tach, fs_hz, threshold=None, hysteresis=0.1))]
fn tach_pulses<'py>(
    py: Python<'py>,
    tach: Arr<'py>,
    fs_hz: f64,
    threshold: Option<f64>,
    hysteresis: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let x = vec1("tach", &tach)?;
    let p = py
        .detach(|| signal::tach_pulses(&x, fs_hz, threshold, hysteresis))
        .map_err(err)?;
    Ok(arr1(py, p))
}

/// Speed of the tachometer shaft from a tachometer signal, as MATLAB's `tachorpm` returns it:
/// (rpm, t), the speed in rev/min at every sample time t = i / fs_hz (s). The pulses are found
/// as by `tach_pulses`; the speed is the derivative of the monotone PCHIP through them (the
/// shaft angle `tsa` resamples with), the end slopes outside the pulsed span. (MATLAB fits a
/// least-squares spline to the pulse-gap speeds instead, so the two differ where the speed
/// changes within a few pulses.)
#[pyfunction]
#[pyo3(signature = (tach, fs_hz, pulses_per_rev=1, threshold=None, hysteresis=0.1))]
fn tachorpm<'py>(
    py: Python<'py>,
    tach: Arr<'py>,
    fs_hz: f64,
    pulses_per_rev: u32,
    threshold: Option<f64>,
    hysteresis: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    let x = vec1("tach", &tach)?;
    let n = x.len();
    let rpm = py
        .detach(|| {
            let p = signal::tach_pulses(&x, fs_hz, threshold, hysteresis)?;
            signal::tachorpm(&p, pulses_per_rev, n, fs_hz)
        })
        .map_err(err)?;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs_hz).collect();
    PyTuple::new(py, [arr1(py, rpm), arr1(py, t)])
}

/// Time-synchronous average of x (sampled at fs_hz, Hz) over the revolutions of a shaft, as
/// `gearlab analyze` computes it: the shaft angle is the monotone PCHIP through the tachometer
/// pulses (times in s; `pulses_per_rev` per revolution of the tachometer shaft; the averaged
/// shaft turns at `ratio_to_tach` times the tachometer shaft), x is low-passed when the angular
/// sampling cannot carry its band (anti_alias) and resampled by cubic spline at
/// `samples_per_rev` points per revolution (a power of two; None: the smallest at or above the
/// samples per revolution at the lowest speed), then averaged.
///
/// Returns the SA of every whole revolution (1-D, at least 2 revolutions), or with
/// `revs_per_block` one SA per block of that many revolutions (2-D: blocks × samples; a final
/// partial block is dropped). Releases the GIL.
#[pyfunction]
#[pyo3(signature = (x, fs_hz, pulse_times_s, pulses_per_rev=1, samples_per_rev=None, revs_per_block=None, ratio_to_tach=1.0, anti_alias=true))]
#[allow(clippy::too_many_arguments)]
fn tsa<'py>(
    py: Python<'py>,
    x: Arr<'py>,
    fs_hz: f64,
    pulse_times_s: Arr<'py>,
    pulses_per_rev: u32,
    samples_per_rev: Option<usize>,
    revs_per_block: Option<usize>,
    ratio_to_tach: f64,
    anti_alias: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let x = vec1("x", &x)?;
    let p = vec1("pulse_times_s", &pulse_times_s)?;
    let o = TsaOptions {
        pulses_per_rev,
        ratio_to_tach,
        samples_per_rev,
        revs_per_block,
        anti_alias,
    };
    let r = py.detach(|| signal::tsa(&x, fs_hz, &p, &o)).map_err(err)?;
    if revs_per_block.is_some() {
        arr2(py, &r.blocks)
    } else {
        Ok(arr1(py, r.blocks.into_iter().next().unwrap_or_default()))
    }
}

fn derived_py<'py>(
    py: Python<'py>,
    sa: Arr<'py>,
    teeth: &Bound<'py, PyAny>,
    sidebands: u32,
    shaft_orders: u32,
    which: Derived,
) -> PyResult<Bound<'py, PyAny>> {
    let input = rows("sa", &sa)?;
    let teeth = teeth_arg(teeth)?;
    let out = py
        .detach(|| {
            input
                .rows()
                .into_iter()
                .map(|r| signal::derived(r, which, &teeth, sidebands, shaft_orders))
                .collect::<crate::Result<Vec<_>>>()
        })
        .map_err(err)?;
    shaped(py, &input, out)
}

/// Regular signal of a synchronous average (1-D, or 2-D: one SA per row): shaft orders
/// 1..=shaft_orders plus every gearmesh harmonic of each gear (`teeth`: an int or the tooth
/// counts of every gear on the shaft) with its ±sidebands shaft-order sidebands; DC removed.
/// Same unit as sa.
#[pyfunction]
#[pyo3(signature = (sa, teeth, sidebands=2, shaft_orders=7))]
fn regular<'py>(
    py: Python<'py>,
    sa: Arr<'py>,
    teeth: &Bound<'py, PyAny>,
    sidebands: u32,
    shaft_orders: u32,
) -> PyResult<Bound<'py, PyAny>> {
    derived_py(py, sa, teeth, sidebands, shaft_orders, Derived::Regular)
}

/// Residual signal: the SA (1-D or 2-D, one per row) without its gearmesh harmonics i·z of
/// every gear in `teeth` (and DC); sidebands kept. Same unit as sa.
#[pyfunction]
#[pyo3(signature = (sa, teeth))]
fn residual<'py>(
    py: Python<'py>,
    sa: Arr<'py>,
    teeth: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    derived_py(py, sa, teeth, 0, 0, Derived::Residual)
}

/// Difference signal: the SA (1-D or 2-D, one per row) without the regular signal (see
/// `regular`: shaft orders 1..=shaft_orders, the gearmesh harmonics of every gear in `teeth`
/// and their ±sidebands) and DC, as `gearlab analyze` writes it. Same unit as sa.
#[pyfunction]
#[pyo3(signature = (sa, teeth, sidebands=2, shaft_orders=7))]
fn difference<'py>(
    py: Python<'py>,
    sa: Arr<'py>,
    teeth: &Bound<'py, PyAny>,
    sidebands: u32,
    shaft_orders: u32,
) -> PyResult<Bound<'py, PyAny>> {
    derived_py(py, sa, teeth, sidebands, shaft_orders, Derived::Difference)
}

/// Envelope |x + i·H(x)| of a periodic signal (1-D, or 2-D: one per row) by the FFT Hilbert
/// transform. Same unit as x.
#[pyfunction]
fn envelope<'py>(py: Python<'py>, x: Arr<'py>) -> PyResult<Bound<'py, PyAny>> {
    let input = rows("x", &x)?;
    let out = py
        .detach(|| {
            input
                .rows()
                .into_iter()
                .map(signal::envelope)
                .collect::<crate::Result<Vec<_>>>()
        })
        .map_err(err)?;
    shaped(py, &input, out)
}

/// The whole order-tracking chain of `gearlab analyze` on one file: tachometer pulses, angular
/// resampling of `shaft` (default: the rig's default shaft), synchronous average of `channel`
/// (default: the rig's default channel) over every whole revolution and, with revs_per_block,
/// per block.
///
/// Returns {"sa", "residual", "difference", "envelope": 1-D arrays over one revolution (the
/// channel's unit), "spectrum": SA order amplitudes (bin k = shaft order k), "blocks": 2-D
/// (blocks × samples), "shaft", "channel", "speed_hz", "speed_min_hz", "speed_max_hz" (rev/s),
/// "samples_per_rev", "revolutions", "anti_alias_cutoff_hz" (Hz or None)}.
#[pyfunction]
#[pyo3(signature = (path, rig=None, shaft=None, channel=None, revs_per_block=None, samples_per_rev=None))]
fn analyze<'py>(
    py: Python<'py>,
    path: PathBuf,
    rig: Option<PathBuf>,
    shaft: Option<String>,
    channel: Option<String>,
    revs_per_block: Option<usize>,
    samples_per_rev: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if revs_per_block == Some(0) {
        return Err(invalid("revs_per_block must be at least 1"));
    }
    let rig = rig_for(&path, rig.as_deref())?;
    let opts = AnalysisOptions {
        shaft,
        channel,
        revs_per_block,
        samples_per_rev,
        ..AnalysisOptions::default()
    };
    let a = py
        .detach(|| {
            let m = read_measurement(&path, &rig)?;
            order_tracking::analyze(&m, &rig, &opts)
        })
        .map_err(|e| err(e.into()))?;
    let out = PyDict::new(py);
    let b = a.overall;
    out.set_item("spectrum", arr1(py, b.spectrum.amplitudes()))?;
    out.set_item("sa", arr1(py, b.sa))?;
    out.set_item("residual", arr1(py, b.residual))?;
    out.set_item("difference", arr1(py, b.difference))?;
    out.set_item("envelope", arr1(py, b.envelope))?;
    let blocks: Vec<Vec<f64>> = a.blocks.into_iter().map(|b| b.sa).collect();
    out.set_item("blocks", arr2(py, &blocks)?)?;
    out.set_item("shaft", a.shaft)?;
    out.set_item("channel", a.channel)?;
    out.set_item("speed_hz", a.speed_hz)?;
    out.set_item("speed_min_hz", a.speed_min_hz)?;
    out.set_item("speed_max_hz", a.speed_max_hz)?;
    out.set_item("samples_per_rev", a.samples_per_rev)?;
    out.set_item("revolutions", a.revolutions)?;
    out.set_item("anti_alias_cutoff_hz", a.anti_alias_cutoff_hz)?;
    Ok(out)
}

/// Short names of the classic CIs → feature names.
const ALIASES: [(&str, &str); 8] = [
    ("rms", "sa.rms"),
    ("kurtosis", "sa.kurtosis"),
    ("fm0", "sa.fm0"),
    ("sideband_level", "sa.sideband_level"),
    ("fm4", "diff.fm4"),
    ("m6a", "diff.m6a"),
    ("m8a", "diff.m8a"),
    ("energy_ratio", "diff.energy_ratio"),
];

fn baseline_arg(ob: Option<&Bound<'_, PyAny>>) -> PyResult<Option<EnsembleBaseline>> {
    let Some(ob) = ob else { return Ok(None) };
    if ob.is_none() {
        return Ok(None);
    }
    let get = |k: &str| -> PyResult<f64> {
        ob.get_item(k)
            .and_then(|v| v.extract::<f64>())
            .map_err(|_| invalid(format!("baseline must be a dict with a float {k:?}")))
    };
    Ok(Some(EnsembleBaseline {
        residual_variance: get("residual_variance")?,
        envelope_variance: get("envelope_variance")?,
    }))
}

fn metrics_map(
    f: &health_indicator::Features,
    na4: f64,
    nb4: f64,
    all: bool,
) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = f
        .names
        .iter()
        .zip(&f.values)
        .filter(|(n, _)| gear_experiment::health::is_shown(n, all))
        .map(|(n, v)| (n.clone(), *v))
        .collect();
    out.push(("res.na4".into(), na4));
    out.push(("nb.nb4".into(), nb4));
    for (short, long) in ALIASES {
        if let Some(v) = f.get(long) {
            out.push((short.into(), v));
        }
    }
    out.push(("na4".into(), na4));
    out.push(("nb4".into(), nb4));
    out
}

/// Condition metrics of a synchronous average (one revolution, 2^k samples) of a gear with
/// `teeth` teeth on a shaft carrying gears `shaft_teeth` (default [teeth]), with the values
/// `gearlab score` reports: every feature by name (`sa.*`, `diff.*`, `res.*`, `env.*`, `nb.*`,
/// the sensitive HI's segment RMS `segIII.rms`, and with all_features each segment's spectral
/// energies), plus the short names rms, kurtosis, fm0, fm4, m6a, m8a, na4, nb4, energy_ratio,
/// sideband_level. NA4 and NB4 are against `baseline` ({"residual_variance",
/// "envelope_variance"}, e.g. `HealthModel.baseline(...)`), or without one against the record
/// itself (NA4 is then the residual's kurtosis). Values are in the SA's unit to the metric's
/// power (RMS, p2p: the SA's unit; kurtosis-type metrics: dimensionless).
///
/// 1-D sa gives {name: float}; 2-D (one SA per row) gives {name: array over the rows}.
#[pyfunction]
#[pyo3(signature = (sa, teeth, shaft_teeth=None, bandwidth_orders=None, segment_width_orders=None, sidebands_removed=2, difference_sidebands=2, difference_shaft_orders=7, baseline=None, all_features=false))]
#[allow(clippy::too_many_arguments)]
fn condition_metrics<'py>(
    py: Python<'py>,
    sa: Arr<'py>,
    teeth: u32,
    shaft_teeth: Option<Vec<u32>>,
    bandwidth_orders: Option<u32>,
    segment_width_orders: Option<u32>,
    sidebands_removed: u32,
    difference_sidebands: u32,
    difference_shaft_orders: u32,
    baseline: Option<Bound<'py, PyAny>>,
    all_features: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let input = rows("sa", &sa)?;
    let base = baseline_arg(baseline.as_ref())?;
    let shaft_teeth = shaft_teeth.unwrap_or_else(|| vec![teeth]);
    let gear = GearRef::new("array", "shaft", &health::gear_name(teeth), teeth);
    let params = FeatureParams {
        sidebands_removed,
        segment_width_orders,
        bandwidth_orders,
        difference_sidebands,
        difference_shaft_orders,
    };
    let maps = py
        .detach(|| {
            input
                .rows()
                .into_iter()
                .map(|r| {
                    signal::condition_metrics(r, &gear, &shaft_teeth, &params, base.as_ref())
                        .map(|(f, na4, nb4)| metrics_map(&f, na4, nb4, all_features))
                })
                .collect::<crate::Result<Vec<_>>>()
        })
        .map_err(err)?;
    let out = PyDict::new(py);
    match input {
        Rows::One(_) => {
            for (k, v) in maps.into_iter().next().unwrap_or_default() {
                out.set_item(k, v)?;
            }
        }
        Rows::Two(_) => {
            let names: Vec<String> = maps
                .first()
                .map(|m| m.iter().map(|(k, _)| k.clone()).collect())
                .unwrap_or_default();
            for (j, name) in names.iter().enumerate() {
                let col: Vec<f64> = maps
                    .iter()
                    .map(|m| m.get(j).map_or(f64::NAN, |(_, v)| *v))
                    .collect();
                out.set_item(name, arr1(py, col))?;
            }
        }
    }
    Ok(out)
}

/// Time-varying gear mesh stiffness over one gear revolution (multi-slice potential-energy
/// method with the damage-mask fault layer), as `gearlab stiffness` tabulates it.
///
/// Returns {"angle_rad": gear rotation (rad), "mesh_cycles", "gms_n_per_m": GMS (N/m),
/// "pairs_in_contact", "contact_length_m" (m), "load_centre_m" (m), "excitation_m" (m),
/// "state", "iso6336_mean_n_per_m" (N/m), "contact_ratio_total"}. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (config=None, fault="healthy", catalogue=None, points=None))]
fn stiffness<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    fault: &str,
    catalogue: Option<PathBuf>,
    points: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = py
        .detach(|| {
            let ch = Chain::load(config.as_deref(), catalogue.as_deref())?;
            chain::stiffness(&ch, fault, points.unwrap_or(4096))
        })
        .map_err(err)?;
    let out = PyDict::new(py);
    out.set_item("angle_rad", arr1(py, c.angle_rad))?;
    out.set_item("mesh_cycles", arr1(py, c.mesh_cycles))?;
    out.set_item("gms_n_per_m", arr1(py, c.gms_n_per_m))?;
    out.set_item("pairs_in_contact", arr1(py, c.pairs_in_contact))?;
    out.set_item("contact_length_m", arr1(py, c.contact_length_m))?;
    out.set_item("load_centre_m", arr1(py, c.load_centre_m))?;
    out.set_item("excitation_m", arr1(py, c.excitation_m))?;
    out.set_item("state", c.state)?;
    out.set_item("iso6336_mean_n_per_m", c.iso6336_mean_n_per_m)?;
    out.set_item("contact_ratio_total", c.contact_ratio_total)?;
    Ok(out)
}

/// Runs a controlled-degradation campaign, as `gearlab experiment CONFIG --out OUT` does
/// (without its figures and summary): every case simulated, analysed and stored in `out`
/// (resumable: cases already there are reused), both HIs fitted on the healthy training
/// records, and the evaluation tables written (`evaluation.csv`, `evaluation.json`,
/// `features.csv`). config: campaign TOML (None: the embedded paper campaign). Load the
/// outputs with `gearlab.load_campaign(out)`.
///
/// Returns {"out", "computed", "reused", "wall_s" (s), "table": one dict per variant, speed
/// (rev/s) and state}. Releases the GIL for the whole run.
#[pyfunction]
#[pyo3(signature = (config, out))]
fn run_campaign<'py>(
    py: Python<'py>,
    config: Option<PathBuf>,
    out: PathBuf,
) -> PyResult<Bound<'py, PyDict>> {
    use gear_experiment::campaign::config::CampaignConfig;
    use gear_experiment::campaign::evaluate;
    use gear_experiment::campaign::run::{RunOptions, Silent, run};
    let (outcome, rows, root) = py
        .detach(|| -> crate::Result<_> {
            let resolved = CampaignConfig::resolve(config.as_deref())?;
            let dir = gear_experiment::OutDir::create(&out)?;
            let outcome = run(&resolved, &dir, &RunOptions::default(), &Silent)?;
            if !outcome.failures.is_empty() {
                return Err(Error::Invalid(format!(
                    "{} case(s) failed (the others are saved; rerun to retry): {}",
                    outcome.failures.len(),
                    outcome.failures.join("; ")
                )));
            }
            if outcome.missing > 0 {
                return Err(Error::Invalid(format!(
                    "{} case(s) missing after the run",
                    outcome.missing
                )));
            }
            let ev = evaluate::evaluate(&resolved, dir.root(), &dir)?;
            evaluate::write_tables(&dir, &ev)?;
            Ok((outcome, ev.rows(), dir.root().display().to_string()))
        })
        .map_err(err)?;
    let d = PyDict::new(py);
    d.set_item("out", root)?;
    d.set_item("computed", outcome.computed)?;
    d.set_item("reused", outcome.reused)?;
    d.set_item("wall_s", outcome.wall_s)?;
    d.set_item("table", json_to_py(py, &to_json(&rows)?)?)?;
    Ok(d)
}

/// Fitted health models (the traditional and the sensitive HI per gear), in the JSON model
/// format of `gearlab fit` / `gearlab score`.
#[pyclass(module = "gearlab", name = "HealthModel", frozen)]
struct HealthModel {
    set: ModelSet,
}

fn row_dict<'py>(py: Python<'py>, r: &health::ScoreRow) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("file", &r.file)?;
    d.set_item("block", r.block)?;
    d.set_item("shaft", &r.shaft)?;
    d.set_item("gear", &r.gear)?;
    d.set_item("teeth", r.teeth)?;
    d.set_item("traditional_hi_sigma", r.traditional_hi_sigma)?;
    d.set_item("sensitive_hi_sigma", r.sensitive_hi_sigma)?;
    d.set_item("own_hi_sigma", r.own_hi_sigma)?;
    d.set_item("calibration", &r.calibration)?;
    d.set_item("speed_hz", r.speed_hz)?;
    let f = PyDict::new(py);
    for (k, v) in &r.features {
        f.set_item(k, v)?;
    }
    d.set_item("features", f)?;
    Ok(d)
}

fn paths_arg(ob: &Bound<'_, PyAny>) -> PyResult<Option<Vec<PathBuf>>> {
    if let Ok(p) = ob.extract::<PathBuf>() {
        return Ok(Some(vec![p]));
    }
    if ob.hasattr("__array__")? || ob.hasattr("__array_interface__")? {
        return Ok(None);
    }
    match ob.extract::<Vec<PathBuf>>() {
        Ok(v) => Ok(Some(v)),
        Err(_) => Ok(None),
    }
}

impl HealthModel {
    fn pretty(&self) -> PyResult<String> {
        let text = self.set.to_json().map_err(|e| err(e.into()))?;
        // as `gearlab fit` writes it: through a JSON value (sorted keys), pretty-printed
        let v: Value = serde_json::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        serde_json::to_string_pretty(&v).map_err(|e| invalid(e.to_string()))
    }

    fn model_for(
        &self,
        shaft: Option<&str>,
        gear: Option<&str>,
    ) -> PyResult<&health_indicator::Model> {
        let gears = self.set.gears();
        let pick: Vec<&GearRef> = gears
            .iter()
            .filter(|g| shaft.is_none_or(|s| g.shaft == s) && gear.is_none_or(|n| g.gear == n))
            .collect();
        let listed = || {
            gears
                .iter()
                .map(|g| format!("{}/{}", g.shaft, g.gear))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match pick.as_slice() {
            [one] => self
                .set
                .models
                .iter()
                .find(|m| &m.gear == *one)
                .ok_or_else(|| invalid("no model for the gear")),
            [] => Err(invalid(format!(
                "no model for shaft={shaft:?} gear={gear:?}; the model has {}",
                listed()
            ))),
            _ => Err(invalid(format!(
                "several gears match shaft={shaft:?} gear={gear:?} ({}): give shaft= and gear=",
                listed()
            ))),
        }
    }

    fn baseline_of(&self, g: &GearRef) -> Option<EnsembleBaseline> {
        // `fit_sa` models record only their baselines, not a full provenance
        let key = format!("{}/{}", g.shaft, g.gear);
        serde_json::from_value::<EnsembleBaseline>(
            self.set.provenance.get("baselines")?.get(&key)?.clone(),
        )
        .ok()
    }
}

#[pymethods]
impl HealthModel {
    /// Fits the traditional and the sensitive HI of every gear of the rig (or of `shafts`) on
    /// healthy files, exactly as `gearlab fit --rig RIG --healthy FILES…` (or `--manifest
    /// FILE.csv`) does: one feature record per block of `revs_per_block` revolutions per
    /// shaft, σ calibrated by `calibration` (leave-one-out, in-sample, leave-one-file-out),
    /// the sensitive HI up to `bandwidth_orders` (default: the measured content's top order).
    /// `healthy` (a path or a list) or `manifest` (a CSV with header `path,condition`, paths
    /// relative to it: one healthy reference per condition label and speed group,
    /// `docs/detector.md` §10), not both. The fit's warnings are raised as `UserWarning`.
    /// Releases the GIL.
    #[staticmethod]
    #[pyo3(signature = (healthy=None, rig=None, channel=None, shafts=None, revs_per_block=4, calibration="leave-one-out", bandwidth_orders=None, manifest=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit(
        py: Python<'_>,
        healthy: Option<&Bound<'_, PyAny>>,
        rig: Option<PathBuf>,
        channel: Option<String>,
        shafts: Option<Vec<String>>,
        revs_per_block: usize,
        calibration: &str,
        bandwidth_orders: Option<u32>,
        manifest: Option<PathBuf>,
    ) -> PyResult<Self> {
        let rig = rig.ok_or_else(|| invalid("rig: the rig TOML is required"))?;
        let inputs = match (healthy, &manifest) {
            (Some(h), None) => health::plain_inputs(
                &paths_arg(h)?
                    .ok_or_else(|| invalid("healthy must be a path or a list of paths"))?,
            ),
            (None, Some(m)) => {
                health::manifest_inputs(m, health_indicator::ManifestNeeds::default())
                    .map_err(|e| err(e.into()))?
            }
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "healthy, manifest: give the files or a manifest, not both",
                ));
            }
            (None, None) => return Err(invalid("healthy: none given (give files or manifest=)")),
        };
        let r = load_rig(&rig)?;
        let o = FitOptions {
            channel,
            shafts: shafts.unwrap_or_default(),
            revs_per_block,
            calibration: health::calibration(calibration).map_err(|e| err(e.into()))?,
            bandwidth_orders,
        };
        let fitted = py
            .detach(|| health::fit_inputs(&r, &rig, &inputs, &o, |_| {}))
            .map_err(|e| err(e.into()))?;
        warn_all(py, &fitted.warnings)?;
        Ok(Self { set: fitted.set })
    }

    /// Fits the models of one gear (`teeth` teeth, on a shaft carrying `shaft_teeth`) on
    /// healthy synchronous averages given as a 2-D array (one SA per row, 2^k samples each).
    /// `groups` (one label per row: the file of each block) is needed by leave-one-file-out
    /// calibration. With `speed_hz` (the mean shaft speed, rev/s) the models are those `gearlab
    /// fit` fits for that gear from the same blocks: every HI (traditional, sensitive, own
    /// orders with `image_periods`), one reference of label `condition`, the file calibration
    /// and the shaft's shaft-order HI; without it, the traditional and the sensitive HI with
    /// block calibration only. Such a model scores arrays (`score(sa)`), not files (it records
    /// no rig).
    #[staticmethod]
    #[pyo3(signature = (sa, teeth, shaft_teeth=None, bandwidth_orders=None, calibration="leave-one-out", groups=None, rig="arrays", shaft="shaft", speed_hz=None, condition="default", image_periods=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit_sa(
        py: Python<'_>,
        sa: Arr<'_>,
        teeth: u32,
        shaft_teeth: Option<Vec<u32>>,
        bandwidth_orders: Option<u32>,
        calibration: &str,
        groups: Option<Vec<String>>,
        rig: &str,
        shaft: &str,
        speed_hz: Option<f64>,
        condition: &str,
        image_periods: Option<Vec<u32>>,
    ) -> PyResult<Self> {
        let Rows::Two(blocks) = rows("sa", &sa)? else {
            return Err(invalid("sa must be 2-D: one healthy SA per row"));
        };
        let cal = health::calibration(calibration).map_err(|e| err(e.into()))?;
        if let Some(v) = speed_hz {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!(
                    "speed_hz must be a positive number of rev/s, got {v}"
                )));
            }
        }
        if let Some(g) = &groups {
            if g.len() != blocks.len() {
                return Err(invalid(format!(
                    "groups has {} labels for {} SAs: give one per row",
                    g.len(),
                    blocks.len()
                )));
            }
        }
        let shaft_teeth = shaft_teeth.unwrap_or_else(|| vec![teeth]);
        let src = health::SaSource {
            rig,
            shaft,
            speed_hz,
            condition,
            image_periods: image_periods.unwrap_or_default(),
        };
        let set = py
            .detach(|| {
                health::fit_sa(
                    &blocks,
                    teeth,
                    &shaft_teeth,
                    bandwidth_orders,
                    cal,
                    groups.as_deref(),
                    &src,
                )
            })
            .map_err(err)?;
        Ok(Self { set })
    }

    /// Reads a model file written by `gearlab fit` (or `save`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let set = ModelSet::load(&path).map_err(|e| err(e.into()))?;
        health::check_model(&set, &path.display().to_string()).map_err(|e| err(e.into()))?;
        Ok(Self { set })
    }

    /// Parses a model file's text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let set = ModelSet::from_json(text, None).map_err(|e| err(e.into()))?;
        health::check_model(&set, "the model text").map_err(|e| err(e.into()))?;
        Ok(Self { set })
    }

    /// Writes the models as `gearlab fit` does (the CLI's `gearlab score --model` reads it).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let text = self.pretty()?;
        // atomic: an exclusive temporary file beside it, renamed over it
        let mut f = gear_experiment::write::AtomicFile::create(&path).map_err(|e| err(e.into()))?;
        f.write_all(text.as_bytes()).map_err(|e| err(e.into()))?;
        f.commit().map_err(|e| err(e.into()))?;
        Ok(())
    }

    /// The model file's text.
    fn to_json(&self) -> PyResult<String> {
        self.pretty()
    }

    /// Scores measurements, as `gearlab score --model` does. `data` is a file path or a list
    /// of paths (each analysed on every shaft of the model with the model's channel, block
    /// length and samples per revolution; `rig`: read them with another rig TOML than the
    /// model's), or an array of SAs (1-D, or 2-D one per row) of the gear picked by `shaft` and
    /// `gear` (both optional when the model has one gear).
    ///
    /// Returns one dict per block and gear: {"file", "block", "shaft", "gear", "teeth",
    /// "traditional_hi_sigma", "sensitive_hi_sigma" (HIs in σ of the model's calibration),
    /// "calibration", "speed_hz" (rev/s), "features": {name: value}}. Releases the GIL.
    #[pyo3(signature = (data, shaft=None, gear=None, rig=None, all_features=false))]
    fn score<'py>(
        &self,
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
        shaft: Option<&str>,
        gear: Option<&str>,
        rig: Option<PathBuf>,
        all_features: bool,
    ) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        if let Some(files) = paths_arg(data)? {
            let rig = match rig {
                Some(p) => Some(load_rig(&p)?),
                None => None,
            };
            let rows = py
                .detach(|| health::score_files(&self.set, &files, rig.as_ref(), all_features))
                .map_err(err)?;
            for r in &rows {
                out.append(row_dict(py, r)?)?;
            }
            return Ok(out);
        }
        let sa: Arr<'py> = data.extract()?;
        let input = rows("data", &sa)?;
        let model = self.model_for(shaft, gear)?;
        let baseline = self.baseline_of(&model.gear);
        let set = &self.set;
        let scored = py
            .detach(|| {
                input
                    .rows()
                    .into_iter()
                    .enumerate()
                    .map(|(b, r)| -> crate::Result<health::ScoreRow> {
                        signal::check_finite("sa", r)?;
                        let f = health_indicator::Features::compute(
                            r,
                            &model.gear,
                            &model.shaft_teeth,
                            &model.params,
                        )?;
                        let features = health::shown_features(&f, baseline.as_ref(), all_features);
                        let (trad, sens, own, cal) = health::score_features(set, &f)?;
                        Ok(health::ScoreRow {
                            file: String::new(),
                            block: b,
                            shaft: model.gear.shaft.clone(),
                            gear: model.gear.gear.clone(),
                            teeth: model.gear.teeth,
                            traditional_hi_sigma: trad,
                            sensitive_hi_sigma: sens,
                            own_hi_sigma: own,
                            calibration: cal,
                            features,
                            speed_hz: f64::NAN,
                        })
                    })
                    .collect::<crate::Result<Vec<_>>>()
            })
            .map_err(err)?;
        for r in &scored {
            let d = row_dict(py, r)?;
            d.set_item("file", py.None())?;
            d.set_item("speed_hz", py.None())?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Alarm and localisation of files, as `gearlab score --json` gives them in
    /// `localisation`: one dict per file, {"file", "alarm", "kind" ("healthy", "gear" or
    /// "other"), "shaft", "teeth" (the named gear, or None), "sigma" (the alarm statistic, file
    /// σ), "threshold", "gear_sigma", "other_sigma", "evidence_ratio", "other_anomalies": [{"shaft",
    /// "teeth", "hi", "sigma"}], "candidate_shaft", "candidate_teeth", "condition"} (rule in
    /// `docs/detector.md` §10). `data`: a path or a list of paths (the model's only condition
    /// label), or `manifest`: a CSV with header `path,condition` (paths relative to it).
    /// `rig`: read the files with this rig TOML instead of the model's. Warnings (a speed
    /// outside the trained range, a training file, how a file was read) are raised as
    /// `UserWarning`. Releases the GIL.
    #[pyo3(signature = (data=None, manifest=None, rig=None))]
    fn diagnose<'py>(
        &self,
        py: Python<'py>,
        data: Option<&Bound<'py, PyAny>>,
        manifest: Option<PathBuf>,
        rig: Option<PathBuf>,
    ) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for v in diagnose_files(py, &[self], data, manifest, rig)? {
            out.append(json_to_py(py, &v)?)?;
        }
        Ok(out)
    }

    /// The NA4/NB4 ensemble baseline of a gear ({"residual_variance", "envelope_variance"},
    /// the SA's unit squared), for `condition_metrics(..., baseline=)`; None if not recorded.
    #[pyo3(signature = (shaft=None, gear=None))]
    fn baseline<'py>(
        &self,
        py: Python<'py>,
        shaft: Option<&str>,
        gear: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model_for(shaft, gear)?;
        match self.baseline_of(&m.gear) {
            Some(b) => json_to_py(py, &to_json(&b)?),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The gears of the models: [{"rig", "shaft", "gear", "teeth"}].
    #[getter]
    fn gears<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &to_json(&self.set.gears())?)
    }

    /// One summary per model: gear, HI, training records, features, calibration.
    #[getter]
    fn models<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<Value> = self
            .set
            .models
            .iter()
            .map(|m| {
                serde_json::json!({
                    "shaft": m.gear.shaft, "gear": m.gear.gear, "teeth": m.gear.teeth,
                    "hi": m.hi.name(), "n_train": m.n_train, "features": m.layout.names.len(),
                    "hi_features": m.layout.groups.len(),
                    "calibration": m.calibration.method.name(),
                    "calibration_mean": m.calibration.mean, "calibration_std": m.calibration.std,
                })
            })
            .collect();
        json_to_py(py, &Value::Array(v))
    }

    /// The provenance `gearlab fit` recorded (rig, channel, shafts, training files, baselines).
    #[getter]
    fn provenance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.set.provenance)
    }

    fn __repr__(&self) -> String {
        let gears: Vec<String> = self
            .set
            .gears()
            .iter()
            .map(|g| format!("{}/{}", g.shaft, g.gear))
            .collect();
        format!(
            "HealthModel({} models; gears {})",
            self.set.models.len(),
            gears.join(", ")
        )
    }
}

/// Compiled half of the `gearlab` package: simulation, order tracking, condition metrics and
/// health models over NumPy arrays (float64, SI units).
#[pymodule]
fn _gearlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(tach_pulses, m)?)?;
    m.add_function(wrap_pyfunction!(image_periods, m)?)?;
    m.add_function(wrap_pyfunction!(tachorpm, m)?)?;
    m.add_function(wrap_pyfunction!(tsa, m)?)?;
    m.add_function(wrap_pyfunction!(regular, m)?)?;
    m.add_function(wrap_pyfunction!(residual, m)?)?;
    m.add_function(wrap_pyfunction!(difference, m)?)?;
    m.add_function(wrap_pyfunction!(envelope, m)?)?;
    m.add_function(wrap_pyfunction!(condition_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(run_campaign, m)?)?;
    m.add_function(wrap_pyfunction!(diagnose_recordings, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_manifest, m)?)?;
    m.add_class::<HealthModel>()?;
    Ok(())
}

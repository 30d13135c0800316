//! The simulated sensor record and the top-level [`simulate`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use mesh_stiffness::MeshModel;

use crate::drive::MotorProfile;
use crate::error::Result;
use crate::linalg::N;
use crate::model::{Model, dof};
use crate::params::{Shaft, SimulationParams, SolverKind};
use crate::solve::{Eval, NS, Rhs, SampleGrid, Stats, integrate};

/// Standard gravity, m/s² (accelerations are recorded in g).
pub const G0: f64 = 9.80665;

/// Fraction of a tachometer pulse period during which the pulse train is high.
pub const TACH_DUTY: f64 = 0.25;

/// Who/what the record is for (written into the metadata).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RunInfo {
    /// Health state name ("healthy", "BT3", …).
    pub state: String,
    /// Hash of the resolved config.
    pub config_hash: String,
}

/// Metadata of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordMeta {
    /// Health state name.
    pub state: String,
    /// Input shaft speed, rev/s.
    pub speed_rps: f64,
    /// Brake torque, N·m.
    pub load_nm: f64,
    /// Seed of noise and speed fluctuation.
    pub seed: u64,
    /// Hash of the resolved config.
    pub config_hash: String,
    /// Mesh model name.
    pub mesh: String,
    /// Solver used.
    pub solver: SolverKind,
    /// Discarded start-up transient, s.
    pub transient_s: f64,
    /// SNR of the additive noise, dB (None: no noise).
    pub snr_db: Option<f64>,
    /// Speed fluctuation RMS, percent.
    pub speed_fluctuation_percent: f64,
    /// Teeth of the pinion (input shaft) and the gear (output shaft).
    pub teeth: (u32, u32),
    /// Solver statistics.
    pub stats: Stats,
}

/// A simulated record: sampled accelerations, tachometer, speeds, GMS and metadata. The time
/// origin is the first recorded sample (after the transient).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// Sample rate, Hz.
    pub fs_hz: f64,
    /// Vertical acceleration ÿ_g + ÿ_p, g.
    pub vertical_g: Vec<f64>,
    /// Horizontal acceleration ẍ_g + ẍ_p, g.
    pub horizontal_g: Vec<f64>,
    /// Axial acceleration z̈_g + z̈_p, g.
    pub axial_g: Vec<f64>,
    /// Tachometer pulse train (1 during the first quarter of each pulse period, else 0).
    pub tach: Vec<f64>,
    /// Exact tachometer pulse times (rising edges), s.
    pub pulse_times_s: Vec<f64>,
    /// Shaft carrying the tachometer.
    pub tach_shaft: Shaft,
    /// Tachometer pulses per revolution.
    pub tach_pulses_per_rev: u32,
    /// Pinion (input shaft) speed, rev/s.
    pub speed_input_rps: Vec<f64>,
    /// Gear (output shaft) speed, rev/s.
    pub speed_output_rps: Vec<f64>,
    /// Mesh stiffness in contact at each sample, N/m.
    pub gms_n_per_m: Vec<f64>,
    /// Mesh force along the normal line of action at each sample, N.
    pub mesh_force_n: Vec<f64>,
    /// The casing sensor behind the transmission path (`simulation.transmission`), if enabled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor: Option<SensorChannel>,
    /// Metadata.
    pub meta: RecordMeta,
}

/// A named sensor channel (the wheel-centre accelerations through the transmission path, plus
/// the non-gear content), g.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorChannel {
    /// Channel name (`simulation.transmission.sensor`).
    pub name: String,
    /// Acceleration, g.
    pub acceleration_g: Vec<f64>,
}

impl Record {
    /// The channel called `name`: `vertical`, `horizontal`, `axial`, or the transmission
    /// path's sensor.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        match name {
            "vertical" => Some(&self.vertical_g),
            "horizontal" => Some(&self.horizontal_g),
            "axial" => Some(&self.axial_g),
            _ => self
                .sensor
                .as_ref()
                .filter(|s| s.name == name)
                .map(|s| s.acceleration_g.as_slice()),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.vertical_g.len()
    }

    /// True when the record has no samples.
    pub fn is_empty(&self) -> bool {
        self.vertical_g.is_empty()
    }

    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.fs_hz
    }

    /// Speed of the output shaft relative to the tachometer shaft.
    pub fn output_ratio(&self) -> f64 {
        let (zp, zg) = self.meta.teeth;
        let r = f64::from(zp) / f64::from(zg);
        match self.tach_shaft {
            Shaft::Input => r,
            Shaft::Output => 1.0,
        }
    }
}

/// Simulates `sim.transient_s + sim.duration_s` seconds, discards the transient and returns
/// the record. The run starts from the static equilibrium of the cycle-averaged system under
/// the brake torque, at rest relative to the nominal rotation.
pub fn simulate(
    model: &Model,
    mesh: &dyn MeshModel,
    sim: &SimulationParams,
    info: &RunInfo,
) -> Result<Record> {
    sim.validate()?;
    crate::solve::check_mesh(mesh)?;
    check_frf(&sim.transmission, sim, 1.0 / model.geometry.ratio())?;
    let motor = MotorProfile::fluctuating(
        sim.speed_rps,
        sim.speed_fluctuation_percent,
        sim.speed_fluctuation_bandwidth_hz,
        sim.seed,
    )
    .tabulated(sim.transient_s + sim.duration_s + 1.0);
    let rhs = Rhs::new(model, mesh, &motor, sim.load_nm, sim.unilateral_contact);
    let u0 = model.static_deflection(sim.load_nm)?;
    let mut y0 = [0.0; NS];
    y0[..N].copy_from_slice(&u0);
    let dt = 1.0 / sim.sample_rate_hz;
    let grid = SampleGrid {
        t0: (sim.transient_s * sim.sample_rate_hz).round() * dt,
        dt,
        n: (sim.duration_s * sim.sample_rate_hz).round() as usize,
    };
    let n = grid.n;
    let mut vert = Vec::with_capacity(n);
    let mut hor = Vec::with_capacity(n);
    let mut ax = Vec::with_capacity(n);
    let mut sp_in = Vec::with_capacity(n);
    let mut sp_out = Vec::with_capacity(n);
    let mut gms = Vec::with_capacity(n);
    let mut fm = Vec::with_capacity(n);
    let inv_ratio = 1.0 / model.geometry.ratio();
    let tau = std::f64::consts::TAU;
    let stats = {
        let mut obs = |t: f64, y: &[f64], dy: &[f64], e: Eval| {
            let a = &dy[N..];
            vert.push((a[dof::YG] + a[dof::YP]) / G0);
            hor.push((a[dof::XG] + a[dof::XP]) / G0);
            ax.push((a[dof::ZG] + a[dof::ZP]) / G0);
            let w = motor.speed(t);
            sp_in.push((w + y[N + dof::TP]) / tau);
            sp_out.push((w * inv_ratio + y[N + dof::TG]) / tau);
            gms.push(e.gms);
            fm.push(e.mesh_force);
        };
        integrate(&rhs, sim, &y0, grid, &mut obs)?
    };

    // The casing sensor sees the clean wheel-centre accelerations through the path; the
    // measurement noise of `snr_db` is then added to it as to every channel.
    let mut sensor = if sim.transmission.enabled {
        let th_in: Vec<f64> = (0..n).map(|i| motor.angle(grid.t(i))).collect();
        let th_out: Vec<f64> = th_in.iter().map(|t| t * inv_ratio).collect();
        Some(SensorChannel {
            name: sim.transmission.sensor.clone(),
            acceleration_g: crate::sensor::sensor_signal(
                &sim.transmission,
                sim.sample_rate_hz,
                [&vert, &hor, &ax],
                &crate::sensor::ShaftAngles {
                    input: &th_in,
                    output: &th_out,
                },
                sim.seed,
            )?,
        })
    } else {
        None
    };
    let mut rng = ChaCha8Rng::seed_from_u64(sim.seed);
    if let Some(snr) = sim.snr_db {
        for ch in [&mut vert, &mut hor, &mut ax] {
            add_noise(ch, snr, &mut rng);
        }
        if let Some(s) = sensor.as_mut() {
            add_noise(&mut s.acceleration_g, snr, &mut rng);
        }
    }

    // Tachometer from the nominal shaft angle (the shaft twist, ~1e-3 rad, is negligible for a
    // pick-up).
    let shaft_scale = match sim.tach_shaft {
        Shaft::Input => 1.0,
        Shaft::Output => inv_ratio,
    };
    let ppr = f64::from(sim.tach_pulses_per_rev);
    let cycles = |t: f64| motor.angle(t) * shaft_scale * ppr / tau;
    let t_first = grid.t0;
    let t_last = grid.t(n.saturating_sub(1));
    let mut pulses = Vec::new();
    let k0 = cycles(t_first).ceil() as i64;
    let k1 = cycles(t_last).floor() as i64;
    for k in k0..=k1 {
        let t = motor.time_of_angle(k as f64 * tau / (ppr * shaft_scale));
        pulses.push(t - t_first);
    }
    let tach = (0..n)
        .map(|i| {
            let c = cycles(grid.t(i));
            if c - c.floor() < TACH_DUTY { 1.0 } else { 0.0 }
        })
        .collect();

    Ok(Record {
        fs_hz: sim.sample_rate_hz,
        vertical_g: vert,
        horizontal_g: hor,
        axial_g: ax,
        tach,
        pulse_times_s: pulses,
        tach_shaft: sim.tach_shaft,
        tach_pulses_per_rev: sim.tach_pulses_per_rev,
        speed_input_rps: sp_in,
        speed_output_rps: sp_out,
        gms_n_per_m: gms,
        mesh_force_n: fm,
        sensor,
        meta: RecordMeta {
            state: info.state.clone(),
            speed_rps: sim.speed_rps,
            load_nm: sim.load_nm,
            seed: sim.seed,
            config_hash: info.config_hash.clone(),
            mesh: mesh.name().to_string(),
            solver: sim.solver,
            transient_s: grid.t0,
            snr_db: sim.snr_db,
            speed_fluctuation_percent: sim.speed_fluctuation_percent,
            teeth: (model.geometry.teeth_pinion, model.geometry.teeth_gear),
            stats,
        },
    })
}

/// A measured FRF of an enabled path must have been read (`frf_file` set without `frf` is a
/// config that did not go through the loader) and must cover the record's band: from the
/// slowest shaft's frequency (`speed_rps` × min(1, `output_ratio`)) to
/// [`crate::sensor::FRF_BAND_FRACTION`] × the sample rate.
fn check_frf(
    p: &crate::sensor::TransmissionParams,
    sim: &SimulationParams,
    output_ratio: f64,
) -> Result<()> {
    if !p.enabled {
        return Ok(());
    }
    match (&p.frf_file, &p.frf) {
        (Some(path), None) => Err(crate::DynError::Frf {
            origin: path.display().to_string(),
            line: None,
            message: "simulation.transmission.frf_file is set but the file was not read (load the config with gear-experiment, or attach a MeasuredFrf)".into(),
        }),
        (_, Some(frf)) => frf.check_covers(
            sim.speed_rps * output_ratio.min(1.0),
            crate::sensor::FRF_BAND_FRACTION * sim.sample_rate_hz,
        ),
        (None, None) => Ok(()),
    }
}

/// Adds white Gaussian noise of RMS rms(x − mean) / 10^(snr/20).
pub fn add_noise(x: &mut [f64], snr_db: f64, rng: &mut ChaCha8Rng) {
    if x.is_empty() {
        return;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let rms = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let sigma = rms / 10f64.powf(snr_db / 20.0);
    if let Ok(d) = Normal::new(0.0, sigma) {
        if sigma > 0.0 {
            for v in x.iter_mut() {
                *v += d.sample(rng);
            }
        }
    }
}

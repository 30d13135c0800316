//! Parameters: the `[dynamics]` (bodies, bearings, shafts, damping) and `[simulation]` (run,
//! sampling, sensors, solver) sections of a model config. SI units, units in the key names.
//!
//! Defaults follow docs/model.md, reference values (the source group's validated model, Dadon et al. 2018; Cohen
//! et al. 2024): bearings 1.9e8 N/m, tilt 1e8 N·m/rad, steel shafts of radius 10 mm and lengths
//! 200 mm (input) / 600 mm (output), brake inertia 4.5e-3 kg·m², modal damping ζ = 0.05, gear
//! bodies as solid steel cylinders of the pitch radius.

use serde::{Deserialize, Serialize};

use crate::error::{DynError, Problem, Result};

/// The `[dynamics]` section: bodies, bearings, shafts and damping. Every value that is `None`
/// is derived (masses and inertias from the gear bodies, shaft stiffness from the shaft
/// dimensions, mean mesh stiffness from the mesh model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsParams {
    /// Radial bearing stiffness (x and y), N/m.
    pub bearing_radial_stiffness_n_per_m: f64,
    /// Axial bearing stiffness, N/m.
    pub bearing_axial_stiffness_n_per_m: f64,
    /// Tilt stiffness of each wheel's support about both transverse axes, N·m/rad.
    pub tilt_stiffness_nm_per_rad: f64,
    /// Shaft radius (both shafts), mm.
    pub shaft_radius_mm: f64,
    /// Input shaft length (motor → pinion), mm.
    pub input_shaft_length_mm: f64,
    /// Output shaft length (gear → brake), mm.
    pub output_shaft_length_mm: f64,
    /// Override of the input shaft torsional stiffness, N·m/rad (default π r⁴ G / (2 L)).
    pub input_shaft_stiffness_nm_per_rad: Option<f64>,
    /// Override of the output shaft torsional stiffness, N·m/rad (default π r⁴ G / (2 L)).
    pub output_shaft_stiffness_nm_per_rad: Option<f64>,
    /// Brake (load) inertia, kg·m².
    pub brake_inertia_kg_m2: f64,
    /// Density of the gear bodies, kg/m³.
    pub density_kg_per_m3: f64,
    /// Young's modulus of the shafts and bodies, Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Override of the pinion mass, kg (default ρ π R² b).
    pub pinion_mass_kg: Option<f64>,
    /// Override of the gear mass, kg (default ρ π R² b).
    pub gear_mass_kg: Option<f64>,
    /// Override of the pinion polar inertia, kg·m² (default ½ m R²).
    pub pinion_inertia_kg_m2: Option<f64>,
    /// Override of the gear polar inertia, kg·m² (default ½ m R²).
    pub gear_inertia_kg_m2: Option<f64>,
    /// Override of the pinion tilt inertia, kg·m² (default m (3R² + b²) / 12).
    pub pinion_tilt_inertia_kg_m2: Option<f64>,
    /// Override of the gear tilt inertia, kg·m² (default m (3R² + b²) / 12).
    pub gear_tilt_inertia_kg_m2: Option<f64>,
    /// Modal damping ratio, applied to every mode of the cycle-averaged system.
    pub damping_ratio: f64,
    /// Override of the mean mesh stiffness of the cycle-averaged system, N/m (default: the
    /// mean of the mesh model over its period).
    pub mean_mesh_stiffness_n_per_m: Option<f64>,
    /// Direction of the transverse line of action, measured from the vertical (y) axis, deg.
    /// Default: the working transverse pressure angle (line of centres horizontal).
    pub line_of_action_from_vertical_deg: Option<f64>,
}

impl Default for DynamicsParams {
    fn default() -> Self {
        Self {
            bearing_radial_stiffness_n_per_m: 1.9e8,
            bearing_axial_stiffness_n_per_m: 1.9e8,
            tilt_stiffness_nm_per_rad: 1.0e8,
            shaft_radius_mm: 10.0,
            input_shaft_length_mm: 200.0,
            output_shaft_length_mm: 600.0,
            input_shaft_stiffness_nm_per_rad: None,
            output_shaft_stiffness_nm_per_rad: None,
            brake_inertia_kg_m2: 4.5e-3,
            density_kg_per_m3: 7840.0,
            youngs_modulus_pa: 210e9,
            poisson_ratio: 0.3,
            pinion_mass_kg: None,
            gear_mass_kg: None,
            pinion_inertia_kg_m2: None,
            gear_inertia_kg_m2: None,
            pinion_tilt_inertia_kg_m2: None,
            gear_tilt_inertia_kg_m2: None,
            damping_ratio: 0.05,
            mean_mesh_stiffness_n_per_m: None,
            line_of_action_from_vertical_deg: None,
        }
    }
}

pub(crate) fn positive(p: &mut Vec<Problem>, field: &str, v: f64) {
    if !v.is_finite() {
        p.push(Problem::new(field, format!("must be finite, got {v}")));
    } else if v <= 0.0 {
        p.push(Problem::new(field, format!("must be > 0, got {v}")));
    }
}

fn positive_opt(p: &mut Vec<Problem>, field: &str, v: Option<f64>) {
    if let Some(v) = v {
        positive(p, field, v);
    }
}

impl DynamicsParams {
    /// Checks every value; returns all problems at once (keys prefixed `dynamics.`).
    pub fn validate(&self) -> Result<()> {
        let mut p = Vec::new();
        self.collect_problems(&mut p);
        if p.is_empty() {
            Ok(())
        } else {
            Err(DynError::Invalid(p))
        }
    }

    pub(crate) fn collect_problems(&self, p: &mut Vec<Problem>) {
        let f = |k: &str| format!("dynamics.{k}");
        positive(
            p,
            &f("bearing_radial_stiffness_n_per_m"),
            self.bearing_radial_stiffness_n_per_m,
        );
        positive(
            p,
            &f("bearing_axial_stiffness_n_per_m"),
            self.bearing_axial_stiffness_n_per_m,
        );
        positive(
            p,
            &f("tilt_stiffness_nm_per_rad"),
            self.tilt_stiffness_nm_per_rad,
        );
        positive(p, &f("shaft_radius_mm"), self.shaft_radius_mm);
        positive(p, &f("input_shaft_length_mm"), self.input_shaft_length_mm);
        positive(p, &f("output_shaft_length_mm"), self.output_shaft_length_mm);
        positive_opt(
            p,
            &f("input_shaft_stiffness_nm_per_rad"),
            self.input_shaft_stiffness_nm_per_rad,
        );
        positive_opt(
            p,
            &f("output_shaft_stiffness_nm_per_rad"),
            self.output_shaft_stiffness_nm_per_rad,
        );
        positive(p, &f("brake_inertia_kg_m2"), self.brake_inertia_kg_m2);
        positive(p, &f("density_kg_per_m3"), self.density_kg_per_m3);
        positive(p, &f("youngs_modulus_pa"), self.youngs_modulus_pa);
        if !(self.poisson_ratio.is_finite()
            && self.poisson_ratio > -1.0
            && self.poisson_ratio < 0.5)
        {
            p.push(Problem::new(
                f("poisson_ratio"),
                format!("must be in (-1, 0.5), got {}", self.poisson_ratio),
            ));
        }
        positive_opt(p, &f("pinion_mass_kg"), self.pinion_mass_kg);
        positive_opt(p, &f("gear_mass_kg"), self.gear_mass_kg);
        positive_opt(p, &f("pinion_inertia_kg_m2"), self.pinion_inertia_kg_m2);
        positive_opt(p, &f("gear_inertia_kg_m2"), self.gear_inertia_kg_m2);
        positive_opt(
            p,
            &f("pinion_tilt_inertia_kg_m2"),
            self.pinion_tilt_inertia_kg_m2,
        );
        positive_opt(
            p,
            &f("gear_tilt_inertia_kg_m2"),
            self.gear_tilt_inertia_kg_m2,
        );
        if !(self.damping_ratio.is_finite()
            && self.damping_ratio >= 0.0
            && self.damping_ratio < 1.0)
        {
            p.push(Problem::new(
                f("damping_ratio"),
                format!("must be in [0, 1), got {}", self.damping_ratio),
            ));
        }
        positive_opt(
            p,
            &f("mean_mesh_stiffness_n_per_m"),
            self.mean_mesh_stiffness_n_per_m,
        );
        if let Some(a) = self.line_of_action_from_vertical_deg {
            if !(a.is_finite() && a.abs() <= 90.0) {
                p.push(Problem::new(
                    f("line_of_action_from_vertical_deg"),
                    format!("must be in [-90, 90], got {a}"),
                ));
            }
        }
    }

    /// Shear modulus G = E / (2 (1 + ν)), Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Torsional stiffness of a solid shaft: k = π r⁴ G / (2 L) (polar moment π r⁴ / 2), N·m/rad.
    pub fn shaft_stiffness(&self, length_mm: f64) -> f64 {
        let r = self.shaft_radius_mm * 1e-3;
        std::f64::consts::PI * r.powi(4) * self.shear_modulus_pa() / (2.0 * length_mm * 1e-3)
    }

    /// Input shaft torsional stiffness, N·m/rad.
    pub fn input_shaft_stiffness(&self) -> f64 {
        self.input_shaft_stiffness_nm_per_rad
            .unwrap_or_else(|| self.shaft_stiffness(self.input_shaft_length_mm))
    }

    /// Output shaft torsional stiffness, N·m/rad.
    pub fn output_shaft_stiffness(&self) -> f64 {
        self.output_shaft_stiffness_nm_per_rad
            .unwrap_or_else(|| self.shaft_stiffness(self.output_shaft_length_mm))
    }
}

/// Which integrator solves the equations of motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// The crate's modal exponential integrator (default): exact for the cycle-averaged linear
    /// system, implicit in the mesh's time-varying unilateral part (see [`crate::modal`]).
    Modal,
    /// diffsol's explicit adaptive Tsitouras 4(5).
    Tsit45,
    /// diffsol's implicit adaptive BDF (for stiff configurations).
    Bdf,
    /// The crate's own fixed-step classical Runge–Kutta 4 (`fixed_step_s`), a cross-check.
    Rk4,
}

/// Which shaft carries the tachometer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shaft {
    /// The input (motor, pinion) shaft.
    Input,
    /// The output (gear, brake) shaft.
    Output,
}

/// The `[simulation]` section: operating point, duration, sampling, sensors and solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationParams {
    /// Input (motor, pinion) shaft speed, rev/s.
    pub speed_rps: f64,
    /// Brake (load) torque on the output shaft, N·m.
    pub load_nm: f64,
    /// Length of the recorded signal, s.
    pub duration_s: f64,
    /// Start-up transient simulated before recording and discarded, s.
    pub transient_s: f64,
    /// Sample rate of the record, Hz.
    pub sample_rate_hz: f64,
    /// Integrator.
    pub solver: SolverKind,
    /// Relative tolerance of the adaptive solvers.
    pub relative_tolerance: f64,
    /// Absolute tolerance on displacements (m) and angles (rad); velocities use it times the
    /// gearmesh angular frequency.
    pub absolute_tolerance: f64,
    /// Step of the fixed-step integrator (`solver = "rk4"`), s.
    pub fixed_step_s: f64,
    /// Largest step of the modal integrator (`solver = "modal"`), s: each sample interval is
    /// split into equal steps of at most this (and of at most 2.4 / ω_max, see
    /// [`crate::modal::MAX_PHASE_PER_STEP`]). Its "tolerance": halving it changes the first 30
    /// gearmesh harmonics of the paper's rig by < 1 %.
    pub modal_step_s: f64,
    /// Interpolation order of the mesh force in the modal integrator (1, 2 or 3).
    pub modal_order: u32,
    /// Maximum number of solver steps over the whole run.
    pub max_steps: u64,
    /// Stop the adaptive solver exactly on the stiffness discontinuities of the mesh model.
    pub stop_at_discontinuities: bool,
    /// Unilateral contact (no mesh force when the teeth separate). `false` makes the mesh
    /// linear (for checks against linear theory).
    pub unilateral_contact: bool,
    /// Tachometer pulses per revolution.
    pub tach_pulses_per_rev: u32,
    /// Shaft carrying the tachometer.
    pub tach_shaft: Shaft,
    /// Signal-to-noise ratio of the additive white noise on each acceleration channel, dB
    /// (`None`: no noise).
    pub snr_db: Option<f64>,
    /// Standard deviation of the slow random speed fluctuation, percent of the speed (0: none).
    pub speed_fluctuation_percent: f64,
    /// Upper frequency of the speed fluctuation, Hz.
    pub speed_fluctuation_bandwidth_hz: f64,
    /// Seed of the noise and speed fluctuation.
    pub seed: u64,
    /// The transmission path to a casing sensor and the non-gear content (off by default).
    #[serde(skip_serializing_if = "crate::sensor::TransmissionParams::is_default")]
    pub transmission: crate::sensor::TransmissionParams,
}

impl Default for SimulationParams {
    fn default() -> Self {
        Self {
            speed_rps: 45.0,
            load_nm: 15.0,
            duration_s: 2.0,
            transient_s: 0.25,
            sample_rate_hz: 50_000.0,
            solver: SolverKind::Modal,
            relative_tolerance: 1e-5,
            absolute_tolerance: 1e-11,
            fixed_step_s: 2e-6,
            modal_step_s: 3e-6,
            modal_order: 2,
            max_steps: 2_000_000_000,
            stop_at_discontinuities: true,
            unilateral_contact: true,
            tach_pulses_per_rev: 1,
            tach_shaft: Shaft::Input,
            snr_db: None,
            speed_fluctuation_percent: 0.0,
            speed_fluctuation_bandwidth_hz: 0.5,
            seed: 1,
            transmission: crate::sensor::TransmissionParams::default(),
        }
    }
}

impl SimulationParams {
    /// Checks every value; returns all problems at once (keys prefixed `simulation.`).
    pub fn validate(&self) -> Result<()> {
        let mut p = Vec::new();
        self.collect_problems(&mut p);
        if p.is_empty() {
            Ok(())
        } else {
            Err(DynError::Invalid(p))
        }
    }

    pub(crate) fn collect_problems(&self, p: &mut Vec<Problem>) {
        let f = |k: &str| format!("simulation.{k}");
        positive(p, &f("speed_rps"), self.speed_rps);
        if !(self.load_nm.is_finite() && self.load_nm >= 0.0) {
            p.push(Problem::new(
                f("load_nm"),
                format!("must be finite and >= 0, got {}", self.load_nm),
            ));
        }
        positive(p, &f("duration_s"), self.duration_s);
        if !(self.transient_s.is_finite() && self.transient_s >= 0.0) {
            p.push(Problem::new(
                f("transient_s"),
                format!("must be finite and >= 0, got {}", self.transient_s),
            ));
        }
        positive(p, &f("sample_rate_hz"), self.sample_rate_hz);
        positive(p, &f("relative_tolerance"), self.relative_tolerance);
        positive(p, &f("absolute_tolerance"), self.absolute_tolerance);
        if self.relative_tolerance.is_finite() && self.relative_tolerance >= 0.1 {
            p.push(Problem::new(
                f("relative_tolerance"),
                format!("must be < 0.1, got {}", self.relative_tolerance),
            ));
        }
        positive(p, &f("fixed_step_s"), self.fixed_step_s);
        positive(p, &f("modal_step_s"), self.modal_step_s);
        if !(1..=crate::modal::MAX_ORDER as u32).contains(&self.modal_order) {
            p.push(Problem::new(
                f("modal_order"),
                format!("must be 1, 2 or 3, got {}", self.modal_order),
            ));
        }
        if self.max_steps == 0 {
            p.push(Problem::new(f("max_steps"), "must be > 0"));
        }
        if self.tach_pulses_per_rev == 0 {
            p.push(Problem::new(f("tach_pulses_per_rev"), "must be > 0"));
        }
        if let Some(s) = self.snr_db {
            if !s.is_finite() {
                p.push(Problem::new(
                    f("snr_db"),
                    format!("must be finite, got {s}"),
                ));
            }
        }
        if !(self.speed_fluctuation_percent.is_finite()
            && (0.0..=10.0).contains(&self.speed_fluctuation_percent))
        {
            p.push(Problem::new(
                f("speed_fluctuation_percent"),
                format!("must be in [0, 10], got {}", self.speed_fluctuation_percent),
            ));
        }
        positive(
            p,
            &f("speed_fluctuation_bandwidth_hz"),
            self.speed_fluctuation_bandwidth_hz,
        );
        if self.transmission.enabled {
            self.transmission.collect_problems(self.sample_rate_hz, p);
        }
        if self.sample_rate_hz.is_finite() && self.duration_s.is_finite() {
            let n = self.sample_rate_hz * self.duration_s;
            if n > 1e9 {
                p.push(Problem::new(
                    f("duration_s"),
                    format!("{n:.3e} samples is too many"),
                ));
            }
        }
    }
}

/// Validates both sections together, listing every problem of both.
pub fn validate_all(dynamics: &DynamicsParams, simulation: &SimulationParams) -> Result<()> {
    let mut p = Vec::new();
    dynamics.collect_problems(&mut p);
    simulation.collect_problems(&mut p);
    if p.is_empty() {
        Ok(())
    } else {
        Err(DynError::Invalid(p))
    }
}

//! The work of one simulated record, bounded before anything is allocated or integrated: the
//! one rule shared by `simulate` ([`crate::Scenario::simulation`]) and campaigns
//! ([`crate::campaign::config::CampaignConfig::resolve_with`]).
//!
//! - **samples** per channel, `(duration_s + transient_s) × sample_rate_hz`, at most
//!   [`MAX_SAMPLES_PER_RECORD`], and at least [`MIN_SAMPLES_PER_RECORD`] recorded;
//! - **integrator steps** per record (an estimate from below, see [`estimated_steps`]), at
//!   most [`MAX_STEPS_PER_RECORD`] and `simulation.max_steps`;
//! - the **gearmesh frequency** `speed_rps × teeth_pinion` below 45 % of the sample rate (the
//!   pass band of the anti-alias filter; above it the record aliases);
//! - the **tachometer pulse rate** `tach_pulses_per_rev × shaft speed` below half the sample
//!   rate (above it the pulse train cannot be sampled, and its pulse-time array alone would
//!   hold more values than the record has samples).

use gear_dynamics::{Shaft, SimulationParams, SolverKind};

/// Most samples (per channel) one simulated record may hold: 2·10⁷ (400 s at 50 kHz; a
/// record holds 8 such arrays, 1.3 GB).
pub const MAX_SAMPLES_PER_RECORD: f64 = 2e7;
/// Most integrator steps one record may take.
pub const MAX_STEPS_PER_RECORD: f64 = 2e9;
/// Fewest recorded samples (per channel) of a record.
pub const MIN_SAMPLES_PER_RECORD: f64 = 4.0;
/// Highest gearmesh frequency, as a fraction of the sample rate.
pub const MAX_MESH_FRACTION: f64 = 0.45;

/// Which bound a record breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// Samples per channel.
    Samples,
    /// Too few recorded samples to analyse (fewer than [`MIN_SAMPLES_PER_RECORD`]).
    TooShort,
    /// Integrator steps.
    Steps,
    /// Gearmesh frequency against the Nyquist frequency.
    MeshNyquist,
    /// Tachometer pulse rate against the Nyquist frequency.
    TachNyquist,
}

/// One broken bound: which, the `simulation.*` key to change, and the message (with the
/// values and the limit).
#[derive(Debug, Clone, PartialEq)]
pub struct WorkProblem {
    /// The bound.
    pub bound: Bound,
    /// The `simulation.*` key at fault.
    pub key: &'static str,
    /// What is wrong, with the numbers and the limit.
    pub message: String,
}

/// Integrator steps of one record, estimated from below: the fixed-step RK4 takes
/// `T / fixed_step_s`; the modal integrator splits every sample interval into steps of at
/// most `modal_step_s`; the adaptive solvers take at least one step per output sample and,
/// stopping on the mesh discontinuities, two per mesh cycle. `T` is duration plus transient.
pub fn estimated_steps(sim: &SimulationParams, pinion_teeth: u32) -> f64 {
    let t = sim.duration_s + sim.transient_s;
    let fs = sim.sample_rate_hz;
    let mesh_hz = sim.speed_rps * f64::from(pinion_teeth);
    match sim.solver {
        SolverKind::Rk4 => t / sim.fixed_step_s,
        SolverKind::Modal => t * fs * (1.0 / (fs * sim.modal_step_s)).ceil().max(1.0),
        SolverKind::Tsit45 | SolverKind::Bdf => {
            let stops = if sim.stop_at_discontinuities {
                2.0 * mesh_hz
            } else {
                0.0
            };
            t * fs.max(stops)
        }
    }
}

/// `x ≤ limit`, false for NaN.
fn within(x: f64, limit: f64) -> bool {
    x.partial_cmp(&limit)
        .is_some_and(|o| o != std::cmp::Ordering::Greater)
}

/// Questionable but legal records, one line each: a recorded span shorter than one
/// revolution of the gear shaft (`teeth`: pinion, gear; the tachometer on the pinion shaft)
/// simulates, but nothing synchronous with the gear can be averaged from it (`analyze`
/// refuses it then).
pub fn record_warnings(sim: &SimulationParams, teeth: (u32, u32)) -> Vec<String> {
    let (zp, zg) = (f64::from(teeth.0), f64::from(teeth.1.max(1)));
    let gear_revs = sim.speed_rps * sim.duration_s * zp / zg;
    let mut out = Vec::new();
    if gear_revs.is_finite() && gear_revs < 1.0 {
        out.push(format!(
            "simulation.duration_s: {} s at {} rps holds {gear_revs:.3} revolutions of the gear \
             shaft ({zp}/{zg} of the input speed): a synchronous average of the gear needs at \
             least one, the record cannot be order-tracked on it; give duration_s ≥ {:.4} s",
            sim.duration_s,
            sim.speed_rps,
            zg / (zp * sim.speed_rps)
        ));
    }
    out
}

/// Every bound the record of `sim` breaks, for a pair of `teeth = (pinion, gear)`. The
/// values of `sim` are assumed to have passed `SimulationParams::validate` (positive and
/// finite); non-finite products are reported as breaking their bound.
pub fn work_problems(sim: &SimulationParams, teeth: (u32, u32)) -> Vec<WorkProblem> {
    let mut out = Vec::new();
    let (zp, zg) = (f64::from(teeth.0), f64::from(teeth.1.max(1)));
    let fs = sim.sample_rate_hz;
    let t = sim.duration_s + sim.transient_s;
    let samples = fs * t;
    if !within(samples, MAX_SAMPLES_PER_RECORD) {
        out.push(WorkProblem {
            bound: Bound::Samples,
            key: if sim.transient_s > sim.duration_s {
                "simulation.transient_s"
            } else {
                "simulation.duration_s"
            },
            message: format!(
                "(duration_s + transient_s) × sample_rate_hz = ({} s + {} s) × {fs} Hz = {samples:.3e} samples per channel: at most {MAX_SAMPLES_PER_RECORD:e}",
                sim.duration_s, sim.transient_s
            ),
        });
    }
    let recorded = fs * sim.duration_s;
    if !within(MIN_SAMPLES_PER_RECORD, recorded) {
        out.push(WorkProblem {
            bound: Bound::TooShort,
            key: "simulation.duration_s",
            message: format!(
                "duration_s × sample_rate_hz = {} s × {fs} Hz = {recorded:.3e} recorded samples: at least {MIN_SAMPLES_PER_RECORD}",
                sim.duration_s
            ),
        });
    }
    let steps = estimated_steps(sim, teeth.0);
    let cap = MAX_STEPS_PER_RECORD.min(sim.max_steps as f64);
    if !within(steps, cap) {
        let (key, how) = match sim.solver {
            SolverKind::Rk4 => (
                "simulation.fixed_step_s",
                format!(
                    "(duration_s + transient_s) / fixed_step_s = {t} s / {:e} s",
                    sim.fixed_step_s
                ),
            ),
            SolverKind::Modal => (
                "simulation.modal_step_s",
                format!(
                    "{t} s at {fs} Hz with steps of at most modal_step_s = {:e} s",
                    sim.modal_step_s
                ),
            ),
            SolverKind::Tsit45 | SolverKind::Bdf => (
                "simulation.duration_s",
                format!("{t} s at {fs} Hz, two stops per mesh cycle"),
            ),
        };
        // Too long a record breaks both bounds: name the duration (or transient) once.
        let key = match out.first() {
            Some(p) if p.bound == Bound::Samples => p.key,
            _ => key,
        };
        out.push(WorkProblem {
            bound: Bound::Steps,
            key,
            message: format!(
                "about {steps:.3e} integrator steps per record ({how}): at most {cap:.3e} (simulation.max_steps = {}, cap {MAX_STEPS_PER_RECORD:e})",
                sim.max_steps
            ),
        });
    }
    let mesh_hz = sim.speed_rps * zp;
    if !within(mesh_hz, MAX_MESH_FRACTION * fs) {
        out.push(WorkProblem {
            bound: Bound::MeshNyquist,
            key: "simulation.speed_rps",
            message: format!(
                "gearmesh at speed_rps × teeth_pinion = {} × {} = {mesh_hz:.4e} Hz is above {:.0} % of sample_rate_hz = {fs} Hz (Nyquist {} Hz): the record would alias; lower the speed or raise simulation.sample_rate_hz",
                sim.speed_rps,
                teeth.0,
                100.0 * MAX_MESH_FRACTION,
                fs / 2.0
            ),
        });
    }
    let shaft_rps = match sim.tach_shaft {
        Shaft::Input => sim.speed_rps,
        Shaft::Output => sim.speed_rps * zp / zg,
    };
    let pulse_hz = f64::from(sim.tach_pulses_per_rev) * shaft_rps;
    if !within(pulse_hz, 0.5 * fs) {
        out.push(WorkProblem {
            bound: Bound::TachNyquist,
            key: "simulation.tach_pulses_per_rev",
            message: format!(
                "tach_pulses_per_rev × shaft speed = {} × {shaft_rps} rev/s = {pulse_hz:.4e} pulses/s is above half of sample_rate_hz = {fs} Hz: the pulse train cannot be sampled",
                sim.tach_pulses_per_rev
            ),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(sim: &SimulationParams) -> Vec<&'static str> {
        work_problems(sim, (23, 47)).iter().map(|p| p.key).collect()
    }

    /// Reference: the defaults (2.25 s at 50 kHz, 45 rps, 23 teeth → 1035 Hz mesh, modal steps
    /// of 3 µs → 7 per 20 µs sample) break nothing; each hostile value of issue 13 breaks
    /// exactly its own bound.
    #[test]
    fn each_hostile_value_breaks_its_bound() {
        let ok = SimulationParams::default();
        assert!(work_problems(&ok, (23, 47)).is_empty());
        let steps = estimated_steps(&ok, 23);
        assert!((steps - 2.25 * 50_000.0 * 7.0).abs() < 1.0, "{steps}");

        let mut s = ok.clone();
        s.speed_rps = 1e9;
        assert_eq!(
            keys(&s),
            ["simulation.speed_rps", "simulation.tach_pulses_per_rev"]
        );
        let mut s = ok.clone();
        s.speed_rps = 1e5; // 1.8 MHz mesh at 50 kHz; 10^5 pulses/s above 25 kHz too
        assert_eq!(
            keys(&s),
            ["simulation.speed_rps", "simulation.tach_pulses_per_rev"]
        );
        let mut s = ok.clone();
        s.speed_rps = 1000.0; // 23 kHz mesh > 22.5 kHz; 1000 pulses/s are fine
        assert_eq!(keys(&s), ["simulation.speed_rps"]);
        let mut s = ok.clone();
        s.sample_rate_hz = 10.0;
        assert!(keys(&s).contains(&"simulation.speed_rps"));
        let mut s = ok.clone();
        s.transient_s = 1e9;
        assert!(keys(&s).contains(&"simulation.transient_s"));
        let mut s = ok.clone();
        s.modal_step_s = 1e-15;
        assert_eq!(keys(&s), ["simulation.modal_step_s"]);
        let mut s = ok.clone();
        s.solver = SolverKind::Rk4;
        s.fixed_step_s = 1e-12;
        assert_eq!(keys(&s), ["simulation.fixed_step_s"]);
        let mut s = ok.clone();
        s.duration_s = 1e-9; // 5e-5 samples at 50 kHz
        assert_eq!(keys(&s), ["simulation.duration_s"]);
        let mut s = ok.clone();
        s.tach_pulses_per_rev = 1_000_000_000;
        assert_eq!(keys(&s), ["simulation.tach_pulses_per_rev"]);
    }
}

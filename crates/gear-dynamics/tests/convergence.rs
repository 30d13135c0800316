//! Spectral convergence of the paper's helical rig with the real mesh (60 slices, PEM, DIN 7
//! profile errors, 45 rps): the criterion for the default integrator, and the modal
//! integrator against diffsol's tsit45 at a tight tolerance (an independent method).
#![allow(clippy::needless_range_loop, clippy::unwrap_used)]

use gear_dynamics::{
    DynamicsParams, Model, PairGeometry, Record, RunInfo, SimulationParams, SolverKind, simulate,
};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{StiffnessParams, TabulatedMesh};

/// Amplitude of the Fourier component at `f` (single-bin DFT).
fn amplitude(x: &[f64], fs: f64, f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let p = std::f64::consts::TAU * f * i as f64 / fs;
        re += v * p.cos();
        im -= v * p.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

/// Gear shaft frequency of the paper's rig at 45 rps input, Hz.
const FG: f64 = 45.0 * 18.0 / 35.0;

struct Rig {
    model: Model,
    meshes: Vec<(&'static str, TabulatedMesh)>,
}

fn rig() -> Rig {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let geom = PairGeometry::from_pair(&pair).unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    let sp = StiffnessParams::default();
    let healthy = TabulatedMesh::new(&pair, &sp, cat.get("healthy").unwrap()).unwrap();
    let model = Model::new(&DynamicsParams::default(), geom, &healthy).unwrap();
    let bt3 = TabulatedMesh::new(&pair, &sp, cat.get("BT3").unwrap()).unwrap();
    Rig {
        model,
        meshes: vec![("healthy", healthy), ("BT3", bt3)],
    }
}

/// Two gear revolutions sampled with an integer number of samples per revolution (so each GM
/// harmonic falls on a DFT bin), after a transient.
fn base(transient_s: f64) -> SimulationParams {
    SimulationParams {
        duration_s: 2.0 / FG,
        transient_s,
        sample_rate_hz: 2160.0 * FG,
        ..SimulationParams::default()
    }
}

/// The first 30 gearmesh harmonics (order 35 of the gear shaft) of the vertical signal, g.
fn harmonics(r: &Record) -> Vec<f64> {
    (1..=30)
        .map(|h| amplitude(&r.vertical_g, r.fs_hz, 35.0 * h as f64 * FG))
        .collect()
}

/// (worst change relative to each harmonic, worst change relative to the largest, at which).
fn compare(a: &[f64], b: &[f64]) -> (f64, f64, usize) {
    let top = b.iter().copied().fold(0.0, f64::max);
    let mut worst = (0.0_f64, 0.0_f64, 0);
    for h in 0..a.len() {
        let rel = (a[h] - b[h]).abs() / b[h];
        if rel > worst.0 {
            worst.0 = rel;
            worst.2 = h + 1;
        }
        worst.1 = worst.1.max((a[h] - b[h]).abs() / top);
    }
    worst
}

#[test]
fn halving_the_step_changes_the_first_30_gm_harmonics_by_less_than_1_percent() {
    // Criterion (issue 4): halving the solver's tolerance changes the first 30 gearmesh harmonic
    // amplitudes by < 1 %. For the default modal integrator the tolerance is its step
    // (`modal_step_s`, the step actually used at most 2.4 / ω_max).
    let rig = rig();
    let sim = base(0.2);
    assert_eq!(sim.solver, SolverKind::Modal);
    for (state, mesh) in &rig.meshes {
        let a = simulate(&rig.model, mesh, &sim, &RunInfo::default()).unwrap();
        let half = SimulationParams {
            modal_step_s: sim.modal_step_s / 2.0,
            ..sim.clone()
        };
        let b = simulate(&rig.model, mesh, &half, &RunInfo::default()).unwrap();
        assert!(b.meta.stats.steps > a.meta.stats.steps * 19 / 10);
        let (ha, hb) = (harmonics(&a), harmonics(&b));
        for h in 0..30 {
            println!(
                "{state} GM{:2}: {:.5e} vs {:.5e} g ({:+.3} %)",
                h + 1,
                ha[h],
                hb[h],
                (ha[h] / hb[h] - 1.0) * 100.0
            );
        }
        let (worst, of_top, at) = compare(&ha, &hb);
        println!(
            "{state}: worst change {:.3} % (GM{at}), {:.4} % of the largest; steps {} / {}",
            worst * 100.0,
            of_top * 100.0,
            a.meta.stats.steps,
            b.meta.stats.steps
        );
        assert!(
            worst < 0.01,
            "{state}: worst relative change {worst} at GM{at}"
        );
    }
}

#[test]
fn modal_integrator_agrees_with_tsit45_on_the_real_mesh() {
    // Reference: diffsol's explicit adaptive Tsitouras 4(5) at rtol 1e-7 (an independent,
    // error-controlled method that resolves every mode) on the same rig and window. Every GM
    // harmonic above 1 % of the largest agrees within 1 %, and all 30 within 0.05 % of the
    // largest.
    let rig = rig();
    for (state, mesh) in &rig.meshes {
        let sim = base(0.12);
        let a = simulate(&rig.model, mesh, &sim, &RunInfo::default()).unwrap();
        let tsit = SimulationParams {
            solver: SolverKind::Tsit45,
            relative_tolerance: 1e-7,
            absolute_tolerance: 1e-13,
            ..sim.clone()
        };
        let b = simulate(&rig.model, mesh, &tsit, &RunInfo::default()).unwrap();
        let (ha, hb) = (harmonics(&a), harmonics(&b));
        let top = hb.iter().copied().fold(0.0, f64::max);
        let mut worst_big = 0.0_f64;
        for h in 0..30 {
            if hb[h] > 0.01 * top {
                worst_big = worst_big.max((ha[h] / hb[h] - 1.0).abs());
            }
        }
        let (_, of_top, _) = compare(&ha, &hb);
        println!(
            "{state}: modal vs tsit45: worst {:.3} % on harmonics > 1 % of the largest, {:.4} % \
             of the largest over all 30; steps {} vs {}",
            worst_big * 100.0,
            of_top * 100.0,
            a.meta.stats.steps,
            b.meta.stats.steps
        );
        assert!(worst_big < 0.01, "{state}: {worst_big}");
        assert!(of_top < 5e-4, "{state}: {of_top}");
    }
}

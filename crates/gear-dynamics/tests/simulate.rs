//! Time-domain checks: statics, linear free decay against the modal solution, diffsol against
#![allow(clippy::needless_range_loop, clippy::unwrap_used, clippy::panic)]
//! the fixed-step integrator, and the spectral signature of a healthy and a faulty mesh.

use gear_dynamics::drive::MotorProfile;
use gear_dynamics::meshes::{RectangularMesh, SmoothMesh};
use gear_dynamics::solve::{NS, Rhs, SampleGrid, integrate};
use gear_dynamics::{
    DynamicsParams, Model, PairGeometry, RunInfo, SimulationParams, SolverKind, simulate,
};
use mesh_stiffness::{ConstantMesh, MeshModel};

const TAU: f64 = std::f64::consts::TAU;

fn spur() -> PairGeometry {
    PairGeometry::standard(18, 35, 3e-3, 20f64.to_radians(), 0.0, 0.03).unwrap()
}

fn helical() -> PairGeometry {
    PairGeometry::standard(18, 35, 3e-3, 20f64.to_radians(), 21.5f64.to_radians(), 0.03).unwrap()
}

/// Runs and returns (t, state) at the grid.
fn states(
    model: &Model,
    mesh: &dyn MeshModel,
    sim: &SimulationParams,
    y0: [f64; NS],
    grid: SampleGrid,
) -> Vec<(f64, [f64; NS])> {
    let motor = MotorProfile::constant(sim.speed_rps);
    let rhs = Rhs::new(model, mesh, &motor, sim.load_nm, sim.unilateral_contact);
    let mut out = Vec::new();
    let mut obs = |t: f64, y: &[f64], _dy: &[f64], _e| {
        let mut a = [0.0; NS];
        a.copy_from_slice(y);
        out.push((t, a));
    };
    integrate(&rhs, sim, &y0, grid, &mut obs).unwrap();
    out
}

#[test]
fn static_mesh_deflection_equals_load_over_stiffness() {
    // Reference: statics. The brake torque T is carried by the mesh force along the normal line
    // of action, F = T / (r_bg cos β_b); with a constant mesh stiffness k the steady mesh
    // deflection is F / k. Here the run starts far from equilibrium (at rest, undeformed) and
    // must settle there.
    for geom in [spur(), helical()] {
        let k = 4.0e8;
        let model = Model::new(
            &DynamicsParams::default(),
            geom,
            &ConstantMesh {
                stiffness_n_per_m: k,
            },
        )
        .unwrap();
        let sim = SimulationParams {
            load_nm: 20.0,
            relative_tolerance: 1e-6,
            ..SimulationParams::default()
        };
        let grid = SampleGrid {
            t0: 0.4,
            dt: 1e-4,
            n: 50,
        };
        let out = states(
            &model,
            &ConstantMesh {
                stiffness_n_per_m: k,
            },
            &sim,
            [0.0; NS],
            grid,
        );
        let d: f64 = out
            .iter()
            .map(|(_, y)| model.mesh_deflection(&y[..13]))
            .sum::<f64>()
            / out.len() as f64;
        let want = 20.0 / (geom.base_radius_gear_m * geom.base_helix_angle_rad.cos()) / k;
        assert!(
            (d / want - 1.0).abs() < 0.01,
            "deflection {d:e} vs {want:e}"
        );
    }
}

/// Modal free-decay solution from rest at displacement Σ q_i0 φ_i: q_i(t) = q_i0 e^{-ζωt}
/// (cos ω_d t + ζ/√(1−ζ²) sin ω_d t), ω_d = ω √(1−ζ²).
fn modal_solution(model: &Model, q0: &[(usize, f64)], t: f64) -> [f64; 13] {
    let z = model.damping_ratio;
    let mut u = [0.0; 13];
    for &(i, q) in q0 {
        let w = model.modes.frequencies_hz[i] * TAU;
        let wd = w * (1.0 - z * z).sqrt();
        let qi =
            q * (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
        for r in 0..13 {
            u[r] += qi * model.modes.shapes[i][r];
        }
    }
    u
}

#[test]
fn linear_free_decay_matches_modal_solution_with_every_integrator() {
    // Reference: the closed-form modal solution of the linear damped system (classical modal
    // damping), for a start in a mix of modes 0, 2 and 5; the helical geometry couples axial
    // motion and tilts into the mesh. The modal integrator propagates the averaged system
    // exactly (a constant mesh has no departure from it), so it must agree to rounding.
    let k = 4.0e8;
    let mesh = ConstantMesh {
        stiffness_n_per_m: k,
    };
    let model = Model::new(&DynamicsParams::default(), helical(), &mesh).unwrap();
    let q0 = [(0usize, 1e-4), (2, 3e-5), (5, 1e-5)];
    let u0 = modal_solution(&model, &q0, 0.0);
    let mut y0 = [0.0; NS];
    y0[..13].copy_from_slice(&u0);
    let grid = SampleGrid {
        t0: 0.0,
        dt: 2e-4,
        n: 150,
    };
    let scale = u0.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    for (solver, tol) in [
        (SolverKind::Tsit45, 2e-4),
        (SolverKind::Rk4, 2e-4),
        (SolverKind::Modal, 1e-9),
    ] {
        let sim = SimulationParams {
            load_nm: 0.0,
            unilateral_contact: false,
            solver,
            relative_tolerance: 1e-8,
            absolute_tolerance: 1e-14,
            fixed_step_s: 1e-6,
            ..SimulationParams::default()
        };
        let out = states(&model, &mesh, &sim, y0, grid);
        assert_eq!(out.len(), 150);
        let mut worst = 0.0_f64;
        for (t, y) in &out {
            let u = modal_solution(&model, &q0, *t);
            for r in 0..13 {
                worst = worst.max((y[r] - u[r]).abs() / scale);
            }
        }
        assert!(worst < tol, "{solver:?}: worst relative error {worst:e}");
    }
}

#[test]
fn diffsol_modal_and_fixed_step_agree_on_the_nonlinear_spur_mesh() {
    // Reference: the crate's independent fixed-step RK4 (h = 0.5 µs) on the same problem; the
    // rectangular-wave mesh (GMS alternating 4e8 / 5e8 N/m) jumps twice per cycle, exercising
    // the stops at discontinuities (and, for the modal integrator, the mesh without a moments
    // fast path). (A pure 0/1-pair wave loses contact and turns chaotic, which no two
    // integrators reproduce over a long run.)
    let mesh = RectangularMesh {
        base_stiffness_n_per_m: 3e8,
        ..RectangularMesh::healthy(1e8, 1.6, 35)
    };
    let model = Model::new(&DynamicsParams::default(), spur(), &mesh).unwrap();
    let base = SimulationParams {
        duration_s: 0.02,
        transient_s: 0.03,
        sample_rate_hz: 50_000.0,
        ..SimulationParams::default()
    };
    let info = RunInfo::default();
    let b = simulate(
        &model,
        &mesh,
        &SimulationParams {
            solver: SolverKind::Rk4,
            fixed_step_s: 5e-7,
            ..base.clone()
        },
        &info,
    )
    .unwrap();
    for (solver, tol) in [(SolverKind::Tsit45, 1e-3), (SolverKind::Modal, 1e-3)] {
        let a = simulate(
            &model,
            &mesh,
            &SimulationParams {
                solver,
                relative_tolerance: 1e-7,
                ..base.clone()
            },
            &info,
        )
        .unwrap();
        assert_eq!(a.len(), b.len());
        let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
        let diff: Vec<f64> = a
            .vertical_g
            .iter()
            .zip(&b.vertical_g)
            .map(|(p, q)| p - q)
            .collect();
        let rel = rms(&diff) / rms(&a.vertical_g);
        println!(
            "{solver:?}: rms vertical {} g, relative difference {rel:e}, {:?}",
            rms(&a.vertical_g),
            a.meta.stats
        );
        assert!(rel < tol, "{solver:?}: relative difference {rel:e}");
        assert!(a.meta.stats.discontinuity_stops > 10);
    }
}

/// Amplitude of the Fourier component of `x` at frequency `f` (single-bin DFT).
fn amplitude(x: &[f64], fs: f64, f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let p = TAU * f * i as f64 / fs;
        re += v * p.cos();
        im -= v * p.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

#[test]
fn healthy_spectrum_is_gearmesh_harmonics_and_a_fault_adds_gear_order_sidebands() {
    // Reference: the classical signature of a localized tooth fault (the paper's fig. 7;
    // McFadden 1986): a healthy mesh excites only the gearmesh harmonics (order 35 of the gear
    // shaft); a once-per-gear-revolution stiffness dip adds sidebands at ±1 gear order around
    // them. (Test mesh: a rectangular-wave spur mesh with gear tooth 0's pair 30 % softer.)
    let speed = 45.0;
    let fg = speed * 18.0 / 35.0;
    let revs = 8.0;
    // An integer number of samples per gear revolution (no leakage in the DFT).
    let fs = 2160.0 * fg;
    // A smooth mesh (no stiffness jumps, so that no sample falls on a two-valued acceleration
    // when the sampling is commensurate with the mesh) with a smooth 30 % dip once per gear
    // revolution as the fault.
    let healthy = SmoothMesh {
        mean_stiffness_n_per_m: 4.5e8,
        variation: 0.15,
        teeth_gear: 35,
        fault_depth: 0.0,
        fault_width_cycles: 1.6,
    };
    let faulty = SmoothMesh {
        fault_depth: 0.3,
        ..healthy.clone()
    };
    let model = Model::new(&DynamicsParams::default(), spur(), &healthy).unwrap();
    let sim = SimulationParams {
        speed_rps: speed,
        duration_s: revs / fg,
        transient_s: 0.4,
        sample_rate_hz: fs,
        relative_tolerance: 1e-5,
        ..SimulationParams::default()
    };
    let h = simulate(&model, &healthy, &sim, &RunInfo::default()).unwrap();
    let f = simulate(&model, &faulty, &sim, &RunInfo::default()).unwrap();
    let amp = |x: &[f64], order: f64| amplitude(x, fs, order * fg);
    let (gm1, gm2) = (amp(&h.vertical_g, 35.0), amp(&h.vertical_g, 70.0));
    let mut off = 0.0_f64;
    for o in [1.0, 7.0, 17.0, 34.0, 36.0, 52.0, 69.0, 71.0] {
        off = off.max(amp(&h.vertical_g, o));
    }
    println!("healthy GM1 {gm1:.4e} GM2 {gm2:.4e}, max non-GM {off:.4e}");
    assert!(
        gm1 > 100.0 * off && gm2 > 100.0 * off,
        "healthy not GM dominated"
    );
    for centre in [35.0, 70.0] {
        for sb in [centre - 1.0, centre + 1.0] {
            let a_h = amp(&h.vertical_g, sb);
            let a_f = amp(&f.vertical_g, sb);
            println!("order {sb}: healthy {a_h:.3e} faulty {a_f:.3e}");
            assert!(
                a_f > 10.0 * a_h.max(1e-9 * gm1),
                "order {sb}: {a_f:e} vs {a_h:e}"
            );
        }
    }
    // The fault leaves the GM harmonic itself within a few tens of percent.
    let r = amp(&f.vertical_g, 35.0) / gm1;
    assert!((0.5..1.5).contains(&r), "GM1 ratio {r}");
}

#[test]
fn record_has_tachometer_pulses_at_the_shaft_period_and_requested_noise() {
    // Reference: at constant speed the pulse interval is 1/(speed·ppr); with SNR s dB the
    // added noise has RMS rms(signal)·10^(−s/20).
    let mesh = RectangularMesh::healthy(2.5e8, 1.6, 35);
    let model = Model::new(&DynamicsParams::default(), spur(), &mesh).unwrap();
    let base = SimulationParams {
        duration_s: 0.1,
        transient_s: 0.05,
        tach_pulses_per_rev: 2,
        ..SimulationParams::default()
    };
    let clean = simulate(&model, &mesh, &base, &RunInfo::default()).unwrap();
    let noisy = simulate(
        &model,
        &mesh,
        &SimulationParams {
            snr_db: Some(10.0),
            ..base.clone()
        },
        &RunInfo::default(),
    )
    .unwrap();
    let p = &clean.pulse_times_s;
    assert!(p.len() >= 8);
    for w in p.windows(2) {
        assert!(((w[1] - w[0]) * 90.0 - 1.0).abs() < 1e-9);
    }
    // The train is high at (just after) each pulse time.
    for &t in p {
        let i = (t * clean.fs_hz).ceil() as usize;
        if i < clean.len() {
            assert_eq!(clean.tach[i], 1.0);
        }
    }
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let noise: Vec<f64> = noisy
        .vertical_g
        .iter()
        .zip(&clean.vertical_g)
        .map(|(a, b)| a - b)
        .collect();
    let mean = clean.vertical_g.iter().sum::<f64>() / clean.len() as f64;
    let sig: Vec<f64> = clean.vertical_g.iter().map(|v| v - mean).collect();
    let ratio = rms(&noise) / rms(&sig);
    assert!(
        (ratio / 10f64.powf(-0.5) - 1.0).abs() < 0.05,
        "noise ratio {ratio}"
    );
    // Speeds: mean input speed is the set speed.
    let mean_in = clean.speed_input_rps.iter().sum::<f64>() / clean.len() as f64;
    assert!((mean_in / 45.0 - 1.0).abs() < 1e-3);
}

#[test]
fn zero_tolerance_and_bad_simulation_values_name_the_keys() {
    let mesh = ConstantMesh {
        stiffness_n_per_m: 4e8,
    };
    let model = Model::new(&DynamicsParams::default(), spur(), &mesh).unwrap();
    let sim = SimulationParams {
        relative_tolerance: 0.0,
        sample_rate_hz: -1.0,
        modal_step_s: 0.0,
        modal_order: 4,
        ..SimulationParams::default()
    };
    let msg = simulate(&model, &mesh, &sim, &RunInfo::default())
        .unwrap_err()
        .to_string();
    for key in [
        "simulation.relative_tolerance",
        "simulation.sample_rate_hz",
        "simulation.modal_step_s",
        "simulation.modal_order",
    ] {
        assert!(msg.contains(key), "{key}: {msg}");
    }
}

#[test]
fn bdf_runs_and_agrees_with_tsit45() {
    // Reference: the explicit tsit45 run of the same short problem.
    let mesh = ConstantMesh {
        stiffness_n_per_m: 4e8,
    };
    let model = Model::new(&DynamicsParams::default(), spur(), &mesh).unwrap();
    let base = SimulationParams {
        duration_s: 0.004,
        transient_s: 0.0,
        relative_tolerance: 1e-7,
        load_nm: 10.0,
        ..SimulationParams::default()
    };
    let grid = SampleGrid {
        t0: 0.0,
        dt: 2e-4,
        n: 20,
    };
    let mut y0 = [0.0; NS];
    let out_t = states(&model, &mesh, &base, y0, grid);
    y0[0] = 0.0;
    let out_b = states(
        &model,
        &mesh,
        &SimulationParams {
            solver: SolverKind::Bdf,
            ..base
        },
        y0,
        grid,
    );
    let scale = out_t.iter().map(|(_, y)| y[1].abs()).fold(0.0, f64::max);
    for ((_, a), (_, b)) in out_t.iter().zip(&out_b) {
        assert!((a[1] - b[1]).abs() < 2e-2 * scale, "{} vs {}", a[1], b[1]);
    }
}

#[test]
fn solver_failure_is_a_typed_error_with_the_time() {
    // A step budget far too small for the run: the solver stops with its time.
    let mesh = ConstantMesh {
        stiffness_n_per_m: 4e8,
    };
    let model = Model::new(&DynamicsParams::default(), spur(), &mesh).unwrap();
    let sim = SimulationParams {
        duration_s: 0.01,
        transient_s: 0.01,
        max_steps: 50,
        ..SimulationParams::default()
    };
    for solver in [SolverKind::Tsit45, SolverKind::Rk4, SolverKind::Modal] {
        match simulate(
            &model,
            &mesh,
            &SimulationParams {
                solver,
                ..sim.clone()
            },
            &RunInfo::default(),
        ) {
            Err(gear_dynamics::DynError::Solver { time_s, .. }) => {
                assert!(time_s > 0.0 && time_s < 0.02)
            }
            other => panic!("{solver:?}: expected a solver error, got {other:?}"),
        }
    }
}

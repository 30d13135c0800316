//! Modal checks of the assembled model against independent references.
#![allow(clippy::needless_range_loop, clippy::unwrap_used)]

use gear_dynamics::{DynError, DynamicsParams, Model, PairGeometry};
use mesh_stiffness::ConstantMesh;

/// The spur 18/35 rig of docs/model.md, reference values (m 3 mm, b 30 mm, α 20°).
fn spur() -> PairGeometry {
    PairGeometry::standard(18, 35, 3e-3, 20f64.to_radians(), 0.0, 0.03).unwrap()
}

#[test]
fn spur_rig_nine_lowest_frequencies_match_spec_list() {
    // Reference: docs/model.md, reference values, the 13 natural frequencies of the source group's spur model
    // (Dadon et al. 2018): the nine lowest are 104, 418, 1471, 1537, 1537, 2540, 2989, 2989,
    // 8747 Hz. Mean mesh stiffness: the middle of the published potential-energy range for this
    // pair, 4.4e8–4.8e8 N/m (docs/model.md, reference values).
    let reference = [
        104.0, 418.0, 1471.0, 1537.0, 1537.0, 2540.0, 2989.0, 2989.0, 8747.0,
    ];
    let m = Model::new(
        &DynamicsParams::default(),
        spur(),
        &ConstantMesh {
            stiffness_n_per_m: 4.6e8,
        },
    )
    .unwrap();
    let f = &m.modes.frequencies_hz;
    println!("{f:?}");
    for (i, r) in reference.iter().enumerate() {
        let rel = (f[i] - r).abs() / r;
        assert!(
            rel < 0.05,
            "mode {i}: {:.1} Hz vs {r} Hz ({:.1} %)",
            f[i],
            rel * 100.0
        );
    }
}

#[test]
fn tilt_modes_match_tilt_stiffness_over_solid_cylinder_inertia() {
    // Reference: a single-DOF tilt oscillator f = √(k_tilt / I) / 2π with the solid-cylinder
    // tilt inertia I = m (3R² + b²) / 12, m = ρ π R² b (docs/model.md, reference values). With a spur pair and the
    // mesh at the face centre, the tilts are decoupled from the mesh.
    let p = DynamicsParams::default();
    let g = spur();
    let m = Model::new(
        &p,
        g,
        &ConstantMesh {
            stiffness_n_per_m: 4.6e8,
        },
    )
    .unwrap();
    let b = 0.03;
    let tilt = |r: f64| {
        let mass = 7840.0 * std::f64::consts::PI * r * r * b;
        (1e8 / (mass * (3.0 * r * r + b * b) / 12.0)).sqrt() / std::f64::consts::TAU
    };
    let fp = tilt(0.027);
    let fg = tilt(0.0525);
    let f = &m.modes.frequencies_hz;
    let count = |target: f64| {
        f.iter()
            .filter(|x| ((*x - target) / target).abs() < 1e-6)
            .count()
    };
    assert_eq!(count(fg), 2, "gear tilt {fg} Hz in {f:?}");
    assert_eq!(count(fp), 2, "pinion tilt {fp} Hz in {f:?}");
    // And the SPEC's listed values used m(3R²+b²) without /12: ours are √12 higher.
    assert!((fg / 11647.0 / 12f64.sqrt() - 1.0).abs() < 0.01);
}

#[test]
fn body_properties_match_spec_values() {
    // Reference: docs/model.md, reference values for the 18/35, m 3, b 30 pair: 0.539 / 2.037 kg,
    // 1.96e-4 / 2.81e-3 kg·m²; shafts 6.34e3 and 2.11e3 N·m/rad.
    let m = Model::new(
        &DynamicsParams::default(),
        spur(),
        &ConstantMesh {
            stiffness_n_per_m: 4.6e8,
        },
    )
    .unwrap();
    let b = m.bodies;
    let close = |a: f64, r: f64| (a / r - 1.0).abs() < 0.005;
    assert!(close(b.pinion_mass_kg, 0.539), "{}", b.pinion_mass_kg);
    assert!(close(b.gear_mass_kg, 2.037));
    assert!(close(b.pinion_inertia_kg_m2, 1.96e-4));
    assert!(close(b.gear_inertia_kg_m2, 2.81e-3));
    assert!(close(b.input_shaft_stiffness_nm_per_rad, 6.34e3));
    assert!(close(b.output_shaft_stiffness_nm_per_rad, 2.11e3));
}

#[test]
fn modal_damping_gives_the_requested_ratio_on_every_mode() {
    // Reference: for C = M Φ diag(2ζω) Φᵀ M with Φᵀ M Φ = I, Φᵀ C Φ = diag(2ζω).
    let g = PairGeometry::standard(18, 35, 3e-3, 20f64.to_radians(), 21.5f64.to_radians(), 0.03)
        .unwrap();
    let m = Model::new(
        &DynamicsParams::default(),
        g,
        &ConstantMesh {
            stiffness_n_per_m: 4.0e8,
        },
    )
    .unwrap();
    let phi = &m.modes.shapes;
    for a in 0..13 {
        for b in 0..13 {
            let mut s = 0.0;
            let mut mm = 0.0;
            for i in 0..13 {
                for j in 0..13 {
                    s += phi[a][i] * m.damping[i][j] * phi[b][j];
                }
                mm += phi[a][i] * m.mass[i] * phi[b][i];
            }
            let w = m.modes.frequencies_hz[a] * std::f64::consts::TAU;
            let want = if a == b { 2.0 * 0.05 * w } else { 0.0 };
            assert!(
                (s - want).abs() < 1e-6 * 2.0 * 0.05 * w,
                "C modal ({a},{b}) {s} vs {want}"
            );
            let want_m = if a == b { 1.0 } else { 0.0 };
            assert!((mm - want_m).abs() < 1e-9);
        }
    }
}

#[test]
fn zero_mesh_stiffness_is_an_unstable_system_naming_the_key() {
    // With no mesh, the gear–brake chain is free: a rigid mode, reported as unstable.
    let e = Model::new(
        &DynamicsParams::default(),
        spur(),
        &ConstantMesh {
            stiffness_n_per_m: 0.0,
        },
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, DynError::Unstable { .. }), "{msg}");
    assert!(msg.contains("mean_mesh_stiffness_n_per_m"), "{msg}");
}

#[test]
fn negative_mass_and_stiffness_are_rejected_naming_every_key() {
    let p = DynamicsParams {
        pinion_mass_kg: Some(-0.5),
        tilt_stiffness_nm_per_rad: -1.0,
        damping_ratio: 1.5,
        ..DynamicsParams::default()
    };
    let e = Model::new(
        &p,
        spur(),
        &ConstantMesh {
            stiffness_n_per_m: 4.6e8,
        },
    )
    .unwrap_err();
    let msg = e.to_string();
    for key in [
        "dynamics.pinion_mass_kg",
        "dynamics.tilt_stiffness_nm_per_rad",
        "dynamics.damping_ratio",
    ] {
        assert!(msg.contains(key), "{key} missing in {msg}");
    }
}

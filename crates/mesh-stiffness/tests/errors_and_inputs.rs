//! Profile errors (DIN 3962 statistics, reproducibility) and bad input → typed errors.

#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

mod common;

use common::{config_pair, ideal};
use gear_geom::{FaultCatalogue, Member};
use mesh_stiffness::din3962::{DinTolerances, ProfileErrors, SCATTER};
use mesh_stiffness::{FaultSpec, MeshModel, StiffnessError, StiffnessParams, TabulatedMesh, mesh};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Least-squares fit e ≈ a + b ŝ + c sin(2πnŝ) + d cos(2πnŝ) (normal equations, 4×4 Gauss).
fn fit(e: &[f64], n: f64) -> [f64; 4] {
    let m = e.len();
    let mut ata = [[0.0f64; 4]; 4];
    let mut atb = [0.0f64; 4];
    for (i, &y) in e.iter().enumerate() {
        let s = i as f64 / (m - 1) as f64;
        let ph = std::f64::consts::TAU * n * s;
        let row = [1.0, s, ph.sin(), ph.cos()];
        for r in 0..4 {
            atb[r] += row[r] * y;
            for c in 0..4 {
                ata[r][c] += row[r] * row[c];
            }
        }
    }
    for k in 0..4 {
        for r in k + 1..4 {
            let f = ata[r][k] / ata[k][k];
            for c in k..4 {
                ata[r][c] -= f * ata[k][c];
            }
            atb[r] -= f * atb[k];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let mut v = atb[r];
        for c in r + 1..4 {
            v -= ata[r][c] * x[c];
        }
        x[r] = v / ata[r][r];
    }
    x
}

#[test]
fn profile_error_amplitudes_match_the_din_3962_table() {
    // Reference: docs/model.md's (reference values) DIN 3962 table. For each grade, fit slope and waviness per tooth
    // over many teeth: mean slope ≈ f_Hα, mean waviness peak-to-peak ≈ f_fα, their scatter
    // ≈ 10 %, the uniform residual within [0, c) (mean c/2, std c/√12).
    for (grade, fha, ffa, c) in [
        (7u8, 9.0, 11.0, 0.30),
        (8, 12.0, 16.0, 0.40),
        (3, 2.0, 3.0, 0.06),
    ] {
        let tol = DinTolerances::for_grade(grade).unwrap();
        assert_eq!(
            (tol.f_h_alpha_m, tol.f_f_alpha_m, tol.c_m),
            (fha * 1e-6, ffa * 1e-6, c * 1e-6)
        );
        let teeth = 2000;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let pe = ProfileErrors::generate(grade, teeth, 400, &mut rng).unwrap();
        let n = pe.waves();
        assert_eq!(n, 3.5); // z ≥ 20 → 2.5 + 1 waves
        let (mut slopes, mut amps, mut offsets) = (Vec::new(), Vec::new(), Vec::new());
        for t in 0..teeth as usize {
            let [a, b, cs, cc] = fit(pe.tooth(t), n);
            slopes.push(b);
            amps.push(2.0 * cs.hypot(cc));
            offsets.push(a);
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let sd = |v: &[f64]| {
            let m = mean(v);
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
        };
        let (ms, ma) = (mean(&slopes), mean(&amps));
        println!(
            "grade {grade}: slope {:.3} µm (table {fha}), waviness p-p {:.3} µm (table {ffa}), \
             scatter {:.3}/{:.3}, offset {:.3} µm (c/2 = {})",
            ms * 1e6,
            ma * 1e6,
            sd(&slopes) / ms,
            sd(&amps) / ma,
            mean(&offsets) * 1e6,
            c / 2.0
        );
        assert!((ms / tol.f_h_alpha_m - 1.0).abs() < 0.02);
        assert!((ma / tol.f_f_alpha_m - 1.0).abs() < 0.02);
        assert!((sd(&slopes) / ms / SCATTER - 1.0).abs() < 0.15);
        assert!((sd(&amps) / ma / SCATTER - 1.0).abs() < 0.15);
        assert!((mean(&offsets) / (tol.c_m / 2.0) - 1.0).abs() < 0.1);
    }
    // Fewer than 20 teeth: 2.5 waves.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(
        ProfileErrors::generate(7, 18, 10, &mut rng)
            .unwrap()
            .waves(),
        2.5
    );
}

#[test]
fn same_seed_same_errors_other_seed_other_errors() {
    let pair = config_pair("paper-helical.toml");
    let p = |seed| StiffnessParams {
        seed,
        ..StiffnessParams::default()
    };
    let a = TabulatedMesh::healthy(&pair, &p(5)).unwrap();
    let b = TabulatedMesh::healthy(&pair, &p(5)).unwrap();
    let c = TabulatedMesh::healthy(&pair, &p(6)).unwrap();
    assert_eq!(a.profile_errors(), b.profile_errors());
    assert_ne!(a.profile_errors(), c.profile_errors());
    // Profile errors never change the stiffness; they enter as the excitation.
    let ideal_mesh = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    assert_eq!(a.period_cycles(), 630.0); // lcm(18, 35)
    let mut nonzero = 0;
    for i in 0..500 {
        let s = i as f64 * 0.137;
        assert_eq!(a.stiffness(s), ideal_mesh.stiffness(s));
        assert_eq!(a.excitation_m(s), b.excitation_m(s));
        let e = a.excitation_m(s);
        // Grade 7: separation of two flanks is at most 2 (f_Hα + ½ f_fα + c) ≈ 2·(1.1·9 + 0.55·11 + 0.3) µm.
        assert!(e.abs() < 2.0 * (1.2 * 9.0 + 0.6 * 11.0 + 0.3) * 1e-6, "{e}");
        if e != 0.0 {
            nonzero += 1;
        }
        assert_eq!(ideal_mesh.excitation_m(s), 0.0);
    }
    assert!(nonzero > 490);
}

#[test]
fn excitation_is_the_stiffness_weighted_mean_of_slice_errors() {
    let pair = config_pair("paper-helical.toml");
    let m = TabulatedMesh::healthy(&pair, &StiffnessParams::default()).unwrap();
    let mut buf = Vec::new();
    for i in 0..100 {
        let s = i as f64 * 0.31;
        m.contacts(s, &mut buf);
        let k: f64 = buf.iter().map(|c| c.stiffness_n_per_m).sum();
        let ke: f64 = buf.iter().map(|c| c.stiffness_n_per_m * c.error_m).sum();
        assert!((m.excitation_m(s) - ke / k).abs() < 1e-15);
    }
}

#[test]
fn mask_grid_not_matching_the_pair_is_a_typed_error() {
    let pair = config_pair("paper-helical.toml");
    let params = ideal();
    let model = mesh::slice_model(&pair, &params).unwrap();
    let bt3 = FaultCatalogue::embedded()
        .unwrap()
        .get("BT3")
        .unwrap()
        .clone();
    // Wrong number of slices.
    let grid = pair.tooth_grid(Member::Gear, 30, 100).unwrap();
    let mask = bt3.mask(&grid);
    let spec = FaultSpec {
        member: Member::Gear,
        tooth: 0,
        grid: &grid,
        mask: &mask,
    };
    assert!(matches!(
        TabulatedMesh::with_model(&pair, &params, model.as_ref(), Some(spec)),
        Err(StiffnessError::MaskShape {
            expected_slices: 60,
            got_slices: 30,
            ..
        })
    ));
    // The pinion's grid for a gear-tooth fault.
    let grid = pair.tooth_grid(Member::Pinion, 60, 100).unwrap();
    let mask = bt3.mask(&grid);
    let spec = FaultSpec {
        member: Member::Gear,
        tooth: 0,
        grid: &grid,
        mask: &mask,
    };
    assert!(matches!(
        TabulatedMesh::with_model(&pair, &params, model.as_ref(), Some(spec)),
        Err(StiffnessError::Geometry(_))
    ));
    // A mask from another grid than the one given.
    let grid = pair.tooth_grid(Member::Gear, 60, 100).unwrap();
    let other = pair.tooth_grid(Member::Gear, 60, 50).unwrap();
    let mask = bt3.mask(&other);
    let spec = FaultSpec {
        member: Member::Gear,
        tooth: 0,
        grid: &grid,
        mask: &mask,
    };
    assert!(matches!(
        TabulatedMesh::with_model(&pair, &params, model.as_ref(), Some(spec)),
        Err(StiffnessError::MaskShape {
            got_heights: 50,
            ..
        })
    ));
    // A tooth the gear does not have.
    let mask = bt3.mask(&grid);
    let spec = FaultSpec {
        member: Member::Gear,
        tooth: 35,
        grid: &grid,
        mask: &mask,
    };
    assert!(matches!(
        TabulatedMesh::with_model(&pair, &params, model.as_ref(), Some(spec)),
        Err(StiffnessError::ToothIndex {
            tooth: 35,
            teeth: 35
        })
    ));
}

#[test]
fn contact_position_off_the_tooth_is_a_typed_error() {
    let pair = config_pair("paper-helical.toml");
    let params = ideal();
    let (a, e) = pair.path_of_contact_m();
    for model in [
        mesh::slice_model(&pair, &params).unwrap(),
        mesh::slice_model(
            &pair,
            &StiffnessParams {
                model: mesh_stiffness::SliceModelKind::Iso6336,
                ..ideal()
            },
        )
        .unwrap(),
    ] {
        assert!(model.stiffness_per_width(0.5 * (a + e)).unwrap() > 0.0);
        for l in [a - 1e-4, e + 1e-4] {
            assert!(
                matches!(
                    model.stiffness_per_width(l),
                    Err(StiffnessError::OffTooth { .. })
                ),
                "{}",
                model.name()
            );
        }
        assert!(matches!(
            model.stiffness_per_width(f64::NAN),
            Err(StiffnessError::NonFinite { .. })
        ));
    }
    let pem = mesh::pem_model(&pair, &params).unwrap();
    assert!(matches!(
        pem.compliances(f64::INFINITY),
        Err(StiffnessError::NonFinite { .. })
    ));
}

#[test]
fn non_finite_params_are_typed_errors_naming_every_field() {
    let pair = config_pair("paper-helical.toml");
    let bad = StiffnessParams {
        youngs_modulus_gpa: f64::INFINITY,
        poisson_ratio: f64::NAN,
        ..ideal()
    };
    match TabulatedMesh::healthy(&pair, &bad) {
        Err(StiffnessError::Invalid(p)) => {
            let f: Vec<_> = p.iter().map(|x| x.field.as_str()).collect();
            assert_eq!(f, ["youngs_modulus_gpa", "poisson_ratio"]);
        }
        other => panic!("{other:?}"),
    }
    // Non-finite mesh positions give no contact, never NaN.
    let m = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let mut buf = Vec::new();
    m.contacts(f64::NAN, &mut buf);
    assert!(buf.is_empty());
    assert_eq!(m.stiffness(f64::INFINITY), 0.0);
}

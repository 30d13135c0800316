//! The one-pass moments (`MeshModel::moments`, the dynamics' hot path) against the sums of the
//! materialised contacts, for every coupling and health state, helical and spur.

#![allow(clippy::unwrap_used)]

use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{ErrorCoupling, MeshModel, MeshMoments, StiffnessParams, TabulatedMesh};

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale
}

fn check(mesh: &TabulatedMesh, what: &str) {
    let mut buf = Vec::new();
    let tabled = mesh.moment_table_intervals().is_some();
    if tabled {
        // The exact piecewise-polynomial table against the pair-by-pair sums it was fitted to,
        // off its sample points (an irrational step through many intervals and cycles).
        for i in 0..20_000 {
            let s = -40.0 + i as f64 * 0.004_142_135_623_730_95;
            let (m, r) = (mesh.moments(s).unwrap(), mesh.moments_summed(s));
            let kmax = r.k.abs().max(1.0);
            assert!(
                close(m.k, r.k, kmax),
                "{what} s {s}: table k {} vs {}",
                m.k,
                r.k
            );
            assert!(close(m.kz, r.kz, kmax * 0.05), "{what} s {s}: table kz");
            assert!(
                close(m.kzz, r.kzz, kmax * 0.0025),
                "{what} s {s}: table kzz"
            );
            assert!(
                close(m.ke, r.ke, kmax * 1e-5),
                "{what} s {s}: table ke {:e} vs {:e} (k {:e})",
                m.ke,
                r.ke,
                r.k
            );
            // On the scale of the ke check: separations of order 10 µm.
            assert!(
                (m.e_max - r.e_max).abs() <= 1e-12 * 1e-5,
                "{what} s {s}: e_max {:e} vs {:e}",
                m.e_max,
                r.e_max
            );
        }
    }
    for i in 0..2000 {
        let s = -3.3 + i as f64 * 0.0173;
        mesh.contacts(s, &mut buf);
        // Reference: the plain sums over the contacts `contacts` returns.
        let r = MeshMoments::from_contacts(&buf);
        let m = mesh.moments(s).unwrap();
        let kmax = r.k.abs().max(1.0);
        let b = 0.05;
        let e = 1e-5;
        assert!(close(m.k, r.k, kmax), "{what} s {s}: k {} vs {}", m.k, r.k);
        assert!(close(m.kz, r.kz, kmax * b), "{what} s {s}: kz");
        assert!(close(m.kzz, r.kzz, kmax * b * b), "{what} s {s}: kzz");
        assert!(
            close(m.ke, r.ke, kmax * e),
            "{what} s {s}: ke {} vs {}",
            m.ke,
            r.ke
        );
        assert!(close(m.kze, r.kze, kmax * e * b), "{what} s {s}: kze");
        if !buf.is_empty() {
            // The z range may be wider (it bounds whole pairs), never narrower.
            assert!(
                m.z_min <= r.z_min + 1e-15 && m.z_max >= r.z_max - 1e-15,
                "{what} s {s}"
            );
            // e_max is an upper bound (exact for the equivalent coupling and intact teeth).
            assert!(
                m.e_max >= r.e_max - 1e-15 - 1e-9 * r.e_max.abs(),
                "{what} s {s}: e_max {} vs {}",
                m.e_max,
                r.e_max
            );
        }
        // The closed-contact bound: where it says closed, every slice is closed.
        for (d0, d1) in [(1e-6, 0.0), (1e-6, 1e-5), (2e-6, -3e-5), (3e-7, 1e-6)] {
            if m.all_closed(d0, d1) {
                assert!(
                    buf.iter().all(|c| d0 + c.z_m * d1 - c.error_m > 0.0),
                    "{what} s {s}"
                );
            }
        }
    }
}

#[test]
fn moments_equal_the_sums_of_the_contacts() {
    let cat = FaultCatalogue::embedded().unwrap();
    let helical = GearPairParams::paper_rig().check().unwrap();
    let mut spur_params = GearPairParams::paper_rig();
    spur_params.helix_angle_deg = 0.0;
    let spur = spur_params.check().unwrap();
    // Tip relief on both wheels and crowning (per-slice separations along u and across z).
    let mut modified = GearPairParams::paper_rig();
    for (m, start_deg) in [
        (&mut modified.pinion_modification, 30.0),
        (&mut modified.gear_modification, 25.0),
    ] {
        m.tip_relief_um = 15.0;
        m.tip_relief_start_roll_deg = Some(start_deg);
        m.crowning_um = 6.0;
    }
    let modified_helical = modified.clone().check().unwrap();
    modified.helix_angle_deg = 0.0;
    let modified_spur = modified.check().unwrap();
    for (pair, name) in [
        (&helical, "helical"),
        (&spur, "spur"),
        (&modified_helical, "modified helical"),
        (&modified_spur, "modified spur"),
    ] {
        for coupling in [ErrorCoupling::Equivalent, ErrorCoupling::PerSlice] {
            for errors in [true, false] {
                let params = StiffnessParams {
                    error_coupling: coupling,
                    profile_errors: errors,
                    pitch_errors: errors,
                    ..StiffnessParams::default()
                };
                for state in ["healthy", "CT2", "BT3", "MT"] {
                    let mesh = TabulatedMesh::new(pair, &params, cat.get(state).unwrap()).unwrap();
                    // The helical meshes with equivalent (or no) separations run from the table
                    // (tip relief and crowning are separations too).
                    let plain = std::ptr::eq(pair, &helical);
                    let want = (plain || std::ptr::eq(pair, &modified_helical))
                        && (coupling == ErrorCoupling::Equivalent || (!errors && plain));
                    assert_eq!(
                        mesh.moment_table_intervals().is_some(),
                        want,
                        "{name} {coupling:?} errors {errors} {state}: table"
                    );
                    check(
                        &mesh,
                        &format!("{name} {coupling:?} errors {errors} {state}"),
                    );
                }
            }
        }
    }
}

/// The table's grid is the mesh's slice crossings, not the errors': the same intervals with
/// and without profile and pitch errors, and at least one per tabulation interval of a cycle
/// (256 path points over ε_α = 1.46 cycles: > 170 per cycle).
#[test]
fn moment_table_grid_is_the_slice_crossings() {
    let cat = FaultCatalogue::embedded().unwrap();
    let pair = GearPairParams::paper_rig().check().unwrap();
    let mut counts = Vec::new();
    for errors in [false, true] {
        let params = StiffnessParams {
            profile_errors: errors,
            pitch_errors: errors,
            ..StiffnessParams::default()
        };
        let mesh = TabulatedMesh::new(&pair, &params, cat.get("BT3").unwrap()).unwrap();
        counts.push(mesh.moment_table_intervals().unwrap());
    }
    assert_eq!(counts[0], counts[1]);
    assert!(counts[0] > 170, "{counts:?}");
}

/// Several damaged teeth on both wheels (a pinion tooth meets every gear tooth, z_p = 18 and
/// z_g = 35 being coprime, so some pairs carry two damaged teeth; two missing teeth): the table
/// with its corrections against the sums of the contacts and the pair-by-pair sums.
#[test]
fn moments_with_several_damaged_teeth_on_both_wheels() {
    let text = r#"
[[state]]
name = "many"
tooth = [0, 17]
damage = { kind = "chip", width_fraction = 0.2, height_fraction = 0.25 }
damaged = [
  { member = "pinion", tooth = 5, damage = { kind = "spall", axial_centre_fraction = 0.5,
    height_centre_fraction = 0.6, axial_size_fraction = 0.2, height_size_fraction = 0.1 } },
  { member = "pinion", tooth = 6, damage = { kind = "breakage", chip_width_fraction = 0.4, chip_height_fraction = 0.45, tip_loss_fraction = 0.25 } },
  { member = "gear", tooth = [10, 11], damage = { kind = "missing" } },
]
"#;
    let cat = FaultCatalogue::from_toml_str("many.toml", text).unwrap();
    let pair = GearPairParams::paper_rig().check().unwrap();
    for errors in [false, true] {
        let params = StiffnessParams {
            profile_errors: errors,
            pitch_errors: errors,
            ..StiffnessParams::default()
        };
        let mesh = TabulatedMesh::new(&pair, &params, cat.get("many").unwrap()).unwrap();
        assert!(mesh.moment_table_intervals().is_some());
        check(&mesh, &format!("several teeth, errors {errors}"));
    }
}

/// A tabulation too fine for the table's memory cap (4,096 path points: about 35,000
/// intervals per cycle with 53 teeth' separations) runs pair by pair, with the same moments.
#[test]
fn a_fine_tabulation_runs_without_the_table() {
    let cat = FaultCatalogue::embedded().unwrap();
    let pair = GearPairParams::paper_rig().check().unwrap();
    let params = StiffnessParams {
        path_points: 4096,
        ..StiffnessParams::default()
    };
    let mesh = TabulatedMesh::new(&pair, &params, cat.get("BT3").unwrap()).unwrap();
    assert_eq!(mesh.moment_table_intervals(), None);
    for i in 0..200 {
        let s = i as f64 * 0.173;
        assert_eq!(mesh.moments(s).unwrap(), mesh.moments_summed(s));
    }
}

//! Pitch deviations and tooth modifications in the mesh: where they enter (the no-load separation
//! of each slice) and what they put into the excitation spectrum.

#![allow(clippy::unwrap_used)]

use gear_geom::{GearPairParams, ReliefShape};
use mesh_stiffness::{ErrorCoupling, MeshModel, StiffnessParams, TabulatedMesh};

fn pitch_only() -> StiffnessParams {
    StiffnessParams {
        profile_errors: false,
        pitch_errors: true,
        ..StiffnessParams::default()
    }
}

/// Σ x_i e^{−2πi f s_i} / n, the Fourier coefficient of samples x at positions s (cycles).
fn coefficient(x: &[f64], ds: f64, f: f64) -> (f64, f64) {
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let a = -std::f64::consts::TAU * f * (i as f64 * ds);
        re += v * a.cos();
        im += v * a.sin();
    }
    (re / x.len() as f64, im / x.len() as f64)
}

#[test]
fn pitch_deviations_shift_every_slice_of_a_pair_by_the_teeth_positions() {
    // Independent truth: the drawn tooth positions P (arc on the reference circle) moved onto the
    // line of action, cos α_t (P_pinion + P_gear), added to the profile-error separation.
    let pair = GearPairParams::paper_rig().check().unwrap();
    let with = TabulatedMesh::healthy(&pair, &StiffnessParams::default()).unwrap();
    let without = TabulatedMesh::healthy(
        &pair,
        &StiffnessParams {
            pitch_errors: false,
            ..StiffnessParams::default()
        },
    )
    .unwrap();
    // Their own random stream: switching them off leaves the profile errors unchanged.
    assert_eq!(with.profile_errors(), without.profile_errors());
    let (pp, pg) = with.pitch_errors().unwrap();
    assert!(without.pitch_errors().is_none());
    let cos_at = pair.transverse_pressure_angle_rad().cos();
    for n in [0i64, 5, 17, 40, 629] {
        let want = cos_at * (pp.at(n.rem_euclid(18) as usize) + pg.at(n.rem_euclid(35) as usize));
        for u in [0.0, 0.3, 0.77, 1.4] {
            let d = with.separation_m(n, u, 0.0) - without.separation_m(n, u, 0.0);
            assert!((d - want).abs() < 1e-18, "n {n} u {u}: {d} vs {want}");
        }
    }
    // Grade 7 of the rig: pinion d = 58 mm, f_pt 12 µm, F_p 35 µm (ISO 1328-1:1995).
    assert!((pp.tolerances().f_pt_m - 12e-6).abs() < 1e-12);
    assert!(pp.cumulative_m() > 0.25 * pp.tolerances().f_p_total_m);
}

#[test]
fn the_tooth_sequence_dft_predicts_the_shaft_orders_of_the_excitation() {
    // Constructed check. With pitch deviations only (no profile errors), the equivalent
    // excitation is e(s) = Σ_n w(s − n) P_n with w = K_pair / K the load share of one pair and
    // P_n the pair's offset, so at pinion order k (frequency k / z_p per mesh cycle, not a
    // multiple of the gearmesh) its Fourier coefficient over lcm(z_p, z_g) cycles is
    // E_k = W(k / z_p) · cos α_t · DFT(P_pinion)[k] / z_p, W the Fourier transform of w.
    // Orders whose tooth-sequence DFT vanishes are absent; the others appear with that weight.
    let pair = GearPairParams::paper_rig().check().unwrap();
    let mesh = TabulatedMesh::healthy(&pair, &pitch_only()).unwrap();
    let (zp, zg) = (18usize, 35usize);
    let per = 32usize;
    let ds = 1.0 / per as f64;
    let cycles = zp * zg;
    let e: Vec<f64> = (0..cycles * per)
        .map(|i| mesh.excitation_m(i as f64 * ds))
        .collect();
    // w(σ) on the same grid, over the pair's whole contact (σ ∈ [−1, ε_γ + 1]).
    let span = (mesh.total_contact_ratio() + 2.0).ceil() as usize;
    let w: Vec<(f64, f64)> = (0..span * per)
        .map(|i| {
            let s = -1.0 + i as f64 * ds;
            let k = mesh.stiffness(s);
            (
                s,
                if k > 0.0 {
                    mesh.pair_stiffness(0, s) / k
                } else {
                    0.0
                },
            )
        })
        .collect();
    let big_w = |f: f64| -> (f64, f64) {
        let (mut re, mut im) = (0.0, 0.0);
        for &(s, v) in &w {
            let a = -std::f64::consts::TAU * f * s;
            re += v * a.cos() * ds;
            im += v * a.sin() * ds;
        }
        (re, im)
    };
    let (pp, _) = mesh.pitch_errors().unwrap();
    let cos_at = pair.transverse_pressure_angle_rad().cos();
    let mut largest_sideband: f64 = 0.0;
    for k in (1..3 * zp).filter(|k| k % zp != 0) {
        let f = k as f64 / zp as f64;
        let (er, ei) = coefficient(&e, ds, f);
        let (dr, di) = (0..zp).fold((0.0, 0.0), |(r, i), t| {
            let a = -std::f64::consts::TAU * (k * t) as f64 / zp as f64;
            (r + pp.at(t) * a.cos(), i + pp.at(t) * a.sin())
        });
        let (wr, wi) = big_w(f);
        let pr = cos_at * (wr * dr - wi * di) / zp as f64;
        let pi = cos_at * (wr * di + wi * dr) / zp as f64;
        let got = er.hypot(ei);
        let want = pr.hypot(pi);
        assert!(
            (er - pr).hypot(ei - pi) <= 1e-6 * want + 1e-15,
            "pinion order {k}: |E| {got:.4e} vs predicted {want:.4e}"
        );
        if k > zp {
            largest_sideband = largest_sideband.max(got);
        }
    }
    // The sidebands around GM1/GM2 are there (not a numerical zero): above 0.1 % of f_pt.
    assert!(
        largest_sideband > 1e-3 * pp.tolerances().f_pt_m,
        "{largest_sideband}"
    );
    // Gear orders not on the gearmesh family appear too (both wheels carry pitch errors).
    let (gr, gi) = coefficient(&e, ds, 1.0 / zg as f64);
    assert!(gr.hypot(gi) > 1e-9);
}

#[test]
fn tip_relief_is_in_the_separation_exactly_where_the_closed_form_puts_it() {
    // Closed form (gear-geom ToothModification::relief_at): pinion relief C_a ((d − d_s)/(d_a − d_s))
    // with d = l, the contact's distance from T1 (the pinion's roll distance); the pinion tip is
    // the end of the path (u = ε_α); gear relief at d = T − l, its tip at u = 0.
    for shape in [ReliefShape::Linear, ReliefShape::Parabolic] {
        let mut p = GearPairParams::paper_rig();
        p.pinion_modification.tip_relief_um = 10.0;
        p.pinion_modification.tip_relief_shape = shape;
        p.pinion_modification.tip_relief_start_roll_deg = Some(30.0);
        p.gear_modification.tip_relief_um = 7.0;
        p.gear_modification.tip_relief_shape = shape;
        p.gear_modification.tip_relief_start_roll_deg = Some(25.0);
        let pair = p.check().unwrap();
        let params = StiffnessParams {
            profile_errors: false,
            pitch_errors: false,
            error_coupling: ErrorCoupling::PerSlice,
            ..StiffnessParams::default()
        };
        let mesh = TabulatedMesh::healthy(&pair, &params).unwrap();
        let eps = mesh.transverse_contact_ratio();
        let (l_a, _) = pair.path_of_contact_m();
        let p_bt = pair.transverse_base_pitch_m();
        let t = pair.line_of_action_m();
        let mp = pair.params().pinion_modification;
        let mg = pair.params().gear_modification;
        // Tabulation tolerance: linear interpolation of the parabola between nodes.
        let tol = 0.01e-6;
        // At the pinion tip (end of path): the whole pinion amount, no gear relief there.
        let tip = mesh.separation_m(3, eps, 0.0);
        assert!((tip - 10e-6).abs() < tol, "{shape:?} pinion tip {tip}");
        // At the gear tip (start of path): the whole gear amount.
        let gtip = mesh.separation_m(3, 0.0, 0.0);
        assert!((gtip - 7e-6).abs() < tol, "{shape:?} gear tip {gtip}");
        let ds_p = mp.relief_start_roll_m(pair.pinion()).unwrap();
        let ds_g = mg.relief_start_roll_m(pair.gear()).unwrap();
        let u_start_p = (ds_p - l_a) / p_bt;
        let u_start_g = (t - ds_g - l_a) / p_bt;
        assert!(u_start_g > 0.05 && u_start_p < eps - 0.05 && u_start_g < u_start_p);
        let du = mesh.table_step_cycles();
        for i in 0..=200 {
            let u = eps * i as f64 / 200.0;
            let l = l_a + u * p_bt;
            let want = mp.relief_at(pair.pinion(), l) + mg.relief_at(pair.gear(), t - l);
            let got = mesh.separation_m(0, u, 0.0);
            assert!((got - want).abs() < tol, "{shape:?} u {u}: {got} vs {want}");
            // Strictly between the two starts (one table step clear of each), nothing at all.
            if u > u_start_g + du && u < u_start_p - du {
                assert_eq!(got, 0.0, "{shape:?} u {u}");
            }
        }
    }
}

#[test]
fn crowning_is_its_amount_at_the_face_ends_and_zero_at_the_centre() {
    let mut p = GearPairParams::paper_rig();
    p.pinion_modification.crowning_um = 5.0;
    p.gear_modification.crowning_um = 3.0;
    let pair = p.check().unwrap();
    let params = StiffnessParams {
        profile_errors: false,
        pitch_errors: false,
        error_coupling: ErrorCoupling::PerSlice,
        ..StiffnessParams::default()
    };
    let mesh = TabulatedMesh::healthy(&pair, &params).unwrap();
    let b = pair.face_width_m();
    assert_eq!(mesh.separation_m(0, 0.7, 0.0), 0.0);
    assert!((mesh.separation_m(0, 0.7, 0.5 * b) - 8e-6).abs() < 1e-18);
    assert!((mesh.separation_m(0, 0.7, -0.5 * b) - 8e-6).abs() < 1e-18);
    // Every slice in contact carries c z_j², c = 8 µm · 4 / b².
    let mut out = Vec::new();
    mesh.contacts(1.3, &mut out);
    assert!(!out.is_empty());
    for c in &out {
        let want = 8e-6 * (2.0 * c.z_m / b).powi(2);
        assert!((c.error_m - want).abs() < 1e-18, "z {}", c.z_m);
    }
}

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

/// The flank of a standard wheel (no profile shift) in tooth coordinates (x along the tooth
/// axis, y across it) at radius r: polar angle θ(r) = π/(2z) + inv α₀ − inv α(r),
/// cos α(r) = r_b / r (the involute's polar form; the BGU model builds its profile the same way).
fn flank_xy(z: f64, alpha0: f64, rb: f64, r: f64) -> (f64, f64) {
    let inv = |a: f64| a.tan() - a;
    let th = std::f64::consts::PI / (2.0 * z) + inv(alpha0) - inv((rb / r).acos());
    (r * th.cos(), r * th.sin())
}

/// The flank radius whose tooth-axis coordinate is x (bisection; x grows with r).
fn radius_at_x(z: f64, alpha0: f64, rb: f64, ra: f64, x: f64) -> f64 {
    let (mut lo, mut hi) = (rb, ra * 1.01);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if flank_xy(z, alpha0, rb, mid).0 < x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn tip_relief_matches_the_bgu_models_relief_formula_as_a_separation() {
    // Reference: the tip relief of the public BGU (PHM-BGU, Ben-Gurion University) spur gear
    // model, "A novel hybrid and publicly available model for spur gear vibrations based on an
    // efficient dynamic model" (repository PHM-BGU/public_dynamic_model_for_gear_vibrations,
    // genHealthyToothProfile / genTipRelief): in tooth coordinates the flank y(x) is replaced
    // beyond the edge x_e = x_tip − x_R by
    //   linear:    y = y_e − (y_R / x_R)(x − x_e),
    //   parabolic: the parabola in x through (x_e, y_e) with the involute's slope there and
    //              through (x_tip, y_e − y_R).
    // Only the formula is used (written here from the description). The material it removes,
    // measured along the flank normal (Δy / √(1 + y′²)), at each point's roll distance
    // d = √(r² − r_b²), is compared with our relief (modification.rs) of the same start (the
    // edge's roll distance) and the same amount at the tip: C_a x (linear) or C_a x²
    // (parabolic), x the share of the relief's roll length. The spur rig's pinion (18 teeth,
    // m 3, 20°); y_R chosen so that 20 µm is removed across y at the tip, x_R = 1 mm (the BGU
    // default).
    let mut params = GearPairParams::paper_rig();
    params.helix_angle_deg = 0.0;
    let pair = params.check().unwrap();
    let w = pair.pinion();
    let (z, a0, rb, ra) = (
        f64::from(w.teeth),
        pair.normal_pressure_angle_rad(),
        w.base_radius_m,
        w.tip_radius_m,
    );
    let (x_t, y_t) = flank_xy(z, a0, rb, ra);
    let x_r = 1e-3;
    let x_e = x_t - x_r;
    let r_e = radius_at_x(z, a0, rb, ra, x_e);
    let y_e = flank_xy(z, a0, rb, r_e).1;
    let y_r = (y_e - y_t) + 20e-6;
    // The involute's slope at the edge (central difference in r).
    let slope = |r: f64| {
        let h = 1e-9;
        let (x1, y1) = flank_xy(z, a0, rb, r - h);
        let (x2, y2) = flank_xy(z, a0, rb, r + h);
        (y2 - y1) / (x2 - x1)
    };
    let s_e = slope(r_e);
    // Parabola y = c2 x² + c1 x + c0: y(x_e) = y_e, y′(x_e) = s_e, y(x_t) = y_e − y_R.
    let dx = x_t - x_e;
    let c2 = (-y_r - s_e * dx) / (dx * dx);
    let parab = |x: f64| y_e + s_e * (x - x_e) + c2 * (x - x_e) * (x - x_e);
    let linear = |x: f64| y_e - y_r / x_r * (x - x_e);
    let d_e = (r_e * r_e - rb * rb).sqrt();
    let d_a = (ra * ra - rb * rb).sqrt();
    for (shape, relieved) in [
        (ReliefShape::Parabolic, &parab as &dyn Fn(f64) -> f64),
        (ReliefShape::Linear, &linear as &dyn Fn(f64) -> f64),
    ] {
        // The BGU removal (normal depth) along the roll distance.
        let bgu = |x: f64| {
            let r = radius_at_x(z, a0, rb, ra, x);
            let dy = flank_xy(z, a0, rb, r).1 - relieved(x);
            let sl = slope(r);
            ((r * r - rb * rb).sqrt(), dy / (1.0 + sl * sl).sqrt())
        };
        let (_, tip_depth) = bgu(x_t);
        let mut m = params.pinion_modification;
        m.tip_relief_um = tip_depth * 1e6;
        m.tip_relief_shape = shape;
        m.tip_relief_start_roll_deg = Some((d_e / rb).to_degrees());
        let mut worst: f64 = 0.0;
        for i in 0..=40 {
            let x = x_e + dx * i as f64 / 40.0;
            let (d, depth) = bgu(x);
            let ours = m.relief_at(w, d);
            worst = worst.max((ours - depth).abs());
        }
        let rel = worst / tip_depth;
        println!(
            "{shape:?}: BGU tip depth {:.2} µm over roll {:.2}–{:.2} mm; ours within {:.2} µm \
             ({:.1} % of the tip amount)",
            tip_depth * 1e6,
            d_e * 1e3,
            d_a * 1e3,
            worst * 1e6,
            rel * 100.0
        );
        // Same start, same tip amount. Parabolic: both tangent to the involute at the start,
        // and the parabola in x and the parabola in roll distance agree within 2 % of the
        // amount (measured 0.8 %, 0.13 µm of 17.3 µm). Linear: the BGU line is a chord of the
        // flank in tooth coordinates, so its depth also holds the involute's own curvature
        // over x_R (the flank bulges above the chord): in the middle of the zone it removes
        // far more than the linear-in-roll relief of ISO 21771 (measured 62 % of the amount,
        // 10.7 µm). The two definitions of a "linear" relief differ; docs/model.md says so.
        match shape {
            ReliefShape::Parabolic => assert!(rel < 0.02, "{shape:?}: {rel}"),
            ReliefShape::Linear => assert!(rel > 0.3 && rel < 1.0, "{shape:?}: {rel}"),
        }
        assert!((tip_depth - 20e-6 / (1.0 + slope(ra).powi(2)).sqrt()).abs() < 1e-9);
    }
}

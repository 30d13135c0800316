//! Contact off the path of contact (tip corners): the separation against an independent
//! construction of the involute, and the limit cases of the issue.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use gear_geom::{FaultCatalogue, GearPair, GearPairParams, Member};
use mesh_stiffness::offpath::corner_separation_m;
use mesh_stiffness::{MeshModel, SliceContact, StiffnessParams, TabulatedMesh};

/// The pinion flank crossing the line of action at `c` (from T1), built from the string
/// definition of the involute: in the frame with the line of action on the x axis and the
/// pinion centre at (0, −r_b), the string leaves the base circle at the point B(β) at angle β
/// (from O→T1, in the sense of rotation) along the tangent t̂(β) = (cos β, −sin β), and the
/// unwound length shrinks by the arc r_b β: Q(β) = B(β) + (c − r_b β) t̂(β). Returns the point of
/// that curve at radius `rho` (bisection on β; the radius grows with the string length).
fn pinion_flank_at_radius(rb: f64, c: f64, rho: f64) -> (f64, f64) {
    let q = |b: f64| {
        let lam = c - rb * b;
        (
            rb * b.sin() + lam * b.cos(),
            -rb + rb * b.cos() - lam * b.sin(),
        )
    };
    let radius = |b: f64| {
        let (x, y) = q(b);
        x.hypot(y + rb)
    };
    // Radius decreases as β grows (the string shortens): bisect on [c/rb − 2, c/rb].
    let (mut lo, mut hi) = (c / rb - 2.0, c / rb);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if radius(mid) > rho {
            lo = mid
        } else {
            hi = mid
        }
    }
    q(0.5 * (lo + hi))
}

/// The separation of the gear's tip corner at radius `r_t`, the gear flank crossing the line of
/// action at `l`: the corner is placed by rotating the gear's own tip point (on the line of
/// action, string length d_a from T2) back about the gear centre by (T − l − d_a)/r_b2; then the
/// pinion flank's crossing c that passes through the corner is found by bisection (matching the
/// polar angle at the corner's radius), and g = c − l.
fn gear_corner_reference(pair: &GearPair, r_t: f64, l: f64) -> f64 {
    let t = pair.line_of_action_m();
    let rb1 = pair.pinion().base_radius_m;
    let rb2 = pair.gear().base_radius_m;
    let d_a = (r_t * r_t - rb2 * rb2).sqrt();
    // The tip point when it is on the line of action: (T − d_a, 0); gear centre (T, r_b2).
    let (px, py) = (t - d_a, 0.0);
    // The gear turns so that its crossings move towards T2 (+x): back by the angle
    // (T − l − d_a)/r_b2, i.e. rotating about the centre in the sense that moves the bottom
    // point towards −x (clockwise seen with y up).
    let ang = (t - l - d_a) / rb2;
    let (dx, dy) = (px - t, py - rb2);
    let (cs, sn) = (ang.cos(), ang.sin());
    // Clockwise by `ang`: (x, y) → (x cos + y sin, −x sin + y cos).
    let (cx, cy) = (t + dx * cs + dy * sn, rb2 - dx * sn + dy * cs);
    let rho = cx.hypot(cy + rb1);
    let polar = |x: f64, y: f64| x.atan2(y + rb1); // clockwise from O1→T1
    let target = polar(cx, cy);
    let f = |c: f64| {
        let (x, y) = pinion_flank_at_radius(rb1, c, rho);
        polar(x, y) - target
    };
    // f grows with c (a later crossing is further round in the sense of rotation).
    let (mut lo, mut hi) = (l - 2e-3, l + 2e-3);
    assert!(f(lo) < 0.0 && f(hi) > 0.0, "bracket");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    0.5 * (lo + hi) - l
}

/// `params` with the off-path contact on (it is off by default).
fn on(params: StiffnessParams) -> StiffnessParams {
    StiffnessParams {
        off_path_contact: true,
        ..params
    }
}

fn spur() -> GearPair {
    common::config_pair("spur-18-35.toml")
}

#[test]
fn gear_tip_corner_separation_matches_the_string_construction_of_the_involute() {
    // Reference: the involute built from its definition (a string unwound from the base circle)
    // and the corner placed by a rigid rotation of the gear, the crossing found by bisection —
    // no involute function. Spur 18/35 and the helical paper rig (transverse section), at the
    // intact tip and at a shortened tip (a broken tooth's edge), 0.01 … 0.15 cycles before it
    // meets the line of action.
    for pair in [spur(), GearPairParams::paper_rig().check().unwrap()] {
        let (l_a, _) = pair.path_of_contact_m();
        let p_bt = pair.transverse_base_pitch_m();
        let g = pair.gear();
        for r_t in [
            g.tip_radius_m,
            g.tip_radius_m - 0.4 * pair.normal_module_m(),
        ] {
            // Where this corner meets the line of action.
            let d = (r_t * r_t - g.base_radius_m.powi(2)).sqrt();
            let l0 = pair.line_of_action_m() - d;
            assert!(l0 >= l_a - 1e-12);
            for du in [0.01, 0.03, 0.07, 0.15] {
                let l = l0 - du * p_bt;
                let ours = corner_separation_m(&pair, Member::Gear, r_t, l).unwrap();
                let reference = gear_corner_reference(&pair, r_t, l);
                assert!(
                    (ours - reference).abs() < 1e-9 + 1e-6 * reference.abs(),
                    "r_t {r_t}, du {du}: {ours} vs {reference}"
                );
                assert!(ours > 0.0);
            }
            // On the line of action the corner touches.
            assert!(
                corner_separation_m(&pair, Member::Gear, r_t, l0)
                    .unwrap()
                    .abs()
                    < 1e-12
            );
        }
    }
}

#[test]
fn pinion_corner_separation_is_the_gear_corner_of_the_swapped_pair() {
    // Reference: symmetry. The pinion's tip corner after E of the pair (z1, z2) is the gear's tip
    // corner before A of the pair with the wheels swapped (z2, z1), mirrored along the line of
    // action; the gear-corner formula is checked against the string construction above.
    let mut ab = GearPairParams::paper_rig();
    ab.helix_angle_deg = 0.0;
    let mut ba = ab.clone();
    ba.teeth_pinion = ab.teeth_gear;
    ba.teeth_gear = ab.teeth_pinion;
    ba.bore_radius_pinion_mm = ab.bore_radius_gear_mm;
    ba.bore_radius_gear_mm = ab.bore_radius_pinion_mm;
    let (a, b) = (ab.check().unwrap(), ba.check().unwrap());
    let t = a.line_of_action_m();
    assert!((t - b.line_of_action_m()).abs() < 1e-12);
    let (_, l_e) = a.path_of_contact_m();
    let r_t = a.pinion().tip_radius_m;
    for du in [0.01, 0.05, 0.12] {
        let l = l_e + du * a.transverse_base_pitch_m();
        let pin = corner_separation_m(&a, Member::Pinion, r_t, l).unwrap();
        let gear = corner_separation_m(&b, Member::Gear, r_t, t - l).unwrap();
        assert!((pin - gear).abs() < 1e-12 + 1e-9 * pin, "{pin} vs {gear}");
    }
}

fn missing_tooth_spur(off_path: bool) -> (GearPair, TabulatedMesh) {
    let pair = spur();
    let cat = FaultCatalogue::embedded().unwrap();
    let params = StiffnessParams {
        off_path_contact: off_path,
        ..common::ideal()
    };
    let mesh = TabulatedMesh::new(&pair, &params, cat.get("MT").unwrap()).unwrap();
    (pair, mesh)
}

#[test]
fn missing_tooth_lets_the_next_tooth_engage_early_at_its_tip_corner() {
    // Reference: the closed form of one contact. Spur 18/35, gear tooth 0 missing, no errors:
    // just before the first pair after the gap (n = 1) reaches A, nothing is in contact on the
    // path (ε_α < 2 and pair 0 is gone, pair −1 has left), so the only contact is pair 1's gear
    // tip corner with the whole face: the static deflection under the normal load W is exactly
    // δ = g + W / k(A), g the corner separation of the involute geometry at that roll distance.
    let (pair, mesh) = missing_tooth_spur(true);
    let (_, without) = missing_tooth_spur(false);
    let eps = mesh.transverse_contact_ratio();
    assert!(eps < 2.0 && eps > 1.0);
    let (l_a, _) = pair.path_of_contact_m();
    let p_bt = pair.transverse_base_pitch_m();
    let w = 15.0 / pair.pinion().base_radius_m; // 15 N·m on the pinion
    let k_a = mesh.table()[0] * mesh.n_slices() as f64;
    for du in [0.005, 0.02, 0.04] {
        let s = 1.0 - du; // pair 1 at u = −du
        // Pair −1 (u = 2 − du) has left the path for good (beyond the pinion-corner window).
        let mut c: Vec<SliceContact> = Vec::new();
        without.contacts(s, &mut c);
        assert!(c.is_empty(), "no contact on the path at s = {s}");
        let g = corner_separation_m(
            &pair,
            Member::Gear,
            pair.gear().tip_radius_m,
            l_a - du * p_bt,
        )
        .unwrap();
        let delta = mesh.loaded_transmission_error_m(s, w);
        let expected = g + w / k_a;
        assert!(
            (delta - expected).abs() < 2e-9 + 1e-6 * expected,
            "du {du}: δ {delta} vs g + W/k {expected} (g {g})"
        );
        assert!(without.loaded_transmission_error_m(s, w).is_nan());
    }
}

/// Σ over the off-path candidates of k max(δ − e, 0) at the static deflection under `load_n`,
/// and the total, N.
fn off_path_share(mesh: &TabulatedMesh, s: f64, load_n: f64) -> (f64, f64) {
    let delta = mesh.loaded_transmission_error_m(s, load_n);
    let mut c = Vec::new();
    mesh.contacts(s, &mut c);
    let f = |off: bool| -> f64 {
        c.iter()
            .filter(|c| c.off_path == off)
            .map(|c| c.stiffness_n_per_m * (delta - c.error_m).max(0.0))
            .sum()
    };
    (f(true), f(true) + f(false))
}

#[test]
fn zero_load_closes_no_off_path_contact() {
    // Limit case: without load the deflection is the lowest no-load separation on the path, and
    // every corner gap away from the path ends is positive, so no off-path candidate carries
    // force, healthy or damaged, with or without profile and pitch errors.
    let cat = FaultCatalogue::embedded().unwrap();
    let pair = GearPairParams::paper_rig().check().unwrap();
    for params in [on(common::ideal()), on(StiffnessParams::default())] {
        for state in ["healthy", "BT6", "MT"] {
            let mesh = TabulatedMesh::new(&pair, &params, cat.get(state).unwrap()).unwrap();
            for i in 0..700 {
                let s = i as f64 * 0.05 + 0.013;
                let (off, total) = off_path_share(&mesh, s, 0.0);
                assert!(
                    off.abs() < 1e-9,
                    "{state} s {s}: {off} N off the path of {total}"
                );
            }
        }
    }
}

#[test]
fn healthy_pair_without_modifications_barely_uses_the_extension() {
    // Limit case: on a healthy pair the corner gaps are positive outside the path and grow
    // quadratically, so under the rig's load (15 N·m) only the slices right at the path ends
    // close: the off-path share of the load is small and every loaded candidate lies within a
    // few slice lags of A or E.
    let pair = GearPairParams::paper_rig().check().unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    let mesh =
        TabulatedMesh::new(&pair, &on(common::ideal()), cat.get("healthy").unwrap()).unwrap();
    let w = 15.0 / pair.gear().base_radius_m; // the rig's 15 N·m brake torque
    let (mut off, mut total) = (0.0, 0.0);
    for i in 0..400 {
        let (o, t) = off_path_share(&mesh, i as f64 / 400.0, w);
        off += o;
        total += t;
    }
    let share = off / total;
    println!("healthy: off-path share of the load {:.3} %", share * 100.0);
    assert!(share < 0.03, "{share}");
    // Loaded candidates have a tiny gap: at most the static deflection (< 1 µm).
    for du in [0.03, 0.05] {
        for start in [true, false] {
            let g = mesh.corner_separation_m(start, du).unwrap();
            assert!(g > 1e-6, "gap {g} m at {du} cycles beyond the path end");
        }
    }
}

#[test]
fn tip_relief_adds_exactly_its_amount_to_the_corner_separation() {
    // Reference: a tip relief of C_a removes C_a at the tip corner (linear and parabolic alike:
    // x = 1 there), so the corner's separation grows by exactly C_a at every roll distance,
    // and the other wheel's corner is unchanged.
    let cat = FaultCatalogue::embedded().unwrap();
    let plain = GearPairParams::paper_rig();
    let plain_mesh = TabulatedMesh::new(
        &plain.clone().check().unwrap(),
        &on(common::ideal()),
        cat.get("healthy").unwrap(),
    )
    .unwrap();
    for shape in ["linear", "parabolic"] {
        let mut p = plain.clone();
        p.pinion_modification = toml::from_str(&format!(
            "tip_relief_um = 12.0\ntip_relief_shape = \"{shape}\"\ntip_relief_start_roll_deg = 28.0"
        ))
        .unwrap();
        let mesh = TabulatedMesh::new(
            &p.check().unwrap(),
            &on(common::ideal()),
            cat.get("healthy").unwrap(),
        )
        .unwrap();
        for du in [0.0, 0.01, 0.04, 0.08] {
            let a = mesh.corner_separation_m(false, du).unwrap();
            let b = plain_mesh.corner_separation_m(false, du).unwrap();
            assert!((a - b - 12e-6).abs() < 1e-12, "{shape} du {du}: {a} − {b}");
            let a = mesh.corner_separation_m(true, du).unwrap();
            let b = plain_mesh.corner_separation_m(true, du).unwrap();
            assert!((a - b).abs() < 1e-15, "gear corner changed: {a} vs {b}");
        }
    }
}

#[test]
fn moments_exclude_the_candidates_and_contacts_flag_them() {
    // Reference: the seam's contract: `moments` equals the sums of the contacts on the path, and
    // `moments_and_off_path` returns exactly the flagged contacts of `contacts`.
    let pair = GearPairParams::paper_rig().check().unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    let mesh = TabulatedMesh::new(
        &pair,
        &on(StiffnessParams::default()),
        cat.get("BT6").unwrap(),
    )
    .unwrap();
    let (mut c, mut off) = (Vec::new(), Vec::new());
    let mut seen = 0;
    for i in 0..300 {
        let s = i as f64 * 0.117;
        mesh.contacts(s, &mut c);
        let m = mesh.moments_and_off_path(s, &mut off).unwrap();
        let flagged: Vec<SliceContact> = c.iter().filter(|c| c.off_path).copied().collect();
        assert_eq!(flagged.len(), off.len(), "s {s}");
        for (a, b) in flagged.iter().zip(&off) {
            assert!((a.stiffness_n_per_m - b.stiffness_n_per_m).abs() < 1e-6 * a.stiffness_n_per_m);
            assert!(
                (a.error_m - b.error_m).abs() < 1e-12,
                "s {s}: {} vs {}",
                a.error_m,
                b.error_m
            );
        }
        seen += off.len();
        let k: f64 = c
            .iter()
            .filter(|c| !c.off_path)
            .map(|c| c.stiffness_n_per_m)
            .sum();
        assert!((m.k - k).abs() < 1e-9 * k.max(1.0));
        assert!((mesh.stiffness(s) - k).abs() < 1e-9 * k.max(1.0));
    }
    assert!(seen > 0);
}

#[test]
fn candidates_below_a_reach_are_the_whole_list_without_the_farther_ones() {
    // Reference: the whole candidate list (`off_path_contacts`, every candidate up to the
    // table cap) with the candidates whose separation is ≥ the reach removed, order kept. The
    // short list (`off_path_contacts_below`, which skips the slices the corner tables put out
    // of reach) must equal it element for element, for intact, broken, chipped and missing
    // teeth, both error couplings, with and without tip relief and crowning, and reaches from
    // below every gap to beyond the cap.
    let cat = FaultCatalogue::embedded().unwrap();
    let mut modified = GearPairParams::paper_rig();
    for (m, start_deg) in [
        (&mut modified.pinion_modification, 30.0),
        (&mut modified.gear_modification, 25.0),
    ] {
        m.tip_relief_um = 8.0;
        m.tip_relief_start_roll_deg = Some(start_deg);
        m.crowning_um = 4.0;
    }
    let pairs = [
        GearPairParams::paper_rig().check().unwrap(),
        modified.check().unwrap(),
    ];
    let mut checked = 0usize;
    for pair in &pairs {
        for coupling in [
            mesh_stiffness::ErrorCoupling::Equivalent,
            mesh_stiffness::ErrorCoupling::PerSlice,
        ] {
            let sp = StiffnessParams {
                off_path_contact: true,
                error_coupling: coupling,
                ..StiffnessParams::default()
            };
            for state in ["healthy", "CT2", "BT3", "BT6", "MT"] {
                let mesh = TabulatedMesh::new(pair, &sp, cat.get(state).unwrap()).unwrap();
                let (mut all, mut short) = (Vec::new(), Vec::new());
                for i in 0..700 {
                    let s = -2.0 + i as f64 * 0.0531;
                    let e_mean = 1e-6 * ((i % 7) as f64 - 3.0);
                    all.clear();
                    mesh.off_path_contacts(s, e_mean, &mut all);
                    for reach in [-1e-5, 0.0, 2e-7, 1e-6, 2.5e-6, 8e-6, 3e-5, 1.0] {
                        short.clear();
                        mesh.off_path_contacts_below(s, e_mean, reach, &mut short);
                        let want: Vec<SliceContact> =
                            all.iter().filter(|c| c.error_m < reach).copied().collect();
                        assert_eq!(short, want, "{state} {coupling:?} s {s} reach {reach}");
                        checked += want.len();
                    }
                }
            }
        }
    }
    assert!(checked > 10_000, "too few candidates compared: {checked}");
}

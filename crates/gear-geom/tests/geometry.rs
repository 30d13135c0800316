//! Derived geometry against independent textbook formulas and published worked examples.

#![allow(clippy::panic)]

use std::f64::consts::PI;

use approx::assert_relative_eq;
use gear_geom::{GearPairParams, Member, involute};

fn inv(a: f64) -> f64 {
    a.tan() - a
}

/// Contact ratios by hand, ISO 21771 / ISO 6336-1 for an unshifted pair:
/// g_α = √(r_a1² − r_b1²) + √(r_a2² − r_b2²) − a sin α_t, ε_α = g_α / (π m_t cos α_t),
/// ε_β = b sin β / (π m_n).
fn hand_ratios(mn: f64, z1: f64, z2: f64, an_deg: f64, b_deg: f64, b: f64) -> (f64, f64) {
    let beta = b_deg.to_radians();
    let an = an_deg.to_radians();
    let mt = mn / beta.cos();
    let at = (an.tan() / beta.cos()).atan();
    let (r1, r2) = (z1 * mt / 2.0, z2 * mt / 2.0);
    let (rb1, rb2) = (r1 * at.cos(), r2 * at.cos());
    let (ra1, ra2) = (r1 + mn, r2 + mn);
    let g = (ra1 * ra1 - rb1 * rb1).sqrt() + (ra2 * ra2 - rb2 * rb2).sqrt() - (r1 + r2) * at.sin();
    (g / (PI * mt * at.cos()), b * beta.sin() / (PI * mn))
}

#[test]
fn paper_rig_contact_ratios() {
    // The paper's helical rig (Cohen et al.): 18/35, m_n 3 mm, α_n 20°, β 21.5°,
    // b 30 mm. Targets from the issue: ε_α ≈ 1.46, ε_β ≈ 1.17, ε_γ ≈ 2.63 (1 %).
    let pair = GearPairParams::paper_rig().check().unwrap();
    let eps = pair.contact_ratio();
    let (ea, eb) = hand_ratios(3.0, 18.0, 35.0, 20.0, 21.5, 30.0);
    assert_relative_eq!(eps.transverse, ea, max_relative = 1e-9);
    assert_relative_eq!(eps.overlap, eb, max_relative = 1e-9);
    assert_relative_eq!(eps.total, ea + eb, max_relative = 1e-9);
    assert_relative_eq!(eps.transverse, 1.46, max_relative = 0.01);
    assert_relative_eq!(eps.overlap, 1.17, max_relative = 0.01);
    assert_relative_eq!(eps.total, 2.63, max_relative = 0.01);
}

#[test]
fn paper_rig_derived_quantities() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let beta = 21.5f64.to_radians();
    let mt = 3e-3 / beta.cos();
    let at = (20f64.to_radians().tan() / beta.cos()).atan();
    assert_relative_eq!(pair.transverse_module_m(), mt, max_relative = 1e-12);
    assert_relative_eq!(
        pair.transverse_pressure_angle_rad(),
        at,
        max_relative = 1e-12
    );
    // tan β_b = tan β cos α_t; equivalently sin β_b = sin β cos α_n (ISO 21771).
    assert_relative_eq!(
        pair.base_helix_angle_rad().sin(),
        beta.sin() * 20f64.to_radians().cos(),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        pair.centre_distance_m(),
        (18.0 + 35.0) * mt / 2.0,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        pair.transverse_base_pitch_m(),
        PI * mt * at.cos(),
        max_relative = 1e-12
    );
    let p = pair.pinion();
    assert_relative_eq!(p.pitch_radius_m, 18.0 * mt / 2.0, max_relative = 1e-12);
    assert_relative_eq!(
        p.tip_radius_m,
        p.pitch_radius_m + 3e-3,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        p.root_radius_m,
        p.pitch_radius_m - 3.75e-3,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        p.base_radius_m,
        p.pitch_radius_m * at.cos(),
        max_relative = 1e-12
    );
}

#[test]
fn textbook_spur_pair() {
    // A standard 20° full-depth spur pair (the lab's spur rig, configs/spur-18-35.toml):
    // 18/35 teeth, m = 3 mm, a = 1 m, b = 1.25 m. Reference: the contact-ratio formula of
    // Budynas & Nisbett, Shigley's Mechanical Engineering Design (9th ed.), eq. 13-8,
    // m_c = [√(r_a1² − r_b1²) + √(r_a2² − r_b2²) − C sin φ] / (π m cos φ), evaluated here in mm.
    // (Shigley's own Example 13-1 pair, 16/40 at 20°, is rejected by our ISO undercut check,
    // z_min = 2 / sin² 20° = 17.1, see tests/invalid.rs.)
    let (m, phi) = (3.0f64, 20f64.to_radians());
    let (r1, r2) = (18.0 * m / 2.0, 35.0 * m / 2.0);
    let (ra1, ra2) = (r1 + m, r2 + m);
    let (rb1, rb2) = (r1 * phi.cos(), r2 * phi.cos());
    let lab =
        (ra1 * ra1 - rb1 * rb1).sqrt() + (ra2 * ra2 - rb2 * rb2).sqrt() - (r1 + r2) * phi.sin();
    let mc = lab / (PI * m * phi.cos());
    let mut params = GearPairParams::paper_rig();
    params.helix_angle_deg = 0.0;
    let pair = params.check().unwrap();
    let eps = pair.contact_ratio();
    assert_relative_eq!(eps.transverse, mc, max_relative = 1e-9);
    assert_relative_eq!(pair.length_of_action_m(), lab * 1e-3, max_relative = 1e-9);
    assert_relative_eq!(
        pair.centre_distance_m(),
        (r1 + r2) * 1e-3,
        max_relative = 1e-12
    );
    assert_eq!(eps.overlap, 0.0);
    assert_eq!(eps.total, eps.transverse);
    // The usual range of a standard 20° spur pair of this size.
    assert!(mc > 1.5 && mc < 1.7, "{mc}");
}

#[test]
fn profile_shifted_spur_khk_example() {
    // KHK Gear Technical Reference, "Profile shifted spur gears" worked example: m = 3,
    // α = 20°, z = 12 / 24, x = +0.6 / +0.36 → inv α_w = 0.034316, α_w = 26.0886°,
    // a_w = 56.4999 mm.
    let params = GearPairParams {
        normal_module_mm: 3.0,
        teeth_pinion: 12,
        teeth_gear: 24,
        normal_pressure_angle_deg: 20.0,
        helix_angle_deg: 0.0,
        face_width_mm: 20.0,
        addendum_factor: 1.0,
        dedendum_factor: 1.25,
        root_fillet_factor: 0.38,
        profile_shift_pinion: 0.6,
        profile_shift_gear: 0.36,
        bore_radius_pinion_mm: 5.0,
        bore_radius_gear_mm: 10.0,
        din_quality: 7,
        pinion_modification: Default::default(),
        gear_modification: Default::default(),
    };
    let pair = params.check().unwrap();
    let awt = pair.working_pressure_angle_rad();
    assert_relative_eq!(inv(awt), 0.034316, max_relative = 2e-5);
    assert_relative_eq!(awt.to_degrees(), 26.0886, max_relative = 1e-5);
    assert_relative_eq!(pair.centre_distance_m() * 1e3, 56.4999, max_relative = 1e-6);
}

#[test]
fn profile_shifted_helical_khk_example() {
    // KHK Gear Technical Reference, "Helical gear, normal system, profile shifted" example:
    // m_n = 3, α_n = 20°, β = 30°, z = 12 / 60, x_n = 0.09809 / 0 → α_t = 22.79588°,
    // α_wt = 23.1126°, a_w = 125.000 mm.
    let params = GearPairParams {
        normal_module_mm: 3.0,
        teeth_pinion: 12,
        teeth_gear: 60,
        normal_pressure_angle_deg: 20.0,
        helix_angle_deg: 30.0,
        face_width_mm: 30.0,
        addendum_factor: 1.0,
        dedendum_factor: 1.25,
        root_fillet_factor: 0.38,
        profile_shift_pinion: 0.09809,
        profile_shift_gear: 0.0,
        bore_radius_pinion_mm: 5.0,
        bore_radius_gear_mm: 20.0,
        din_quality: 7,
        pinion_modification: Default::default(),
        gear_modification: Default::default(),
    };
    let pair = params.check().unwrap();
    assert_relative_eq!(
        pair.transverse_pressure_angle_rad().to_degrees(),
        22.79588,
        max_relative = 1e-6
    );
    assert_relative_eq!(
        pair.working_pressure_angle_rad().to_degrees(),
        23.1126,
        max_relative = 1e-5
    );
    assert_relative_eq!(pair.centre_distance_m() * 1e3, 125.0, max_relative = 1e-5);
}

#[test]
fn involute_thickness_matches_reference_thickness() {
    // At the reference circle the transverse tooth thickness is
    // s_t = m_t (π/2 + 2 x tan α_n) (ISO 21771); the chordal half thickness is r sin(s_t / 2r).
    for x in [-0.2, 0.0, 0.3] {
        let mut p = GearPairParams::paper_rig();
        p.profile_shift_pinion = x;
        p.profile_shift_gear = -x;
        let pair = p.check().unwrap();
        let mt = pair.transverse_module_m();
        let w = pair.pinion();
        let st = mt * (PI / 2.0 + 2.0 * x * pair.normal_pressure_angle_rad().tan());
        let r = w.pitch_radius_m;
        assert_relative_eq!(
            w.half_thickness_at(r).unwrap(),
            r * (st / (2.0 * r)).sin(),
            max_relative = 1e-12
        );
        // Base half angle: ψ_b = s_t / 2r + inv α_t.
        assert_relative_eq!(
            w.base_half_angle(),
            st / (2.0 * r) + involute(pair.transverse_pressure_angle_rad()),
            max_relative = 1e-12
        );
    }
}

#[test]
fn fillet_joins_the_involute() {
    // The trochoid generated by the rack-tip circle must meet the involute (also generated by
    // the rack, but computed from the involute function) at the form radius, with the same
    // position: an independent check of both constructions.
    for p in [GearPairParams::paper_rig(), {
        let mut s = GearPairParams::paper_rig();
        s.helix_angle_deg = 0.0;
        s.profile_shift_pinion = 0.25;
        s
    }] {
        let pair = p.check().unwrap();
        for m in [Member::Pinion, Member::Gear] {
            let w = pair.wheel(m);
            let fil = w.fillet_points(200);
            let (x0, y0) = fil[0];
            assert_relative_eq!(x0.hypot(y0), w.root_radius_m, max_relative = 1e-12);
            let (xe, ye) = *fil.last().unwrap();
            let re = xe.hypot(ye);
            assert!(re >= w.base_radius_m, "{m}: form radius below base circle");
            let psi_inv = w.base_half_angle() - involute((w.base_radius_m / re).acos());
            assert_relative_eq!(xe.atan2(ye), psi_inv, max_relative = 1e-6);
            // The fillet radius grows monotonically from the root to the form radius.
            for pair in fil.windows(2) {
                assert!(pair[1].0.hypot(pair[1].1) >= pair[0].0.hypot(pair[0].1) - 1e-12);
            }
            // The involute points start there and end on the tip circle.
            let inv_pts = w.involute_points(50);
            let (xt, yt) = *inv_pts.last().unwrap();
            assert_relative_eq!(xt.hypot(yt), w.tip_radius_m, max_relative = 1e-12);
            assert_relative_eq!(2.0 * xt, 2.0 * w.half_thickness_at(w.tip_radius_m).unwrap());
        }
    }
}

#[test]
fn thickness_decreases_up_the_involute_and_errors_outside() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let w = pair.gear();
    let r0 = w.involute_start_radius_m();
    let mut last = f64::INFINITY;
    for i in 0..=100 {
        let r = r0 + (w.tip_radius_m - r0) * f64::from(i) / 100.0;
        let h = w.half_thickness_at(r).unwrap();
        assert!(h < last && h > 0.0);
        last = h;
    }
    // Through the whole height it is defined and positive.
    for i in 0..=100 {
        let r = w.root_radius_m + w.tooth_height_m() * f64::from(i) / 100.0;
        assert!(w.half_thickness_at(r).unwrap() > 0.0);
    }
    assert!(w.half_thickness_at(w.tip_radius_m * 1.01).is_err());
    assert!(w.half_thickness_at(w.root_radius_m * 0.99).is_err());
    assert!(w.half_thickness_at(f64::NAN).is_err());
}

#[test]
fn path_of_contact_and_contact_radius() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let (a, e) = pair.path_of_contact_m();
    assert_relative_eq!(e - a, pair.length_of_action_m(), max_relative = 1e-12);
    // Engagement starts at the gear tip and ends at the pinion tip.
    assert_relative_eq!(
        pair.contact_radius(Member::Gear, a),
        pair.gear().tip_radius_m,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        pair.contact_radius(Member::Pinion, e),
        pair.pinion().tip_radius_m,
        max_relative = 1e-12
    );
    // At the pitch point both radii are the pitch radii.
    let lp = pair.pinion().base_radius_m * pair.working_pressure_angle_rad().tan();
    assert_relative_eq!(
        pair.contact_radius(Member::Pinion, lp),
        pair.pinion().pitch_radius_m,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        pair.contact_radius(Member::Gear, lp),
        pair.gear().pitch_radius_m,
        max_relative = 1e-12
    );
}

#[test]
fn inverse_involute_roundtrip() {
    for deg in [5.0f64, 14.5, 20.0, 26.0886, 35.0, 60.0] {
        let a = deg.to_radians();
        assert_relative_eq!(
            gear_geom::inverse_involute(inv(a)).unwrap(),
            a,
            max_relative = 1e-12
        );
    }
    assert!(gear_geom::inverse_involute(0.0).is_none());
    assert!(gear_geom::inverse_involute(-1.0).is_none());
    assert!(gear_geom::inverse_involute(f64::NAN).is_none());
}

#[test]
fn slices_of_the_paper_rig() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let s = pair.slices(50).unwrap();
    assert_eq!(s.len(), 50);
    assert_relative_eq!(s.width_m * 50.0, 30e-3, max_relative = 1e-12);
    assert_relative_eq!(s.z_m[0], -15e-3 + 0.3e-3, max_relative = 1e-12);
    assert_relative_eq!(
        s.total_lag_cycles(),
        pair.contact_ratio().overlap,
        max_relative = 1e-12
    );
    assert!(pair.slices(0).is_err());
    assert!(pair.tooth_grid(Member::Gear, 0, 10).is_err());
    assert!(pair.tooth_grid(Member::Gear, 10, 0).is_err());
}

#[test]
fn config_files_parse() {
    #[derive(serde::Deserialize)]
    struct File {
        gear: GearPairParams,
    }
    for (name, text) in [
        (
            "paper-helical",
            include_str!("../../../configs/paper-helical.toml"),
        ),
        (
            "spur-18-35",
            include_str!("../../../configs/spur-18-35.toml"),
        ),
    ] {
        let f: File = toml::from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let pair = f.gear.check().unwrap();
        assert!(pair.contact_ratio().transverse > 1.0, "{name}");
    }
    let f: File = toml::from_str(include_str!("../../../configs/paper-helical.toml")).unwrap();
    assert_eq!(f.gear, GearPairParams::paper_rig());
}

#[test]
fn tooth_outline_is_symmetric_and_bounded() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    for m in [Member::Pinion, Member::Gear] {
        let w = pair.wheel(m);
        let o = w.tooth_outline(30);
        let n = o.len();
        for k in 0..n {
            let (a, b) = (o[k], o[n - 1 - k]);
            assert_relative_eq!(a.0, -b.0, epsilon = 1e-15);
            assert_relative_eq!(a.1, b.1, epsilon = 1e-15);
            let r = a.0.hypot(a.1);
            assert!(r >= w.root_radius_m * (1.0 - 1e-12) && r <= w.tip_radius_m * (1.0 + 1e-12));
        }
        // The tooth fits in one angular pitch.
        let half_pitch = PI / f64::from(w.teeth);
        assert!(o.iter().all(|(x, y)| x.atan2(*y).abs() < half_pitch));
    }
}

#[test]
fn fillet_is_tangent_to_root_circle_and_involute() {
    // Slope continuity, computed from the generated points only: at the root the fillet runs
    // along the circle (tangent ⟂ radius); at the form radius the fillet's tangent is parallel
    // to the involute's.
    let pair = GearPairParams::paper_rig().check().unwrap();
    for m in [Member::Pinion, Member::Gear] {
        let w = pair.wheel(m);
        let f = w.fillet_points(4001);
        let (p0, p1) = (f[0], f[1]);
        let (tx, ty) = (p1.0 - p0.0, p1.1 - p0.1);
        let cos_root = (tx * p0.0 + ty * p0.1) / (tx.hypot(ty) * p0.0.hypot(p0.1));
        assert!(cos_root.abs() < 0.02, "{m}: root tangency {cos_root}");
        let n = f.len();
        let (a, b) = (f[n - 2], f[n - 1]);
        let inv = w.involute_points(20001);
        let (c, d) = (inv[0], inv[1]);
        let t1 = (b.1 - a.1).atan2(b.0 - a.0);
        let t2 = (d.1 - c.1).atan2(d.0 - c.0);
        assert!((t1 - t2).abs() < 2e-3, "{m}: {t1} vs {t2}");
        assert_relative_eq!(b.0, c.0, max_relative = 1e-6);
        assert_relative_eq!(b.1, c.1, max_relative = 1e-9);
    }
}

#[test]
fn length_of_action_by_intersecting_the_line_of_action_with_the_tip_circles() {
    // Independent of the √(r_a² − r_b²) formula: walk along the line of action in the plane
    // (pinion centre at the origin, gear centre at (a_w, 0)) and find by bisection where it
    // crosses each tip circle.
    for p in [GearPairParams::paper_rig(), {
        let mut s = GearPairParams::paper_rig();
        s.profile_shift_pinion = 0.3;
        s.profile_shift_gear = 0.1;
        s
    }] {
        let pair = p.check().unwrap();
        let aw = pair.centre_distance_m();
        let awt = pair.working_pressure_angle_rad();
        let rb1 = pair.pinion().base_radius_m;
        // The line of action through the pitch point, at α_wt to the common tangent: it
        // touches the pinion base circle at T1 = r_b1 (cos α_wt, sin α_wt), direction
        // (sin α_wt, −cos α_wt).
        let t1 = (rb1 * awt.cos(), rb1 * awt.sin());
        let dir = (awt.sin(), -awt.cos());
        let point = |l: f64| (t1.0 + l * dir.0, t1.1 + l * dir.1);
        let bisect = |f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64| {
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if (f(lo) > 0.0) == (f(mid) > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let len = aw * awt.sin();
        let ra1 = pair.pinion().tip_radius_m;
        let ra2 = pair.gear().tip_radius_m;
        let e = bisect(&|l| point(l).0.hypot(point(l).1) - ra1, 0.0, len);
        let a = bisect(&|l| (point(l).0 - aw).hypot(point(l).1) - ra2, 0.0, len);
        let (a0, e0) = pair.path_of_contact_m();
        assert_relative_eq!(a, a0, max_relative = 1e-9);
        assert_relative_eq!(e, e0, max_relative = 1e-9);
        // The line touches the gear base circle at its far end.
        let t2 = point(len);
        assert_relative_eq!(
            (t2.0 - aw).hypot(t2.1),
            pair.gear().base_radius_m,
            max_relative = 1e-9
        );
    }
}

/// ISO 6336-3:2019 method B (external spur gears, no protuberance): the tooth root chord s_Fn
/// and the fillet radius ρ_F at the point where the tangent makes 30° with the tooth
/// centreline, from the basic-rack data alone (eqs. for E, G, H, θ, s_Fn, ρ_F).
fn iso6336_root(z: f64, mn: f64, an: f64, hfp: f64, rho_fp: f64, x: f64) -> (f64, f64) {
    let e = PI / 4.0 * mn - hfp * an.tan() - (1.0 - an.sin()) * rho_fp / an.cos();
    let g = rho_fp / mn - hfp / mn + x;
    let h = 2.0 / z * (PI / 2.0 - e / mn) - PI / 3.0;
    let mut th = PI / 6.0;
    for _ in 0..100 {
        th = 2.0 * g / z * th.tan() - h;
    }
    let sfn = mn * (z * (PI / 3.0 - th).sin() + 3f64.sqrt() * (g / th.cos() - rho_fp / mn));
    let rho_f = mn * (rho_fp / mn + 2.0 * g * g / (th.cos() * (z * th.cos().powi(2) - 2.0 * g)));
    (sfn, rho_f)
}

#[test]
fn root_fillet_matches_iso_6336_3_thirty_degree_tangent() {
    // Our trochoid is generated point by point from the rack; ISO 6336-3 gives the chord and
    // the curvature radius at the 30° tangent in closed form. Spur wheels (β = 0), where the
    // transverse section is the normal one.
    for (z, x) in [(18u32, 0.0), (35, 0.0), (18, 0.3), (25, -0.2)] {
        let mut p = GearPairParams::paper_rig();
        p.helix_angle_deg = 0.0;
        p.teeth_pinion = z;
        p.profile_shift_pinion = x;
        p.profile_shift_gear = -x;
        p.teeth_gear = 40;
        let pair = p.check().unwrap();
        let w = pair.pinion();
        let mn = pair.normal_module_m();
        let (sfn, rho_f) = iso6336_root(
            f64::from(z),
            mn,
            20f64.to_radians(),
            1.25 * mn,
            0.38 * mn,
            x,
        );
        let f = w.fillet_points(20001);
        // From the root (tangent across the tooth) −dx/dy falls towards the involute; find
        // where the tangent is at 30° to the centreline (−dx/dy = tan 30°).
        let k = (1..f.len() - 1)
            .find(|&i| {
                let (dx, dy) = (f[i + 1].0 - f[i - 1].0, f[i + 1].1 - f[i - 1].1);
                -dx / dy < 30f64.to_radians().tan()
            })
            .unwrap();
        let chord = 2.0 * f[k].0;
        // Measured: agreement to ~2e-5 (chord) and ~1.5e-4 (radius, three-point estimate).
        assert_relative_eq!(chord, sfn, max_relative = 1e-4);
        // Curvature radius from three points around k.
        let (a, b, c) = (f[k - 200], f[k], f[k + 200]);
        let ab = (b.0 - a.0).hypot(b.1 - a.1);
        let bc = (c.0 - b.0).hypot(c.1 - b.1);
        let ca = (a.0 - c.0).hypot(a.1 - c.1);
        let area2 = ((b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)).abs();
        let radius = ab * bc * ca / (2.0 * area2);
        assert_relative_eq!(radius, rho_f, max_relative = 1e-3);
    }
}

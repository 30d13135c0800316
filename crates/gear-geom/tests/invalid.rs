//! Every invalid-parameter case gives its error, naming the field; nothing panics.

#![allow(clippy::panic)]

use gear_geom::{GearPairParams, GeomError, Problem};
use proptest::prelude::*;

fn problems(p: &GearPairParams) -> Vec<Problem> {
    match p.check() {
        Err(GeomError::Invalid(v)) => v,
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => Vec::new(),
    }
}

fn assert_field(p: &GearPairParams, field: &str, needle: &str) {
    let v = problems(p);
    assert!(
        v.iter()
            .any(|q| q.field == field && q.message.contains(needle)),
        "expected {field} ({needle}), got {v:?}"
    );
}

fn rig() -> GearPairParams {
    GearPairParams::paper_rig()
}

#[test]
fn valid_rig_passes() {
    assert!(problems(&rig()).is_empty());
}

#[test]
fn too_few_teeth() {
    let mut p = rig();
    p.teeth_pinion = 4;
    assert_field(&p, "teeth_pinion", "at least 5");
    let mut p = rig();
    p.teeth_gear = 0;
    assert_field(&p, "teeth_gear", "at least 5");
}

#[test]
fn helix_angle_range() {
    for b in [-1.0, 45.0, 60.0] {
        let mut p = rig();
        p.helix_angle_deg = b;
        assert_field(&p, "helix_angle_deg", "[0, 45)");
    }
    let mut p = rig();
    p.helix_angle_deg = 44.9;
    p.face_width_mm = 30.0;
    assert!(problems(&p).iter().all(|q| q.field != "helix_angle_deg"));
}

#[test]
fn non_positive_sizes() {
    for (set, field) in [
        (
            (|p: &mut GearPairParams| p.normal_module_mm = 0.0) as fn(&mut GearPairParams),
            "normal_module_mm",
        ),
        (|p| p.normal_module_mm = -3.0, "normal_module_mm"),
        (|p| p.face_width_mm = 0.0, "face_width_mm"),
        (|p| p.bore_radius_pinion_mm = 0.0, "bore_radius_pinion_mm"),
        (|p| p.bore_radius_gear_mm = -1.0, "bore_radius_gear_mm"),
        (|p| p.addendum_factor = 0.0, "addendum_factor"),
        (|p| p.dedendum_factor = -1.0, "dedendum_factor"),
    ] {
        let mut p = rig();
        set(&mut p);
        assert_field(&p, field, "positive");
    }
}

#[test]
fn non_finite_values() {
    let mut p = rig();
    p.normal_module_mm = f64::NAN;
    p.helix_angle_deg = f64::INFINITY;
    p.profile_shift_gear = f64::NEG_INFINITY;
    let v = problems(&p);
    for f in ["normal_module_mm", "helix_angle_deg", "profile_shift_gear"] {
        assert!(
            v.iter()
                .any(|q| q.field == f && q.message.contains("finite")),
            "{f}: {v:?}"
        );
    }
}

#[test]
fn pressure_angle_range() {
    for a in [0.0, 5.0, 40.0] {
        let mut p = rig();
        p.normal_pressure_angle_deg = a;
        assert_field(&p, "normal_pressure_angle_deg", "[10, 35]");
    }
}

#[test]
fn undercut() {
    // ISO 21771 / textbook: a rack-generated spur wheel with α = 20°, h_a* = 1, x = 0 undercuts
    // below z_min = 2 / sin² 20° = 17.1 teeth; x = 0.1 allows 2 · 0.9 / sin² 20° = 15.4.
    let mut p = rig();
    p.helix_angle_deg = 0.0;
    p.teeth_pinion = 16;
    assert_field(&p, "teeth_pinion", "undercut");
    p.teeth_pinion = 17;
    assert_field(&p, "teeth_pinion", "undercut");
    p.teeth_pinion = 18;
    assert!(problems(&p).iter().all(|q| !q.message.contains("undercut")));
    p.teeth_pinion = 16;
    p.profile_shift_pinion = 0.1;
    assert!(
        problems(&p).iter().all(|q| !q.message.contains("undercut")),
        "{:?}",
        problems(&p)
    );
    p.teeth_pinion = 15;
    assert_field(&p, "teeth_pinion", "undercut");
}

#[test]
fn pointed_teeth() {
    // A large positive shift on a small pinion makes the tip pointed.
    let mut p = rig();
    p.teeth_pinion = 8;
    p.profile_shift_pinion = 0.8;
    p.profile_shift_gear = -0.8;
    p.teeth_gear = 60;
    assert_field(&p, "profile_shift_pinion", "pointed");
}

#[test]
fn contact_ratio_below_one() {
    // Stub teeth (h_a* = 0.4) give ε_α < 1.
    let mut p = rig();
    p.helix_angle_deg = 0.0;
    p.addendum_factor = 0.4;
    p.dedendum_factor = 0.6;
    p.root_fillet_factor = 0.2;
    assert_field(&p, "contact_ratio", "below 1");
}

#[test]
fn bore_reaches_root() {
    let mut p = rig();
    p.bore_radius_pinion_mm = 26.0; // root radius 25.27 mm
    assert_field(&p, "bore_radius_pinion_mm", "root radius");
}

#[test]
fn din_grade_range() {
    for g in [0u8, 13] {
        let mut p = rig();
        p.din_quality = g;
        assert_field(&p, "din_quality", "1..=12");
    }
}

#[test]
fn fillet_must_fit_the_rack() {
    let mut p = rig();
    p.root_fillet_factor = 0.6;
    assert_field(&p, "root_fillet_factor", "does not fit");
    p.root_fillet_factor = -0.1;
    assert_field(&p, "root_fillet_factor", "negative");
}

#[test]
fn every_problem_at_once() {
    let mut p = rig();
    p.teeth_pinion = 3;
    p.helix_angle_deg = 50.0;
    p.face_width_mm = -1.0;
    p.din_quality = 0;
    p.normal_pressure_angle_deg = f64::NAN;
    let v = problems(&p);
    for f in [
        "teeth_pinion",
        "helix_angle_deg",
        "face_width_mm",
        "din_quality",
        "normal_pressure_angle_deg",
    ] {
        assert!(v.iter().any(|q| q.field == f), "{f} missing from {v:?}");
    }
    // Display names every field.
    let msg = p.check().unwrap_err().to_string();
    for f in [
        "teeth_pinion",
        "helix_angle_deg",
        "face_width_mm",
        "din_quality",
    ] {
        assert!(msg.contains(f), "{msg}");
    }
}

#[test]
fn unknown_key_is_rejected_with_its_name_and_line() {
    let text = "normal_module_mm = 3.0\nteeth_pinion = 18\nteeth_gear = 35\nface_width_mm = 30.0\n\
                bore_radius_pinion_mm = 10.0\nbore_radius_gear_mm = 10.0\nhelix_angel_deg = 21.5\n";
    let err = toml::from_str::<GearPairParams>(text)
        .unwrap_err()
        .to_string();
    assert!(err.contains("helix_angel_deg"), "{err}");
    assert!(err.contains("line 7"), "{err}");
}

#[test]
fn defaults_apply() {
    let text = "normal_module_mm = 3.0\nteeth_pinion = 18\nteeth_gear = 35\nface_width_mm = 30.0\n\
                bore_radius_pinion_mm = 10.0\nbore_radius_gear_mm = 10.0\n";
    let p: GearPairParams = toml::from_str(text).unwrap();
    assert_eq!(p.normal_pressure_angle_deg, 20.0);
    assert_eq!(p.helix_angle_deg, 0.0);
    assert_eq!(p.addendum_factor, 1.0);
    assert_eq!(p.dedendum_factor, 1.25);
    assert_eq!(p.root_fillet_factor, 0.38);
    assert_eq!(p.din_quality, 7);
    assert!(p.check().is_ok());
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0f64..100.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => proptest::num::f64::ANY,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]
    /// Arbitrary (also absurd) parameters never panic; every error names a field.
    #[test]
    fn check_never_panics(
        m in any_f64(), z1 in 0u32..200, z2 in 0u32..400, a in any_f64(), b in any_f64(),
        w in any_f64(), ha in any_f64(), hf in any_f64(), rho in any_f64(),
        x1 in any_f64(), x2 in any_f64(), r1 in any_f64(), r2 in any_f64(), q in 0u8..20,
    ) {
        let p = GearPairParams {
            normal_module_mm: m, teeth_pinion: z1, teeth_gear: z2,
            normal_pressure_angle_deg: a, helix_angle_deg: b, face_width_mm: w,
            addendum_factor: ha, dedendum_factor: hf, root_fillet_factor: rho,
            profile_shift_pinion: x1, profile_shift_gear: x2,
            bore_radius_pinion_mm: r1, bore_radius_gear_mm: r2, din_quality: q,
            pinion_modification: Default::default(), gear_modification: Default::default(),
        };
        match p.check() {
            Ok(pair) => {
                let e = pair.contact_ratio();
                prop_assert!(e.transverse.is_finite() && e.transverse >= 1.0);
                prop_assert!(pair.centre_distance_m().is_finite());
            }
            Err(GeomError::Invalid(v)) => {
                prop_assert!(!v.is_empty());
                for q in v { prop_assert!(!q.field.is_empty()); }
            }
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }
}

#[test]
fn implausible_sizes_are_rejected() {
    // A typo of an exponent must not pass as a gear of astronomical size.
    let mut p = rig();
    p.face_width_mm = 1e308;
    assert_field(&p, "face_width_mm", "at most 200 normal modules");
    let mut p = rig();
    p.normal_module_mm = 3e4;
    assert_field(&p, "normal_module_mm", "[0.05, 100]");
    let mut p = rig();
    p.teeth_gear = 1_000_000;
    assert_field(&p, "teeth_gear", "at most 10000");
    // The paper's rig (b = 30 mm = 10 m_n) is far inside the bounds.
    assert!(rig().check().is_ok());
}

//! Property tests over random valid gear pairs.

#![allow(clippy::panic)]

use std::f64::consts::PI;

use gear_geom::{GearPair, GearPairParams, Member};
use proptest::prelude::*;

fn pairs() -> impl Strategy<Value = GearPairParams> {
    (
        0.5f64..12.0,
        12u32..60,
        0u32..150,
        17.0f64..25.0,
        0.0f64..44.9,
        2.0f64..200.0,
        -0.3f64..0.6,
        -0.3f64..0.6,
    )
        .prop_map(|(m, z1, dz, a, b, bw, x1, x2)| GearPairParams {
            normal_module_mm: m,
            teeth_pinion: z1,
            teeth_gear: z1 + dz,
            normal_pressure_angle_deg: a,
            helix_angle_deg: b,
            face_width_mm: bw,
            addendum_factor: 1.0,
            dedendum_factor: 1.25,
            root_fillet_factor: 0.3,
            profile_shift_pinion: x1,
            profile_shift_gear: x2,
            bore_radius_pinion_mm: 0.5 * m,
            bore_radius_gear_mm: 0.5 * m,
            din_quality: 7,
            pinion_modification: Default::default(),
            gear_modification: Default::default(),
        })
}

fn valid() -> impl Strategy<Value = GearPair> {
    pairs().prop_filter_map("invalid pair", |p| p.check().ok())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// ε_β = b sin β / (π m_n) (ISO 21771), from the parameters in config units.
    #[test]
    fn overlap_ratio_formula(pair in valid()) {
        let p = pair.params();
        let want = p.face_width_mm * p.helix_angle_deg.to_radians().sin() / (PI * p.normal_module_mm);
        let got = pair.contact_ratio().overlap;
        prop_assert!((got - want).abs() <= 1e-12 * (1.0 + want), "{got} vs {want}");
    }

    /// The slice lags step by Δb tan β_b / p_bt and add up to ε_β over the face.
    #[test]
    fn slice_lags_sum_to_overlap(pair in valid(), n in 1usize..200) {
        let s = pair.slices(n).unwrap();
        let eb = pair.contact_ratio().overlap;
        let sum: f64 = (0..n).map(|_| s.lag_step_cycles).sum();
        prop_assert!((sum - eb).abs() <= 1e-9 * (1.0 + eb));
        prop_assert!((s.lag_cycles[n - 1] + s.lag_step_cycles / 2.0 - eb).abs() <= 1e-9 * (1.0 + eb));
        for w in s.lag_cycles.windows(2) {
            prop_assert!((w[1] - w[0] - s.lag_step_cycles).abs() <= 1e-9 * (1.0 + eb));
        }
        prop_assert!((s.z_m.iter().sum::<f64>()).abs() <= 1e-12);
    }

    /// Working geometry: inv α_wt satisfies ISO 21771, the path of contact spans g_α between
    /// the tip circles, and the total ratio is the sum.
    #[test]
    fn working_geometry_consistent(pair in valid()) {
        let p = pair.params();
        let inv = |a: f64| a.tan() - a;
        let want = inv(pair.transverse_pressure_angle_rad())
            + 2.0 * pair.normal_pressure_angle_rad().tan()
                * (p.profile_shift_pinion + p.profile_shift_gear)
                / f64::from(p.teeth_pinion + p.teeth_gear);
        prop_assert!((inv(pair.working_pressure_angle_rad()) - want).abs() < 1e-12);
        let (a, e) = pair.path_of_contact_m();
        prop_assert!((e - a - pair.length_of_action_m()).abs() < 1e-12);
        let ra2 = pair.contact_radius(Member::Gear, a);
        prop_assert!((ra2 - pair.gear().tip_radius_m).abs() < 1e-9 * ra2);
        let c = pair.contact_ratio();
        prop_assert!(c.transverse >= 1.0);
        prop_assert!((c.total - c.transverse - c.overlap).abs() < 1e-12);
        // Base circles: a_w cos α_wt = r_b1 + r_b2.
        let lhs = pair.centre_distance_m() * pair.working_pressure_angle_rad().cos();
        prop_assert!((lhs - pair.pinion().base_radius_m - pair.gear().base_radius_m).abs() < 1e-12);
    }

    /// The tooth thickness is finite and positive over the whole height of valid wheels.
    #[test]
    fn thickness_positive(pair in valid()) {
        for m in [Member::Pinion, Member::Gear] {
            let w = pair.wheel(m);
            for i in 0..=20 {
                let r = w.root_radius_m + w.tooth_height_m() * f64::from(i) / 20.0;
                let h = w.half_thickness_at(r).unwrap();
                prop_assert!(h.is_finite() && h > 0.0, "{m} r={r} h={h}");
            }
        }
    }
}

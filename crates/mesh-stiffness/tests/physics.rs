//! Physics checks of the multi-slice mesh against independent references.

#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

mod common;

use common::{config_pair, ideal, iso_reference, sample, stats};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{
    MeshModel, PemPairStiffness, SliceModelKind, SliceStiffness, StiffnessParams, TabulatedMesh,
    mesh,
};

#[test]
fn helical_rig_mean_gms_within_25_percent_of_iso_6336() {
    // Reference: ISO 6336-1 method B c_γα·b from docs/model.md (reference values), computed in the test.
    let pair = config_pair("paper-helical.toml");
    let m = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let (_, _, mean) = stats(&sample(&m, 1, 2000));
    let iso = iso_reference(&pair);
    let dev = mean / iso - 1.0;
    println!(
        "helical: PEM mean {mean:.4e} N/m, ISO {iso:.4e} N/m, deviation {:.1} %",
        100.0 * dev
    );
    assert!(dev.abs() < 0.25, "{dev}");
}

#[test]
fn spur_rig_mean_gms_within_25_percent_of_iso_and_in_published_pem_range() {
    // References: ISO 6336-1 method B (computed here) and the published potential-energy range
    // 4.4e8–4.8e8 N/m for this pair (docs/model.md, reference values).
    let pair = config_pair("spur-18-35.toml");
    let m = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let (_, _, mean) = stats(&sample(&m, 1, 2000));
    let iso = iso_reference(&pair);
    println!(
        "spur: PEM mean {mean:.4e} N/m, ISO {iso:.4e} N/m ({:.1} %)",
        100.0 * (mean / iso - 1.0)
    );
    assert!(
        (iso / 5.4e8 - 1.0).abs() < 0.01,
        "ISO reference itself: {iso}"
    );
    assert!((mean / iso - 1.0).abs() < 0.25);
    assert!((4.4e8..=4.8e8).contains(&mean), "{mean}");
}

#[test]
fn iso_constant_slices_sum_to_exactly_c_gamma_alpha_b() {
    // Closed form: ε_α pairs in contact on average, each c_γα/ε_α per unit width ⇒ mean c_γα·b.
    let pair = config_pair("paper-helical.toml");
    let params = StiffnessParams {
        model: SliceModelKind::Iso6336,
        ..ideal()
    };
    let m = TabulatedMesh::healthy(&pair, &params).unwrap();
    let (_, _, mean) = stats(&sample(&m, 1, 4000));
    let iso = iso_reference(&pair);
    assert!((mean / iso - 1.0).abs() < 2e-3, "{mean} vs {iso}");
}

fn spur_reference(pair: &gear_geom::GearPair, params: &StiffnessParams, s: f64) -> f64 {
    // The plain spur model: Σ over pairs n with u = s − n on [0, ε_α] of b · k_pw(l_A + u p_bt).
    let pem: PemPairStiffness = mesh::pem_model(pair, params).unwrap();
    let (l_a, _) = pair.path_of_contact_m();
    let eps = pair.contact_ratio().transverse;
    let mut k = 0.0;
    for n in (s - eps).floor() as i64..=s.floor() as i64 {
        let u = s - n as f64;
        if (0.0..=eps).contains(&u) {
            let l = (l_a + u * pair.transverse_base_pitch_m()).min(pair.path_of_contact_m().1);
            k += pem.stiffness_per_width(l).unwrap() * pair.face_width_m();
        }
    }
    k
}

#[test]
fn beta_to_zero_with_one_slice_equals_the_spur_model() {
    let mut gp = GearPairParams::paper_rig();
    gp.helix_angle_deg = 1e-7;
    let pair = gp.check().unwrap();
    let params = StiffnessParams {
        slices: 1,
        path_points: 2000,
        ..ideal()
    };
    let m = TabulatedMesh::healthy(&pair, &params).unwrap();
    for i in 0..97 {
        let s = 0.013 + i as f64 * 0.0311;
        let r = spur_reference(&pair, &params, s);
        assert!(
            (m.stiffness(s) / r - 1.0).abs() < 1e-4,
            "s {s}: {} vs {r}",
            m.stiffness(s)
        );
    }
}

#[test]
fn halving_face_width_halves_gms() {
    // Spur: pointwise exactly half. Helical: the mean halves (each slice contributes
    // Δb ∫ k_pw du per cycle), while the shape changes with ε_β.
    for helix in [0.0, 21.5] {
        let mut gp = GearPairParams::paper_rig();
        gp.helix_angle_deg = helix;
        let full = gp.clone().check().unwrap();
        gp.face_width_mm /= 2.0;
        let half = gp.check().unwrap();
        let a = TabulatedMesh::healthy(&full, &ideal()).unwrap();
        let b = TabulatedMesh::healthy(&half, &ideal()).unwrap();
        let (ka, kb) = (sample(&a, 1, 1000), sample(&b, 1, 1000));
        let ratio = stats(&kb).2 / stats(&ka).2;
        assert!(
            (ratio - 0.5).abs() < 1e-3,
            "helix {helix}: mean ratio {ratio}"
        );
        if helix == 0.0 {
            for (x, y) in ka.iter().zip(&kb) {
                assert!((y / x - 0.5).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn gms_converges_in_the_number_of_slices() {
    // Reference: the curve with twice the slices. Each slice enters contact with a step of
    // Δb · k_pw(0), so the pointwise change is first order in 1/N_s; the RMS change is smaller.
    // Reports the N_s from which each metric changes by < 0.5 % of the mean.
    let pair = config_pair("paper-helical.toml");
    let curve = |n: usize| {
        let p = StiffnessParams {
            slices: n,
            ..ideal()
        };
        sample(&TabulatedMesh::healthy(&pair, &p).unwrap(), 1, 400)
    };
    let (mut max_conv, mut rms_conv) = (None, None);
    let mut prev = curve(5);
    let mut prev_change = f64::INFINITY;
    let (mut at_40, mut last) = (f64::NAN, f64::NAN);
    let mut n = 5;
    while n <= 640 {
        let next = curve(2 * n);
        let mean = stats(&next).2;
        let diffs: Vec<f64> = prev.iter().zip(&next).map(|(a, b)| (a - b).abs()).collect();
        let max = diffs.iter().copied().fold(0.0, f64::max) / mean;
        let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt() / mean;
        println!(
            "N_s {n:4} → {:4}: max change {:.3} %, rms change {:.3} %",
            2 * n,
            100.0 * max,
            100.0 * rms
        );
        if max < 0.005 && max_conv.is_none() {
            max_conv = Some(n);
        }
        if rms < 0.005 && rms_conv.is_none() {
            rms_conv = Some(n);
        }
        if n >= 40 {
            // The change shrinks with every doubling…
            assert!(max < prev_change, "N_s {n}: {max} vs {prev_change}");
        }
        if n == 40 {
            at_40 = max;
        }
        last = max;
        prev_change = max;
        prev = next;
        n *= 2;
    }
    println!("GMS changes < 0.5 %: pointwise max from N_s = {max_conv:?}, rms from {rms_conv:?}");
    assert!(max_conv.is_some() && rms_conv.is_some());
    // …at about first order: 16× the slices (40 → 640) cut it by more than 10×.
    assert!(last < 0.1 * at_40, "{last} vs {at_40}");
}

#[test]
fn healthy_gms_period_is_one_mesh_cycle() {
    for name in ["paper-helical.toml", "spur-18-35.toml"] {
        let pair = config_pair(name);
        let m = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
        assert_eq!(m.period_cycles(), 1.0);
        let mut max_rel: f64 = 0.0;
        let mut half_shift: f64 = 0.0;
        for i in 0..200 {
            let s = 0.37 + i as f64 * 0.0173;
            let k = m.stiffness(s);
            for shift in [1.0, 7.0, 35.0] {
                max_rel = max_rel.max((m.stiffness(s + shift) / k - 1.0).abs());
            }
            half_shift = half_shift.max((m.stiffness(s + 0.5) / k - 1.0).abs());
        }
        assert!(max_rel < 1e-9, "{name}: {max_rel}");
        // …and not shorter: half a cycle later the stiffness differs.
        assert!(half_shift > 1e-3, "{name}: {half_shift}");
    }
}

#[test]
fn helical_fluctuation_far_below_spur() {
    // Same teeth, module and face width; only β differs.
    let h = TabulatedMesh::healthy(&config_pair("paper-helical.toml"), &ideal()).unwrap();
    let s = TabulatedMesh::healthy(&config_pair("spur-18-35.toml"), &ideal()).unwrap();
    let f = |m: &TabulatedMesh| {
        let (mn, mx, mean) = stats(&sample(m, 1, 2000));
        (mx - mn) / mean
    };
    let (fh, fs) = (f(&h), f(&s));
    println!(
        "peak-to-peak / mean: helical {:.1} %, spur {:.1} %, ratio {:.3}",
        100.0 * fh,
        100.0 * fs,
        fh / fs
    );
    // Claim: the helical fluctuation is less than a quarter of the spur one.
    assert!(fh < 0.25 * fs, "{fh} vs {fs}");
}

#[test]
fn mean_gms_decreases_strictly_along_the_catalogue() {
    // The paper's observation (fig. 6): healthy > CT1 > … > CT4 > BT1 > … > BT6 > MT.
    let cat = FaultCatalogue::embedded().unwrap();
    for name in ["paper-helical.toml", "spur-18-35.toml"] {
        let pair = config_pair(name);
        let means: Vec<(String, f64)> = cat
            .states()
            .iter()
            .map(|st| {
                let m = TabulatedMesh::new(&pair, &ideal(), st).unwrap();
                (st.name.clone(), stats(&sample(&m, 35, 200)).2)
            })
            .collect();
        println!("{name}: {means:?}");
        for w in means.windows(2) {
            assert!(w[1].1 < w[0].1, "{name}: {} !< {}", w[1].0, w[0].0);
        }
    }
}

#[test]
fn a_fault_changes_gms_only_while_the_faulty_tooth_is_in_contact() {
    let cat = FaultCatalogue::embedded().unwrap();
    let pair = config_pair("paper-helical.toml");
    let healthy = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let eps_g = healthy.total_contact_ratio();
    for st in cat.states().iter().filter(|s| !s.is_healthy()) {
        let m = TabulatedMesh::new(&pair, &ideal(), st).unwrap();
        let t = f64::from(st.tooth);
        let mut changed_inside = false;
        for i in 0..35 * 100 {
            let s = (i as f64 + 0.5) / 100.0;
            // Pair n = tooth (mod 35) is in contact for s − n ∈ [0, ε_γ].
            let d = (s - t).rem_euclid(35.0);
            let (kh, kf) = (healthy.stiffness(s), m.stiffness(s));
            if d > eps_g + 1e-9 {
                assert_eq!(kh, kf, "{} changed GMS at s = {s}", st.name);
            } else if (kf - kh).abs() > 1e-6 * kh {
                changed_inside = true;
            }
            assert!(kf <= kh * (1.0 + 1e-12));
        }
        assert!(changed_inside, "{} never changed the GMS", st.name);
    }
}

#[test]
fn contacts_match_stiffness_and_do_not_reallocate() {
    let cat = FaultCatalogue::embedded().unwrap();
    let pair = config_pair("paper-helical.toml");
    let m =
        TabulatedMesh::new(&pair, &StiffnessParams::default(), cat.get("BT3").unwrap()).unwrap();
    let mut buf = Vec::new();
    m.contacts(0.3, &mut buf);
    let cap = buf.capacity().max(256);
    buf.reserve(cap);
    let cap = buf.capacity();
    for i in 0..2000 {
        let s = i as f64 * 0.0173;
        m.contacts(s, &mut buf);
        let sum: f64 = buf.iter().map(|c| c.stiffness_n_per_m).sum();
        assert!((sum - m.stiffness(s)).abs() <= 1e-9 * sum.max(1.0));
        assert!(
            buf.iter()
                .all(|c| c.error_m.is_finite() && c.z_m.abs() <= 0.015)
        );
        assert_eq!(buf.capacity(), cap);
    }
}

#[test]
fn load_centre_moves_away_from_a_chipped_end_face() {
    // CT4 removes material near the end face z = −b/2 (slice 0): while the faulty tooth's
    // chipped corner is in contact the stiffness-weighted load centre moves toward +z.
    let cat = FaultCatalogue::embedded().unwrap();
    let pair = config_pair("paper-helical.toml");
    let h = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let f = TabulatedMesh::new(&pair, &ideal(), cat.get("CT4").unwrap()).unwrap();
    let mut moved = false;
    for i in 0..300 {
        let s = i as f64 * 0.01;
        let (a, b) = (h.eval(s), f.eval(s));
        assert!(b.load_centre_m >= a.load_centre_m - 1e-12);
        assert!(b.contact_length_m <= a.contact_length_m + 1e-12);
        moved |= b.load_centre_m > a.load_centre_m + 1e-5;
    }
    assert!(moved);
}

#[test]
fn helical_mesh_equals_the_brute_force_slice_sum() {
    // Reference: docs/model.md K(s) = Σ_pairs Σ_slices Δb k_pw(l_A + (s − n − λ_j) p_bt), evaluated
    // here directly from the per-width model (no table), λ_j = (z_j + b/2) tan β_b / p_bt, with
    // each slice weighted by the smoothstep 3x² − 2x³ of the share x of its lag band
    // [u − δ/2, u + δ/2] (δ = Δb tan β_b / p_bt) that lies on the path [0, ε_α] (the contact
    // line sweeps over a slice gradually).
    let pair = config_pair("paper-helical.toml");
    let params = ideal();
    let m = TabulatedMesh::healthy(&pair, &params).unwrap();
    let pem = mesh::pem_model(&pair, &params).unwrap();
    let (l_a, l_e) = pair.path_of_contact_m();
    let p_bt = pair.transverse_base_pitch_m();
    let eps = pair.contact_ratio().transverse;
    let b = pair.face_width_m();
    let n_s = params.slices;
    let db = b / n_s as f64;
    let tan_bb = pair.base_helix_angle_rad().tan();
    for i in 0..53 {
        let s = 3.0 + i as f64 * 0.0191;
        let mut k = 0.0;
        for n in -5..=5 {
            for j in 0..n_s {
                let z = -b / 2.0 + (j as f64 + 0.5) * db;
                let u = s - 3.0 - n as f64 - (z + b / 2.0) * tan_bb / p_bt;
                let delta = db * tan_bb / p_bt;
                let share =
                    ((u + delta / 2.0).min(eps) - (u - delta / 2.0).max(0.0)).max(0.0) / delta;
                if share > 0.0 {
                    let uc = u.clamp(0.0, eps);
                    let w = share * share * (3.0 - 2.0 * share);
                    k += w * db * pem.stiffness_per_width((l_a + uc * p_bt).min(l_e)).unwrap();
                }
            }
        }
        assert!(
            (m.stiffness(s) / k - 1.0).abs() < 1e-4,
            "s {s}: {} vs {k}",
            m.stiffness(s)
        );
    }
}

#[test]
fn discontinuities_and_periods_follow_the_faulty_tooth() {
    let cat = FaultCatalogue::embedded().unwrap();
    // Helical BT6 on gear tooth 0: mask flips only during the pair's passage s ∈ [0, ε_γ] (mod 35).
    let pair = config_pair("paper-helical.toml");
    let m = TabulatedMesh::new(&pair, &ideal(), cat.get("BT6").unwrap()).unwrap();
    assert_eq!(m.period_cycles(), 35.0);
    let d = m.discontinuities(-1.0, 71.0);
    assert!(!d.is_empty());
    for s in &d {
        let r = s.rem_euclid(35.0);
        assert!(r <= m.total_contact_ratio() + 1e-9, "{s}");
        // The stiffness really jumps there.
        let (a, b) = (m.stiffness(s - 1e-9), m.stiffness(s + 1e-9));
        assert!((a - b).abs() > 1e5, "no jump at {s}: {a} {b}");
    }
    // Healthy helical: none; healthy spur: every pair's engagement and separation.
    assert!(
        TabulatedMesh::healthy(&pair, &ideal())
            .unwrap()
            .discontinuities(0.0, 5.0)
            .is_empty()
    );
    let spur = TabulatedMesh::healthy(&config_pair("spur-18-35.toml"), &ideal()).unwrap();
    let d = spur.discontinuities(0.0, 3.0);
    let eps = spur.transverse_contact_ratio();
    // In [0, 3): pairs 0, 1, 2 engage at s = n; pairs −1, 0, 1 separate at s = n + ε_α.
    let expected = [0.0, eps - 1.0, 1.0, eps, 2.0, eps + 1.0];
    assert_eq!(d.len(), 6, "{d:?}");
    for (got, want) in d.iter().zip(expected) {
        assert!((got - want).abs() < 1e-9, "{d:?}");
    }
}

#[test]
fn helical_gms_has_no_slice_staircase_but_spur_keeps_its_real_steps() {
    // With plain slicing every slice entry is a step of one slice's stiffness (≈ k̄ / (ε_γ N_s),
    // 0.6 % of the mean at 60 slices); with the gradual entry the GMS is continuous: between
    // samples 1e-5 cycles apart it moves by at most the smooth-variation bound below. A spur
    // pair enters with its whole face at once, a real step of ~ k̄ / ε_α.
    let pair = config_pair("paper-helical.toml");
    let m = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let mean = m.mean_stiffness();
    let slice_step = mean / (m.total_contact_ratio() * m.n_slices() as f64);
    // Largest change of the GMS between samples 1e-5 cycles apart over two cycles.
    let largest_step = |mesh: &TabulatedMesh| {
        let mut worst = 0.0_f64;
        let mut prev = mesh.stiffness(0.0);
        for i in 1..=200_000 {
            let k = mesh.stiffness(i as f64 * 1e-5);
            worst = worst.max((k - prev).abs());
            prev = k;
        }
        worst
    };
    let worst = largest_step(&m);
    println!("largest change between samples {worst:.3e} N/m, one slice {slice_step:.3e} N/m");
    assert!(
        worst < 0.01 * slice_step,
        "{worst} vs slice step {slice_step}"
    );

    let mut spur_params = GearPairParams::paper_rig();
    spur_params.helix_angle_deg = 0.0;
    let spur = TabulatedMesh::healthy(&spur_params.check().unwrap(), &ideal()).unwrap();
    let big = largest_step(&spur);
    assert!(big > 0.2 * spur.mean_stiffness(), "spur step {big}");
}

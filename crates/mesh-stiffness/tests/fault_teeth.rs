//! Damage on any tooth of either wheel, and on several teeth at once, against the mesh's own
//! symmetries: tooth pair n carries pinion tooth n mod z_p and gear tooth n mod z_g, so moving
//! the damage from tooth 0 to tooth k shifts the GMS by k mesh cycles (no profile errors: all
//! healthy pairs are identical); the stiffness is a sum over pairs, so damage on different
//! pairs removes the sum of the single removals; a pinion tooth returns every z_p cycles.

#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{config_pair, ideal};
use gear_geom::{FaultCatalogue, FaultState, GearPair, Member};
use mesh_stiffness::{MeshModel, TabulatedMesh};

/// A catalogue of one state from TOML.
fn state(text: &str) -> FaultState {
    let cat = FaultCatalogue::from_toml_str("test.toml", text).unwrap();
    cat.states()[0].clone()
}

const BT3: &str = "{ kind = \"breakage\", chip_width_fraction = 0.4, chip_height_fraction = 0.45, tip_loss_fraction = 0.25 }";

fn bt3_on(member: &str, teeth: &str) -> FaultState {
    state(&format!(
        "[[state]]\nname = \"x\"\nmember = \"{member}\"\ntooth = {teeth}\ndamage = {BT3}\n"
    ))
}

fn pair() -> GearPair {
    config_pair("paper-helical.toml")
}

/// max |a − b| / max |a| over the samples.
fn rel_dev(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn damage_on_tooth_k_is_the_tooth_0_gms_shifted_by_k_cycles() {
    let pair = pair();
    for (member, z, k) in [
        ("gear", 35.0, 7u32),
        ("gear", 34.0, 34),
        ("pinion", 18.0, 5),
    ] {
        let m0 = TabulatedMesh::new(&pair, &ideal(), &bt3_on(member, "0")).unwrap();
        let mk = TabulatedMesh::new(&pair, &ideal(), &bt3_on(member, &k.to_string())).unwrap();
        let n = 4000;
        let s: Vec<f64> = (0..n).map(|i| z * (i as f64 + 0.37) / n as f64).collect();
        let a: Vec<f64> = s.iter().map(|&s| m0.stiffness(s)).collect();
        let b: Vec<f64> = s.iter().map(|&s| mk.stiffness(s + f64::from(k))).collect();
        let d = rel_dev(&a, &b);
        assert!(d < 1e-12, "{member} tooth {k}: {d}");
        // And the damage did change the GMS (the shift is not trivially of a constant).
        let h = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
        let hh: Vec<f64> = s.iter().map(|&s| h.stiffness(s)).collect();
        assert!(rel_dev(&hh, &a) > 1e-3);
        assert_eq!(
            mk.damaged_teeth(),
            vec![(
                if member == "gear" {
                    Member::Gear
                } else {
                    Member::Pinion
                },
                k
            )]
        );
    }
}

#[test]
fn pinion_damage_repeats_at_the_pinion_period() {
    let pair = pair();
    let h = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let m = TabulatedMesh::new(&pair, &ideal(), &bt3_on("pinion", "0")).unwrap();
    assert_eq!(m.stiffness_period_cycles(), 18);
    assert_eq!(m.period_cycles(), 18.0);
    let eps_g = h.total_contact_ratio();
    let mut changed = 0;
    for i in 0..18 * 4 * 50 {
        let s = (i as f64 + 0.5) / 50.0;
        let (kh, k) = (h.stiffness(s), m.stiffness(s));
        // Period z_p = 18 cycles (one pinion revolution), not z_g.
        assert!((m.stiffness(s + 18.0) - k).abs() <= 1e-12 * kh, "s = {s}");
        // Only pair n ≡ 0 (mod 18) is damaged: outside its contact window nothing changes.
        let d = s.rem_euclid(18.0);
        if d > eps_g + 1e-9 {
            assert_eq!(k, kh, "s = {s}");
        } else if kh - k > 1e-6 * kh {
            changed += 1;
        }
    }
    assert!(changed > 0);
}

#[test]
fn damage_on_several_teeth_removes_the_sum_of_the_single_removals() {
    // Different gear teeth are different tooth pairs, and K is a sum over pairs: the removals
    // add, also where both pairs are in contact at once (teeth 0 and 1 overlap in time for
    // ε_γ − 1 cycles, teeth 0 and 10 never do).
    let pair = pair();
    let h = TabulatedMesh::healthy(&pair, &ideal()).unwrap();
    let one = |t: &str| TabulatedMesh::new(&pair, &ideal(), &bt3_on("gear", t)).unwrap();
    let (m0, m1, m10) = (one("0"), one("1"), one("10"));
    let ct2 = "{ kind = \"chip\", width_fraction = 0.2, height_fraction = 0.25 }";
    for (both, a, b) in [
        (bt3_on("gear", "[0, 1]"), &m0, &m1),
        (bt3_on("gear", "[0, 10]"), &m0, &m10),
    ] {
        let m = TabulatedMesh::new(&pair, &ideal(), &both).unwrap();
        assert_eq!(m.stiffness_period_cycles(), 35);
        for i in 0..35 * 100 {
            let s = (i as f64 + 0.5) / 100.0;
            let kh = h.stiffness(s);
            let want = kh - (kh - a.stiffness(s)) - (kh - b.stiffness(s));
            let got = m.stiffness(s);
            assert!((got - want).abs() <= 1e-12 * kh, "s = {s}: {got} vs {want}");
            // The moments (the dynamics' hot path) and the per-slice contacts agree.
            let mo = m.moments(s).unwrap();
            assert!(
                (mo.k - got).abs() <= 1e-9 * kh,
                "moments at {s}: {} vs {got}",
                mo.k
            );
        }
    }
    // A `damaged` list with different shapes on different teeth: each tooth's own removal.
    let mixed = state(&format!(
        "[[state]]\nname = \"mix\"\ndamage = {BT3}\ndamaged = [ {{ tooth = 10, damage = {ct2} }} ]\n"
    ));
    let m = TabulatedMesh::new(&pair, &ideal(), &mixed).unwrap();
    let c10 = TabulatedMesh::new(
        &pair,
        &ideal(),
        &state(&format!(
            "[[state]]\nname = \"c\"\ntooth = 10\ndamage = {ct2}\n"
        )),
    )
    .unwrap();
    for i in 0..35 * 50 {
        let s = (i as f64 + 0.5) / 50.0;
        let kh = h.stiffness(s);
        let want = kh - (kh - m0.stiffness(s)) - (kh - c10.stiffness(s));
        assert!((m.stiffness(s) - want).abs() <= 1e-12 * kh, "s = {s}");
    }
}

#[test]
fn a_pair_with_both_teeth_damaged_touches_only_where_both_are_present() {
    // Missing pinion tooth 0 and a chipped gear tooth 0. Pair n has pinion tooth n mod 18 and
    // gear tooth n mod 35: pair 0 (and every 630th) carries both and is removed whole; the pairs
    // n ≡ 0 (mod 18) lose their pinion tooth, the pairs n ≡ 0 (mod 35) only the chip.
    let pair = pair();
    let ideal = ideal();
    let h = TabulatedMesh::healthy(&pair, &ideal).unwrap();
    let st = state(&format!(
        "[[state]]\nname = \"pg\"\nmember = \"pinion\"\ndamage = {{ kind = \"missing\" }}\ndamaged = [ {{ member = \"gear\", tooth = 0, damage = {BT3} }} ]\n"
    ));
    let m = TabulatedMesh::new(&pair, &ideal, &st).unwrap();
    assert_eq!(m.stiffness_period_cycles(), 630);
    let chip = TabulatedMesh::new(&pair, &ideal, &bt3_on("gear", "0")).unwrap();
    let eps_g = h.total_contact_ratio();
    for i in 0..(70 * 40) {
        let s = -3.0 + (i as f64 + 0.5) / 40.0;
        let kh = h.stiffness(s);
        // Independent sum over the pairs in contact: a healthy pair's own stiffness, minus the
        // whole pair for a missing pinion tooth, minus the chip's removal on gear tooth 0.
        let mut want = kh;
        let lo = (s - eps_g - 1.0).floor() as i64;
        for n in lo..=s.ceil() as i64 {
            let kp = h.pair_stiffness(n, s);
            if n.rem_euclid(18) == 0 {
                want -= kp;
            } else if n.rem_euclid(35) == 0 {
                want -= kp - chip.pair_stiffness(n, s);
            }
        }
        let got = m.stiffness(s);
        assert!((got - want).abs() <= 1e-9 * kh, "s = {s}: {got} vs {want}");
        assert!((m.moments(s).unwrap().k - got).abs() <= 1e-9 * kh);
    }
    // The same state read back from its canonical text builds the same mesh.
    let back = FaultCatalogue::from_toml_str("c", &st.to_canonical_toml()).unwrap();
    let m2 = TabulatedMesh::new(&pair, &ideal, &back.states()[0]).unwrap();
    for i in 0..200 {
        let s = i as f64 * 0.173;
        assert_eq!(m.stiffness(s), m2.stiffness(s));
    }
}

#[test]
fn two_chips_on_one_pair_remove_the_union_of_their_contacts() {
    // Chipped pinion tooth 0 and chipped gear tooth 0 (pair 0 carries both). A slice of pair 0
    // touches iff it touches in the pinion-only mesh and in the gear-only mesh: the contacts of
    // the combined mesh are the healthy contacts minus the union of the two removed sets
    // (slices identified by their (z, k) bits).
    let pair = pair();
    let ideal = ideal();
    let h = TabulatedMesh::healthy(&pair, &ideal).unwrap();
    let p = TabulatedMesh::new(&pair, &ideal, &bt3_on("pinion", "0")).unwrap();
    let g = TabulatedMesh::new(&pair, &ideal, &bt3_on("gear", "0")).unwrap();
    let st = state(&format!(
        "[[state]]\nname = \"pg\"\nmember = \"pinion\"\ndamage = {BT3}\ndamaged = [ {{ member = \"gear\", damage = {BT3} }} ]\n"
    ));
    let both = TabulatedMesh::new(&pair, &ideal, &st).unwrap();
    let key = |m: &TabulatedMesh, s: f64| -> Vec<(u64, u64)> {
        let mut out = Vec::new();
        m.contacts(s, &mut out);
        let mut v: Vec<(u64, u64)> = out
            .iter()
            .map(|c| (c.z_m.to_bits(), c.stiffness_n_per_m.to_bits()))
            .collect();
        v.sort_unstable();
        v
    };
    let mut strictly_more = 0;
    for i in 0..400 {
        let s = -0.5 + (i as f64 + 0.5) * 4.0 / 400.0;
        let (kh, kp, kg) = (key(&h, s), key(&p, s), key(&g, s));
        let want: Vec<(u64, u64)> = kh
            .iter()
            .filter(|c| kp.binary_search(c).is_ok() && kg.binary_search(c).is_ok())
            .copied()
            .collect();
        assert_eq!(key(&both, s), want, "s = {s}");
        if want.len() < kp.len().min(kg.len()) {
            strictly_more += 1;
        }
    }
    // Somewhere both teeth's damage is in contact at once (the union is larger than either).
    assert!(strictly_more > 0);
}

//! The fault catalogue: order, nesting, removed volume, file-format errors.

#![allow(clippy::panic)]

use gear_geom::{
    Chip, DamageMask, FaultCatalogue, GearPairParams, GeomError, Member, TipLoss, ToothDamage,
    ToothGrid,
};
use proptest::prelude::*;

const ORDER: [&str; 12] = [
    "healthy", "CT1", "CT2", "CT3", "CT4", "BT1", "BT2", "BT3", "BT4", "BT5", "BT6", "MT",
];

#[test]
fn embedded_catalogue_has_the_spec_states_in_order() {
    let cat = FaultCatalogue::embedded().unwrap();
    let names: Vec<&str> = cat.states().iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ORDER);
    for s in cat.states() {
        assert_eq!(s.member, Member::Gear);
        assert_eq!(s.tooth, 0);
    }
    assert!(cat.get("healthy").unwrap().is_healthy());
    assert!(cat.get("ct3").is_some() && cat.get("Mt").is_some());
    assert!(cat.get("XX").is_none());
    assert_eq!(cat.states().iter().filter(|s| s.is_healthy()).count(), 1);
    // The file on disk is the embedded one.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/faults.toml");
    assert_eq!(FaultCatalogue::load(&path).unwrap().states(), cat.states());
}

#[test]
fn removed_fraction_strictly_increases_along_the_catalogue() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    for (ns, nh) in [(50, 40), (100, 80), (20, 20)] {
        let grid = pair.tooth_grid(Member::Gear, ns, nh).unwrap();
        let f: Vec<f64> = cat
            .states()
            .iter()
            .map(|s| s.mask(&grid).removed_fraction(&grid, pair.gear()))
            .collect();
        assert_eq!(f[0], 0.0);
        assert_eq!(f[11], 1.0);
        for w in f.windows(2) {
            assert!(w[1] > w[0], "{ns}x{nh}: {f:?}");
        }
    }
}

#[test]
fn removed_fraction_of_a_tip_loss_matches_the_integral() {
    // Independent truth: the removed fraction of a tip loss t is
    // ∫_{r_a − tH}^{r_a} s(r) dr / ∫_{r_f}^{r_a} s(r) dr, integrated here by the trapezoid rule
    // on a fine radial mesh with the wheel's own thickness function.
    let pair = GearPairParams::paper_rig().check().unwrap();
    let w = pair.gear();
    let t = 0.3;
    let integral = |a: f64, b: f64| {
        let n = 20_000;
        let h = (b - a) / f64::from(n);
        (0..=n)
            .map(|i| {
                let r = a + h * f64::from(i);
                let c = if i == 0 || i == n { 0.5 } else { 1.0 };
                c * w.half_thickness_at(r).unwrap()
            })
            .sum::<f64>()
            * h
    };
    let h = w.tooth_height_m();
    let truth = integral(w.tip_radius_m - t * h, w.tip_radius_m)
        / integral(w.root_radius_m, w.tip_radius_m);
    let grid = pair.tooth_grid(Member::Gear, 10, 400).unwrap();
    let m = TipLoss { height_fraction: t }.mask(&grid);
    let f = m.removed_fraction(&grid, w);
    assert!((f - truth).abs() < 2e-3, "{f} vs {truth}");
}

#[test]
fn chip_shape_follows_the_formula() {
    // CT4 on a 10 × 20 grid: slice j centre z'/W = (j + 0.5)/10, height i centre x/H = (i + 0.5)/20;
    // removed iff z' < 0.4 W and x > H − 0.45 H (1 − z'/(0.4 W)).
    let grid = ToothGrid::new(Member::Gear, 0.03, 0.05, 0.057, 10, 20).unwrap();
    let chip = Chip {
        width_fraction: 0.4,
        height_fraction: 0.45,
    };
    let m = chip.mask(&grid);
    for j in 0..10 {
        for i in 0..20 {
            let z = (j as f64 + 0.5) / 10.0;
            let x = (i as f64 + 0.5) / 20.0;
            let removed = z < 0.4 && x > 1.0 - 0.45 * (1.0 - z / 0.4);
            assert_eq!(!m.present(j, i), removed, "cell ({j}, {i})");
        }
    }
    assert!(!m.present(10, 0) && !m.present(0, 20));
    // present_at uses the height index of a radius.
    assert!(!m.present_at(&grid, 0, 0.057));
    assert!(m.present_at(&grid, 0, 0.05));
    assert!(!m.present_at(&grid, 0, 0.06));
}

#[test]
fn unknown_keys_are_rejected_with_file_key_and_line() {
    let text = "[[state]]\nname = \"CT1\"\ncolour = \"red\"\n";
    let e = FaultCatalogue::from_toml_str("my-faults.toml", text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("my-faults.toml") && e.contains("colour") && e.contains("line 3"),
        "{e}"
    );
    let text = "[[state]]\nname = \"CT1\"\n\ndamage = { kind = \"chip\", width_fraction = 0.1, heigth_fraction = 0.2 }\n";
    let e = FaultCatalogue::from_toml_str("f.toml", text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("f.toml") && e.contains("heigth_fraction") && e.contains("line 4"),
        "{e}"
    );
    let text = "[[state]]\nname = \"X\"\ndamage = { kind = \"crack\" }\n";
    let e = FaultCatalogue::from_toml_str("f.toml", text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("crack") && e.contains("line 3"), "{e}");
    let text = "[[stat]]\nname = \"X\"\n";
    let e = FaultCatalogue::from_toml_str("f.toml", text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stat") && e.contains("line 1"), "{e}");
}

#[test]
fn bad_values_are_rejected_with_key_and_line() {
    let text = "[[state]]\nname = \"a\"\n\n[[state]]\nname = \"b\"\ndamage = { kind = \"breakage\", chip_width_fraction = 0.4, chip_height_fraction = 1.5, tip_loss_fraction = 0.0 }\n[[state]]\nname = \"A\"\n";
    match FaultCatalogue::from_toml_str("f.toml", text) {
        Err(GeomError::Catalogue { origin, problems }) => {
            assert_eq!(origin, "f.toml");
            let s: Vec<String> = problems.iter().map(ToString::to_string).collect();
            assert!(
                s.iter()
                    .any(|p| p.contains("state[1].damage.chip_height_fraction")
                        && p.contains("line 6")),
                "{s:?}"
            );
            assert!(
                s.iter()
                    .any(|p| p.contains("state[1].damage.tip_loss_fraction")),
                "{s:?}"
            );
            assert!(
                s.iter().any(|p| p.contains("state[2].name")
                    && p.contains("duplicate")
                    && p.contains("line 8")),
                "{s:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    let e = FaultCatalogue::from_toml_str("f.toml", "state = []\n").unwrap_err();
    assert!(e.to_string().contains("no states"));
    let e =
        FaultCatalogue::from_toml_str("f.toml", "[[state]]\nname = \"a\"\nmember = \"wheel\"\n")
            .unwrap_err()
            .to_string();
    assert!(e.contains("wheel") && e.contains("line 3"), "{e}");
    assert!(
        FaultCatalogue::load(std::path::Path::new("/nonexistent/faults.toml"))
            .unwrap_err()
            .to_string()
            .contains("/nonexistent/faults.toml")
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// On any grid of at least 2 × 2 cells: the masks of later catalogue states are contained in
    /// those of earlier ones (CT1 ⊃ … ⊃ CT4 ⊃ BT1 ⊃ … ⊃ BT6 ⊃ MT in material), only healthy is
    /// intact, MT is all removed and no other state is.
    #[test]
    fn catalogue_masks_nest(ns in 2usize..120, nh in 2usize..120, member in prop_oneof![Just(Member::Pinion), Just(Member::Gear)]) {
        let pair = GearPairParams::paper_rig().check().unwrap();
        let grid = pair.tooth_grid(member, ns, nh).unwrap();
        let cat = FaultCatalogue::embedded().unwrap();
        let masks: Vec<DamageMask> = cat.states().iter().map(|s| s.mask(&grid)).collect();
        for w in masks.windows(2) {
            prop_assert!(w[1].material_within(&w[0]));
        }
        for (s, m) in cat.states().iter().zip(&masks) {
            prop_assert_eq!(m.is_intact(), s.is_healthy(), "{}", s.name);
            prop_assert_eq!(m.is_all_removed(), s.name == "MT", "{}", s.name);
        }
    }

    /// Chips nest whenever both w and h grow; tip losses nest in t.
    #[test]
    fn shapes_nest(w1 in 0.01f64..1.0, dw in 0.0f64..0.5, h1 in 0.01f64..1.0, dh in 0.0f64..0.5,
                   t1 in 0.01f64..1.0, dt in 0.0f64..0.5, ns in 1usize..80, nh in 1usize..80) {
        let grid = ToothGrid::new(Member::Gear, 0.03, 0.05, 0.057, ns, nh).unwrap();
        let a = Chip { width_fraction: w1, height_fraction: h1 }.mask(&grid);
        let b = Chip { width_fraction: (w1 + dw).min(1.0), height_fraction: (h1 + dh).min(1.0) }.mask(&grid);
        prop_assert!(b.material_within(&a));
        prop_assert!(!a.is_intact());
        let a = TipLoss { height_fraction: t1 }.mask(&grid);
        let b = TipLoss { height_fraction: (t1 + dt).min(1.0) }.mask(&grid);
        prop_assert!(b.material_within(&a));
    }
}

#[test]
fn tooth_index_checked_against_the_pair() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    FaultCatalogue::embedded()
        .unwrap()
        .check_pair(&pair)
        .unwrap();
    let text = "[[state]]\nname = \"a\"\nmember = \"pinion\"\ntooth = 18\n[[state]]\nname = \"b\"\ntooth = 34\n";
    let cat = FaultCatalogue::from_toml_str("f.toml", text).unwrap();
    let e = cat.check_pair(&pair).unwrap_err().to_string();
    assert!(
        e.contains("f.toml") && e.contains("state[0].tooth") && !e.contains("state[1]"),
        "{e}"
    );
}

#[test]
fn missing_takes_no_parameters_and_problem_display() {
    let text = "[[state]]\nname = \"MT\"\ndamage = { kind = \"missing\", width_fraction = 0.5 }\n";
    let e = FaultCatalogue::from_toml_str("f.toml", text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("width_fraction") && e.contains("line 3"), "{e}");
    let p = gear_geom::Problem::new("teeth_gear", "must be at least 5, got 3");
    assert_eq!(p.to_string(), "teeth_gear: must be at least 5, got 3");
}

/// `damaged = []` named a fault and damaged nothing: the state loaded as healthy under a
/// fault's name (its GMS equal to healthy, a campaign's "fault" indistinguishable), while
/// `tooth = []` was refused. It is refused the same way, with its key and line.
#[test]
fn an_empty_damaged_list_is_refused_like_an_empty_tooth_list() {
    let text = "[[state]]\nname = \"healthy\"\n\n[[state]]\nname = \"CT9\"\ndamaged = []\n";
    let e = gear_geom::FaultCatalogue::from_toml_str("e.toml", text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("state[1].damaged: state \"CT9\", line 6: the list of damaged teeth is empty"),
        "{e}"
    );
    // a state without `damaged` (or with entries) loads as before
    let ok = "[[state]]\nname = \"healthy\"\n\n[[state]]\nname = \"P\"\ndamaged = [ { member = \"pinion\", tooth = 2, damage = { kind = \"missing\" } } ]\n";
    let c = gear_geom::FaultCatalogue::from_toml_str("ok.toml", ok).unwrap();
    assert_eq!(c.get("P").unwrap().damaged_teeth().len(), 1);
    assert!(c.get("healthy").unwrap().damaged_teeth().is_empty());
}

/// A state named "healthy " (trailing space) loaded beside "Healthy": the evaluation takes the
/// first name equal to `healthy` ignoring case as the healthy state, so the other ran as a
/// fault without damage. Surrounding white space is refused, and names that differ only by
/// it (or by case) are duplicates.
#[test]
fn state_names_with_surrounding_white_space_are_refused() {
    let text = "[[state]]\nname = \"Healthy\"\n\n[[state]]\nname = \"healthy \"\n";
    let e = gear_geom::FaultCatalogue::from_toml_str("w.toml", text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("state[1].name: state \"healthy \", line 5: leading or trailing white space: write \"healthy\""),
        "{e}"
    );
    assert!(e.contains("duplicate state name \"healthy \""), "{e}");
}

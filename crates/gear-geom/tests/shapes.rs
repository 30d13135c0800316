//! The damage shapes against independent truths (closed forms, polygon areas, cell counts on
//! aligned grids), the shipped catalogue's masks against the formulas it documents, and the
//! catalogue format's multi-tooth states, checks and content hash.

#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

use gear_geom::{
    Chip, DamageMask, DamageShape, DamagedTooth, EMBEDDED_FAULTS, FaultCatalogue, FaultState,
    GearPairParams, GeomError, Member, PlaneChip, Rectangle, Spall, TipLoss, ToothDamage,
    ToothGrid,
};

fn repo_file(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[test]
fn shipped_catalogue_is_in_the_crate_and_configs_holds_an_identical_copy() {
    let inside = std::fs::read_to_string(repo_file("faults.toml")).unwrap();
    assert_eq!(inside, EMBEDDED_FAULTS);
    let copy = std::fs::read_to_string(repo_file("../../configs/faults.toml")).unwrap();
    assert!(
        copy == inside,
        "configs/faults.toml differs from crates/gear-geom/faults.toml: copy the crate's file over it"
    );
    let a = FaultCatalogue::from_path(repo_file("../../configs/faults.toml")).unwrap();
    assert_eq!(a.states(), FaultCatalogue::embedded().unwrap().states());
}

/// The documented formulas of the paper's shapes, written out independently of the crate:
/// chip removed where z' < wW and x > H − hH(1 − z'/(wW)), tip loss where x > H − tH, breakage
/// the union, missing everything; the corner cell (slice 0, top) always removed when damaged.
fn legacy_mask(name: &str, ns: usize, nh: usize) -> Vec<Vec<bool>> {
    let ct = |k: usize| [(0.1, 0.15), (0.2, 0.25), (0.3, 0.35), (0.4, 0.45)][k - 1];
    let (chip, tip) = match name {
        "healthy" => (None, None),
        "MT" => return vec![vec![false; nh]; ns],
        n if n.starts_with("CT") => (Some(ct(n[2..].parse().unwrap())), None),
        n if n.starts_with("BT") => {
            let k: f64 = n[2..].parse().unwrap();
            (Some(ct(4)), Some(0.05 + 0.1 * (k - 1.0)))
        }
        n => panic!("{n}"),
    };
    let mut m = vec![vec![true; nh]; ns];
    for j in 0..ns {
        let z = (j as f64 + 0.5) / ns as f64;
        for i in 0..nh {
            let x = (i as f64 + 0.5) / nh as f64;
            let c = chip.is_some_and(|(w, h)| z < w && x > 1.0 - h * (1.0 - z / w));
            let t = tip.is_some_and(|t| x > 1.0 - t);
            m[j][i] = !(c || t);
        }
    }
    if chip.is_some() || tip.is_some() {
        m[0][nh - 1] = false;
    }
    m
}

#[test]
fn the_paper_states_keep_their_masks() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    for (ns, nh) in [(60, 40), (50, 40), (7, 3), (1, 1), (120, 97)] {
        for member in [Member::Gear, Member::Pinion] {
            let grid = pair.tooth_grid(member, ns, nh).unwrap();
            for s in cat.states() {
                let m = s.mask(&grid);
                let want = legacy_mask(&s.name, ns, nh);
                // Cells whose centre lies within 1e-9 of a shape boundary may go either way
                // with rounding; the BT tip-loss levels (0.05 + 0.1 k) put centres exactly on it.
                let mut diff = 0;
                for j in 0..ns {
                    for i in 0..nh {
                        if m.present(j, i) != want[j][i] {
                            diff += 1;
                        }
                    }
                }
                assert!(
                    diff == 0 || (diff <= ns && nh >= 20),
                    "{} {ns}x{nh}: {diff}",
                    s.name
                );
                assert_eq!(s.damaged_teeth().len(), usize::from(!s.is_healthy()));
            }
        }
    }
    let grid = pair.tooth_grid(Member::Gear, 30, 20).unwrap();
    assert_eq!(
        cat.get("MT").unwrap().mask(&grid),
        DamageMask::all_removed(&grid)
    );
    assert_eq!(
        cat.get("healthy").unwrap().mask(&grid),
        DamageMask::intact(&grid)
    );
}

/// Area of {a p + b q < d} ∩ [0, W] × [0, H] by clipping the rectangle with the half-plane
/// (Sutherland–Hodgman) and the shoelace formula: independent of the crate's closed form.
fn clipped_area(a: f64, b: f64, d: f64, w: f64, h: f64) -> f64 {
    let poly = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)];
    let f = |p: (f64, f64)| a * p.0 + b * p.1 - d;
    let mut out: Vec<(f64, f64)> = Vec::new();
    for k in 0..4 {
        let (p, q) = (poly[k], poly[(k + 1) % 4]);
        let (fp, fq) = (f(p), f(q));
        if fp < 0.0 {
            out.push(p);
        }
        if (fp < 0.0) != (fq < 0.0) {
            let t = fp / (fp - fq);
            out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    let n = out.len();
    (0..n)
        .map(|k| {
            let (p, q) = (out[k], out[(k + 1) % n]);
            p.0 * q.1 - q.0 * p.1
        })
        .sum::<f64>()
        .abs()
        / 2.0
}

#[test]
fn plane_chip_area_closed_form_matches_polygon_and_cell_count() {
    let (w, h) = (0.030, 0.00675);
    let (ns, nh) = (600, 400);
    let grid = ToothGrid::new(Member::Gear, w, 0.05, 0.05 + h, ns, nh).unwrap();
    let cell = (w / ns as f64) * (h / nh as f64);
    for angle in [0.0, 5.0, 15.0, 30.0, 45.0, 60.0, 74.0, 89.0, 90.0] {
        for depth_mm in [0.3, 1.0, 2.5, 6.0, 40.0] {
            let c = PlaneChip {
                angle_deg: angle,
                depth_mm,
            };
            let (s, co) = if angle == 90.0 {
                (1.0, 0.0)
            } else {
                (f64::to_radians(angle).sin(), f64::to_radians(angle).cos())
            };
            let truth = clipped_area(co, s, depth_mm * 1e-3, w, h);
            let f = c.flank_area_fraction(w, h);
            assert!(
                (f * w * h - truth).abs() <= 1e-12 * w * h,
                "{angle}° {depth_mm} mm: {} vs {truth}",
                f * w * h
            );
            // Cell count: the centres inside a convex region of area A differ from A / cell by
            // at most the cells the boundary crosses, ≲ (boundary length) / (cell size) + 1.
            let m = c.mask(&grid);
            let count = m.removed_cells() as f64 * cell;
            let tol = (2.0 * (w / ns as f64 + h / nh as f64) * (w + h)).max(2.0 * cell);
            assert!(
                (count - truth).abs() <= tol,
                "{angle}° {depth_mm} mm: cells {count} vs {truth} (tol {tol})"
            );
        }
    }
    // Triangle regime: d = √(f W H sin 2θ) removes the flank-area fraction f.
    for angle in [20.0, 45.0, 70.0] {
        let f = 0.03;
        let d = (f * w * h * f64::to_radians(2.0 * angle).sin()).sqrt();
        let got = PlaneChip::depth_m_for_area_fraction(angle, f, w, h).unwrap();
        assert!((got - d).abs() < 1e-12, "{got} vs {d}");
    }
}

#[test]
fn plane_chip_reproduces_a_triangular_chip_and_its_limits() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let grid = pair.tooth_grid(Member::Gear, 50, 40).unwrap();
    let (w, h) = (grid.face_width_m(), grid.tooth_height_m());
    for (cw, ch) in [(0.1, 0.15), (0.2, 0.25), (0.4, 0.45), (1.0, 1.0)] {
        let chip = Chip {
            width_fraction: cw,
            height_fraction: ch,
        };
        let p = PlaneChip::from_chip(&chip, w, h);
        let (a, b) = (chip.mask(&grid), p.mask(&grid));
        for j in 0..50 {
            for i in 0..40 {
                let z = (j as f64 + 0.5) / 50.0;
                let x = (i as f64 + 0.5) / 40.0;
                let on_line = (x - (1.0 - ch * (1.0 - z / cw))).abs() < 1e-9;
                if !on_line {
                    assert_eq!(a.present(j, i), b.present(j, i), "{cw},{ch} cell ({j},{i})");
                }
            }
        }
        // Its area is the triangle's, ½ w h.
        assert!((p.flank_area_fraction(w, h) - 0.5 * cw * ch).abs() < 1e-12);
    }
    // θ = 90°: a tip loss t = d / H; θ = 0: the slab z' < d over the whole height.
    let t = 0.3;
    let p = PlaneChip::from_depth_m(90.0, t * h + 1e-9 * h);
    assert_eq!(p.mask(&grid), TipLoss { height_fraction: t }.mask(&grid));
    let p = PlaneChip::from_depth_m(0.0, 0.21 * w);
    let slab = Rectangle {
        axial_start_fraction: 0.0,
        axial_end_fraction: 0.21,
        height_start_fraction: 0.0,
        height_end_fraction: 1.0,
    };
    assert_eq!(p.mask(&grid), slab.mask(&grid));
    assert_eq!(p.mask(&grid).removed_cells(), 10 * 40); // centres (j + ½)/50 < 0.21: j ≤ 9
    // A chip too small for any cell centre still removes the corner cell.
    let tiny = PlaneChip {
        angle_deg: 40.0,
        depth_mm: 1e-6,
    };
    assert_eq!(tiny.mask(&grid).removed_cells(), 1);
    assert!(!tiny.mask(&grid).present(0, 39));
}

#[test]
fn plane_chip_volume_matches_the_thickness_integral_and_fine_masks() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let wheel = pair.gear();
    let b = pair.face_width_m();
    let hh = wheel.tooth_height_m();
    // θ = 90°, d = tH is a tip loss: its volume fraction is ∫_{r_a − tH}^{r_a} s / ∫ s,
    // integrated here by the trapezoid rule on the wheel's thickness function.
    let integral = |a: f64, c: f64| {
        let n = 20_000;
        let step = (c - a) / f64::from(n);
        (0..=n)
            .map(|i| {
                let wgt = if i == 0 || i == n { 0.5 } else { 1.0 };
                wgt * wheel.half_thickness_at(a + step * f64::from(i)).unwrap()
            })
            .sum::<f64>()
            * step
    };
    let t = 0.3;
    let truth = integral(wheel.tip_radius_m - t * hh, wheel.tip_radius_m)
        / integral(wheel.root_radius_m, wheel.tip_radius_m);
    let v = PlaneChip::from_depth_m(90.0, t * hh).volume_fraction(wheel, b);
    assert!((v - truth).abs() < 1e-6, "{v} vs {truth}");
    // θ = 0 with d = 0.25 W removes a quarter of the volume exactly (constant axial section).
    let v = PlaneChip::from_depth_m(0.0, 0.25 * b).volume_fraction(wheel, b);
    assert!((v - 0.25).abs() < 1e-9, "{v}");
    // Fine masks converge to the integral.
    let grid = pair.tooth_grid(Member::Gear, 400, 400).unwrap();
    for angle in [15.0, 45.0, 74.0] {
        let c = PlaneChip::from_depth_m(angle, 0.4 * hh);
        let v = c.volume_fraction(wheel, b);
        let m = c.mask(&grid).removed_fraction(&grid, wheel);
        assert!(
            (v - m).abs() < 2e-3 * v.max(0.01),
            "{angle}°: {v} vs mask {m}"
        );
    }
}

#[test]
fn plane_chip_depth_for_a_volume_fraction_inverts_the_volume() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let (wheel, b) = (pair.gear(), pair.face_width_m());
    let ct2 = Chip {
        width_fraction: 0.2,
        height_fraction: 0.25,
    };
    let target = ct2.volume_fraction(wheel, b);
    // A thin tip region: less than the flank-area fraction ½ w h = 0.025.
    assert!(target > 0.0 && target < 0.025, "{target}");
    for angle in [0.0, 15.0, 30.0, 45.0, 60.0, 74.0, 90.0] {
        let c = PlaneChip::for_volume_fraction(wheel, b, angle, target).unwrap();
        let v = c.volume_fraction(wheel, b);
        assert!((v - target).abs() < 1e-12, "{angle}°: {v} vs {target}");
        assert!(c.depth_mm > 0.0 && c.depth_m() < b + wheel.tooth_height_m());
    }
    // CT2 is itself a plane chip (at atan(wW / hH)): the inversion finds its depth again.
    let p = PlaneChip::from_chip(&ct2, b, wheel.tooth_height_m());
    let q = PlaneChip::for_volume_fraction(wheel, b, p.angle_deg, target).unwrap();
    assert!(
        (q.depth_mm - p.depth_mm).abs() < 1e-9,
        "{} vs {}",
        q.depth_mm,
        p.depth_mm
    );
    assert!(PlaneChip::for_volume_fraction(wheel, b, 30.0, 0.0).is_none());
    assert!(PlaneChip::for_volume_fraction(wheel, b, 91.0, 0.1).is_none());
}

#[test]
fn rectangle_removes_exactly_the_cells_of_its_ranges() {
    // Grid 20 × 40: slice centres (j + ½)/20, height centres (i + ½)/40. The range [0.25, 0.6)
    // holds slices 5..=11 (7 = 0.35·20) and [0.5, 0.9) heights 20..=35 (16 = 0.4·40).
    let grid = ToothGrid::new(Member::Pinion, 0.03, 0.05, 0.057, 20, 40).unwrap();
    let r = Rectangle {
        axial_start_fraction: 0.25,
        axial_end_fraction: 0.6,
        height_start_fraction: 0.5,
        height_end_fraction: 0.9,
    };
    let m = r.mask(&grid);
    assert_eq!(m.removed_cells(), 7 * 16);
    for j in 0..20 {
        for i in 0..40 {
            let inside = (5..=11).contains(&j) && (20..=35).contains(&i);
            assert_eq!(!m.present(j, i), inside, "({j},{i})");
        }
    }
    // Whole tooth = missing.
    let all = Rectangle {
        axial_start_fraction: 0.0,
        axial_end_fraction: 1.0,
        height_start_fraction: 0.0,
        height_end_fraction: 1.0,
    };
    assert!(all.mask(&grid).is_all_removed());
    // A box between cell centres still removes the cell holding its centre.
    let thin = Rectangle {
        axial_start_fraction: 0.51,
        axial_end_fraction: 0.52,
        height_start_fraction: 0.1,
        height_end_fraction: 0.11,
    };
    let m = thin.mask(&grid);
    assert_eq!(m.removed_cells(), 1);
    assert!(!m.present(10, 4));
}

#[test]
fn spall_removes_its_elliptical_patch_from_contact_only() {
    // A patch well inside the flank on a fine grid: cell count × cell area → π (aW)(hH) / 4.
    let (ns, nh) = (500, 500);
    let grid = ToothGrid::new(Member::Gear, 0.03, 0.05, 0.057, ns, nh).unwrap();
    let s = Spall {
        axial_centre_fraction: 0.5,
        height_centre_fraction: 0.6,
        axial_size_fraction: 0.3,
        height_size_fraction: 0.2,
    };
    let m = s.mask(&grid);
    let frac = m.removed_cells() as f64 / (ns * nh) as f64;
    let truth = std::f64::consts::PI * 0.3 * 0.2 / 4.0;
    assert!(
        (frac - truth).abs() < 2e-3 * truth + 4.0 / ns as f64 * 0.5,
        "{frac} vs {truth}"
    );
    // Nothing outside the bounding box, the centre removed, the tip corner intact.
    for j in 0..ns {
        for i in 0..nh {
            let z = (j as f64 + 0.5) / ns as f64;
            let x = (i as f64 + 0.5) / nh as f64;
            if (z - 0.5).abs() > 0.15 || (x - 0.6).abs() > 0.1 {
                assert!(m.present(j, i));
            }
        }
    }
    assert!(!m.present(250, 300) && m.present(0, nh - 1));
    // A spall smaller than a cell removes the one cell holding its centre.
    let g = ToothGrid::new(Member::Gear, 0.03, 0.05, 0.057, 10, 10).unwrap();
    let tiny = Spall {
        axial_size_fraction: 0.01,
        height_size_fraction: 0.01,
        axial_centre_fraction: 0.33,
        height_centre_fraction: 0.77,
    };
    let m = tiny.mask(&g);
    assert_eq!(m.removed_cells(), 1);
    assert!(!m.present(3, 7));
}

#[test]
fn new_shapes_load_from_toml_and_every_bad_value_is_listed() {
    let text = r#"
[[state]]
name = "P30"
damage = { kind = "plane_chip", angle_deg = 30.0, depth_mm = 1.2 }

[[state]]
name = "R"
member = "pinion"
tooth = 3
damage = { kind = "rectangle", axial_start_fraction = 0.0, axial_end_fraction = 0.2, height_start_fraction = 0.5, height_end_fraction = 1.0 }

[[state]]
name = "S"
damage = { kind = "spall", axial_centre_fraction = 0.5, height_centre_fraction = 0.6, axial_size_fraction = 0.2, height_size_fraction = 0.1 }
"#;
    let cat = FaultCatalogue::from_toml_str("user.toml", text).unwrap();
    assert_eq!(
        cat.get("P30").unwrap().damage(),
        Some(&DamageShape::PlaneChip(PlaneChip {
            angle_deg: 30.0,
            depth_mm: 1.2
        }))
    );
    let r = cat.get("R").unwrap();
    assert_eq!((r.member, r.tooth), (Member::Pinion, 3));
    assert_eq!(cat.get("S").unwrap().damage().unwrap().kind(), "spall");

    let bad = r#"
[[state]]
name = "P"
damage = { kind = "plane_chip", angle_deg = 95.0, depth_mm = -1.0 }

[[state]]
name = "R"
damage = { kind = "rectangle", axial_start_fraction = 0.6, axial_end_fraction = 0.2, height_start_fraction = 0.5, height_end_fraction = 1.5 }

[[state]]
name = "S"
damage = { kind = "spall", axial_centre_fraction = 1.2, height_centre_fraction = 0.6, axial_size_fraction = 0.0, height_size_fraction = 0.1 }
"#;
    match FaultCatalogue::from_toml_str("bad.toml", bad) {
        Err(GeomError::Catalogue { origin, problems }) => {
            assert_eq!(origin, "bad.toml");
            let s: Vec<String> = problems.iter().map(ToString::to_string).collect();
            for (key, state, line) in [
                ("state[0].damage.angle_deg", "\"P\"", 4),
                ("state[0].damage.depth_mm", "\"P\"", 4),
                ("state[1].damage.axial_end_fraction", "\"R\"", 8),
                ("state[1].damage.height_end_fraction", "\"R\"", 8),
                ("state[2].damage.axial_centre_fraction", "\"S\"", 12),
                ("state[2].damage.axial_size_fraction", "\"S\"", 12),
            ] {
                assert!(
                    s.iter().any(|p| p.starts_with(key)
                        && p.contains(state)
                        && p.contains(&format!("line {line}"))),
                    "{key}: {s:?}"
                );
            }
            assert_eq!(s.len(), 6, "{s:?}");
        }
        other => panic!("{other:?}"),
    }
    // An unknown key of a new shape is a parse error naming the key, the state and the line.
    let e = FaultCatalogue::from_toml_str(
        "u.toml",
        "[[state]]\nname = \"a\"\n\n[[state]]\nname = \"P\"\ndamage = { kind = \"plane_chip\", angle_deg = 30.0, depth = 1.0 }\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("u.toml")
            && e.contains("state[1] \"P\"")
            && e.contains("depth")
            && e.contains("line 6"),
        "{e}"
    );
}

#[test]
fn a_state_may_damage_several_teeth_of_either_wheel() {
    let text = r#"
[[state]]
name = "multi"
member = "gear"
tooth = [0, 12]
damage = { kind = "chip", width_fraction = 0.2, height_fraction = 0.25 }
damaged = [
  { member = "pinion", tooth = 5, damage = { kind = "missing" } },
  { tooth = [20], damage = { kind = "tip_loss", height_fraction = 0.3 } },
]
"#;
    let cat = FaultCatalogue::from_toml_str("m.toml", text).unwrap();
    let st = cat.get("multi").unwrap();
    let teeth = st.damaged_teeth();
    let chip = DamageShape::Chip(Chip {
        width_fraction: 0.2,
        height_fraction: 0.25,
    });
    assert_eq!(
        teeth,
        vec![
            DamagedTooth::new(Member::Gear, 0, chip),
            DamagedTooth::new(Member::Gear, 12, chip),
            DamagedTooth::new(
                Member::Pinion,
                5,
                DamageShape::Missing(gear_geom::Missing {})
            ),
            DamagedTooth::new(
                Member::Gear,
                20,
                DamageShape::TipLoss(TipLoss {
                    height_fraction: 0.3
                })
            ),
        ]
    );
    assert_eq!(
        (st.member, st.tooth, st.damage()),
        (Member::Gear, 0, Some(&chip))
    );
    let pair = GearPairParams::paper_rig().check().unwrap();
    cat.check_pair(&pair).unwrap();
    // Tooth 40 of the gear (35 teeth) and 18 of the pinion (18 teeth) do not exist.
    let far = text
        .replace("[0, 12]", "[0, 40]")
        .replace("tooth = 5", "tooth = 18");
    let e = FaultCatalogue::from_toml_str("m.toml", &far)
        .unwrap()
        .check_pair(&pair)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("tooth 40") && e.contains("tooth 18") && e.contains("\"multi\""),
        "{e}"
    );
    // Duplicates, empty lists and a list without damage are refused, all at once.
    let bad = r#"
[[state]]
name = "dup"
tooth = [3, 3]
damage = { kind = "missing" }
damaged = [ { tooth = [], damage = { kind = "missing" } } ]

[[state]]
name = "nodamage"
tooth = [1, 2]
"#;
    match FaultCatalogue::from_toml_str("d.toml", bad) {
        Err(GeomError::Catalogue { problems, .. }) => {
            let s: Vec<String> = problems.iter().map(ToString::to_string).collect();
            assert!(
                s.iter().any(|p| p.starts_with("state[0].tooth")
                    && p.contains("twice")
                    && p.contains("line 4")),
                "{s:?}"
            );
            assert!(
                s.iter()
                    .any(|p| p.starts_with("state[0].damaged[0].tooth") && p.contains("empty")),
                "{s:?}"
            );
            assert!(
                s.iter().any(|p| p.starts_with("state[1].tooth")
                    && p.contains("needs `damage`")
                    && p.contains("\"nodamage\"")),
                "{s:?}"
            );
            assert_eq!(s.len(), 3, "{s:?}");
        }
        other => panic!("{other:?}"),
    }
    // A negative tooth is a parse error naming the state.
    let e = FaultCatalogue::from_toml_str("n.toml", "[[state]]\nname = \"neg\"\ntooth = -1\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("state[0] \"neg\"") && e.contains("line 3"),
        "{e}"
    );
}

#[test]
fn content_hash_follows_the_values_not_the_layout() {
    let a = "[[state]]\nname = \"CT\"\ndamage = { kind = \"chip\", width_fraction = 0.1, height_fraction = 0.15 }\n";
    // Same values: comments, key order, spelling of numbers, explicit defaults.
    let b = "# my catalogue\n[[state]]\ndamage = { height_fraction = 1.5e-1, kind = \"chip\", width_fraction = 0.10 }\nmember = \"gear\"\ntooth = 0\nname = \"CT\"   # chip\n";
    let (ca, cb) = (
        FaultCatalogue::from_toml_str("a", a).unwrap(),
        FaultCatalogue::from_toml_str("b", b).unwrap(),
    );
    assert_eq!(ca.content_hash(), cb.content_hash());
    assert_eq!(ca.to_canonical_toml(), cb.to_canonical_toml());
    // Any value changes it.
    for changed in [
        a.replace("0.15", "0.16"),
        a.replace("\"CT\"", "\"CT1\""),
        a.replace("[[state]]\n", "[[state]]\ntooth = 1\n"),
        a.replace("[[state]]\n", "[[state]]\nmember = \"pinion\"\n"),
        a.replace("kind = \"chip\", width_fraction = 0.1, height_fraction = 0.15", "kind = \"breakage\", chip_width_fraction = 0.1, chip_height_fraction = 0.15, tip_loss_fraction = 0.1"),
    ] {
        let c = FaultCatalogue::from_toml_str("c", &changed).unwrap();
        assert_ne!(c.content_hash(), ca.content_hash(), "{changed}");
        assert_ne!(c.states()[0].content_hash(), ca.states()[0].content_hash(), "{changed}");
    }
    // A description changes the catalogue's hash but not the state's.
    let d = FaultCatalogue::from_toml_str(
        "d",
        &a.replace("[[state]]\n", "[[state]]\ndescription = \"x\"\n"),
    )
    .unwrap();
    assert_ne!(d.content_hash(), ca.content_hash());
    assert_eq!(d.states()[0].content_hash(), ca.states()[0].content_hash());
    // Canonical text reads back to the same catalogue, also for multi-tooth states and odd names.
    let cat = FaultCatalogue::embedded().unwrap();
    let back = FaultCatalogue::from_toml_str("canon", &cat.to_canonical_toml()).unwrap();
    assert_eq!(back.states(), cat.states());
    let odd = FaultState::with_teeth(
        "a \"quoted\"\\name\u{1}",
        vec![
            DamagedTooth::new(
                Member::Pinion,
                2,
                DamageShape::Spall(Spall {
                    axial_centre_fraction: 0.5,
                    height_centre_fraction: 0.5,
                    axial_size_fraction: 0.1,
                    height_size_fraction: 1e-7,
                }),
            ),
            DamagedTooth::new(
                Member::Gear,
                9,
                DamageShape::PlaneChip(PlaneChip {
                    angle_deg: 33.3,
                    depth_mm: 1.0 / 3.0,
                }),
            ),
        ],
    )
    .with_description("line\nbreak");
    let c = FaultCatalogue::from_states("odd", vec![odd.clone()]).unwrap();
    let back = FaultCatalogue::from_toml_str("odd", &c.to_canonical_toml()).unwrap();
    assert_eq!(back.states(), &[odd]);
    // The shipped catalogue's hash is pinned: it changes only when its content does (and then
    // every cached result must be recomputed, which is the point).
    assert_eq!(format!("{:016x}", cat.content_hash()), "217f0ea735d35917");
}

#[test]
fn the_chip_angle_sweep_catalogue_holds_ct2s_volume_at_every_angle() {
    // configs/faults-chip-angle.toml (written by the chip_angle_sweep example): CHIP15 … CHIP60
    // are plane chips at 15°, 30°, 45°, 60° whose thickness-weighted removed volume equals CT2's
    // on the paper rig's gear, to the rounding of depth_mm (1e-6 mm).
    let cat = FaultCatalogue::from_path(repo_file("../../configs/faults-chip-angle.toml")).unwrap();
    let pair = GearPairParams::paper_rig().check().unwrap();
    cat.check_pair(&pair).unwrap();
    let (wheel, b) = (pair.gear(), pair.face_width_m());
    let ct2 = match cat.get("CT2").unwrap().damage() {
        Some(DamageShape::Chip(c)) => c.volume_fraction(wheel, b),
        other => panic!("{other:?}"),
    };
    for a in [15.0, 30.0, 45.0, 60.0] {
        let st = cat.get(&format!("CHIP{a}")).unwrap();
        assert_eq!((st.member, st.tooth), (Member::Gear, 0));
        match st.damage() {
            Some(DamageShape::PlaneChip(c)) => {
                assert_eq!(c.angle_deg, a);
                let v = c.volume_fraction(wheel, b);
                assert!((v / ct2 - 1.0).abs() < 1e-6, "CHIP{a}: {v} vs CT2 {ct2}");
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn from_states_checks_like_a_file() {
    let chip = DamageShape::Chip(Chip {
        width_fraction: 0.2,
        height_fraction: 1.5,
    });
    let a = FaultState::new("A", Member::Gear, 0, Some(chip));
    let b = FaultState::new("a", Member::Pinion, 1, None);
    match FaultCatalogue::from_states("mine", vec![a, b]) {
        Err(GeomError::Catalogue { origin, problems }) => {
            assert_eq!(origin, "mine");
            let s: Vec<String> = problems.iter().map(ToString::to_string).collect();
            assert!(
                s.iter()
                    .any(|p| p.starts_with("state[0].damage.height_fraction")),
                "{s:?}"
            );
            assert!(
                s.iter()
                    .any(|p| p.starts_with("state[1].name") && p.contains("duplicate")),
                "{s:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    let ok =
        FaultCatalogue::from_states("mine", vec![FaultState::new("h", Member::Pinion, 3, None)])
            .unwrap();
    assert_eq!(
        (ok.states()[0].member, ok.states()[0].tooth),
        (Member::Pinion, 3)
    );
}

mod props {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// A deeper plane chip at the same angle removes at least the same cells (corner shapes
        /// nest) and at least the same volume; every shape removes at least one cell.
        #[test]
        fn plane_chips_nest_in_depth(angle in 0.0f64..=90.0, d1 in 0.001f64..20.0, dd in 0.0f64..10.0,
                                     ns in 1usize..80, nh in 1usize..80) {
            let grid = ToothGrid::new(Member::Gear, 0.03, 0.05, 0.05675, ns, nh).unwrap();
            let a = PlaneChip { angle_deg: angle, depth_mm: d1 };
            let b = PlaneChip { angle_deg: angle, depth_mm: d1 + dd };
            prop_assert!(b.mask(&grid).material_within(&a.mask(&grid)));
            prop_assert!(a.mask(&grid).removed_cells() >= 1);
            let (w, h) = (0.03, 0.00675);
            prop_assert!(b.flank_area_fraction(w, h) >= a.flank_area_fraction(w, h) - 1e-15);
        }

        #[test]
        fn rectangles_and_spalls_never_vanish(z0 in 0.0f64..0.99, dz in 0.001f64..1.0, x0 in 0.0f64..0.99,
                                              dx in 0.001f64..1.0, ns in 1usize..60, nh in 1usize..60) {
            let grid = ToothGrid::new(Member::Pinion, 0.03, 0.05, 0.057, ns, nh).unwrap();
            let r = Rectangle {
                axial_start_fraction: z0,
                axial_end_fraction: (z0 + dz).min(1.0),
                height_start_fraction: x0,
                height_end_fraction: (x0 + dx).min(1.0),
            };
            prop_assert!(DamageShape::Rectangle(r).check().is_empty());
            prop_assert!(r.mask(&grid).removed_cells() >= 1);
            let s = Spall {
                axial_centre_fraction: z0,
                height_centre_fraction: x0,
                axial_size_fraction: dz,
                height_size_fraction: dx,
            };
            prop_assert!(DamageShape::Spall(s).check().is_empty());
            prop_assert!(s.mask(&grid).removed_cells() >= 1);
        }
    }
}

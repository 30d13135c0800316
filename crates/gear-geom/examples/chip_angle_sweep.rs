//! Plane chips at several angles with the removed volume of CT2, on the gear of the paper's rig:
//! writes the catalogue `configs/faults-chip-angle.toml` to stdout and a table to stderr.
//!
//! Run with `cargo run -p gear-geom --example chip_angle_sweep > configs/faults-chip-angle.toml`
//! (optional arguments: the angles in degrees, default 15 30 45 60).

use gear_geom::{Chip, GearPairParams, Member, PlaneChip, ToothDamage};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let angles: Vec<f64> = {
        let a: Vec<f64> = std::env::args()
            .skip(1)
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()?;
        if a.is_empty() {
            vec![15.0, 30.0, 45.0, 60.0]
        } else {
            a
        }
    };
    let pair = GearPairParams::paper_rig().check()?;
    let gear = pair.gear();
    let (b, h) = (pair.face_width_m(), gear.tooth_height_m());
    let ct2 = Chip {
        width_fraction: 0.2,
        height_fraction: 0.25,
    };
    let target = ct2.volume_fraction(gear, b);
    let ct2_plane = PlaneChip::from_chip(&ct2, b, h);
    // The grid of configs/paper-helical.toml ([stiffness] slices = 60, mask_height_cells = 100).
    let grid = pair.tooth_grid(Member::Gear, 60, 100)?;
    eprintln!(
        "paper rig gear: W = {:.3} mm, H = {:.4} mm; CT2 = plane chip at {:.3}° with d = {:.4} mm",
        b * 1e3,
        h * 1e3,
        ct2_plane.angle_deg,
        ct2_plane.depth_mm
    );
    eprintln!(
        "{:>8} {:>9} {:>9} {:>9} {:>11} {:>11} {:>12}",
        "state", "angle/deg", "d/mm", "tip/mm", "face/mm", "volume", "mask 60x100"
    );
    let row = |name: &str, c: &PlaneChip| {
        let (s, co) = c.angle_deg.to_radians().sin_cos();
        let v = c.volume_fraction(gear, b);
        let m = c.mask(&grid).removed_fraction(&grid, gear);
        eprintln!(
            "{name:>8} {:>9.3} {:>9.4} {:>9.3} {:>11.3} {:>11.6} {:>12.6}",
            c.angle_deg,
            c.depth_mm,
            c.depth_mm / co,
            c.depth_mm / s,
            v,
            m
        );
    };
    row("CT2", &ct2_plane);
    println!(
        "# Plane chips on gear tooth 0 with the removed volume of CT2 (w = 0.2, h = 0.25), for a sweep of\n\
         # the chip angle at constant removed volume. Generated for the paper's rig (configs/paper-helical.toml:\n\
         # W = {:.1} mm, H = {:.4} mm) by `cargo run -p gear-geom --example chip_angle_sweep`; the depths\n\
         # only hold that volume on this geometry. Removed volume fraction (thickness-weighted) of each\n\
         # state: {:.6} (CT2's). Schema: docs/faults.md.\n\
         #\n\
         # plane_chip: removed where z' cos θ + (H − x) sin θ < d, θ = angle_deg to the end face,\n\
         # d = depth_mm from the tip corner of the end face. CT2 itself is the plane chip at {:.2}°, d = {:.4} mm.\n",
        b * 1e3,
        h * 1e3,
        target,
        ct2_plane.angle_deg,
        ct2_plane.depth_mm
    );
    println!(
        "[[state]]\nname = \"healthy\"\ndescription = \"no damage\"\n\n[[state]]\nname = \"CT2\"\n\
         description = \"chipped tooth, w = 0.2, h = 0.25 (the reference volume)\"\n\
         damage = {{ kind = \"chip\", width_fraction = 0.2, height_fraction = 0.25 }}"
    );
    for a in angles {
        let c = PlaneChip::for_volume_fraction(gear, b, a, target)
            .ok_or_else(|| format!("angle {a}: must be in [0, 90]"))?;
        // Six decimals of a millimetre (1 nm): the volume then matches to ~1e-7 relative.
        let c = PlaneChip {
            depth_mm: (c.depth_mm * 1e6).round() / 1e6,
            ..c
        };
        let name = format!("CHIP{a}");
        row(&name, &c);
        println!(
            "\n[[state]]\nname = \"{name}\"\ndescription = \"plane chip at {a}° to the end face, CT2's volume\"\n\
             damage = {{ kind = \"plane_chip\", angle_deg = {:?}, depth_mm = {:?} }}",
            c.angle_deg, c.depth_mm
        );
    }
    Ok(())
}

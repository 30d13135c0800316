//! What each state of a fault catalogue does to the GMS of the paper's helical rig (no profile
//! errors): removed volume, the deepest GMS drop, how long the damage is in contact, the lost
//! contact length and the steepest GMS step at 200 points per mesh cycle.
//!
//! Run: `cargo run -p mesh-stiffness --example fault_gms [-- CATALOGUE.toml]` (default: the
//! shipped catalogue), e.g. with `configs/faults-chip-angle.toml` for the chip-angle sweep.

use gear_geom::{FaultCatalogue, GearPairParams, Member};
use mesh_stiffness::{StiffnessParams, TabulatedMesh};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cat = match std::env::args().nth(1) {
        Some(p) => FaultCatalogue::from_path(p)?,
        None => FaultCatalogue::embedded()?,
    };
    let pair = GearPairParams::paper_rig().check()?;
    cat.check_pair(&pair)?;
    let params = StiffnessParams {
        profile_errors: false,
        ..StiffnessParams::default()
    };
    let healthy = TabulatedMesh::healthy(&pair, &params)?;
    let per = 200usize;
    let cycles = pair.gear().teeth as usize;
    let s_of = |i: usize| (i as f64 + 0.5) / per as f64;
    let kh: Vec<f64> = (0..cycles * per)
        .map(|i| healthy.eval(s_of(i)).stiffness_n_per_m)
        .collect();
    let lh: Vec<f64> = (0..cycles * per)
        .map(|i| healthy.eval(s_of(i)).contact_length_m)
        .collect();
    let mean_h = kh.iter().sum::<f64>() / kh.len() as f64;
    println!(
        "catalogue {} on the paper rig, one gear revolution ({cycles} cycles × {per}); healthy mean GMS {mean_h:.4e} N/m",
        cat.origin()
    );
    println!(
        "{:>10} {:>9} {:>10} {:>10} {:>10} {:>12} {:>12}",
        "state", "volume", "mean ΔK/K", "max ΔK/K", "in contact", "lost L·s", "max |step|"
    );
    println!(
        "{:>10} {:>9} {:>10} {:>10} {:>10} {:>12} {:>12}",
        "", "(mask)", "(%)", "(%)", "(cycles)", "(mm·cycles)", "(% of K)"
    );
    let grid = pair.tooth_grid(Member::Gear, params.slices, params.mask_height_cells)?;
    for st in cat.states() {
        let m = TabulatedMesh::new(&pair, &params, st)?;
        let vol = match st.damage() {
            Some(_) if st.member == Member::Gear => {
                st.mask(&grid).removed_fraction(&grid, pair.gear())
            }
            _ => 0.0,
        };
        let (mut sum_d, mut max_d, mut n_in, mut lost, mut max_step) =
            (0.0, 0.0f64, 0, 0.0, 0.0f64);
        let mut prev: Option<f64> = None;
        for i in 0..cycles * per {
            let e = m.eval(s_of(i));
            let d = (kh[i] - e.stiffness_n_per_m) / kh[i];
            sum_d += d;
            max_d = max_d.max(d);
            if d > 1e-9 {
                n_in += 1;
            }
            lost += (lh[i] - e.contact_length_m) / per as f64;
            if let Some(p) = prev {
                max_step = max_step.max((d - p).abs());
            }
            prev = Some(d);
        }
        println!(
            "{:>10} {:>9.5} {:>10.4} {:>10.3} {:>10.3} {:>12.3} {:>12.4}",
            st.name,
            vol,
            100.0 * sum_d / (cycles * per) as f64,
            100.0 * max_d,
            n_in as f64 / per as f64,
            lost * 1e3,
            100.0 * max_step
        );
    }
    Ok(())
}

//! Mean, minimum and maximum GMS of the paper's helical rig for every catalogue state, and the
//! ISO 6336-1 estimate beside it.
//!
//! Run: `cargo run -p mesh-stiffness --example gms_states`

use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{MeshModel, StiffnessParams, TabulatedMesh, iso_estimate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let pair = GearPairParams::paper_rig().check()?;
    let params = StiffnessParams {
        profile_errors: false,
        pitch_errors: false,
        ..StiffnessParams::default()
    };
    let iso = iso_estimate(&pair)?;
    let cr = pair.contact_ratio();
    println!(
        "paper rig: ε_α {:.3}, ε_β {:.3}, ε_γ {:.3}; ISO 6336 c_γα·b = {:.3e} N/m",
        cr.transverse, cr.overlap, cr.total, iso.mean_mesh_stiffness_n_per_m
    );
    let z_gear = pair.gear().teeth as usize;
    for state in FaultCatalogue::embedded()?.states() {
        let mesh = TabulatedMesh::new(&pair, &params, state)?;
        // One gear revolution (z_gear mesh cycles), 200 points per cycle.
        let k: Vec<f64> = (0..z_gear * 200)
            .map(|i| mesh.stiffness(i as f64 / 200.0))
            .collect();
        let mean = k.iter().sum::<f64>() / k.len() as f64;
        let min = k.iter().copied().fold(f64::INFINITY, f64::min);
        let max = k.iter().copied().fold(0.0, f64::max);
        println!(
            "{:8} mean {mean:.4e}  min {min:.4e}  max {max:.4e} N/m",
            state.name
        );
    }
    Ok(())
}

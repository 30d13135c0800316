//! Simulates the paper's helical rig (18/35, β = 21.5°, 60 slices) at 45 rps, healthy and with
//! the BT3 fault, with the default modal integrator, and prints the run time and the first
//! gearmesh harmonics.
//!
//! `cargo run --release -p gear-dynamics --example helical_rig [seconds] [modal_step_s]`

use std::time::Instant;

use gear_dynamics::{DynamicsParams, Model, PairGeometry, RunInfo, SimulationParams, simulate};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{MeshModel, StiffnessParams, TabulatedMesh};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seconds: f64 = std::env::args().nth(1).map_or(Ok(1.0), |s| s.parse())?;
    let pair = GearPairParams::paper_rig().check()?;
    let geom = PairGeometry::from_pair(&pair)?;
    let stiffness = StiffnessParams::default();
    let catalogue = FaultCatalogue::embedded()?;
    let step: f64 = std::env::args()
        .nth(2)
        .map_or(Ok(SimulationParams::default().modal_step_s), |s| s.parse())?;
    let sim = SimulationParams {
        duration_s: seconds,
        modal_step_s: step,
        ..SimulationParams::default()
    };
    let fg = sim.speed_rps * f64::from(geom.teeth_pinion) / f64::from(geom.teeth_gear);
    for state in ["healthy", "BT3"] {
        let fault = catalogue.get(state).ok_or("unknown state")?;
        let mesh = TabulatedMesh::new(&pair, &stiffness, fault)?;
        let model = Model::new(&DynamicsParams::default(), geom, &mesh)?;
        // Cost of the mesh seam alone: the slice contacts, and the one-pass moments the modal
        // integrator evaluates once per step.
        let mut buf = Vec::new();
        let n = 200_000;
        let tc = Instant::now();
        let mut acc = 0usize;
        for i in 0..n {
            mesh.contacts(i as f64 * 0.001_37, &mut buf);
            acc += buf.len();
        }
        let contacts_ns = tc.elapsed().as_secs_f64() / n as f64 * 1e9;
        let tm = Instant::now();
        let mut k = 0.0;
        for i in 0..n {
            k += mesh.moments(i as f64 * 0.001_37).map_or(0.0, |m| m.k);
        }
        let moments_ns = tm.elapsed().as_secs_f64() / n as f64 * 1e9;
        // Range of the slice profile-error separations over one full error period.
        let (mut emin, mut emax) = (f64::INFINITY, f64::NEG_INFINITY);
        let period = mesh.period_cycles();
        for i in 0..(period * 64.0) as usize {
            mesh.contacts(i as f64 / 64.0, &mut buf);
            for c in &buf {
                emin = emin.min(c.error_m);
                emax = emax.max(c.error_m);
            }
        }
        println!(
            "  slice error separations over {period} cycles: {:.2} .. {:.2} µm; static mesh deflection {:.2} µm",
            emin * 1e6,
            emax * 1e6,
            model.nominal_mesh_force(sim.load_nm) / model.mesh_average.k0 * 1e6
        );
        println!(
            "  mesh.contacts: {contacts_ns:.0} ns per call, {:.1} slices in contact on average; \
             mesh.moments: {moments_ns:.0} ns (mean GMS {:.4e} N/m)",
            acc as f64 / n as f64,
            k / n as f64
        );
        let t0 = Instant::now();
        let info = RunInfo {
            state: state.to_string(),
            config_hash: String::new(),
        };
        let rec = simulate(&model, &mesh, &sim, &info)?;
        let wall = t0.elapsed().as_secs_f64();
        let total = sim.duration_s + sim.transient_s;
        println!(
            "{state}: {} samples, wall {wall:.3} s, realtime factor {:.2} (incl. {:.2} s transient), {:?}",
            rec.len(),
            total / wall,
            sim.transient_s,
            rec.meta.stats
        );
        let amps: Vec<String> = (1..=6)
            .map(|h| {
                format!(
                    "{:.3e}",
                    amplitude(&rec.vertical_g, rec.fs_hz, 35.0 * h as f64 * fg)
                )
            })
            .collect();
        println!("  GM harmonics 1..6 (g): {}", amps.join(" "));
    }
    Ok(())
}

/// Single-bin DFT amplitude at `f`.
fn amplitude(x: &[f64], fs: f64, f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let p = std::f64::consts::TAU * f * i as f64 / fs;
        re += v * p.cos();
        im -= v * p.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

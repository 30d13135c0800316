//! What the healthy vertical acceleration of the paper's helical rig is made of: the share of
//! its variance at the gearmesh harmonics, at the other gear-shaft orders, at the other
//! pinion-shaft orders, at the remaining lines of the common period, and the rest, for ideal
//! profiles, profile errors only, pitch errors only and both (the default), at 45 and 30 rps.
//!
//! The sample rate is 51 840 Hz, an integer number of samples per mesh period at both speeds
//! (64 at 45 rps, 96 at 30 rps), and the record is two common periods (630 mesh cycles each),
//! so each part is a plain time-domain synchronous average: mesh-period average → GM family;
//! gear-revolution average → gear orders; pinion-revolution average → pinion orders;
//! common-period average → every line of the pair. Orthogonality gives the shares.
//!
//! `cargo run --release -p gear-dynamics --example healthy_spectrum`

use gear_dynamics::{DynamicsParams, Model, PairGeometry, RunInfo, SimulationParams, simulate};
use gear_geom::GearPairParams;
use mesh_stiffness::{StiffnessParams, TabulatedMesh};

/// The periodic average of `x` with period `p` samples, repeated over the length of x.
fn periodic(x: &[f64], p: usize) -> Vec<f64> {
    let reps = x.len() / p;
    let mut avg = vec![0.0; p];
    for r in 0..reps {
        for (a, v) in avg.iter_mut().zip(&x[r * p..(r + 1) * p]) {
            *a += v;
        }
    }
    for a in avg.iter_mut() {
        *a /= reps as f64;
    }
    (0..reps * p).map(|i| avg[i % p]).collect()
}

fn var(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let pair = GearPairParams::paper_rig().check()?;
    let geom = PairGeometry::from_pair(&pair)?;
    let (zp, zg) = (18usize, 35usize);
    let fs = 51_840.0;
    println!(
        "speed  errors           RMS g    GM %   gear-ord %  pinion-ord %  other-lines %  rest %   top non-GM lines (order of pinion shaft: g)"
    );
    for speed in [45.0, 30.0] {
        let spm = (fs / (speed * zp as f64)).round() as usize; // samples per mesh period
        let common = zp * zg * spm / gcd(zp, zg);
        for (label, profile, pitch) in [
            ("ideal", false, false),
            ("profile only", true, false),
            ("pitch only", false, true),
            ("profile+pitch", true, true),
        ] {
            let stiffness = StiffnessParams {
                profile_errors: profile,
                pitch_errors: pitch,
                ..StiffnessParams::default()
            };
            let mesh = TabulatedMesh::healthy(&pair, &stiffness)?;
            let model = Model::new(&DynamicsParams::default(), geom, &mesh)?;
            let sim = SimulationParams {
                speed_rps: speed,
                sample_rate_hz: fs,
                duration_s: 2.0 * common as f64 / fs,
                transient_s: 0.25,
                ..SimulationParams::default()
            };
            let rec = simulate(&model, &mesh, &sim, &RunInfo::default())?;
            let x = &rec.vertical_g[..2 * common];
            let total = var(x);
            let gm = var(&periodic(x, spm));
            let gear = var(&periodic(x, zg * spm));
            let pinion = var(&periodic(x, zp * spm));
            let all = var(&periodic(x, common));
            let pct = |v: f64| 100.0 * v / total;
            // Largest lines of the pinion-order part outside the GM family (order k of the
            // pinion shaft, k not a multiple of zp), by a DFT over one pinion revolution.
            let pin = periodic(x, zp * spm);
            let period = &pin[..zp * spm];
            let mut lines: Vec<(usize, f64)> = (1..4 * zp)
                .filter(|k| k % zp != 0)
                .map(|k| {
                    let (mut re, mut im) = (0.0, 0.0);
                    for (i, v) in period.iter().enumerate() {
                        let a = std::f64::consts::TAU * (k * i) as f64 / period.len() as f64;
                        re += v * a.cos();
                        im += v * a.sin();
                    }
                    (k, 2.0 * re.hypot(im) / period.len() as f64)
                })
                .collect();
            lines.sort_by(|a, b| b.1.total_cmp(&a.1));
            let top: Vec<String> = lines
                .iter()
                .take(4)
                .map(|(k, a)| format!("{k}: {a:.3}"))
                .collect();
            println!(
                "{speed:>5}  {label:<15} {:>6.3}  {:>6.2}  {:>10.2}  {:>12.2}  {:>13.2}  {:>6.2}   {}",
                total.sqrt(),
                pct(gm),
                pct(gear - gm),
                pct(pinion - gm),
                pct(all - gear - pinion + gm),
                pct(total - all),
                top.join(", ")
            );
        }
    }
    Ok(())
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

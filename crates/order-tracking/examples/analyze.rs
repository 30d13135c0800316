//! Order tracking end to end.
//!
//! `cargo run -p order-tracking --example analyze` analyses a synthetic record: a 35-tooth gear
//! on a shaft sweeping from 20 to 30 rev/s, a local tooth fault (a short burst once per
//! revolution), broadband noise and a raw 1-per-rev tachometer. With arguments,
//! `… --example analyze -- RIG.toml FILE [SHAFT]` analyses a real file instead, e.g.
//! `configs/phm09-helical.toml phm09/helical2_30hz_High_1.zip idler` (PHM09 challenge data).

use std::f64::consts::PI;
use std::path::PathBuf;

use order_tracking::io::{Channel, Measurement};
use order_tracking::{AnalysisOptions, Rig, analyze, read_measurement};

const RIG: &str = r#"
sample_rate_hz = 20000.0
[channels]
acc = 0
tach = 1
[tach]
channel = "tach"
pulses_per_rev = 1
shaft = "pinion"
[shafts.pinion]
ratio_to_tach = 1.0
gear_teeth = [35]
"#;

fn synthetic() -> Measurement {
    let fs = 20_000.0;
    let t_end = 8.0;
    // φ(t) = 20 t + 10 t² / (2 t_end): speed 20 → 30 rev/s
    let phi = |t: f64| 20.0 * t + 5.0 * t * t / t_end;
    let mut seed = 7u64;
    let (mut acc, mut tach) = (Vec::new(), Vec::new());
    for i in 0..(t_end * fs) as usize {
        let t = i as f64 / fs;
        let p = phi(t);
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let noise = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0;
        // the fault: a burst at 200 orders, Gaussian in angle around φ = 0.3 rev
        let d = (p.fract() - 0.3) / 0.005;
        let burst = 0.4 * (-0.5 * d * d).exp() * (2.0 * PI * 200.0 * p).cos();
        acc.push((2.0 * PI * 35.0 * p).cos() + 0.3 * (2.0 * PI * 70.0 * p).cos() + burst + noise);
        tach.push(if p.fract() < 0.2 { 5.0 } else { 0.0 });
    }
    Measurement {
        source: PathBuf::from("synthetic"),
        fs_hz: fs,
        channels: vec![
            Channel {
                name: "acc".into(),
                data: acc,
            },
            Channel {
                name: "tach".into(),
                data: tach,
            },
        ],
        pulse_times_s: None,
        notes: Vec::new(),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (rig, m, shaft) = if args.len() >= 2 {
        let rig = Rig::load(&args[0])?;
        let m = read_measurement(&args[1], &rig)?;
        (rig, m, args.get(2).cloned())
    } else {
        (
            Rig::from_toml_str("example-rig.toml".as_ref(), RIG)?,
            synthetic(),
            None,
        )
    };
    let opts = AnalysisOptions {
        shaft,
        revs_per_block: Some(20),
        ..AnalysisOptions::default()
    };
    let a = analyze(&m, &rig, &opts)?;
    println!(
        "{}: shaft '{}' at {:.3} Hz ({:.3}..{:.3}), {} revolutions, {} blocks, {} samples/rev",
        a.source.display(),
        a.shaft,
        a.speed_hz,
        a.speed_min_hz,
        a.speed_max_hz,
        a.revolutions,
        a.blocks.len(),
        a.samples_per_rev
    );
    let amp = a.overall.spectrum.amplitudes();
    let mut k: Vec<usize> = (1..amp.len()).collect();
    k.sort_by(|&i, &j| amp[j].total_cmp(&amp[i]));
    for &o in &k[..6] {
        println!("  order {o:4}: {:.4}", amp[o]);
    }
    let env = &a.overall.envelope;
    let (imax, emax) = env
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, v)| if *v > b.1 { (i, *v) } else { b });
    println!(
        "  difference-signal envelope peaks at {:.3} rev (value {emax:.3})",
        imax as f64 / env.len() as f64
    );
    Ok(())
}

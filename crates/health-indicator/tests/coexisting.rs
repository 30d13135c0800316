//! Coexisting faults, on constructed synchronous averages: a gear's exclusive orders rise
//! together with another shaft's low orders. The rule of `localise` must name the gear and
//! list the other anomaly beside it, call a lone shaft anomaly `other`, and stay quiet on a new
//! healthy file.
//!
//! The layout is the PHM09 helical gearbox's (independent reference: its tooth counts and
//! speed ratios): an input shaft with a 16-tooth pinion turning at 3× an idler shaft that
//! carries a 48-tooth and a 24-tooth gear. Input-synchronous content lands at idler orders
//! divisible by 3 (image period 3), and every input order is an idler image (period 1), so
//! the 24T owns the idler orders about its odd gearmesh harmonics that are not divisible by 3.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::f64::consts::PI;

use common::{add, gaussian, mesh};
use health_indicator::localise::shaft_order_features;
use health_indicator::{
    CalibrationMethod, FeatureParams, Features, FileRecords, GearRef, Kind, ShaftRecords,
    alarm_threshold, diagnose, fit_set, image_periods,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 1024;
const BLOCKS: usize = 8;

/// Sinusoids of amplitude `amp` at `orders` (random phases), one revolution of `N` samples.
fn tones(rng: &mut ChaCha8Rng, orders: &[usize], amp: f64) -> Vec<f64> {
    let ph: Vec<f64> = orders
        .iter()
        .map(|_| rng.random::<f64>() * 2.0 * PI)
        .collect();
    (0..N)
        .map(|j| {
            let p = 2.0 * PI * j as f64 / N as f64;
            orders
                .iter()
                .zip(&ph)
                .map(|(&k, f)| amp * (k as f64 * p + f).cos())
                .sum()
        })
        .collect()
}

/// Idler orders the 24T alone owns, away from the removed ±2 sidebands: `24·(2j+1) ± m`,
/// `m` ∈ {4, 5, 7, 8, 10, 11} (none divisible by 3), up to the SA's top order.
fn own_orders_24() -> Vec<usize> {
    let mut v = Vec::new();
    let mut c = 24;
    while c + 11 < N / 2 - 1 {
        for m in [4, 5, 7, 8, 10, 11] {
            v.push(c - m);
            v.push(c + m);
        }
        c += 48;
    }
    v
}

/// One file: per block an idler SA (48T and 24T mesh content, white noise, plus `own_amp`
/// at the 24T's own orders) and an input SA (16T mesh content with its shaft orders 1–7,
/// noise, plus `order1_amp` at input order 1: an unbalance).
fn file(name: &str, seed: u64, own_amp: f64, order1_amp: f64) -> FileRecords {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let own = own_orders_24();
    let idler_teeth = [48u32, 24];
    let (mut z48, mut z24, mut idl_orders) = (Vec::new(), Vec::new(), Vec::new());
    let (mut z16, mut in_orders) = (Vec::new(), Vec::new());
    let params = FeatureParams::default();
    for _ in 0..BLOCKS {
        let scale = 1.0 + 0.2 * (rng.random::<f64>() - 0.5);
        let m = add(
            &mesh(&mut rng, N, 48, scale),
            &mesh(&mut rng, N, 24, 0.7 * scale),
        );
        let mut sa = add(&m, &gaussian(&mut rng, N, 0.1));
        if own_amp > 0.0 {
            sa = add(&sa, &tones(&mut rng, &own, own_amp));
        }
        for (z, out) in [(48u32, &mut z48), (24, &mut z24)] {
            let g = GearRef::new("synthetic", "idler", &format!("z{z}"), z);
            out.push(Features::compute(&sa, &g, &idler_teeth, &params).unwrap());
        }
        idl_orders.push(shaft_order_features(&sa, "synthetic", "idler").unwrap());
        let scale = 1.0 + 0.2 * (rng.random::<f64>() - 0.5);
        let mut sa = add(&mesh(&mut rng, N, 16, scale), &gaussian(&mut rng, N, 0.1));
        if order1_amp > 0.0 {
            sa = add(&sa, &tones(&mut rng, &[1], order1_amp));
        }
        let g = GearRef::new("synthetic", "input", "z16", 16);
        z16.push(Features::compute(&sa, &g, &[16], &params).unwrap());
        in_orders.push(shaft_order_features(&sa, "synthetic", "input").unwrap());
    }
    FileRecords {
        file: name.into(),
        label: "default".into(),
        shafts: vec![
            ShaftRecords {
                shaft: "input".into(),
                speed_hz: 30.0,
                gears: vec![(16, z16)],
                orders: in_orders,
                image_periods: image_periods(3.0, &[1.0]),
            },
            ShaftRecords {
                shaft: "idler".into(),
                speed_hz: 10.0,
                gears: vec![(48, z48), (24, z24)],
                orders: idl_orders,
                image_periods: image_periods(1.0, &[3.0]),
            },
        ],
    }
}

#[test]
fn a_gear_fault_next_to_a_larger_shaft_fault_is_named_with_the_other_listed() {
    // Six healthy training recordings: the file calibration is leave-one-file-out.
    let train: Vec<FileRecords> = (0..6)
        .map(|k| file(&format!("healthy{k}"), 10 + k, 0.0, 0.0))
        .collect();
    let set = fit_set(&train, CalibrationMethod::LeaveOneOut).unwrap();
    let sigma = |d: &health_indicator::FileDiagnosis, shaft: &str, teeth: Option<u32>, hi: &str| {
        d.indicators
            .iter()
            .find(|i| {
                i.indicator.shaft == shaft && i.indicator.teeth == teeth && i.indicator.hi == hi
            })
            .map(|i| i.indicator.sigma)
            .unwrap()
    };
    let run = |name: &str, own_amp: f64, order1_amp: f64| {
        let d = diagnose(&set, &file(name, 99, own_amp, order1_amp)).unwrap();
        let g = sigma(&d, "idler", Some(24), "own");
        let o = sigma(&d, "input", None, "shaft_orders");
        println!(
            "{name}: {:?}, own24 {g:.1}σ, input orders {o:.1}σ",
            d.localisation
        );
        (d.localisation, g, o)
    };
    // A new healthy recording: no alarm, nothing listed.
    let (l, _, _) = run("healthy-new", 0.0, 0.0);
    assert_eq!((l.alarm, l.kind), (false, Kind::Healthy), "{l:?}");
    assert!(l.other_anomalies.is_empty());
    let t = l.threshold;
    // Six recordings; 9 alarm indicators (traditional and sensitive HIs of the three gears,
    // the 24T's own orders, the two shaft-order HIs): the Student-t bound.
    assert!((t - alarm_threshold(6, 9)).abs() < 1e-12, "{t}");
    // The 24T's own orders rise, and the input shaft's order 1 rises more (in σ): the old rule
    // (the gear must outweigh every other anomaly) called this `other`. The gear's excess over
    // the threshold is more than half the shaft's (ln(g/T) > ½·ln(o/T)): the gear is named,
    // and the shaft anomaly is listed beside it.
    let (l, g, o) = run("both", 0.04, 3.0);
    assert!(o > g && g > t, "input {o}σ, own {g}σ");
    assert!((g / t).ln() > 0.5 * (o / t).ln());
    assert_eq!(
        (l.kind, l.shaft.as_deref(), l.teeth),
        (Kind::Gear, Some("idler"), Some(24)),
        "{l:?}"
    );
    assert!(l.evidence_ratio > 0.0);
    assert_eq!(l.other_anomalies.len(), 1, "{l:?}");
    let a = &l.other_anomalies[0];
    assert_eq!(
        (a.shaft.as_str(), a.teeth, a.hi.as_str()),
        ("input", None, "shaft_orders")
    );
    assert!((a.sigma - o).abs() < 1e-9 * o);
    // A small rise of the own orders beside the same shaft anomaly (above the threshold, but
    // less than half its excess): not a fault of the gear; candidate kept, shaft listed.
    let (l, g, o) = run("weak", 0.012, 3.0);
    assert!(
        g > t && (g / t).ln() < 0.5 * (o / t).ln(),
        "own {g}σ, input {o}σ"
    );
    assert_eq!(
        (l.alarm, l.kind, l.teeth),
        (true, Kind::Other, None),
        "{l:?}"
    );
    assert_eq!(l.candidate, Some(("idler".to_string(), 24)));
    assert_eq!(l.other_anomalies.len(), 1);
    // The shaft anomaly alone: `other`, the idler's own orders quiet.
    let (l, g, _) = run("shaft", 0.0, 3.0);
    assert!(g < t);
    assert_eq!((l.alarm, l.kind), (true, Kind::Other), "{l:?}");
    assert_eq!(l.other_anomalies[0].shaft, "input");
    // The gear fault alone: named, nothing else listed.
    let (l, _, o) = run("gear", 0.04, 0.0);
    assert!(o < t);
    assert_eq!((l.kind, l.teeth), (Kind::Gear, Some(24)), "{l:?}");
    assert!(l.other_anomalies.is_empty(), "{l:?}");
}

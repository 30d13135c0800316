//! Alarms and localisation of one recording from its per-file indicators.
//!
//! Every indicator is a per-file σ (median of the file's blocks, file-calibrated, see
//! [`crate::calibrate`]). The rule, with no knowledge of the physics beyond which gears sit on
//! which shaft:
//!
//! 1. **Alarm** when the largest indicator of the file (traditional, sensitive and own-orders
//!    HI of every gear, shaft-order HI of every shaft) exceeds the threshold of
//!    [`alarm_threshold`]: a Student-t prediction bound for a new healthy recording, given the
//!    `F` healthy training recordings behind the file calibration, with a Bonferroni
//!    correction over the `K` indicators, so that a new healthy file alarms with probability
//!    at most [`FALSE_ALARM_RATE`] when the held-out values are normal. (Models without a file
//!    calibration, format version 1, use the fixed [`ALARM_SIGMA`].)
//! 2. **Gear evidence.** A gear that owns some orders is judged by its *own-orders* HI alone
//!    ([`crate::hi::OwnOrdersHi`]: segments about gearmesh harmonics no shaft-mate shares, and
//!    in them only orders where no other shaft's synchronous content lands; on the PHM09
//!    idler, the 24-tooth gear by the odd multiples of 24, orders not divisible by 3). A gear
//!    that owns no order (the idler's 48-tooth gear: every multiple of 48 is one of 24; the
//!    input pinion: every input order is an idler image, the idler turning at a third of its
//!    speed) is judged by its sensitive HI, but only when every own-orders HI of the rig stays
//!    below the threshold (shared orders that moved with another gear's own orders are that
//!    gear's). The candidate is the gear with the largest own-orders σ if that exceeds the
//!    threshold, else the gear without own orders with the largest sensitive σ.
//! 3. **Other evidence**: the own-orders HI of every other gear (a tooth fault puts its energy
//!    at its own gear's orders; a new build or a bearing fault moves the others too) and the
//!    shaft-order HI ([`ShaftOrdersHi`]) of every *other* shaft (unbalance, a bent or
//!    misaligned shaft live at that shaft's low orders). The candidate's own shaft's low
//!    orders are no evidence against it (a tooth impact is broadband and reaches them), and
//!    neither are its image orders: an impact once per revolution raises every order of its
//!    shaft, the images included.
//! 4. **Kind**: `healthy` without alarm; `gear` when the candidate's evidence exceeds the
//!    threshold and every other evidence (the gear is named); `other` otherwise (the anomaly
//!    does not sit where a fault of one gear puts it). The *evidence ratio*
//!    `ln(max(gear, 1) / max(other, 1))` (σ below 1 count as no evidence) is positive exactly
//!    when the gear is named above threshold; evaluations rank files by it.
//!
//! [`ShaftOrdersHi`]: crate::hi::ShaftOrdersHi

use order_tracking::OrderSpectrum;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::features::{FeatureParams, Features, GearRef};

/// The alarm threshold of a model without a file calibration (format version 1), in σ.
pub const ALARM_SIGMA: f64 = 5.0;

/// Probability that a new healthy recording alarms (on any of its indicators), fixed a priori.
pub const FALSE_ALARM_RATE: f64 = 0.05;

/// Alarm threshold in file σ for a file with `n_indicators` alarm indicators whose file
/// calibration rests on `n_files` healthy training recordings:
/// `√(1 + 1/F) · t_{F−1}(1 − α/K)`, the one-sided Student-t prediction bound of a new value
/// from `F` values (mean and spread estimated from them) at level `α/K`
/// ([`FALSE_ALARM_RATE`] shared by the `K` indicators, Bonferroni). The degrees of freedom
/// count recordings, not blocks or parts: parts of one file are no re-acquisition. Infinite
/// with fewer than 2 recordings (nothing bounds a new recording then).
pub fn alarm_threshold(n_files: usize, n_indicators: usize) -> f64 {
    if n_files < 2 {
        return f64::INFINITY;
    }
    let f = n_files as f64;
    let k = n_indicators.max(1) as f64;
    (1.0 + 1.0 / f).sqrt() * crate::stats::t_quantile(1.0 - FALSE_ALARM_RATE / k, f - 1.0)
}

/// Evidence ratio `ln(max(gear, 1) / max(other, 1))` of a candidate gear's σ against the
/// largest other evidence (σ below 1 are no evidence); `-∞` without a candidate.
pub fn evidence_ratio(gear_sigma: Option<f64>, other_sigma: f64) -> f64 {
    match gear_sigma {
        Some(g) => g.max(1.0).ln() - other_sigma.max(1.0).ln(),
        None => f64::NEG_INFINITY,
    }
}

/// Shaft orders `1..=SHAFT_ORDERS` in the shaft-order features.
pub const SHAFT_ORDERS: usize = 3;

/// Gear name of the shaft-order records.
pub const SHAFT_ORDERS_GEAR: &str = "shaft_orders";

/// The shaft-order features of one SA: amplitudes of orders `1..=SHAFT_ORDERS`, named
/// `ord.oKKK`. `shaft` names the record's shaft (its gear is [`SHAFT_ORDERS_GEAR`], 0 teeth).
pub fn shaft_order_features(sa: &[f64], rig: &str, shaft: &str) -> Result<Features> {
    let spec = OrderSpectrum::of(sa)?;
    let top = SHAFT_ORDERS.min(spec.max_order());
    let names = (1..=top).map(|k| format!("ord.o{k:03}")).collect();
    let values = (1..=top).map(|k| spec.amplitude(k)).collect();
    Features::from_parts(
        GearRef::new(rig, shaft, SHAFT_ORDERS_GEAR, 0),
        Vec::new(),
        FeatureParams::default(),
        sa.len(),
        names,
        values,
    )
}

/// One per-file indicator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Indicator {
    /// Shaft.
    pub shaft: String,
    /// Teeth of the gear (`None`: the shaft-order HI).
    pub teeth: Option<u32>,
    /// HI name (`sensitive`, `own`, `traditional`, `shaft_orders`).
    pub hi: String,
    /// File σ.
    pub sigma: f64,
}

/// What the localisation concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// No alarm.
    Healthy,
    /// A gear fault; the gear is named.
    Gear,
    /// An anomaly whose evidence is not where a gear fault puts it.
    Other,
}

impl Kind {
    /// `healthy`, `gear`, `other`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Healthy => "healthy",
            Self::Gear => "gear",
            Self::Other => "other",
        }
    }
}

/// The localisation of one file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Localisation {
    /// The file.
    pub file: String,
    /// Whether the largest indicator exceeds `threshold`.
    pub alarm: bool,
    /// The alarm threshold in file σ ([`alarm_threshold`], or [`ALARM_SIGMA`]).
    pub threshold: f64,
    /// Healthy, gear or other.
    pub kind: Kind,
    /// Shaft of the named gear (`kind = gear`).
    pub shaft: Option<String>,
    /// Teeth of the named gear (`kind = gear`).
    pub teeth: Option<u32>,
    /// The largest indicator of the file (the alarm statistic).
    pub sigma: f64,
    /// Evidence of the candidate gear (own-orders σ, or sensitive σ for a gear without own
    /// orders); `None` without a candidate.
    pub gear_sigma: Option<f64>,
    /// The candidate gear (shaft, teeth), named or not.
    pub candidate: Option<(String, u32)>,
    /// The largest other evidence.
    pub other_sigma: f64,
}

fn get(ind: &[Indicator], shaft: &str, teeth: Option<u32>, hi: &str) -> Option<f64> {
    ind.iter()
        .find(|i| i.shaft == shaft && i.teeth == teeth && i.hi == hi)
        .map(|i| i.sigma)
}

/// [`localise_at`] with the fixed threshold [`ALARM_SIGMA`].
pub fn localise(file: &str, ind: &[Indicator], shafts: &[(String, Vec<u32>)]) -> Localisation {
    localise_at(file, ind, shafts, ALARM_SIGMA)
}

/// Applies the rule of the module documentation to one file's indicators with the alarm
/// threshold `threshold` (file σ); `shafts` lists each shaft with the teeth of its gears.
pub fn localise_at(
    file: &str,
    ind: &[Indicator],
    shafts: &[(String, Vec<u32>)],
    threshold: f64,
) -> Localisation {
    let sigma = ind
        .iter()
        .filter(|i| i.hi != "images")
        .map(|i| i.sigma)
        .fold(f64::NEG_INFINITY, f64::max);
    let alarm = sigma > threshold;
    // Candidate among gears with own orders.
    let mut best_own: Option<(String, u32, f64)> = None;
    for (s, teeth) in shafts {
        for &z in teeth {
            if let Some(v) = get(ind, s, Some(z), "own") {
                if best_own.as_ref().is_none_or(|b| v > b.2) {
                    best_own = Some((s.clone(), z, v));
                }
            }
        }
    }
    let candidate = match best_own {
        Some(b) if b.2 > threshold => Some(b),
        _ => {
            // Every gear with own orders is quiet: a gear without own orders may carry it.
            let mut best: Option<(String, u32, f64)> = None;
            for (s, teeth) in shafts {
                for &z in teeth {
                    if get(ind, s, Some(z), "own").is_some() {
                        continue;
                    }
                    if let Some(v) = get(ind, s, Some(z), "sensitive") {
                        if best.as_ref().is_none_or(|b| v > b.2) {
                            best = Some((s.clone(), z, v));
                        }
                    }
                }
            }
            best.or(best_own)
        }
    };
    let other_sigma = ind
        .iter()
        .filter(|i| match (&candidate, i.teeth) {
            (Some((s, z, _)), Some(t)) => i.hi == "own" && !(&i.shaft == s && *z == t),
            (Some((s, _, _)), None) => i.hi == "shaft_orders" && &i.shaft != s,
            _ => false,
        })
        .map(|i| i.sigma)
        .fold(f64::NEG_INFINITY, f64::max);
    let named = candidate
        .as_ref()
        .filter(|c| alarm && c.2 > threshold && c.2 > other_sigma);
    let kind = match (alarm, named) {
        (false, _) => Kind::Healthy,
        (true, Some(_)) => Kind::Gear,
        (true, None) => Kind::Other,
    };
    Localisation {
        file: file.to_string(),
        alarm,
        threshold,
        kind,
        shaft: named.map(|c| c.0.clone()),
        teeth: named.map(|c| c.1),
        sigma,
        gear_sigma: candidate.as_ref().map(|c| c.2),
        candidate: candidate.map(|c| (c.0, c.1)),
        other_sigma,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ind(shaft: &str, teeth: Option<u32>, hi: &str, sigma: f64) -> Indicator {
        Indicator {
            shaft: shaft.into(),
            teeth,
            hi: hi.into(),
            sigma,
        }
    }

    fn shafts() -> Vec<(String, Vec<u32>)> {
        vec![
            ("input".into(), vec![16]),
            ("idler".into(), vec![48, 24]),
            ("output".into(), vec![40]),
        ]
    }

    /// Constructed indicator sets, one per branch of the rule (PHM09 layout: the input pinion
    /// and the idler's 48-tooth gear own no orders).
    #[test]
    fn the_rule_names_the_gear_whose_own_orders_moved_and_calls_other_shafts_evidence_other() {
        // `ord`: the input shaft's low orders (another shaft than the idler's); `idl`: the
        // idler's own.
        let base = |own24: f64, img24: f64, sens48: f64, ord: f64, idl: f64| {
            vec![
                ind("input", Some(16), "sensitive", 2.0),
                ind("input", None, "shaft_orders", ord),
                ind("idler", Some(48), "sensitive", sens48),
                ind("idler", Some(24), "sensitive", own24.max(sens48)),
                ind("idler", Some(24), "own", own24),
                ind("idler", Some(24), "images", img24),
                ind("idler", None, "shaft_orders", idl),
                ind("output", Some(40), "sensitive", 1.0),
                ind("output", Some(40), "own", 1.0),
                ind("output", None, "shaft_orders", 0.0),
            ]
        };
        let quiet = localise("a", &base(1.0, 1.0, 1.0, 1.0, 0.0), &shafts());
        assert_eq!((quiet.alarm, quiet.kind), (false, Kind::Healthy));
        assert_eq!(quiet.threshold, ALARM_SIGMA);
        // The image HI alone never raises the alarm.
        let img = localise("a", &base(1.0, 9.0, 1.0, 1.0, 0.0), &shafts());
        assert!(!img.alarm);
        let z24 = localise("b", &base(20.0, 5.0, 12.0, 1.0, 0.0), &shafts());
        assert_eq!(z24.kind, Kind::Gear);
        assert_eq!((z24.shaft.as_deref(), z24.teeth), (Some("idler"), Some(24)));
        // Image orders above the own ones do not argue against the gear (an impact raises
        // every order of its shaft), nor do its own shaft's low orders.
        let z24b = localise("b", &base(20.0, 40.0, 12.0, 1.0, 90.0), &shafts());
        assert_eq!(
            (z24b.kind, z24b.teeth, z24b.sigma),
            (Kind::Gear, Some(24), 90.0)
        );
        // Shared orders alone moved: the gear that owns none of its orders.
        let z48 = localise("c", &base(2.0, 2.0, 12.0, 1.0, 0.0), &shafts());
        assert_eq!((z48.kind, z48.teeth), (Kind::Gear, Some(48)));
        // Another shaft's low orders moved more than the idler's own: not a fault of one gear.
        let other = localise("d", &base(20.0, 4.0, 12.0, 60.0, 0.0), &shafts());
        assert_eq!(
            (other.alarm, other.kind, other.teeth),
            (true, Kind::Other, None)
        );
        assert_eq!(other.candidate, Some(("idler".to_string(), 24)));
        assert!(evidence_ratio(other.gear_sigma, other.other_sigma) < 0.0);
        assert!((evidence_ratio(z24.gear_sigma, z24.other_sigma) - 20f64.ln()).abs() < 1e-12);
        // A higher threshold silences the same file.
        let hi = localise_at("b", &base(20.0, 5.0, 12.0, 1.0, 0.0), &shafts(), 25.0);
        assert_eq!(
            (hi.alarm, hi.kind, hi.threshold),
            (false, Kind::Healthy, 25.0)
        );
    }

    #[test]
    fn the_alarm_threshold_is_the_bonferroni_t_prediction_bound() {
        // Independent reference: with F = 2 recordings, ν = 1 (Cauchy), whose quantile is
        // tan(π(p − ½)) in closed form; K = 10 indicators at α = 0.05 → p = 0.995.
        let want = 1.5f64.sqrt() * (std::f64::consts::PI * (0.995 - 0.5)).tan();
        assert!((alarm_threshold(2, 10) - want).abs() < 1e-6 * want);
        // F = 4, K = 1: √1.25 · t(0.95; 3) = √1.25 · 2.353363 (t table).
        assert!((alarm_threshold(4, 1) - 1.25f64.sqrt() * 2.353_363).abs() < 1e-5);
        // More recordings lower it towards the normal bound; one recording bounds nothing.
        assert!(alarm_threshold(30, 10) < alarm_threshold(4, 10));
        assert!(alarm_threshold(1, 10).is_infinite());
    }
}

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
//!    idler, the 24-tooth gear by the odd multiples of 24, orders not divisible by 3), against
//!    its own healthy calibration. The candidate is the gear with the largest own-orders σ. A
//!    gear that owns no order (the idler's 48-tooth gear: every multiple of 48 is one of 24;
//!    the input pinion: every input order is an idler image) is never named: nothing tells it
//!    from its shaft-mates and the other shafts. Only when no gear of the file has an
//!    own-orders HI (a version-1 model) is the candidate the gear with the largest sensitive σ.
//! 3. **Other anomalies**: the own-orders HI of every other gear (a tooth fault puts its
//!    energy at its own gear's orders; a new build or a bearing fault moves the others too)
//!    and the shaft-order HI ([`ShaftOrdersHi`]) of every *other* shaft (unbalance, a bent or
//!    misaligned shaft live at that shaft's low orders). The candidate's own shaft's low
//!    orders are no evidence against it (a tooth impact is broadband and reaches them), and
//!    neither are its image orders: an impact once per revolution raises every order of its
//!    shaft, the images included. Those above the threshold are listed
//!    ([`Localisation::other_anomalies`]) whatever the kind.
//! 4. **Coexisting faults.** With `g` the candidate's σ, `o` the largest other evidence and
//!    `T` the threshold, the *evidence ratio*
//!    `e = ln(max(g, 1)/T) − β·max(0, ln(max(o, 1)/T))`, `β` = [`COEXISTING_WEIGHT`] = ½:
//!    the gear's excess over the threshold (in log σ) must exceed half the excess of the
//!    largest other anomaly. Evidence below the threshold is no anomaly and never counts
//!    against the gear; `β = 1` would let any larger anomaly elsewhere silence the gear (a
//!    gear fault next to a bent shaft is then `other`), `β = 0` would name the gear whatever
//!    moved elsewhere (a rebuild that moves the gear's own orders a little next to a large
//!    shaft fault is then `gear`).
//! 5. **Kind**: `healthy` without alarm; `gear` when `e > 0` (the gear is named, the other
//!    anomalies listed beside it); `other` otherwise (the anomaly does not sit where a fault
//!    of one gear puts it). Evaluations rank files by `e`.
//! 6. **Recordings with several sensors** ([`localise_recording`]): one verdict per file, the
//!    alarm where an indicator exceeds the threshold on every sensor, the gear named by the
//!    sensor with the largest evidence ratio at β = [`RECORDING_COEXISTING_WEIGHT`] = 1.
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

/// Weight `β` of another anomaly's excess over the threshold against a gear's
/// ([`evidence_ratio`]): ½, the middle on the log scale between "any larger anomaly elsewhere
/// silences the gear" (1) and "anomalies elsewhere are ignored" (0). Not fixed a priori: it
/// was chosen among 0, ¼, ½, ¾ and 1 on the PHM09 study (`docs/phm09-study.md`).
pub const COEXISTING_WEIGHT: f64 = 0.5;

/// Evidence ratio of a candidate gear's σ `g` against the largest other evidence `o` at the
/// alarm threshold `T`: `ln(max(g, 1)/T) − β·max(0, ln(max(o, 1)/T))` with
/// `β` = [`COEXISTING_WEIGHT`] (σ below 1 are no evidence, other evidence below `T` no
/// anomaly). Positive exactly when the gear is named: `g > T` and, where `o > T`,
/// `g > T·(o/T)^β`. `-∞` without a candidate or with an infinite threshold.
pub fn evidence_ratio(gear_sigma: Option<f64>, other_sigma: f64, threshold: f64) -> f64 {
    evidence_ratio_with(gear_sigma, other_sigma, threshold, COEXISTING_WEIGHT)
}

/// [`evidence_ratio`] with the weight `beta` of the other anomaly's excess.
pub fn evidence_ratio_with(
    gear_sigma: Option<f64>,
    other_sigma: f64,
    threshold: f64,
    beta: f64,
) -> f64 {
    match gear_sigma {
        Some(g) if threshold.is_finite() && threshold > 0.0 => {
            let t = threshold.ln();
            let other_excess = (other_sigma.max(1.0).ln() - t).max(0.0);
            g.max(1.0).ln() - t - beta * other_excess
        }
        _ => f64::NEG_INFINITY,
    }
}

/// Weight `β` of another anomaly's excess in the *recording* rule ([`localise_recording`]):
/// 1, the gear must be the largest anomaly of the sensor that names it. With one sensor per
/// verdict, a gear fault beside a larger fault near that sensor (PHM09: the input shaft next
/// to the input-side accelerometer) is silenced by β = 1, which is why the per-channel rule
/// takes [`COEXISTING_WEIGHT`] = ½; with several sensors of one recording the gear is judged
/// in the sensor where it stands out, and the strict limit is affordable. Not fixed a priori:
/// chosen among 0, ¼, ½, ¾ and 1 on the PHM09 study (`docs/phm09-study.md`).
pub const RECORDING_COEXISTING_WEIGHT: f64 = 1.0;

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
    /// Evidence of the candidate gear (its own-orders σ; the sensitive σ only when no gear of
    /// the file has an own-orders HI); `None` without a candidate.
    pub gear_sigma: Option<f64>,
    /// The candidate gear (shaft, teeth), named or not.
    pub candidate: Option<(String, u32)>,
    /// The largest other evidence.
    pub other_sigma: f64,
    /// The evidence ratio ([`evidence_ratio`]): positive exactly when the gear is named.
    #[serde(default = "neg_infinity")]
    pub evidence_ratio: f64,
    /// Every other evidence above the threshold (other gears' own-orders HIs, other shafts'
    /// shaft-order HIs), largest first: the anomalies that coexist with a named gear, or make
    /// up an `other`.
    #[serde(default)]
    pub other_anomalies: Vec<Indicator>,
}

fn neg_infinity() -> f64 {
    f64::NEG_INFINITY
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
    localise_with(file, ind, shafts, threshold, COEXISTING_WEIGHT)
}

/// [`localise_at`] with the weight `beta` of a coexisting anomaly ([`evidence_ratio_with`]).
pub fn localise_with(
    file: &str,
    ind: &[Indicator],
    shafts: &[(String, Vec<u32>)],
    threshold: f64,
    beta: f64,
) -> Localisation {
    let sigma = ind
        .iter()
        .filter(|i| i.hi != "images")
        .map(|i| i.sigma)
        .fold(f64::NEG_INFINITY, f64::max);
    let alarm = sigma > threshold;
    // The candidate: the gear with the largest own-orders σ; only when no gear has an
    // own-orders HI (a version-1 model), the gear with the largest sensitive σ.
    let largest = |hi: &str| {
        let mut best: Option<(String, u32, f64)> = None;
        for (s, teeth) in shafts {
            for &z in teeth {
                if let Some(v) = get(ind, s, Some(z), hi) {
                    if best.as_ref().is_none_or(|b| v > b.2) {
                        best = Some((s.clone(), z, v));
                    }
                }
            }
        }
        best
    };
    let candidate = largest("own").or_else(|| largest("sensitive"));
    let mut others: Vec<&Indicator> = ind
        .iter()
        .filter(|i| match (&candidate, i.teeth) {
            (Some((s, z, _)), Some(t)) => i.hi == "own" && !(&i.shaft == s && *z == t),
            (Some((s, _, _)), None) => i.hi == "shaft_orders" && &i.shaft != s,
            _ => false,
        })
        .collect();
    let other_sigma = others
        .iter()
        .map(|i| i.sigma)
        .fold(f64::NEG_INFINITY, f64::max);
    let gear_sigma = candidate.as_ref().map(|c| c.2);
    let evidence = evidence_ratio_with(gear_sigma, other_sigma, threshold, beta);
    others.retain(|i| i.sigma > threshold);
    others.sort_by(|a, b| b.sigma.total_cmp(&a.sigma));
    let named = candidate.as_ref().filter(|_| alarm && evidence > 0.0);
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
        gear_sigma,
        candidate: candidate.map(|c| (c.0, c.1)),
        other_sigma,
        evidence_ratio: evidence,
        other_anomalies: others.into_iter().cloned().collect(),
    }
}

/// The localisation of one channel of a recording, under the recording's threshold and
/// [`RECORDING_COEXISTING_WEIGHT`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelLocalisation {
    /// The channel (sensor).
    pub channel: String,
    /// Its localisation.
    pub localisation: Localisation,
}

/// One verdict per recording from several sensors ([`localise_recording`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingLocalisation {
    /// The verdict: `alarm` and `sigma` from [`recording_alarm_statistic`] (an indicator
    /// above the threshold on every channel), `threshold` the
    /// recording's; the candidate, the evidence and the other anomalies those of the deciding
    /// channel.
    #[serde(flatten)]
    pub verdict: Localisation,
    /// The deciding channel: the one with the largest evidence ratio (`None` without one).
    pub channel: Option<String>,
    /// Every channel under the recording's threshold and weight.
    pub channels: Vec<ChannelLocalisation>,
}

/// One verdict for a recording from the indicators of each of its sensors (`channels`: name
/// and indicators, each channel's σ in its own calibration), at the alarm threshold
/// `threshold` of one channel ([`alarm_threshold`] with `K` the alarm indicators of one
/// channel, see below).
///
/// 1. **Alarm** when some alarm indicator (same shaft, gear and HI) exceeds `threshold` on
///    *every* channel: the alarm statistic (`sigma`) is the largest over the indicators of
///    their smallest σ over the channels. A new healthy recording exceeds `T` on every sensor
///    with at most the probability that it does on any one of them, whatever the dependence
///    between the sensors, so one channel's Bonferroni bound keeps the false-alarm rate
///    [`FALSE_ALARM_RATE`] per recording without counting the channels. A change of the
///    machine reaches every sensor on its casing; an excursion of one sensor alone (its
///    mounting, its cable) does not alarm. With one channel this is the per-channel alarm.
/// 2. Each channel is localised on its own ([`localise_with`], `threshold`,
///    [`RECORDING_COEXISTING_WEIGHT`]): its candidate gear against the other anomalies *that
///    sensor* sees. A σ is comparable only within one sensor's calibration, and a fault
///    close to one sensor dominates it.
/// 3. The **deciding channel** is the one with the largest evidence ratio: the gear is named
///    when the recording alarms and some sensor sees its own orders as the largest anomaly
///    (β = 1); `other` when none does. The recording's evidence ratio is that largest one
///    (what evaluations rank).
///
/// An indicator missing from a channel does not enter the alarm statistic. With one channel
/// this is [`localise_with`] at [`RECORDING_COEXISTING_WEIGHT`]. An empty `channels` gives a
/// healthy verdict without a candidate.
pub fn localise_recording(
    file: &str,
    channels: &[(String, Vec<Indicator>)],
    shafts: &[(String, Vec<u32>)],
    threshold: f64,
) -> RecordingLocalisation {
    let per: Vec<ChannelLocalisation> = channels
        .iter()
        .map(|(c, ind)| ChannelLocalisation {
            channel: c.clone(),
            localisation: localise_with(file, ind, shafts, threshold, RECORDING_COEXISTING_WEIGHT),
        })
        .collect();
    let sigma = recording_alarm_statistic(channels);
    let alarm = sigma > threshold;
    let best = per
        .iter()
        .filter(|c| c.localisation.candidate.is_some())
        .max_by(|a, b| {
            a.localisation
                .evidence_ratio
                .total_cmp(&b.localisation.evidence_ratio)
        });
    let mut verdict = match best {
        Some(c) => c.localisation.clone(),
        None => Localisation {
            file: file.to_string(),
            alarm,
            threshold,
            kind: Kind::Healthy,
            shaft: None,
            teeth: None,
            sigma,
            gear_sigma: None,
            candidate: None,
            other_sigma: f64::NEG_INFINITY,
            evidence_ratio: f64::NEG_INFINITY,
            other_anomalies: Vec::new(),
        },
    };
    verdict.alarm = alarm;
    verdict.sigma = sigma;
    let named = alarm && verdict.candidate.is_some() && verdict.evidence_ratio > 0.0;
    verdict.kind = match (alarm, named) {
        (false, _) => Kind::Healthy,
        (true, true) => Kind::Gear,
        (true, false) => Kind::Other,
    };
    if named {
        let (s, z) = verdict.candidate.clone().unzip();
        verdict.shaft = s;
        verdict.teeth = z;
    } else {
        verdict.shaft = None;
        verdict.teeth = None;
    }
    RecordingLocalisation {
        verdict,
        channel: best.map(|c| c.channel.clone()),
        channels: per,
    }
}

/// The alarm statistic of a recording ([`localise_recording`]): over the alarm indicators
/// (every HI but `images`) present in every channel, the largest of their smallest σ over the
/// channels; `-∞` without channels or common indicators.
pub fn recording_alarm_statistic(channels: &[(String, Vec<Indicator>)]) -> f64 {
    let Some((_, first)) = channels.first() else {
        return f64::NEG_INFINITY;
    };
    first
        .iter()
        .filter(|i| i.hi != "images")
        .filter_map(|i| {
            channels
                .iter()
                .map(|(_, ind)| get(ind, &i.shaft, i.teeth, &i.hi))
                .try_fold(f64::INFINITY, |m, v| v.map(|v| m.min(v)))
        })
        .fold(f64::NEG_INFINITY, f64::max)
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
    /// and the idler's 48-tooth gear own no orders). Independent reference: the rule's
    /// inequalities worked by hand at T = 5 (`ALARM_SIGMA`), β = ½.
    #[test]
    fn the_rule_names_the_gear_whose_own_orders_moved_and_lists_coexisting_anomalies() {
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
        assert!(quiet.other_anomalies.is_empty());
        // The image HI alone never raises the alarm.
        let img = localise("a", &base(1.0, 9.0, 1.0, 1.0, 0.0), &shafts());
        assert!(!img.alarm);
        let z24 = localise("b", &base(20.0, 5.0, 12.0, 1.0, 0.0), &shafts());
        assert_eq!(z24.kind, Kind::Gear);
        assert_eq!((z24.shaft.as_deref(), z24.teeth), (Some("idler"), Some(24)));
        // Other evidence below the threshold is no anomaly: e = ln(20/5).
        assert!((z24.evidence_ratio - 4f64.ln()).abs() < 1e-12);
        assert!(z24.other_anomalies.is_empty());
        // Image orders above the own ones do not argue against the gear (an impact raises
        // every order of its shaft), nor do its own shaft's low orders.
        let z24b = localise("b", &base(20.0, 40.0, 12.0, 1.0, 90.0), &shafts());
        assert_eq!(
            (z24b.kind, z24b.teeth, z24b.sigma),
            (Kind::Gear, Some(24), 90.0)
        );
        // Shared orders alone moved: a gear that owns none of its orders is not named (nothing
        // tells the 48T from the 24T there); the candidate stays the 24T, below threshold.
        let z48 = localise("c", &base(2.0, 2.0, 12.0, 1.0, 0.0), &shafts());
        assert_eq!((z48.alarm, z48.kind, z48.teeth), (true, Kind::Other, None));
        assert_eq!(z48.candidate, Some(("idler".to_string(), 24)));
        // Coexisting faults: another shaft's low orders moved three times as much as the
        // idler's own (60σ against 20σ), yet the gear's excess ln(20/5) = 1.39 exceeds half
        // the other's, ½·ln(60/5) = 1.24: the gear is named and the other anomaly listed.
        let both = localise("d", &base(20.0, 4.0, 12.0, 60.0, 0.0), &shafts());
        assert_eq!(
            (both.kind, both.shaft.as_deref(), both.teeth),
            (Kind::Gear, Some("idler"), Some(24))
        );
        assert!((both.evidence_ratio - (4f64.ln() - 0.5 * 12f64.ln())).abs() < 1e-12);
        assert_eq!(
            both.other_anomalies,
            vec![ind("input", None, "shaft_orders", 60.0)]
        );
        // A small move of the gear's own orders next to a large anomaly elsewhere (20σ against
        // 400σ: ln 4 < ½·ln 80) is not a fault of that gear.
        let other = localise("e", &base(20.0, 4.0, 12.0, 400.0, 0.0), &shafts());
        assert_eq!(
            (other.alarm, other.kind, other.teeth),
            (true, Kind::Other, None)
        );
        assert_eq!(other.candidate, Some(("idler".to_string(), 24)));
        assert!(other.evidence_ratio < 0.0);
        assert_eq!(other.other_anomalies.len(), 1);
        // A higher threshold silences the same file.
        let hi = localise_at("b", &base(20.0, 5.0, 12.0, 1.0, 0.0), &shafts(), 25.0);
        assert_eq!(
            (hi.alarm, hi.kind, hi.threshold),
            (false, Kind::Healthy, 25.0)
        );
        // Without own-orders HIs (a version-1 model) the largest sensitive σ is the candidate.
        let v1: Vec<Indicator> = base(1.0, 1.0, 30.0, 1.0, 0.0)
            .into_iter()
            .filter(|i| i.hi == "sensitive")
            .collect();
        let l = localise("f", &v1, &shafts());
        assert_eq!((l.kind, l.teeth), (Kind::Gear, Some(48)));
    }

    /// The recording rule on constructed two-sensor indicator sets. Independent reference:
    /// the inequalities worked by hand at T = 5, β = 1 per sensor.
    #[test]
    fn one_verdict_per_recording_names_the_gear_where_one_sensor_sees_it_dominate() {
        let chan = |own24: f64, own40: f64, ord_in: f64| {
            vec![
                ind("input", Some(16), "sensitive", 2.0),
                ind("input", None, "shaft_orders", ord_in),
                ind("idler", Some(48), "sensitive", 1.0),
                ind("idler", Some(24), "sensitive", own24),
                ind("idler", Some(24), "own", own24),
                ind("idler", None, "shaft_orders", 0.0),
                ind("output", Some(40), "sensitive", own40),
                ind("output", Some(40), "own", own40),
                ind("output", None, "shaft_orders", 0.0),
            ]
        };
        let rec = |a: Vec<Indicator>, b: Vec<Indicator>| {
            localise_recording(
                "r",
                &[("input_side".into(), a), ("output_side".into(), b)],
                &shafts(),
                ALARM_SIGMA,
            )
        };
        // A gear fault beside a shaft fault near the input sensor: there the shaft's orders
        // outweigh the gear (ln(72/5) < ln(240/5)); the output sensor sees the gear dominate
        // (600σ against 130σ): named, decided by the output side, σ the largest of both.
        let r = rec(chan(72.0, 1.0, 240.0), chan(600.0, 100.0, 130.0));
        assert_eq!(
            (r.verdict.kind, r.verdict.shaft.as_deref(), r.verdict.teeth),
            (Kind::Gear, Some("idler"), Some(24))
        );
        assert_eq!(r.channel.as_deref(), Some("output_side"));
        // The alarm statistic: the largest over the indicators of the smaller σ of the two
        // sensors: input shaft orders min(240, 130) = 130 (the 24T's own: min(72, 600) = 72).
        assert_eq!(r.verdict.sigma, 130.0);
        assert!((r.verdict.evidence_ratio - (120f64.ln() - 26f64.ln())).abs() < 1e-12);
        assert_eq!(r.channels.len(), 2);
        assert_eq!(r.channels[0].localisation.kind, Kind::Other);
        // A rebuild that moves the gear's own orders less than a shaft fault in *every*
        // sensor (20 < 110, 50 < 73) is `other`, though the per-channel rule (β = ½) names the
        // gear on the output side: ln(50/5) = 2.30 > ½·ln(73/5) = 1.34.
        let r = rec(chan(20.0, 1.0, 110.0), chan(50.0, 1.0, 73.0));
        assert_eq!((r.verdict.alarm, r.verdict.kind), (true, Kind::Other));
        assert_eq!(r.verdict.teeth, None);
        assert!(r.verdict.evidence_ratio < 0.0);
        let one = localise_at("r", &chan(50.0, 1.0, 73.0), &shafts(), ALARM_SIGMA);
        assert_eq!((one.kind, one.teeth), (Kind::Gear, Some(24)));
        // The alarm needs every sensor: 9σ of shaft orders on one sensor alone does not alarm
        // (the per-channel rule would), 6σ and 9σ on both does, as `other`.
        let r = rec(chan(1.0, 1.0, 1.0), chan(1.0, 1.0, 9.0));
        assert_eq!((r.verdict.alarm, r.verdict.kind), (false, Kind::Healthy));
        assert_eq!(r.verdict.sigma, 2.0);
        assert!(localise_at("r", &chan(1.0, 1.0, 9.0), &shafts(), ALARM_SIGMA).alarm);
        let r = rec(chan(1.0, 1.0, 6.0), chan(1.0, 1.0, 9.0));
        assert_eq!((r.verdict.alarm, r.verdict.kind), (true, Kind::Other));
        assert_eq!(r.verdict.sigma, 6.0);
        // One sensor: the per-channel rule at β = 1.
        let solo = localise_recording(
            "r",
            &[("input_side".into(), chan(20.0, 1.0, 60.0))],
            &shafts(),
            ALARM_SIGMA,
        );
        let direct = localise_with("r", &chan(20.0, 1.0, 60.0), &shafts(), ALARM_SIGMA, 1.0);
        assert_eq!(solo.verdict, direct);
        assert_eq!(solo.verdict.kind, Kind::Other);
        assert!(
            localise_recording("r", &[], &shafts(), ALARM_SIGMA)
                .channel
                .is_none()
        );
    }

    #[test]
    fn the_evidence_ratio_weighs_another_anomaly_by_half_its_excess() {
        // Closed forms of ln(max(g,1)/T) − ½·max(0, ln(max(o,1)/T)).
        let t = 7.0;
        assert!((evidence_ratio(Some(14.0), 3.0, t) - 2f64.ln()).abs() < 1e-12);
        assert!(
            (evidence_ratio(Some(14.0), 28.0, t) - (2f64.ln() - 0.5 * 4f64.ln())).abs() < 1e-12
        );
        // On the boundary g = T·(o/T)^½ it is zero: g = 14, o = 28 → T·√4 = 14.
        assert!(evidence_ratio(Some(14.0), 28.0, t).abs() < 1e-12);
        assert!(evidence_ratio(Some(0.2), 0.1, t) < 0.0);
        assert_eq!(evidence_ratio(None, 1.0, t), f64::NEG_INFINITY);
        assert_eq!(
            evidence_ratio(Some(1e3), 1.0, f64::INFINITY),
            f64::NEG_INFINITY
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

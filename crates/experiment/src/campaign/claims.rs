//! The source paper's checkable claims, each measured on one campaign run: what the paper
//! reports, the value this run gives (computed here from the run's own data, never typed in)
//! and whether it is reproduced under a stated criterion.
//!
//! Paper: O. Matania et al., localized tooth breakage in helical gears (multi-slice fault
//! modelling and a sensitive health indicator), Structural Health Monitoring, SAGE, 2025,
//! doi:10.1177/14759217251369337. Its statements are paraphrased in [`Claim::paper`].

use health_indicator::segment_signal;
use mesh_stiffness::TabulatedMesh;
use serde::Serialize;

use super::config::Resolved;
use super::evaluate::{Evaluation, Group, Row, StateData, median};
use crate::error::{Error, Result};

/// One claim of the paper against this run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short identifier (`single_pair_span`, …).
    pub id: String,
    /// What the paper says, in words.
    pub paper: String,
    /// What this run measured, in words with the numbers.
    pub measured: String,
    /// The headline number of `measured` (None when it could not be measured).
    pub value: Option<f64>,
    /// The criterion applied to decide `reproduced`.
    pub criterion: String,
    /// Reproduced (None: not checkable in this run, e.g. the speed or state is absent).
    pub reproduced: Option<bool>,
}

impl Claim {
    fn new(id: &str, paper: &str, criterion: &str) -> Self {
        Self {
            id: id.into(),
            paper: paper.into(),
            measured: "not measurable in this run".into(),
            value: None,
            criterion: criterion.into(),
            reproduced: None,
        }
    }

    fn set(mut self, measured: String, value: f64, reproduced: bool) -> Self {
        self.measured = measured;
        self.value = Some(value);
        self.reproduced = Some(reproduced);
        self
    }
}

/// The claims measured on the base variant (variant 0) of `ev`, whose campaign is `r`.
pub fn claims(r: &Resolved, ev: &Evaluation) -> Result<Vec<Claim>> {
    let mut out = mesh_claims(r)?;
    let group = |rps: f64| {
        ev.groups
            .iter()
            .find(|g| g.variant == 0 && (g.speed_rps - rps).abs() < 1e-9)
    };
    let g45 = group(45.0);
    let g30 = group(30.0);

    // Impulse size (difference-signal RMS) against fault size within each family.
    let mut c = Claim::new(
        "impulse_not_monotone",
        "the impulse caused by the fault does not grow monotonically with the fault size",
        "the mean difference-signal RMS decreases at least once along CT1…CT4 or BT1…BT6 at some speed",
    );
    let mut texts = Vec::new();
    let mut drops = 0usize;
    for g in ev.groups.iter().filter(|g| g.variant == 0) {
        for fam in ["CT", "BT"] {
            let seq = family(&g.rows, fam);
            if seq.len() < 2 {
                continue;
            }
            let d = seq.windows(2).filter(|w| w[1].1 < w[0].1).count();
            drops += d;
            texts.push(format!(
                "{} rps {fam}: {} ({d} decrease(s))",
                fmt(g.speed_rps),
                seq.iter()
                    .map(|(n, v)| format!("{n} {v:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
    }
    if !texts.is_empty() {
        c = c.set(
            format!("difference RMS, g: {}", texts.join("; ")),
            drops as f64,
            drops > 0,
        );
    }
    out.push(c);

    // Fault energy in sidebands, GM lines unaffected.
    let mut c = Claim::new(
        "energy_in_sidebands",
        "the fault adds energy at the sidebands; the gearmesh (GM) lines are unaffected",
        "median over faulty states and speeds of the GM lines' share of |Δ power| (faulty − healthy mean spectrum) < 10 %",
    );
    let mut shares = Vec::new();
    for g in ev.groups.iter().filter(|g| g.variant == 0) {
        shares.extend(gm_shares(g));
    }
    if !shares.is_empty() {
        let m = median(&shares);
        let max = shares.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        c = c.set(
            format!(
                "GM lines carry {:.1} % (median), {:.1} % (max) of the spectral power change over {} state×speed pairs",
                100.0 * m,
                100.0 * max,
                shares.len()
            ),
            m,
            m < 0.1,
        );
    }
    out.push(c);

    // GM6/GM7 segments carry the fault, GM3 stays near zero.
    let mut c = Claim::new(
        "segments_gm6_gm7",
        "the segment signals around GM6 and GM7 carry the fault while the GM3 segment stays near zero",
        "median over faulty states (first SA block) of max(GM6, GM7) segment RMS / healthy > 1.5 × that of GM3, and GM3's ratio < 1.5",
    );
    let mut parts = Vec::new();
    let mut ok_all = true;
    let mut headline = f64::NAN;
    for g in [g45, g30].into_iter().flatten() {
        if let Some((r3, r67)) = segment_ratios(g) {
            let ok = r67 > 1.5 * r3 && r3 < 1.5;
            ok_all &= ok;
            if headline.is_nan() {
                headline = r67 / r3;
            }
            parts.push(format!(
                "{} rps: GM3 ×{r3:.2}, max(GM6, GM7) ×{r67:.2} of healthy",
                fmt(g.speed_rps)
            ));
        }
    }
    if !parts.is_empty() {
        c = c.set(parts.join("; "), headline, ok_all);
    }
    out.push(c);

    // Kurtosis: low except a CT3/CT4 peak (30 rps).
    let mut c = Claim::new(
        "kurtosis_peak_ct3_ct4",
        "the difference-signal kurtosis stays low except for a peak at CT3/CT4 (30 rps; simulation and experiment, Fig. 8)",
        "the faulty state with the highest mean kurtosis at 30 rps is CT3 or CT4",
    );
    if let Some(g) = g30
        && let Some(top) = g
            .rows
            .iter()
            .filter(|x| x.state != "healthy")
            .max_by(|a, b| a.diff_kurtosis.total_cmp(&b.diff_kurtosis))
    {
        let healthy = g.rows.first().map_or(f64::NAN, |x| x.diff_kurtosis);
        let ct34: Vec<String> = g
            .rows
            .iter()
            .filter(|x| x.state == "CT3" || x.state == "CT4")
            .map(|x| format!("{} {:.2}", x.state, x.diff_kurtosis))
            .collect();
        let ct34 = if ct34.is_empty() {
            "CT3/CT4 not in this run".to_string()
        } else {
            ct34.join(", ")
        };
        c = c.set(
            format!(
                "highest: {} at {:.2}; {ct34} (healthy {:.2})",
                top.state, top.diff_kurtosis, healthy
            ),
            top.diff_kurtosis,
            top.state == "CT3" || top.state == "CT4",
        );
    }
    out.push(c);

    // HI claims per speed.
    for g in [g45, g30].into_iter().flatten() {
        out.extend(hi_claims(g));
    }
    Ok(out)
}

/// The HI claims of one speed group: the traditional HI poor on CT/BT1–BT3, the sensitive HI
/// above the paper's level on CT, the sensitive HI beating the traditional one everywhere.
fn hi_claims(g: &Group) -> Vec<Claim> {
    let mut out = Vec::new();
    let sp = fmt(g.speed_rps);
    let ct: Vec<&Row> = g
        .rows
        .iter()
        .filter(|x| x.state.starts_with("CT"))
        .collect();
    let bt13: Vec<&Row> = g
        .rows
        .iter()
        .filter(|x| matches!(x.state.as_str(), "BT1" | "BT2" | "BT3"))
        .collect();
    let mut c = Claim::new(
        &format!("traditional_poor_{sp}rps"),
        "the traditional HI struggles to detect most of the CT faults and performs poorly on BT1–BT3 (measured data, Fig. 11)",
        "traditional median HI < 3σ for most (more than half) of the CT states and for every BT1–BT3 state in the run",
    );
    if !(ct.is_empty() && bt13.is_empty()) {
        let list = |v: &[&Row]| {
            v.iter()
                .map(|x| format!("{} {:.1}σ", x.state, x.traditional.median_sigma))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let ct_weak = ct
            .iter()
            .filter(|x| x.traditional.median_sigma < 3.0)
            .count();
        let bt_weak = bt13
            .iter()
            .filter(|x| x.traditional.median_sigma < 3.0)
            .count();
        let ok = 2 * ct_weak > ct.len() && bt_weak == bt13.len();
        c = c.set(
            format!(
                "{sp} rps traditional median: {}; {}; below 3σ: {ct_weak} of {} CT, {bt_weak} of {} BT1–BT3",
                if ct.is_empty() { "no CT state".into() } else { list(&ct[..]) },
                if bt13.is_empty() { "no BT1–BT3 state".into() } else { list(&bt13[..]) },
                ct.len(),
                bt13.len()
            ),
            (ct_weak + bt_weak) as f64,
            ok,
        );
    }
    out.push(c);

    let target = if (g.speed_rps - 45.0).abs() < 1e-9 {
        10.0
    } else {
        100.0
    };
    let mut c = Claim::new(
        &format!("sensitive_ct_{sp}rps"),
        &format!(
            "the sensitive HI scores the CT states above {target:.0}σ at {sp} rps (measured data, Fig. 11)"
        ),
        &format!("the lowest sensitive median HI over CT states > {target:.0}σ"),
    );
    if !ct.is_empty() {
        let (lo, _) = span(ct.iter().map(|x| x.sensitive.median_sigma));
        c = c.set(
            format!(
                "{sp} rps sensitive median: {}",
                ct.iter()
                    .map(|x| format!("{} {:.1}σ", x.state, x.sensitive.median_sigma))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            lo,
            lo > target,
        );
    }
    out.push(c);

    let faulty: Vec<&Row> = g.rows.iter().filter(|x| x.state != "healthy").collect();
    let mut c = Claim::new(
        &format!("sensitive_beats_traditional_{sp}rps"),
        "the sensitive HI exceeds the traditional HI for every faulty state (measured data, Fig. 11)",
        "sensitive median σ > traditional median σ for every faulty state",
    );
    if !faulty.is_empty() {
        let losers: Vec<String> = faulty
            .iter()
            .filter(|x| x.sensitive.median_sigma <= x.traditional.median_sigma)
            .map(|x| {
                format!(
                    "{} {:.1} vs {:.1}σ",
                    x.state, x.sensitive.median_sigma, x.traditional.median_sigma
                )
            })
            .collect();
        let wins = faulty.len() - losers.len();
        let tail = if losers.is_empty() {
            String::new()
        } else {
            format!(" (not: {})", losers.join(", "))
        };
        c = c.set(
            format!("{sp} rps: {wins} of {} states{tail}", faulty.len()),
            wins as f64,
            losers.is_empty(),
        );
    }
    out.push(c);
    out
}

/// The run conditions the HI claims depend on, in words: the SA block length and the
/// manufacturing errors of the base variant (see `docs/detector.md`, "Block length and error
/// grade of the default campaign").
pub fn conditions(r: &Resolved) -> String {
    let c = &r.config.campaign;
    let blocks = match c.revs_per_block {
        Some(k) => format!("SA blocks of {k} gear revolution(s)"),
        None => "one SA per record".to_string(),
    };
    let Some(v) = r.variants.first() else {
        return blocks;
    };
    let st = &v.model.stiffness;
    let q = v.model.gear.din_quality;
    let errors = match (st.profile_errors, st.pitch_errors) {
        (true, true) => format!(
            "profile errors DIN {q}, pitch errors grade {}",
            st.pitch_grade.unwrap_or(q)
        ),
        (true, false) => format!("profile errors DIN {q}, no pitch errors"),
        (false, true) => format!(
            "ideal profiles, pitch errors grade {}",
            st.pitch_grade.unwrap_or(q)
        ),
        (false, false) => "ideal profiles, no pitch errors".to_string(),
    };
    let snr = v
        .model
        .simulation
        .snr_db
        .map_or("no measurement noise".to_string(), |d| {
            format!("SNR {d} dB")
        });
    format!(
        "{blocks}; {errors}; {snr}; {} s per record; channel {}",
        c.seconds_per_record, c.channel
    )
}

/// The claims about the healthy mesh (single-pair span, GMS vs contact line, GMS minimum).
fn mesh_claims(r: &Resolved) -> Result<Vec<Claim>> {
    let Some(v) = r.variants.first() else {
        return Ok(Vec::new());
    };
    let pair = v.model.gear.check()?;
    let loaded = v.loaded(&r.origin, &r.catalogue)?;
    let st = loaded
        .catalogue
        .get("healthy")
        .ok_or_else(|| Error::NotFound {
            what: "fault state".into(),
            name: "healthy".into(),
            hint: String::new(),
        })?;
    let mesh = TabulatedMesh::new(&pair, &v.model.stiffness, st)?;
    let eps = mesh.total_contact_ratio();

    // Single pair: how many mesh cycles pair 0 (engaging at s = 0) carries load.
    let step = 1e-3;
    let n_steps = ((eps + 2.0) / step) as usize;
    let loaded_steps = (0..n_steps)
        .filter(|&i| mesh.pair_stiffness(0, -0.5 + i as f64 * step) > 0.0)
        .count();
    let span_cycles = loaded_steps as f64 * step;
    let c1 = Claim::new(
        "single_pair_span",
        "one tooth pair is in contact over ε ≈ 2.63 mesh cycles",
        "the measured span is within 0.05 mesh cycles of 2.63",
    )
    .set(
        format!(
            "pair stiffness > 0 over {span_cycles:.3} mesh cycles (ε_γ of the geometry {eps:.3})"
        ),
        span_cycles,
        (span_cycles - 2.63).abs() < 0.05,
    );

    // GMS against the contact-line length over one mesh cycle.
    let n = 512;
    let states: Vec<_> = (0..n).map(|i| mesh.eval(i as f64 / n as f64)).collect();
    let k: Vec<f64> = states.iter().map(|s| s.stiffness_n_per_m).collect();
    let l: Vec<f64> = states.iter().map(|s| s.contact_length_m).collect();
    let rr = pearson(&k, &l);
    let c2 = Claim::new(
        "gms_follows_contact_line",
        "the GMS follows the total contact-line length",
        "Pearson r of GMS and contact-line length over one mesh cycle > 0.9",
    )
    .set(format!("r = {rr:.3}"), rr, rr > 0.9);

    // Pairs in contact at the GMS minimum.
    let (imin, _) =
        k.iter().enumerate().fold(
            (0, f64::INFINITY),
            |b, (i, v)| if *v < b.1 { (i, *v) } else { b },
        );
    let pairs = states.get(imin).map_or(0, |s| s.pairs_in_contact);
    let c3 = Claim::new(
        "gms_min_three_pairs",
        "the GMS is lowest where 3 pairs are in contact (ε ≈ 2.65)",
        "pairs in contact at the healthy GMS minimum = 3",
    )
    .set(
        format!(
            "{pairs} pair(s) in contact at the minimum ({:.3} mesh cycles into the cycle), ε_γ = {eps:.3}",
            imin as f64 / n as f64
        ),
        pairs as f64,
        pairs == 3,
    );
    Ok(vec![c1, c2, c3])
}

/// `(state, mean diff RMS)` of `fam`1, `fam`2, … in fault-size order.
fn family(rows: &[Row], fam: &str) -> Vec<(String, f64)> {
    let mut v: Vec<(u32, String, f64)> = rows
        .iter()
        .filter_map(|x| {
            let n: u32 = x.state.strip_prefix(fam)?.parse().ok()?;
            Some((n, x.state.clone(), x.diff_rms))
        })
        .collect();
    v.sort_by_key(|x| x.0);
    v.into_iter().map(|(_, s, r)| (s, r)).collect()
}

/// Per faulty state: the GM lines' share of |Δ power| against the healthy mean spectrum.
fn gm_shares(g: &Group) -> Vec<f64> {
    let Some(h) = g.states.first() else {
        return Vec::new();
    };
    let zg = g.teeth.0 as usize;
    g.states
        .iter()
        .skip(1)
        .filter_map(|s| {
            let (mut gm, mut all) = (0.0, 0.0);
            for (k, (a, b)) in s.mean_spectrum.iter().zip(&h.mean_spectrum).enumerate() {
                if k == 0 {
                    continue;
                }
                let d = (a * a - b * b).abs();
                all += d;
                if zg > 0 && k % zg == 0 {
                    gm += d;
                }
            }
            (all > 0.0).then_some(gm / all)
        })
        .collect()
}

/// Medians over faulty states of (GM3 segment RMS / healthy, max(GM6, GM7) / healthy).
fn segment_ratios(g: &Group) -> Option<(f64, f64)> {
    let healthy = g.states.first()?;
    let hsa = healthy.first_sa.as_ref()?;
    let n = hsa.len();
    let zg = g.teeth.0;
    let segs = crate::signal::feature_params(g.fs_hz, g.nominal_gear_hz, n)
        .segments(zg, &[zg], n)
        .ok()?;
    let seg = |h: usize| segs.iter().find(|s| s.harmonic == h);
    let (s3, s6, s7) = (seg(3)?, seg(6)?, seg(7)?);
    let rms = |sa: &[f64], s| -> Option<f64> {
        let x = segment_signal(sa, s).ok()?;
        Some((x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt())
    };
    let (h3, h6, h7) = (rms(hsa, s3)?, rms(hsa, s6)?, rms(hsa, s7)?);
    let (mut r3, mut r67) = (Vec::new(), Vec::new());
    for s in g.states.iter().skip(1) {
        let Some(sa) = state_sa(s) else { continue };
        if sa.len() != n {
            continue;
        }
        let (Some(a3), Some(a6), Some(a7)) = (rms(sa, s3), rms(sa, s6), rms(sa, s7)) else {
            continue;
        };
        r3.push(a3 / h3.max(1e-300));
        r67.push((a6 / h6.max(1e-300)).max(a7 / h7.max(1e-300)));
    }
    (!r3.is_empty()).then(|| (median(&r3), median(&r67)))
}

fn state_sa(s: &StateData) -> Option<&[f64]> {
    s.first_sa.as_deref()
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        f64::NAN
    }
}

fn span(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    })
}

fn fmt(rps: f64) -> String {
    super::plan::fmt_speed(rps)
}

#[cfg(test)]
mod tests {
    use super::super::evaluate::HiRow;
    use super::*;

    #[test]
    fn pearson_of_a_line_is_one_and_of_its_mirror_minus_one() {
        // Reference: r = ±1 for exactly linear data (definition of the correlation coefficient).
        let a = [1.0, 2.0, 3.0, 5.0];
        let b: Vec<f64> = a.iter().map(|x| 3.0 * x - 1.0).collect();
        let c: Vec<f64> = a.iter().map(|x| -x).collect();
        assert!((pearson(&a, &b) - 1.0).abs() < 1e-12);
        assert!((pearson(&a, &c) + 1.0).abs() < 1e-12);
    }
    fn row(state: &str, trad: f64, sens: f64) -> Row {
        let hi = |m: f64| HiRow {
            median_sigma: m,
            mean_sigma: m,
            std_sigma: 0.0,
            auc: None,
            detect_3sigma: 0.0,
            detect_6sigma: 0.0,
        };
        Row {
            variant: "base".into(),
            speed_rps: 30.0,
            state: state.into(),
            blocks: 1,
            gms_mean_n_per_m: 4e8,
            diff_rms: 1.0,
            diff_kurtosis: 3.0,
            traditional: hi(trad),
            sensitive: hi(sens),
            extra: Default::default(),
        }
    }

    fn group(rows: Vec<Row>) -> Group {
        Group {
            label: "base 30 rps".into(),
            variant: 0,
            speed_rps: 30.0,
            teeth: (35, 18),
            fs_hz: 50_000.0,
            nominal_gear_hz: 15.4,
            max_order: 100,
            rows,
            states: Vec::new(),
            n_train_blocks: 9,
            samples_per_rev: 1024,
        }
    }

    fn verdicts(g: &Group) -> Vec<(String, Option<bool>, Option<f64>)> {
        hi_claims(g)
            .into_iter()
            .map(|c| (c.id, c.reproduced, c.value))
            .collect()
    }

    #[test]
    fn hi_claims_are_decided_from_the_table_values() {
        // Reference: hand-made tables whose verdicts follow from the stated criteria. The paper's
        // picture: traditional < 3σ on most CT (3 of 4) and all BT1–BT3, sensitive > 100σ on CT
        // at 30 rps and above the traditional HI everywhere.
        let paper = group(vec![
            row("healthy", 0.1, 0.2),
            row("CT1", 5.0, 120.0),
            row("CT2", 1.0, 150.0),
            row("CT3", 2.0, 130.0),
            row("CT4", 2.5, 200.0),
            row("BT1", 1.0, 300.0),
            row("BT2", 2.0, 250.0),
            row("BT3", 0.5, 260.0),
            row("MT", 40.0, 90.0),
        ]);
        assert_eq!(
            verdicts(&paper),
            [
                ("traditional_poor_30rps".to_string(), Some(true), Some(6.0)),
                ("sensitive_ct_30rps".to_string(), Some(true), Some(120.0)),
                (
                    "sensitive_beats_traditional_30rps".to_string(),
                    Some(true),
                    Some(8.0)
                ),
            ]
        );
        // Two CT states of four below 3σ is not "most"; one BT1–BT3 state above 3σ fails too;
        // CT4 below 100σ; MT lost to the traditional HI.
        let other = group(vec![
            row("healthy", 0.1, 0.2),
            row("CT1", 5.0, 120.0),
            row("CT2", 1.0, 150.0),
            row("CT3", 4.0, 130.0),
            row("CT4", 2.5, 99.0),
            row("BT2", 3.5, 250.0),
            row("MT", 40.0, 30.0),
        ]);
        let v = verdicts(&other);
        assert_eq!(v[0].1, Some(false), "{v:?}");
        assert_eq!(
            v[1],
            ("sensitive_ct_30rps".to_string(), Some(false), Some(99.0))
        );
        assert_eq!(v[2].1, Some(false));
        let text: Vec<String> = hi_claims(&other).into_iter().map(|c| c.measured).collect();
        assert!(
            text[0].contains("CT3 4.0σ") && text[0].contains("2 of 4 CT"),
            "{}",
            text[0]
        );
        assert!(text[2].contains("MT 30.0 vs 40.0σ"), "{}", text[2]);
        // No CT and no BT1–BT3 in the run: not measurable, not "not reproduced".
        let none = group(vec![row("healthy", 0.1, 0.2), row("MT", 4.0, 9.0)]);
        let v = verdicts(&none);
        assert_eq!(v[0].1, None);
        assert_eq!(v[1].1, None);
        assert_eq!(v[2].1, Some(true));
    }
}

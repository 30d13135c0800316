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
        "the difference-signal kurtosis stays low except for a peak at CT3/CT4 (30 rps)",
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
        c = c.set(
            format!(
                "highest: {} at {:.2} (healthy {:.2})",
                top.state, top.diff_kurtosis, healthy
            ),
            top.diff_kurtosis,
            top.state == "CT3" || top.state == "CT4",
        );
    }
    out.push(c);

    // HI claims per speed.
    for g in [g45, g30].into_iter().flatten() {
        let sp = fmt(g.speed_rps);
        let weak: Vec<&Row> = g
            .rows
            .iter()
            .filter(|x| {
                x.state.starts_with("CT") || matches!(x.state.as_str(), "BT1" | "BT2" | "BT3")
            })
            .collect();
        let mut c = Claim::new(
            &format!("traditional_poor_{sp}rps"),
            "the traditional HI detects CT1–CT4 and BT1–BT3 poorly",
            "every one of these states has a traditional median HI < 3σ",
        );
        if !weak.is_empty() {
            let (lo, hi) = span(weak.iter().map(|x| x.traditional.median_sigma));
            c = c.set(
                format!(
                    "{sp} rps: traditional median {lo:.1}–{hi:.1}σ over {} states",
                    weak.len()
                ),
                hi,
                hi < 3.0,
            );
        }
        out.push(c);

        let target = if (g.speed_rps - 45.0).abs() < 1e-9 {
            10.0
        } else {
            100.0
        };
        let ct: Vec<&Row> = g
            .rows
            .iter()
            .filter(|x| x.state.starts_with("CT"))
            .collect();
        let mut c = Claim::new(
            &format!("sensitive_ct_{sp}rps"),
            &format!("the sensitive HI scores every CT state above {target:.0}σ at {sp} rps"),
            &format!("the lowest sensitive median HI over CT states > {target:.0}σ"),
        );
        if !ct.is_empty() {
            let (lo, hi) = span(ct.iter().map(|x| x.sensitive.median_sigma));
            c = c.set(
                format!("{sp} rps: sensitive median {lo:.1}–{hi:.1}σ over CT"),
                lo,
                lo > target,
            );
        }
        out.push(c);

        let faulty: Vec<&Row> = g.rows.iter().filter(|x| x.state != "healthy").collect();
        let mut c = Claim::new(
            &format!("sensitive_beats_traditional_{sp}rps"),
            "the sensitive HI exceeds the traditional HI for every faulty state",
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
    }
    Ok(out)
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
}

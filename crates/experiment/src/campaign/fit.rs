//! A detector fitted on a campaign group's healthy training blocks in passes over the stored
//! cases, holding a few numbers per training block instead of every block's features.
//!
//! The fit is the one of [`HealthIndicator::fit_grouped`] with leave-one-out calibration, in
//! three passes over the training blocks (read back from disk each time):
//!
//! 1. **mean**: `S_k = Σ_j x_jk` of each selected feature, `μ_k = S_k / n`;
//! 2. **spread**: `M2_k = Σ_j (x_jk − μ_k)²`, `σ_k = √(M2_k / (n − 1))`. Both are summed in
//!    block order exactly as the in-memory standardiser sums them, so the model's `mean` and
//!    `std` are the same numbers to the last bit;
//! 3. **calibration**: the raw HI of each training block `j` under the standardiser fitted
//!    without it, obtained from the sums rather than by refitting (Welford's update run
//!    backwards, Welford 1962, Technometrics 4(3) 419–420):
//!    `μ_k⁻ʲ = (S_k − x_jk) / (n − 1)`, `M2_k⁻ʲ = M2_k − (x_jk − μ_k)(x_jk − μ_k⁻ʲ)`,
//!    `σ_k⁻ʲ = √(M2_k⁻ʲ / (n − 2))`. The calibration is the mean and sample standard deviation of
//!    these `n` raw HIs (one `f64` kept per training block).
//!
//! The in-memory fit refits the standardiser `n` times, O(n² k) for `k` features; this is
//! O(n k) and its memory does not grow with `n` beyond the `n` calibration HIs. The
//! leave-one-out standardisers are equal to the refitted ones in exact arithmetic; in floating
//! point they differ by rounding (relative 1e-15 or so, a test checks 1e-12), and so do the σ
//! values derived from the calibration.

use health_indicator::{
    Calibration, CalibrationMethod, Error as HiError, Features, HealthIndicator,
    MODEL_FORMAT_VERSION, Model,
};

/// Spread below this fraction of the mean's magnitude is numerical noise around a constant
/// (the in-memory standardiser's rule).
const RELATIVE_NOISE: f64 = 1e-12;

/// Where a [`StreamingFit`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    Mean,
    Spread,
    Calibrate,
    Done,
}

/// One detector's fit in passes (see the module doc): call [`StreamingFit::add`] with every
/// training block, then [`StreamingFit::next_pass`], three times over; the model is then
/// ready to score ([`StreamingFit::model`]).
pub struct StreamingFit {
    pass: Pass,
    /// The model being fitted: layout, gear and parameters from the first training block.
    model: Option<Model>,
    /// Position of each layout feature in the blocks' canonical names.
    index: Vec<usize>,
    /// Names of the first training block (every block must have them).
    n_names: usize,
    /// Training blocks seen in the current pass.
    seen: usize,
    /// Training blocks (from the mean pass).
    n: usize,
    /// Σ x per selected feature.
    sum: Vec<f64>,
    /// Σ (x − μ)² per selected feature.
    m2: Vec<f64>,
    /// Leave-one-out raw HI of each training block.
    calibration: Vec<f64>,
    /// Scratch: the leave-one-out standardiser.
    loo_mean: Vec<f64>,
    loo_std: Vec<f64>,
}

/// Feature `want` of `f` at position `i`, checking that `f` has the names of the first
/// training block (`n_names` of them) there.
fn pick(f: &Features, i: usize, want: &str, n_names: usize) -> Result<f64, HiError> {
    match f.names.get(i) {
        Some(n) if f.names.len() == n_names && n == want => Ok(f.values[i]),
        found => Err(HiError::FeatureMismatch {
            expected: want.to_string(),
            found: found.cloned().unwrap_or_else(|| "<missing>".into()),
        }),
    }
}

impl Default for StreamingFit {
    fn default() -> Self {
        Self::new()
    }
}

impl StreamingFit {
    /// A fit before its first pass.
    pub fn new() -> Self {
        Self {
            pass: Pass::Mean,
            model: None,
            index: Vec::new(),
            n_names: 0,
            seen: 0,
            n: 0,
            sum: Vec::new(),
            m2: Vec::new(),
            calibration: Vec::new(),
            loo_mean: Vec::new(),
            loo_std: Vec::new(),
        }
    }

    fn start(&mut self, hi: &dyn HealthIndicator, f: &Features) -> Result<(), HiError> {
        f.check_finite(0)?;
        let layout = hi.layout(f)?;
        let index = layout.index_in(f)?;
        let k = layout.names.len();
        self.index = index;
        self.n_names = f.names.len();
        self.sum = vec![0.0; k];
        self.model = Some(Model {
            format_version: MODEL_FORMAT_VERSION,
            crate_version: health_indicator::VERSION.to_string(),
            hi: hi.kind(),
            gear: f.gear.clone(),
            shaft_teeth: f.shaft_teeth.clone(),
            params: f.params.clone(),
            layout,
            mean: Vec::new(),
            std: Vec::new(),
            n_train: 0,
            calibration: Calibration {
                method: CalibrationMethod::LeaveOneOut,
                mean: 0.0,
                std: 1.0,
                n: 0,
            },
            condition: None,
            file_calibration: None,
        });
        Ok(())
    }

    /// Takes training block `f` into the current pass. Every pass must see the same blocks in
    /// the same order.
    pub fn add(&mut self, hi: &dyn HealthIndicator, f: &Features) -> Result<(), HiError> {
        if self.model.is_none() {
            self.start(hi, f)?;
        }
        let Some(model) = self.model.as_ref() else {
            return Ok(());
        };
        if f.gear != model.gear {
            return Err(HiError::WrongGear {
                expected: Box::new(model.gear.clone()),
                found: Box::new(f.gear.clone()),
            });
        }
        if f.params != model.params {
            return Err(HiError::ParamsMismatch {
                expected: serde_json::to_string(&model.params).unwrap_or_default(),
                found: serde_json::to_string(&f.params).unwrap_or_default(),
            });
        }
        f.check_finite(self.seen)?;
        match self.pass {
            Pass::Mean => {
                for (k, s) in self.sum.iter_mut().enumerate() {
                    *s += pick(f, self.index[k], &model.layout.names[k], self.n_names)?;
                }
            }
            Pass::Spread => {
                for (k, (s, m)) in self.m2.iter_mut().zip(&model.mean).enumerate() {
                    let d = pick(f, self.index[k], &model.layout.names[k], self.n_names)? - m;
                    *s += d * d;
                }
            }
            Pass::Calibrate => {
                let raw = self.leave_one_out(hi, f)?;
                self.calibration.push(raw);
            }
            Pass::Done => {}
        }
        self.seen += 1;
        Ok(())
    }

    /// Raw HI of training block `f` under the standardiser fitted without it.
    fn leave_one_out(&mut self, hi: &dyn HealthIndicator, f: &Features) -> Result<f64, HiError> {
        let Self {
            model,
            index,
            n_names,
            n,
            sum,
            m2,
            loo_mean,
            loo_std,
            ..
        } = self;
        let Some(model) = model.as_mut() else {
            return Err(HiError::NoModel(
                "leave-one-out pass before the first".into(),
            ));
        };
        let n = *n as f64;
        loo_mean.clear();
        loo_std.clear();
        for (k, &i) in index.iter().enumerate() {
            let x = pick(f, i, &model.layout.names[k], *n_names)?;
            let (s, m, q) = (sum[k], model.mean[k], m2[k]);
            let m_out = (s - x) / (n - 1.0);
            let q_out = (q - (x - m) * (x - m_out)).max(0.0);
            let sd = (q_out / (n - 2.0)).sqrt();
            if sd.is_nan() || sd <= RELATIVE_NOISE * m_out.abs().max(f64::MIN_POSITIVE) {
                return Err(HiError::ZeroVariance {
                    feature: model.layout.names[k].clone(),
                    value: m_out,
                });
            }
            loo_mean.push(m_out);
            loo_std.push(sd);
        }
        std::mem::swap(&mut model.mean, loo_mean);
        std::mem::swap(&mut model.std, loo_std);
        let raw = hi.raw(model, f);
        std::mem::swap(&mut model.mean, loo_mean);
        std::mem::swap(&mut model.std, loo_std);
        raw
    }

    /// Ends the current pass (the model is ready after the third).
    pub fn next_pass(&mut self) -> Result<(), HiError> {
        let seen = std::mem::replace(&mut self.seen, 0);
        match self.pass {
            Pass::Mean => {
                // Leave-one-out calibration needs 3 records (2 for every left-out fit).
                if seen < 3 {
                    return Err(HiError::TooFewRecords {
                        what: "fitting",
                        n: seen,
                        min: 3,
                    });
                }
                let model = self
                    .model
                    .as_mut()
                    .ok_or(HiError::NoModel("unfitted".into()))?;
                self.n = seen;
                model.n_train = seen;
                model.mean = self.sum.iter().map(|s| s / seen as f64).collect();
                self.m2 = vec![0.0; self.sum.len()];
                self.pass = Pass::Spread;
            }
            Pass::Spread => {
                self.check_count(seen)?;
                let model = self
                    .model
                    .as_mut()
                    .ok_or(HiError::NoModel("unfitted".into()))?;
                let mut std = Vec::with_capacity(self.m2.len());
                for (j, q) in self.m2.iter().enumerate() {
                    let sd = (q / (seen as f64 - 1.0)).sqrt();
                    if sd.is_nan()
                        || sd <= RELATIVE_NOISE * model.mean[j].abs().max(f64::MIN_POSITIVE)
                    {
                        return Err(HiError::ZeroVariance {
                            feature: model.layout.names[j].clone(),
                            value: model.mean[j],
                        });
                    }
                    std.push(sd);
                }
                model.std = std;
                self.calibration = Vec::with_capacity(seen);
                self.pass = Pass::Calibrate;
            }
            Pass::Calibrate => {
                self.check_count(seen)?;
                let model = self
                    .model
                    .as_mut()
                    .ok_or(HiError::NoModel("unfitted".into()))?;
                let his = std::mem::take(&mut self.calibration);
                let n = his.len() as f64;
                let mu = his.iter().sum::<f64>() / n;
                let sd = (his.iter().map(|h| (h - mu) * (h - mu)).sum::<f64>() / (n - 1.0)).sqrt();
                if !(sd.is_finite() && sd > 0.0) {
                    return Err(HiError::ZeroVariance {
                        feature: "calibration HI".into(),
                        value: mu,
                    });
                }
                model.calibration = Calibration {
                    method: CalibrationMethod::LeaveOneOut,
                    mean: mu,
                    std: sd,
                    n: his.len(),
                };
                self.sum = Vec::new();
                self.m2 = Vec::new();
                self.pass = Pass::Done;
            }
            Pass::Done => {}
        }
        Ok(())
    }

    fn check_count(&self, seen: usize) -> Result<(), HiError> {
        if seen == self.n {
            Ok(())
        } else {
            Err(HiError::InvalidSignal(format!(
                "a fitting pass saw {seen} training blocks, the first saw {}",
                self.n
            )))
        }
    }

    /// The fitted model, once the three passes are over.
    pub fn model(&self) -> Result<&Model, HiError> {
        match (self.pass, &self.model) {
            (Pass::Done, Some(m)) => Ok(m),
            _ => Err(HiError::NoModel("a detector's fit is not complete".into())),
        }
    }

    /// The model's standardisation (after the spread pass; its calibration is only set after
    /// the third pass): enough for raw HIs.
    pub fn standardised(&self) -> Result<&Model, HiError> {
        match (self.pass, &self.model) {
            (Pass::Calibrate | Pass::Done, Some(m)) => Ok(m),
            _ => Err(HiError::NoModel(
                "a detector's standardisation is not fitted".into(),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use health_indicator::{FeatureParams, FeatureSetHi, GearRef, TraditionalHi};

    /// Features with the traditional HI's four names and two more, values from a fixed
    /// linear congruential generator (spread over several decades, as real features are).
    fn records(n: usize) -> Vec<Features> {
        let names: Vec<String> = [
            "diff.rms",
            "diff.kurtosis",
            "env.rms",
            "env.skewness",
            "sa.p2p",
            "res.m2",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut state = 12345u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let values: Vec<f64> = (0..names.len())
                    .map(|k| 10f64.powi(k as i32 - 2) * (1.0 + next()))
                    .collect();
                Features::from_parts(
                    GearRef::new("synthetic", "output", "gear", 35),
                    vec![35],
                    FeatureParams::default(),
                    256,
                    names.clone(),
                    values,
                )
                .unwrap_or_else(|e| panic!("constructed features: {e}"))
            })
            .collect()
    }

    fn streamed(hi: &dyn HealthIndicator, recs: &[Features]) -> Result<Model, HiError> {
        let mut fit = StreamingFit::new();
        for _ in 0..3 {
            for f in recs {
                fit.add(hi, f)?;
            }
            fit.next_pass()?;
        }
        fit.model().cloned()
    }

    /// Reference: `HealthIndicator::fit_grouped` with leave-one-out calibration, which refits
    /// the standardiser without each record. The standardisation must be bit-identical (same
    /// sums in the same order), the calibration equal to rounding.
    #[test]
    fn streamed_fit_equals_the_refitting_leave_one_out_fit() {
        let recs = records(57);
        let his: [Box<dyn HealthIndicator>; 2] = [
            Box::new(TraditionalHi),
            Box::new(FeatureSetHi {
                names: vec!["sa.p2p".into(), "res.m2".into()],
            }),
        ];
        for hi in &his {
            let direct = hi
                .fit_grouped(&recs, CalibrationMethod::LeaveOneOut, None)
                .unwrap_or_else(|e| panic!("direct fit: {e}"));
            let s = streamed(hi.as_ref(), &recs).unwrap_or_else(|e| panic!("streamed fit: {e}"));
            assert_eq!(s.layout, direct.layout);
            assert_eq!(s.mean, direct.mean, "mean must be bit-identical");
            assert_eq!(s.std, direct.std, "std must be bit-identical");
            assert_eq!(s.n_train, direct.n_train);
            assert_eq!(s.calibration.n, direct.calibration.n);
            assert_eq!(s.calibration.method, direct.calibration.method);
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
            assert!(rel(s.calibration.mean, direct.calibration.mean) < 1e-12);
            assert!(rel(s.calibration.std, direct.calibration.std) < 1e-12);
            for f in &recs {
                let (a, b) = (
                    hi.score(&s, f).unwrap_or(f64::NAN),
                    hi.score(&direct, f).unwrap_or(f64::NAN),
                );
                assert!((a - b).abs() < 1e-10 * b.abs().max(1.0), "{a} vs {b}");
            }
        }
    }

    /// Reference: the refitting fit's errors: fewer than 3 records, and a feature constant over
    /// the training set.
    #[test]
    fn streamed_fit_refuses_what_the_refitting_fit_refuses() {
        let recs = records(2);
        assert!(matches!(
            streamed(&TraditionalHi, &recs),
            Err(HiError::TooFewRecords { n: 2, min: 3, .. })
        ));
        let mut recs = records(5);
        for f in &mut recs {
            f.values[0] = 1.5;
        }
        match streamed(&TraditionalHi, &recs) {
            Err(HiError::ZeroVariance { feature, .. }) => assert_eq!(feature, "diff.rms"),
            other => panic!("expected a zero-variance error, got {other:?}"),
        }
        // A model is only given out once every pass is done.
        let mut fit = StreamingFit::new();
        for f in &records(4) {
            let _ = fit.add(&TraditionalHi, f);
        }
        assert!(fit.model().is_err() && fit.standardised().is_err());
    }
}

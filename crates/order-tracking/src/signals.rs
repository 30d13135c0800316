//! Regular, residual and difference signals of a synchronous average, and order-band filtering.
//!
//! Definitions (the source group's, after Stewart 1977 and McFadden 1987; docs/detector.md), for the
//! synchronous average of one shaft carrying gears with `z_1, z_2, …` teeth:
//! - *regular*: the shaft orders `1..=shaft_orders` plus every gearmesh harmonic `i·z` and its
//!   `±1 … ±sidebands` shaft-order sidebands;
//! - *residual*: the SA with the gearmesh harmonics removed (sidebands kept);
//! - *difference*: the SA with the regular signal removed (and DC).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::spectrum::OrderSpectrum;

/// Which orders of a shaft's synchronous average count as "regular" meshing content.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshFilter {
    /// Tooth counts of the gears on the analysed shaft (one gearmesh family each).
    pub gear_teeth: Vec<u32>,
    /// Sidebands removed on each side of every gearmesh harmonic (the source: 2).
    #[serde(default = "default_sidebands")]
    pub sidebands: u32,
    /// Shaft orders `1..=shaft_orders` removed (the source: 7).
    #[serde(default = "default_shaft_orders")]
    pub shaft_orders: u32,
}

fn default_sidebands() -> u32 {
    2
}
fn default_shaft_orders() -> u32 {
    7
}

impl MeshFilter {
    /// The source group's difference-signal filter for gears with these tooth counts:
    /// ±2 sidebands and shaft orders 1…7.
    pub fn new(gear_teeth: &[u32]) -> Self {
        Self {
            gear_teeth: gear_teeth.to_vec(),
            sidebands: default_sidebands(),
            shaft_orders: default_shaft_orders(),
        }
    }

    fn check(&self) -> Result<()> {
        if self.gear_teeth.is_empty() || self.gear_teeth.contains(&0) {
            return Err(Error::InvalidBand(format!(
                "gear_teeth must be non-empty and positive, got {:?}",
                self.gear_teeth
            )));
        }
        Ok(())
    }

    /// True when `order` is a gearmesh harmonic `i·z` (i ≥ 1) of any gear.
    pub fn is_gearmesh(&self, order: usize) -> bool {
        order > 0 && self.gear_teeth.iter().any(|&z| order % z as usize == 0)
    }

    /// True when `order` is a gearmesh harmonic or within `±sidebands` of one (i ≥ 1).
    pub fn is_mesh_or_sideband(&self, order: usize) -> bool {
        let sb = self.sidebands as usize;
        self.gear_teeth.iter().any(|&z| {
            let z = z as usize;
            // nearest harmonic index at or above 1
            let i = ((order + z / 2) / z).max(1);
            let h = i * z;
            order.abs_diff(h) <= sb
                || (i > 1 && order.abs_diff(h - z) <= sb)
                || order.abs_diff(h + z) <= sb
        })
    }

    /// True when `order` belongs to the regular signal.
    pub fn is_regular(&self, order: usize) -> bool {
        (order >= 1 && order <= self.shaft_orders as usize) || self.is_mesh_or_sideband(order)
    }
}

/// Regular signal: shaft orders and gearmesh harmonics with their sidebands (DC removed).
pub fn regular(sa: &[f64], filter: &MeshFilter) -> Result<Vec<f64>> {
    filter.check()?;
    let mut s = OrderSpectrum::of(sa)?;
    s.zero_where(|k| k == 0 || !filter.is_regular(k));
    s.to_signal()
}

/// Residual signal: the SA without its gearmesh harmonics (and DC).
pub fn residual(sa: &[f64], filter: &MeshFilter) -> Result<Vec<f64>> {
    filter.check()?;
    let mut s = OrderSpectrum::of(sa)?;
    s.zero_where(|k| k == 0 || filter.is_gearmesh(k));
    s.to_signal()
}

/// Difference signal: the SA without the regular signal (and DC).
pub fn difference(sa: &[f64], filter: &MeshFilter) -> Result<Vec<f64>> {
    filter.check()?;
    let mut s = OrderSpectrum::of(sa)?;
    s.zero_where(|k| k == 0 || filter.is_regular(k));
    s.to_signal()
}

/// Keeps only the orders `lo..=hi` of a periodic signal (ideal band-pass in the order domain).
pub fn band_pass_orders(x: &[f64], lo: usize, hi: usize) -> Result<Vec<f64>> {
    if lo > hi {
        return Err(Error::InvalidBand(format!(
            "lower order {lo} above upper {hi}"
        )));
    }
    let mut s = OrderSpectrum::of(x)?;
    s.zero_where(|k| k < lo || k > hi);
    s.to_signal()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn orders(n: usize, content: &[(usize, f64)]) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let p = 2.0 * PI * i as f64 / n as f64;
                content.iter().map(|&(k, a)| a * (k as f64 * p).cos()).sum()
            })
            .collect()
    }

    #[test]
    fn classification_of_orders_for_35_teeth() {
        let f = MeshFilter::new(&[35]);
        for k in [1, 7, 33, 34, 35, 36, 37, 68, 70, 72] {
            assert!(f.is_regular(k), "order {k} should be regular");
        }
        for k in [8, 20, 32, 38, 50, 67, 73] {
            assert!(!f.is_regular(k), "order {k} should not be regular");
        }
        assert!(f.is_gearmesh(70) && !f.is_gearmesh(71));
    }

    #[test]
    fn difference_keeps_only_non_regular_orders() {
        let n = 1024;
        let sa = orders(
            n,
            &[
                (1, 2.0),
                (35, 5.0),
                (36, 1.0),
                (70, 3.0),
                (20, 0.25),
                (52, 0.5),
            ],
        );
        let d = difference(&sa, &MeshFilter::new(&[35])).unwrap();
        let expect = orders(n, &[(20, 0.25), (52, 0.5)]);
        for (a, b) in d.iter().zip(&expect) {
            assert!((a - b).abs() < 1e-12);
        }
        let r = residual(&sa, &MeshFilter::new(&[35])).unwrap();
        let expect = orders(n, &[(1, 2.0), (36, 1.0), (20, 0.25), (52, 0.5)]);
        for (a, b) in r.iter().zip(&expect) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn two_gears_on_one_shaft_both_filtered() {
        let f = MeshFilter::new(&[48, 24]);
        assert!(f.is_gearmesh(24) && f.is_gearmesh(48) && f.is_gearmesh(72));
        assert!(f.is_regular(22) && f.is_regular(50));
        assert!(!f.is_regular(30));
    }

    #[test]
    fn bad_filters_are_errors() {
        let sa = vec![0.0; 64];
        assert!(difference(&sa, &MeshFilter::new(&[])).is_err());
        assert!(difference(&sa, &MeshFilter::new(&[0])).is_err());
        assert!(band_pass_orders(&sa, 5, 2).is_err());
    }
}

//! Exact piecewise-polynomial tables of a function of the mesh phase φ ∈ [0, 1) (or of its
//! periodic extension over several cycles) that is a polynomial of degree ≤ [`DEGREE`] between
//! known breakpoints.
//!
//! The aligned mesh's moments are such a function: per slice the stiffness is interpolated
//! linearly along the path (degree 1 in the roll position), the entry ramp is a smoothstep
//! (degree 3) and a profile separation is linear again (degree 1), so every sum over the slices
//! in contact is a polynomial of degree ≤ 5 between the points where a slice crosses a
//! tabulation node, a ramp end or the end of the table. Six samples per interval then fix the
//! polynomial exactly (to rounding), and one evaluation replaces the sum over every pair and
//! slice ([`crate::mesh::TabulatedMesh`] builds and checks it).

/// Highest polynomial degree an interval holds.
pub const DEGREE: usize = 5;
/// Coefficients per interval and component.
pub const NC: usize = DEGREE + 1;

/// The breakpoints of one cycle, with an O(1) lookup.
#[derive(Debug, Clone)]
pub struct PhaseGrid {
    /// Ascending, `bp[0] = 0`, last = 1; interval i is `[bp[i], bp[i + 1])`.
    bp: Vec<f64>,
    /// 2 / (bp[i + 1] − bp[i]).
    two_inv_w: Vec<f64>,
    /// Per bucket b of width 1 / nb, the interval holding b / nb.
    bucket: Vec<u32>,
    nb: f64,
    /// Most breakpoints inside one bucket: the lookup's fixed number of branch-free steps.
    steps: usize,
}

/// Breakpoints closer than this (in cycles) are merged: the function is continuous, so the
/// interval spanning a merged sliver misses at most its kink over that width.
const MERGE: f64 = 1e-12;

impl PhaseGrid {
    /// The grid of the breakpoints `points` (each reduced into [0, 1)); None for a grid of more
    /// than `max_intervals`.
    pub fn new(mut points: Vec<f64>, max_intervals: usize) -> Option<Self> {
        for p in &mut points {
            *p -= p.floor();
            if !(0.0..1.0).contains(p) {
                *p = 0.0;
            }
        }
        points.push(0.0);
        points.sort_by(f64::total_cmp);
        let mut bp: Vec<f64> = Vec::with_capacity(points.len() + 1);
        for p in points {
            if bp.last().is_none_or(|&l| p - l > MERGE) {
                bp.push(p);
            }
        }
        while bp.len() > 1 && 1.0 - bp[bp.len() - 1] <= MERGE {
            bp.pop();
        }
        bp.push(1.0);
        let n = bp.len() - 1;
        if n > max_intervals || n == 0 {
            return None;
        }
        let two_inv_w = bp.windows(2).map(|w| 2.0 / (w[1] - w[0])).collect();
        let nbu = 8 * n;
        let mut bucket = Vec::with_capacity(nbu);
        let mut i = 0usize;
        for b in 0..nbu {
            let x = b as f64 / nbu as f64;
            while i + 1 < n && bp[i + 1] <= x {
                i += 1;
            }
            bucket.push(i as u32);
        }
        // The steps a lookup may need past its bucket's first interval: the breakpoints in the
        // bucket's span (and one for the rounding of φ · nb at a bucket's edge).
        let mut steps = 1;
        for (b, &first) in bucket.iter().enumerate() {
            let hi = (b + 1) as f64 / nbu as f64;
            let first = first as usize;
            let inside = bp[first + 1..n].iter().take_while(|&&p| p <= hi).count();
            steps = steps.max(inside + 1);
        }
        Some(Self {
            bp,
            two_inv_w,
            bucket,
            nb: nbu as f64,
            steps,
        })
    }

    /// Number of intervals.
    pub fn len(&self) -> usize {
        self.bp.len() - 1
    }

    /// Whether the grid has no interval (never: [`Self::new`] refuses one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The interval holding φ and the local coordinate x = 2 (φ − bp\[i\]) / width − 1 ∈ \[−1, 1)
    /// (φ outside \[0, 1) is clamped into it). The centred coordinate keeps the monomial fit
    /// well conditioned.
    #[inline(always)]
    pub fn locate(&self, phi: f64) -> (usize, f64) {
        let n = self.len();
        let b = ((phi * self.nb) as usize).min(self.bucket.len() - 1);
        let mut i = self.bucket[b] as usize;
        // A fixed number of branch-free steps (the bucket's breakpoints are few and the
        // positions of successive calls jump several intervals: a data-dependent loop
        // mispredicts).
        for _ in 0..self.steps {
            let up = usize::from(i + 1 < n && self.bp[i + 1] <= phi);
            i += up;
        }
        (i, (phi - self.bp[i]) * self.two_inv_w[i] - 1.0)
    }

    /// The phase at local coordinate x ∈ [−1, 1] of interval i.
    pub fn phase(&self, i: usize, x: f64) -> f64 {
        self.bp[i] + 0.5 * (x + 1.0) * (self.bp[i + 1] - self.bp[i])
    }
}

/// The sample points of an interval's fit in the local coordinate (Chebyshev points of the
/// first kind on (−1, 1): no sample at an interval's ends, where the function's pieces meet).
pub fn sample_points() -> [f64; NC] {
    std::array::from_fn(|q| -(std::f64::consts::PI * (2 * q + 1) as f64 / (2 * NC) as f64).cos())
}

/// A point of each interval that is no sample (the fit's check).
pub const CHECK_POINT: f64 = 0.0;

/// The fit of the monomial coefficients from the values at [`sample_points`]: the inverse of
/// their Vandermonde matrix, by Gauss–Jordan elimination with partial pivoting.
#[derive(Debug, Clone)]
pub struct Fitter {
    inv: [[f64; NC]; NC],
}

impl Default for Fitter {
    fn default() -> Self {
        let t = sample_points();
        let mut a: [[f64; 2 * NC]; NC] = [[0.0; 2 * NC]; NC];
        for (r, row) in a.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().take(NC).enumerate() {
                *v = t[r].powi(c as i32);
            }
            row[NC + r] = 1.0;
        }
        for col in 0..NC {
            let piv = (col..NC)
                .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
                .unwrap_or(col);
            a.swap(col, piv);
            let d = a[col][col];
            for v in a[col].iter_mut() {
                *v /= d;
            }
            for r in 0..NC {
                if r != col {
                    let f = a[r][col];
                    if f != 0.0 {
                        let pivot_row = a[col];
                        for (v, p) in a[r].iter_mut().zip(pivot_row) {
                            *v -= f * p;
                        }
                    }
                }
            }
        }
        Self {
            inv: std::array::from_fn(|r| std::array::from_fn(|c| a[r][NC + c])),
        }
    }
}

impl Fitter {
    /// Coefficients c (value = Σ c_m x^m) of the polynomial through `values` at the samples.
    pub fn fit(&self, values: &[f64; NC]) -> [f64; NC] {
        std::array::from_fn(|m| (0..NC).map(|q| self.inv[m][q] * values[q]).sum())
    }
}

/// Σ c_m x^m by Horner's rule.
#[inline(always)]
pub fn horner(c: &[f64; NC], x: f64) -> f64 {
    let mut v = c[NC - 1];
    for m in (0..NC - 1).rev() {
        v = v * x + c[m];
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_reproduces_a_quintic_and_locate_finds_its_interval() {
        // Reference: a polynomial of degree 5 is its own interpolant through six points.
        let p =
            |x: f64| 1.5 - 2.0 * x + 0.25 * x * x - 3.0 * x.powi(3) + 0.7 * x.powi(4) + x.powi(5);
        let f = Fitter::default();
        let t = sample_points();
        let c = f.fit(&std::array::from_fn(|q| p(t[q])));
        for x in [-1.0, -0.3, 0.0, 0.5, 1.0] {
            assert!((horner(&c, x) - p(x)).abs() < 1e-13, "x {x}");
        }
        let g = PhaseGrid::new(vec![0.3, 0.7, 1.3, 0.3 + 1e-14, -0.2], 100).expect("grid");
        // 0.3 (1.3 and the near-duplicate merged), 0.7, 0.8 (from −0.2), plus 0 and 1.
        assert_eq!(g.len(), 4);
        for (phi, want) in [
            (0.0, 0),
            (0.29, 0),
            (0.3, 1),
            (0.75, 2),
            (0.8, 3),
            (0.999, 3),
        ] {
            let (i, x) = g.locate(phi);
            assert_eq!(i, want, "φ {phi}");
            assert!((-1.0..1.0).contains(&x), "φ {phi}: x {x}");
            assert!((g.phase(i, x) - phi).abs() < 1e-15);
        }
        assert!(PhaseGrid::new(vec![0.1, 0.2, 0.3], 2).is_none());
    }
}

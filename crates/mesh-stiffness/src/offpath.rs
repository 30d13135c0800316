//! Contact off the theoretical path of contact: the tip corner of a tooth against the mating
//! flank.
//!
//! On the path of contact A–E the flanks of a pair touch on the line of action. Outside it the
//! involute of the tooth that would carry the contact is no longer there (beyond the tip
//! circle), and the nearest point of that tooth to the mating flank is its **tip corner**: the
//! gear's tip before A, the pinion's tip after E, or the new edge of a shortened (broken,
//! chipped) tooth. The no-load separation g between that corner and the mating involute,
//! measured as the relative rotation along the line of action that closes it, is computed
//! here from the involute geometry alone. Under load the mesh deflection δ closes it wherever
//! δ > g, so a tooth engages early (before A) or leaves late (after E) — the extended tooth
//! contact of the gear-dynamics literature (e.g. Ma et al., "Fault features analysis of
//! cracked gear considering the effects of the extended tooth contact", Engineering Failure
//! Analysis 48, 2015) — and the first intact tooth after a missing or shortened one engages at
//! its tip corner, with an impact.
//!
//! ## The involute coordinate
//! Put the line of action on the x axis from T1 (x = 0) to T2 (x = T = T1T2), the pinion
//! centre at (0, −r_b1), the gear centre at (T, r_b2). A point P at radius ρ₁ from the pinion
//! centre, at polar angle φ measured from the direction O1→T1 in the pinion's sense of rotation,
//! lies on the pinion involute that crosses the line of action at
//!
//!   L₁(P) = r_b1 (φ + inv α),  cos α = r_b1 / ρ₁,  inv α = tan α − α;
//!
//! on the line of action (φ = atan(x / r_b1)) this is x itself, and rotating the pinion by dθ
//! adds r_b1 dθ. The same holds for the gear with its angle ψ measured from O2→T2 towards T1 and
//! the distance D = T − x from T2. In the nominal kinematics both flanks of a pair cross the
//! line of action at the same point l (from T1).
//!
//! - **Gear tip corner** (before A, or before the start of a shortened gear tooth): the corner
//!   at radius r_t on the gear involute crossing at D = T − l sits at ψ = D / r_b2 − inv α_t; the
//!   separation is the pinion rotation (× r_b1) that brings its flank onto the corner,
//!   g = L₁(P) − l.
//! - **Pinion tip corner** (after E): the corner at φ = l / r_b1 − inv α_t; the separation is the
//!   gear rotation (× r_b2) that brings the gear flank onto it, g = D₂(P) − (T − l).
//!
//! Both vanish where the corner is on the line of action (A, E, or the start/end of a shortened
//! tooth's path) and grow about quadratically with the roll distance from there. The normal of
//! the corner contact is that of the mating involute, which differs from the line of action by
//! the small angle the corner has turned off it; the deflection along the line of action is used
//! for it (first order in that angle).

use gear_geom::{GearPair, Member};

/// tan α − α.
#[inline]
fn inv(alpha: f64) -> f64 {
    alpha.tan() - alpha
}

/// The no-load separation (m) between the tip corner of wheel `corner` at radius
/// `corner_radius_m` and the mating flank, when the corner tooth's involute crosses the line of
/// action at `l_m` from T1 (the nominal, rigid kinematics; the mating flank crosses there too).
/// Positive is a gap. None when the corner radius is below its base circle or the point the
/// corner would touch lies below the mating wheel's involute start (no involute flank there).
pub fn corner_separation_m(
    pair: &GearPair,
    corner: Member,
    corner_radius_m: f64,
    l_m: f64,
) -> Option<f64> {
    let t = pair.line_of_action_m();
    let rb1 = pair.pinion().base_radius_m;
    let rb2 = pair.gear().base_radius_m;
    match corner {
        Member::Gear => {
            if corner_radius_m <= rb2 {
                return None;
            }
            let psi = (t - l_m) / rb2 - inv((rb2 / corner_radius_m).acos());
            // The corner relative to the pinion centre (0, −r_b1).
            let x = t - corner_radius_m * psi.sin();
            let y = rb2 - corner_radius_m * psi.cos() + rb1;
            let rho = x.hypot(y);
            if rho < pair.pinion().involute_start_radius_m() || rho <= rb1 {
                return None;
            }
            let phi = x.atan2(y);
            Some(rb1 * (phi + inv((rb1 / rho).acos())) - l_m)
        }
        Member::Pinion => {
            if corner_radius_m <= rb1 {
                return None;
            }
            let phi = l_m / rb1 - inv((rb1 / corner_radius_m).acos());
            // The corner relative to the gear centre (T, r_b2).
            let x = corner_radius_m * phi.sin() - t;
            let y = -rb1 + corner_radius_m * phi.cos() - rb2;
            let rho = x.hypot(y);
            if rho < pair.gear().involute_start_radius_m() || rho <= rb2 {
                return None;
            }
            let psi = (-x).atan2(-y);
            Some(rb2 * (psi + inv((rb2 / rho).acos())) - (t - l_m))
        }
    }
}

/// The separation of one tip corner tabulated against the roll distance beyond the point where
/// the corner meets the line of action, Δu ≥ 0 in mesh cycles (away from the path: towards
/// smaller u for the gear's corner, larger u for the pinion's), up to the window where it
/// exceeds the cap (or the mating flank ends).
#[derive(Debug, Clone)]
pub(crate) struct CornerTable {
    /// (g_i, g_{i+1} − g_i) per interval, m.
    g: Vec<[f64; 2]>,
    /// Per gap level k Δg (k = 0..=[`GAP_LEVELS`]), the number of nodes i whose suffix minimum
    /// min_{k ≥ i} g_k is below it: where the gap can still fall below a given value, looked up
    /// in O(1) ([`Self::reach_du`]).
    below: Vec<u32>,
    /// 1 / Δg, 1/m.
    inv_dg: f64,
    inv_h: f64,
    /// Window length, cycles (the table covers [0, window]).
    pub(crate) window: f64,
}

/// Intervals of a corner table.
const CORNER_POINTS: usize = 192;

/// Gap levels of a corner table's reach lookup (up to the table's cap).
const GAP_LEVELS: usize = 512;

/// ⌈x⌉ as an index for x > 0 (saturating for huge x).
#[inline]
fn fceil_usize(x: f64) -> usize {
    let t = x as usize;
    if (t as f64) < x {
        t.saturating_add(1)
    } else {
        t
    }
}

impl CornerTable {
    /// The table of the corner of wheel `corner` at radius `r_t`, meeting the line of action at
    /// u = `u_corner`, capped where g exceeds `cap_m`. None when the corner has no separation
    /// defined just beyond its point.
    pub(crate) fn new(
        pair: &GearPair,
        corner: Member,
        r_t: f64,
        u_corner: f64,
        cap_m: f64,
    ) -> Option<Self> {
        let (l_a, _) = pair.path_of_contact_m();
        let p_bt = pair.transverse_base_pitch_m();
        let sign = match corner {
            Member::Gear => -1.0,
            Member::Pinion => 1.0,
        };
        let g_at =
            |du: f64| corner_separation_m(pair, corner, r_t, l_a + (u_corner + sign * du) * p_bt);
        // The window: double until g passes the cap or the flank ends, then bisect to the cap.
        let mut hi = 1e-3;
        let mut lo = 0.0;
        loop {
            match g_at(hi) {
                Some(g) if g < cap_m && hi < 1.0 => {
                    lo = hi;
                    hi *= 2.0;
                }
                _ => break,
            }
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            match g_at(mid) {
                Some(g) if g < cap_m => lo = mid,
                _ => hi = mid,
            }
        }
        let window = lo;
        if window <= 0.0 {
            return None;
        }
        let h = window / CORNER_POINTS as f64;
        let vals: Vec<f64> = (0..=CORNER_POINTS)
            .map(|i| g_at(i as f64 * h).unwrap_or(cap_m).max(0.0))
            .collect();
        let mut suffix_min = vals.clone();
        for i in (0..suffix_min.len().saturating_sub(1)).rev() {
            suffix_min[i] = suffix_min[i].min(suffix_min[i + 1]);
        }
        let dg = cap_m / GAP_LEVELS as f64;
        let below = (0..=GAP_LEVELS)
            .map(|k| suffix_min.partition_point(|&g| g < k as f64 * dg) as u32)
            .collect();
        Some(Self {
            g: vals.windows(2).map(|w| [w[0], w[1] - w[0]]).collect(),
            below,
            inv_dg: 1.0 / dg,
            inv_h: 1.0 / h,
            window,
        })
    }

    /// A bound D on the roll distance at which the gap can be below `gap_m`: [`Self::at`]`(Δu)`
    /// < `gap_m` only for Δu < D (None: nowhere in the window). The interpolated gap on
    /// interval i is ≥ min(g_i, g_{i+1}), so D is the upper end of the last interval with a node
    /// below `gap_m` (rounded up to the next gap level, so it is an over-estimate), plus one
    /// interval against rounding in the interval index.
    #[inline]
    pub(crate) fn reach_du(&self, gap_m: f64) -> Option<f64> {
        // The gaps are ≥ 0: nothing is below a gap ≤ 0 (or NaN).
        if gap_m.is_nan() || gap_m <= 0.0 {
            return None;
        }
        // Nodes i with suffix_min[i] < gap form a prefix 0..n, n ≤ below[k] for gap ≤ k Δg.
        let k = fceil_usize(gap_m * self.inv_dg);
        let n = match self.below.get(k) {
            Some(&n) => n as usize,
            None => self.g.len() + 1,
        };
        if n == 0 {
            return None;
        }
        Some((n + 1) as f64 / self.inv_h)
    }

    /// The separation at Δu (clamped to ≥ 0), m; None beyond the window.
    #[inline]
    pub(crate) fn at(&self, du: f64) -> Option<f64> {
        let x = du.max(0.0) * self.inv_h;
        let i = x as usize;
        if i >= self.g.len() {
            return None;
        }
        let [a, b] = self.g[i];
        Some(a + (x - i as f64) * b)
    }
}

//! Tooth damage: the boolean [`DamageMask`] over a [`ToothGrid`], the [`ToothDamage`] trait and
//! the shapes a fault catalogue can name: the paper's chip, tip loss, breakage and missing tooth
//! (Matania et al., "Helical gear tooth breakage", Structural Health Monitoring 2025,
//! doi:10.1177/14759217251369337), and the plane chip, rectangle and surface spall.
//!
//! Conventions (see [`ToothGrid`]): x is the height above the root circle, H = r_a − r_f the
//! tooth height; z' is the axial position measured from the end face at slice 0, W = b the face
//! width. A cell is removed when its centre lies in the removed region.
//!
//! So that a non-empty shape never vanishes on a coarse grid, each shape names one cell it
//! always removes when its region is non-empty: the corner cell (slice 0, top height cell) for
//! the corner shapes (chip, tip loss, breakage, plane chip), the cell holding the region's
//! centre for the rectangle and the spall. Every corner shape removes a region that contains
//! the tip corner at z' = 0 and grows towards it (if (z', x) is removed so is every
//! (z'' ≤ z', x'' ≥ x)), so the corner rule keeps the masks of nested corner shapes nested.
//!
//! How the mask acts (mesh-stiffness): a slice of the damaged tooth carries no load while its
//! contact point lies in a removed cell, and its full healthy stiffness otherwise. The mask is
//! only consulted at the contact point, so every shape removes *contact*; the body stiffness of
//! the slices that still touch is the healthy one. A [`Spall`] is therefore represented exactly
//! by the cells of its patch, like any other shape; it differs from a [`Rectangle`] only in
//! its shape (an ellipse) and in what its [`DamageMask::removed_fraction`] means (the
//! thickness-weighted patch area, not the small volume of the pit).

use serde::{Deserialize, Serialize};

use crate::slices::ToothGrid;
use crate::wheel::Wheel;

/// A boolean grid (slices × heights) over one tooth: `true` where material is present.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DamageMask {
    n_slices: usize,
    n_heights: usize,
    /// Row-major: index = slice * n_heights + height.
    cells: Vec<bool>,
}

impl DamageMask {
    /// A mask with every cell present (a healthy tooth).
    pub fn intact(grid: &ToothGrid) -> Self {
        Self {
            n_slices: grid.n_slices(),
            n_heights: grid.n_heights(),
            cells: vec![true; grid.n_slices() * grid.n_heights()],
        }
    }
    /// A mask with every cell removed (a missing tooth).
    pub fn all_removed(grid: &ToothGrid) -> Self {
        Self {
            n_slices: grid.n_slices(),
            n_heights: grid.n_heights(),
            cells: vec![false; grid.n_slices() * grid.n_heights()],
        }
    }
    /// A mask removing the cells whose centre satisfies `removed(z'/W, x/H)`; when `non_empty`
    /// the corner cell (slice 0, top) is removed too (see the module docs).
    pub fn from_region(
        grid: &ToothGrid,
        non_empty: bool,
        removed: impl Fn(f64, f64) -> bool,
    ) -> Self {
        let mut m = Self::intact(grid);
        for j in 0..m.n_slices {
            let zf = grid.slice_axial_fraction(j);
            for i in 0..m.n_heights {
                if removed(zf, grid.cell_height_fraction(i)) {
                    m.cells[j * m.n_heights + i] = false;
                }
            }
        }
        if non_empty && let Some(c) = m.cells.get_mut(m.n_heights - 1) {
            *c = false;
        }
        m
    }
    /// Removes the cell holding the point (z'/W = `zf`, x/H = `xf`) when no cell is removed
    /// yet (the fallback that keeps a small non-empty region from vanishing on a coarse grid).
    fn remove_if_intact(&mut self, zf: f64, xf: f64) {
        if !self.is_intact() {
            return;
        }
        let index = |f: f64, n: usize| ((f.clamp(0.0, 1.0) * n as f64) as usize).min(n - 1);
        let (j, i) = (index(zf, self.n_slices), index(xf, self.n_heights));
        self.set(j, i, false);
    }
    /// Number of slices.
    pub fn n_slices(&self) -> usize {
        self.n_slices
    }
    /// Number of height cells.
    pub fn n_heights(&self) -> usize {
        self.n_heights
    }
    /// Whether material is present in cell (`slice`, `height`); `false` out of range.
    pub fn present(&self, slice: usize, height: usize) -> bool {
        if slice >= self.n_slices || height >= self.n_heights {
            return false;
        }
        self.cells[slice * self.n_heights + height]
    }
    /// Whether material is present in `slice` at radius `r` (`false` outside the tooth).
    pub fn present_at(&self, grid: &ToothGrid, slice: usize, r: f64) -> bool {
        grid.height_index(r).is_some_and(|i| self.present(slice, i))
    }
    /// Marks cell (`slice`, `height`) present or removed; out-of-range indices are ignored.
    pub fn set(&mut self, slice: usize, height: usize, present: bool) {
        if slice < self.n_slices && height < self.n_heights {
            self.cells[slice * self.n_heights + height] = present;
        }
    }
    /// Fraction of the tooth volume removed, each cell weighted by the tooth thickness at its
    /// centre radius (volume ≈ Σ 2 h(r) Δr Δz over the cells). 0 for an intact tooth, 1 for a
    /// missing one.
    pub fn removed_fraction(&self, grid: &ToothGrid, wheel: &Wheel) -> f64 {
        let weights: Vec<f64> = (0..self.n_heights)
            .map(|i| {
                wheel
                    .half_thickness_at(grid.cell_radius(i))
                    .unwrap_or(0.0)
                    .max(0.0)
            })
            .collect();
        let mut total = 0.0;
        let mut removed = 0.0;
        for j in 0..self.n_slices {
            for (i, w) in weights.iter().enumerate() {
                total += w;
                if !self.cells[j * self.n_heights + i] {
                    removed += w;
                }
            }
        }
        if total > 0.0 { removed / total } else { 0.0 }
    }
    /// Number of removed cells.
    pub fn removed_cells(&self) -> usize {
        self.cells.iter().filter(|c| !**c).count()
    }
    /// True when every cell is present.
    pub fn is_intact(&self) -> bool {
        self.cells.iter().all(|c| *c)
    }
    /// True when every cell is removed.
    pub fn is_all_removed(&self) -> bool {
        self.cells.iter().all(|c| !*c)
    }
    /// True when every cell present in `self` is present in `other` too, i.e. `self`'s
    /// material ⊆ `other`'s (`self` has at least the damage of `other`). False for masks of
    /// different sizes.
    pub fn material_within(&self, other: &DamageMask) -> bool {
        self.n_slices == other.n_slices
            && self.n_heights == other.n_heights
            && self.cells.iter().zip(&other.cells).all(|(a, b)| !*a || *b)
    }
    /// Rows of the mask (one per slice, `true` = present), for plotting.
    pub fn rows(&self) -> impl Iterator<Item = &[bool]> {
        self.cells.chunks(self.n_heights)
    }
}

/// A tooth-damage shape: builds the mask of one tooth on a grid. New shapes (pitting, cracks)
/// implement this.
pub trait ToothDamage: Send + Sync + std::fmt::Debug {
    /// Short name of the shape (e.g. `"chip"`).
    fn name(&self) -> &str;
    /// The mask of the damaged tooth on `grid`.
    fn mask(&self, grid: &ToothGrid) -> DamageMask;
}

/// A planar corner chip from the tip at the end face z' = 0 (the paper's CT shape): removed where
/// z' < w·W and x > H − h·H·(1 − z'/(w·W)), with x the height above the root circle and
/// H = r_a − r_f.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chip {
    /// w: axial extent of the chip as a fraction of the face width, (0, 1].
    pub width_fraction: f64,
    /// h: radial depth of the chip at the end face as a fraction of the tooth height, (0, 1].
    pub height_fraction: f64,
}

impl Chip {
    fn removes(&self, zf: f64, xf: f64) -> bool {
        let (w, h) = (self.width_fraction, self.height_fraction);
        w > 0.0 && zf < w && xf > 1.0 - h * (1.0 - zf / w)
    }
    fn non_empty(&self) -> bool {
        self.width_fraction > 0.0 && self.height_fraction > 0.0
    }
}

impl ToothDamage for Chip {
    fn name(&self) -> &str {
        "chip"
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        DamageMask::from_region(grid, self.non_empty(), |z, x| self.removes(z, x))
    }
}

/// Loss of the tip over the whole face width: removed where x > H − t·H.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TipLoss {
    /// t: lost height as a fraction of the tooth height, (0, 1].
    pub height_fraction: f64,
}

impl TipLoss {
    fn removes(&self, _zf: f64, xf: f64) -> bool {
        xf > 1.0 - self.height_fraction
    }
}

impl ToothDamage for TipLoss {
    fn name(&self) -> &str {
        "tip_loss"
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        DamageMask::from_region(grid, self.height_fraction > 0.0, |z, x| self.removes(z, x))
    }
}

/// A broken tooth: a corner chip plus a tip loss over the whole face width (the union).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Breakage {
    /// Chip w (fraction of the face width).
    pub chip_width_fraction: f64,
    /// Chip h (fraction of the tooth height).
    pub chip_height_fraction: f64,
    /// Tip loss t (fraction of the tooth height).
    pub tip_loss_fraction: f64,
}

impl Breakage {
    /// The chip part.
    pub fn chip(&self) -> Chip {
        Chip {
            width_fraction: self.chip_width_fraction,
            height_fraction: self.chip_height_fraction,
        }
    }
    /// The tip-loss part.
    pub fn tip_loss(&self) -> TipLoss {
        TipLoss {
            height_fraction: self.tip_loss_fraction,
        }
    }
}

impl ToothDamage for Breakage {
    fn name(&self) -> &str {
        "breakage"
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        let (c, t) = (self.chip(), self.tip_loss());
        DamageMask::from_region(grid, c.non_empty() || t.height_fraction > 0.0, |z, x| {
            c.removes(z, x) || t.removes(z, x)
        })
    }
}

/// The whole tooth removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Missing {}

impl ToothDamage for Missing {
    fn name(&self) -> &str {
        "missing"
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        DamageMask::all_removed(grid)
    }
}

/// A corner chip cut by a plane through the whole tooth thickness at angle θ to the end face
/// and depth d: removed where z' cos θ + (H − x) sin θ < d (lengths in metres).
///
/// The plane contains the tooth's thickness direction; in the flank's (z', x) plane it is the
/// line at angle θ to the end face (z' = 0) whose distance from the tip corner (z' = 0, x = H)
/// is d. θ = 0 cuts a slab parallel to the end face (z' < d), θ = 90° a tip loss (x > H − d).
/// The chip reaches d / cos θ along the tip and d / sin θ down the end face; while both fit on
/// the tooth (d ≤ W cos θ and d ≤ H sin θ) it is the paper's triangular chip with
/// w W = d / cos θ and h H = d / sin θ (see [`PlaneChip::from_chip`]).
///
/// Removed flank area, triangle regime: A = d² / sin 2θ, so the depth removing a fraction f of
/// the flank area W·H is d = √(f W H sin 2θ); in general see [`PlaneChip::flank_area_fraction`].
/// Removed volume (thickness-weighted, what a sweep at constant removed volume needs):
/// [`PlaneChip::volume_fraction`] and, for the depth, [`PlaneChip::for_volume_fraction`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneChip {
    /// θ: angle between the cut plane and the end face, degrees, in [0, 90].
    pub angle_deg: f64,
    /// d: distance from the tip corner of the end face to the cut plane, mm, > 0.
    pub depth_mm: f64,
}

/// sin θ, cos θ of an angle in degrees, with the exact values at 0° and 90°.
fn sin_cos_deg(angle_deg: f64) -> (f64, f64) {
    if angle_deg <= 0.0 {
        (0.0, 1.0)
    } else if angle_deg >= 90.0 {
        (1.0, 0.0)
    } else {
        angle_deg.to_radians().sin_cos()
    }
}

/// Bisection for the root of an increasing `g` on [lo, hi] (g(lo) ≤ 0 ≤ g(hi)).
fn bisect(mut lo: f64, mut hi: f64, g: impl Fn(f64) -> f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Half tooth thickness at the midpoints of `n` equal height steps from root to tip.
struct ThicknessProfile {
    height_m: f64,
    dx: f64,
    half: Vec<f64>,
    total: f64,
}

impl ThicknessProfile {
    fn new(wheel: &Wheel) -> Self {
        let n = 20_000;
        let height_m = wheel.tooth_height_m();
        let dx = height_m / n as f64;
        let half: Vec<f64> = (0..n)
            .map(|i| {
                wheel
                    .half_thickness_at(wheel.root_radius_m + (i as f64 + 0.5) * dx)
                    .unwrap_or(0.0)
                    .max(0.0)
            })
            .collect();
        let total = half.iter().sum::<f64>();
        Self {
            height_m,
            dx,
            half,
            total,
        }
    }
    /// Σ_i s_i L̄_i / (W Σ_i s_i): s_i the half thickness at the midpoint of height step i and
    /// L̄_i the mean removed axial length over the step (`removed_length(x_lo, x_hi)`, exact
    /// for the piecewise-linear L of a plane chip, so the result is continuous in the depth).
    fn fraction(&self, face_width_m: f64, removed_length: impl Fn(f64, f64) -> f64) -> f64 {
        if self.total <= 0.0 || face_width_m <= 0.0 {
            return 0.0;
        }
        let s: f64 = self
            .half
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let lo = i as f64 * self.dx;
                h * removed_length(lo, lo + self.dx).clamp(0.0, face_width_m)
            })
            .sum();
        s / (face_width_m * self.total)
    }
}

/// Mean of clamp(α + β x, 0, w) over x ∈ [lo, hi] (lo < hi), exactly.
fn mean_clamped_linear(alpha: f64, beta: f64, lo: f64, hi: f64, w: f64) -> f64 {
    let g = |x: f64| alpha + beta * x;
    // Antiderivative of clamp(g, 0, w) from lo, on pieces split where g crosses 0 and w.
    let mut cuts = vec![lo, hi];
    if beta != 0.0 {
        for level in [0.0, w] {
            let x = (level - alpha) / beta;
            if x > lo && x < hi {
                cuts.push(x);
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let total: f64 = cuts
        .windows(2)
        .map(|c| {
            let (a, b) = (c[0], c[1]);
            let mid = g(0.5 * (a + b));
            let v = if mid <= 0.0 {
                0.0
            } else if mid >= w {
                w
            } else {
                mid // linear on the piece: its mean is the value at the midpoint
            };
            v * (b - a)
        })
        .sum();
    total / (hi - lo)
}

impl PlaneChip {
    /// The plane chip at `angle_deg` with depth `depth_m` (metres).
    pub fn from_depth_m(angle_deg: f64, depth_m: f64) -> Self {
        Self {
            angle_deg,
            depth_mm: depth_m * 1e3,
        }
    }
    /// The depth d, m.
    pub fn depth_m(&self) -> f64 {
        self.depth_mm * 1e-3
    }
    /// The plane chip removing the same region as the triangular `chip` on a tooth of face
    /// width `face_width_m` and height `tooth_height_m`: θ = atan(w W / (h H)),
    /// d = w W · h H / √((w W)² + (h H)²).
    pub fn from_chip(chip: &Chip, face_width_m: f64, tooth_height_m: f64) -> Self {
        let a = chip.width_fraction * face_width_m;
        let b = chip.height_fraction * tooth_height_m;
        Self::from_depth_m(a.atan2(b).to_degrees(), a * b / a.hypot(b))
    }
    /// Whether the point at axial position `z_m` (from the end face) and `below_tip_m` below the
    /// tip circle (H − x) is removed.
    fn removes_m(&self, z_m: f64, below_tip_m: f64) -> bool {
        let (s, c) = sin_cos_deg(self.angle_deg);
        z_m * c + below_tip_m * s < self.depth_m()
    }
    /// Mean removed axial length (clipped to `face_width_m`) over the heights [`x_lo`, `x_hi`]
    /// above the root on a tooth of height `tooth_height_m`: L(x) = clamp((d − (H − x) sin θ)
    /// / cos θ, 0, W), and W · [H − x < d] at θ = 90°.
    fn mean_removed_length_m(
        &self,
        tooth_height_m: f64,
        face_width_m: f64,
        x_lo: f64,
        x_hi: f64,
    ) -> f64 {
        let (s, c) = sin_cos_deg(self.angle_deg);
        let d = self.depth_m();
        if c > 0.0 {
            // (d − (H − x) s) / c = α + β x
            let alpha = (d - tooth_height_m * s) / c;
            mean_clamped_linear(alpha, s / c, x_lo, x_hi, face_width_m)
        } else {
            let from = (tooth_height_m - d).clamp(x_lo, x_hi);
            face_width_m * (x_hi - from) / (x_hi - x_lo)
        }
    }
    /// Removed fraction of the flank area W·H (the area of the region in the (z', x) plane), in
    /// closed form: with a = cos θ, b = sin θ and F(t) = max(t, 0)²,
    /// A = [F(d) − F(d − aW) − F(d − bH) + F(d − aW − bH)] / (2ab) for 0° < θ < 90°,
    /// min(d, W)·H at θ = 0 and W·min(d, H) at θ = 90°. (Evaluated as the exact integral of the
    /// clipped boundary line along the axis it is least steep to, which equals the formula and
    /// stays accurate near 0° and 90° where the formula cancels.)
    pub fn flank_area_fraction(&self, face_width_m: f64, tooth_height_m: f64) -> f64 {
        let (w, h, d) = (face_width_m, tooth_height_m, self.depth_m());
        if !(w > 0.0 && h > 0.0 && d > 0.0) {
            return 0.0;
        }
        let (b, a) = sin_cos_deg(self.angle_deg);
        // Region a p + b q < d over p ∈ [0, W] (axial) and q ∈ [0, H] (below the tip).
        let area = if a >= b {
            h * mean_clamped_linear(d / a, -b / a, 0.0, h, w)
        } else {
            w * mean_clamped_linear(d / b, -a / b, 0.0, w, h)
        };
        (area / (w * h)).clamp(0.0, 1.0)
    }
    /// The depth d (m) removing a fraction `fraction` in (0, 1] of the flank area at
    /// `angle_deg` (√(f W H sin 2θ) in the triangle regime; bisection on the closed form in
    /// general). `None` for a fraction outside (0, 1] or a non-positive size.
    pub fn depth_m_for_area_fraction(
        angle_deg: f64,
        fraction: f64,
        face_width_m: f64,
        tooth_height_m: f64,
    ) -> Option<f64> {
        if !(fraction > 0.0 && fraction <= 1.0 && face_width_m > 0.0 && tooth_height_m > 0.0) {
            return None;
        }
        let hi = face_width_m + tooth_height_m;
        Some(bisect(0.0, hi, |d| {
            Self::from_depth_m(angle_deg, d).flank_area_fraction(face_width_m, tooth_height_m)
                - fraction
        }))
    }
    /// Removed fraction of the tooth volume on `wheel` with face width `face_width_m`, each
    /// height weighted by the tooth thickness there: ∫ s(x) L(x) dx / (W ∫ s(x) dx) with s the
    /// half thickness and L(x) = min(W, max(0, (d − (H − x) sin θ) / cos θ)) the removed axial
    /// length (20 000 height steps, L averaged exactly over each). The limit of
    /// [`DamageMask::removed_fraction`] on fine grids.
    pub fn volume_fraction(&self, wheel: &Wheel, face_width_m: f64) -> f64 {
        let p = ThicknessProfile::new(wheel);
        p.fraction(face_width_m, |a, b| {
            self.mean_removed_length_m(p.height_m, face_width_m, a, b)
        })
    }
    /// The plane chip at `angle_deg` whose [`volume_fraction`](Self::volume_fraction) on
    /// `wheel` (face width `face_width_m`) is `fraction` in (0, 1) (bisection on the depth to
    /// machine precision). `None` for a fraction outside (0, 1), an angle outside [0°, 90°] or
    /// a non-positive face width.
    pub fn for_volume_fraction(
        wheel: &Wheel,
        face_width_m: f64,
        angle_deg: f64,
        fraction: f64,
    ) -> Option<Self> {
        if !(fraction > 0.0
            && fraction < 1.0
            && (0.0..=90.0).contains(&angle_deg)
            && face_width_m > 0.0)
        {
            return None;
        }
        let p = ThicknessProfile::new(wheel);
        let hi = face_width_m + p.height_m;
        let d = bisect(0.0, hi, |d| {
            let c = Self::from_depth_m(angle_deg, d);
            p.fraction(face_width_m, |a, b| {
                c.mean_removed_length_m(p.height_m, face_width_m, a, b)
            }) - fraction
        });
        Some(Self::from_depth_m(angle_deg, d))
    }
}

impl ToothDamage for PlaneChip {
    fn name(&self) -> &str {
        "plane_chip"
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        let (w, h) = (grid.face_width_m(), grid.tooth_height_m());
        DamageMask::from_region(grid, self.depth_mm > 0.0, |z, x| {
            self.removes_m(z * w, (1.0 - x) * h)
        })
    }
}

impl Chip {
    /// Removed fraction of the tooth volume (thickness-weighted, see
    /// [`PlaneChip::volume_fraction`]) on `wheel` with face width `face_width_m`.
    pub fn volume_fraction(&self, wheel: &Wheel, face_width_m: f64) -> f64 {
        PlaneChip::from_chip(self, face_width_m, wheel.tooth_height_m())
            .volume_fraction(wheel, face_width_m)
    }
}

/// A rectangular region of the (z', x) plane through the whole tooth thickness: removed where
/// `axial_start_fraction` ≤ z'/W < `axial_end_fraction` and `height_start_fraction` ≤ x/H <
/// `height_end_fraction` (cell centres). On a grid of N_s slices that is the slices j with
/// start ≤ (j + ½)/N_s < end, and likewise for the heights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rectangle {
    /// Start of the axial range, fraction of the face width from the end face at slice 0, [0, 1).
    pub axial_start_fraction: f64,
    /// End of the axial range (exclusive), fraction of the face width, (start, 1].
    pub axial_end_fraction: f64,
    /// Start of the height range, fraction of the tooth height above the root circle, [0, 1).
    pub height_start_fraction: f64,
    /// End of the height range (exclusive), fraction of the tooth height, (start, 1].
    pub height_end_fraction: f64,
}

impl ToothDamage for Rectangle {
    fn name(&self) -> &str {
        "rectangle"
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        let (z0, z1) = (self.axial_start_fraction, self.axial_end_fraction);
        let (x0, x1) = (self.height_start_fraction, self.height_end_fraction);
        let mut m = DamageMask::from_region(grid, false, |z, x| {
            (z0..z1).contains(&z) && (x0..x1).contains(&x)
        });
        if z1 > z0 && x1 > x0 {
            m.remove_if_intact(0.5 * (z0 + z1), 0.5 * (x0 + x1));
        }
        m
    }
}

/// A surface spall: an elliptical patch of the flank, centred at (`axial_centre_fraction` W,
/// `height_centre_fraction` H) with axial and radial diameters `axial_size_fraction` W and
/// `height_size_fraction` H, where the flank makes no contact. Removed where
/// ((z'/W − c_z) / (a/2))² + ((x/H − c_x) / (h/2))² < 1 (cell centres; the patch is clipped to
/// the tooth).
///
/// The mask is binary over (slice, height) and the mesh consults it only at the contact
/// point, so the patch's cells are simply removed from contact; the tooth body's stiffness
/// stays healthy (as it does for every shape here). [`DamageMask::removed_fraction`] of a
/// spall is the thickness-weighted patch area, not the pit's (small) volume. A patch wholly
/// below the start of the active profile never meets the contact and leaves the mesh healthy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spall {
    /// Axial position of the patch centre, fraction of the face width from the end face at
    /// slice 0, [0, 1].
    pub axial_centre_fraction: f64,
    /// Height of the patch centre above the root circle, fraction of the tooth height, [0, 1].
    pub height_centre_fraction: f64,
    /// Axial diameter of the patch, fraction of the face width, (0, 1].
    pub axial_size_fraction: f64,
    /// Radial diameter of the patch, fraction of the tooth height, (0, 1].
    pub height_size_fraction: f64,
}

impl ToothDamage for Spall {
    fn name(&self) -> &str {
        "spall"
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        let (cz, cx) = (self.axial_centre_fraction, self.height_centre_fraction);
        let (az, ax) = (
            0.5 * self.axial_size_fraction,
            0.5 * self.height_size_fraction,
        );
        let mut m = DamageMask::from_region(grid, false, |z, x| {
            az > 0.0 && ax > 0.0 && ((z - cz) / az).powi(2) + ((x - cx) / ax).powi(2) < 1.0
        });
        if az > 0.0 && ax > 0.0 {
            m.remove_if_intact(cz, cx);
        }
        m
    }
}

/// The damage shapes a catalogue file can name, tagged by `kind` (`chip`, `tip_loss`,
/// `breakage`, `missing`, `plane_chip`, `rectangle`, `spall`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum DamageShape {
    /// [`Chip`].
    Chip(Chip),
    /// [`TipLoss`].
    TipLoss(TipLoss),
    /// [`Breakage`].
    Breakage(Breakage),
    /// [`Missing`].
    Missing(Missing),
    /// [`PlaneChip`].
    PlaneChip(PlaneChip),
    /// [`Rectangle`].
    Rectangle(Rectangle),
    /// [`Spall`].
    Spall(Spall),
}

impl DamageShape {
    /// The shape as a trait object.
    pub fn as_damage(&self) -> &dyn ToothDamage {
        match self {
            DamageShape::Chip(s) => s,
            DamageShape::TipLoss(s) => s,
            DamageShape::Breakage(s) => s,
            DamageShape::Missing(s) => s,
            DamageShape::PlaneChip(s) => s,
            DamageShape::Rectangle(s) => s,
            DamageShape::Spall(s) => s,
        }
    }
    /// The `kind` key of the shape in a catalogue file.
    pub fn kind(&self) -> &'static str {
        match self {
            DamageShape::Chip(_) => "chip",
            DamageShape::TipLoss(_) => "tip_loss",
            DamageShape::Breakage(_) => "breakage",
            DamageShape::Missing(_) => "missing",
            DamageShape::PlaneChip(_) => "plane_chip",
            DamageShape::Rectangle(_) => "rectangle",
            DamageShape::Spall(_) => "spall",
        }
    }
    /// The parameters of the shape with their catalogue keys, in declaration order.
    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        match self {
            DamageShape::Chip(c) => vec![
                ("width_fraction", c.width_fraction),
                ("height_fraction", c.height_fraction),
            ],
            DamageShape::TipLoss(t) => vec![("height_fraction", t.height_fraction)],
            DamageShape::Breakage(b) => vec![
                ("chip_width_fraction", b.chip_width_fraction),
                ("chip_height_fraction", b.chip_height_fraction),
                ("tip_loss_fraction", b.tip_loss_fraction),
            ],
            DamageShape::Missing(_) => vec![],
            DamageShape::PlaneChip(p) => {
                vec![("angle_deg", p.angle_deg), ("depth_mm", p.depth_mm)]
            }
            DamageShape::Rectangle(r) => vec![
                ("axial_start_fraction", r.axial_start_fraction),
                ("axial_end_fraction", r.axial_end_fraction),
                ("height_start_fraction", r.height_start_fraction),
                ("height_end_fraction", r.height_end_fraction),
            ],
            DamageShape::Spall(s) => vec![
                ("axial_centre_fraction", s.axial_centre_fraction),
                ("height_centre_fraction", s.height_centre_fraction),
                ("axial_size_fraction", s.axial_size_fraction),
                ("height_size_fraction", s.height_size_fraction),
            ],
        }
    }
    /// Every problem with the shape's values: (key, what is wrong), empty when valid.
    pub fn check(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let mut need = |key: &'static str, v: f64, ok: bool, range: &str| {
            if !(v.is_finite() && ok) {
                out.push((key, format!("must be in {range}, got {v}")));
            }
        };
        let mut order = Vec::new();
        let frac = |v: f64| v > 0.0 && v <= 1.0;
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        match self {
            DamageShape::Chip(_) | DamageShape::TipLoss(_) | DamageShape::Breakage(_) => {
                for (key, v) in self.parameters() {
                    need(key, v, frac(v), "(0, 1]");
                }
            }
            DamageShape::Missing(_) => {}
            DamageShape::PlaneChip(p) => {
                need(
                    "angle_deg",
                    p.angle_deg,
                    (0.0..=90.0).contains(&p.angle_deg),
                    "[0, 90]",
                );
                need("depth_mm", p.depth_mm, p.depth_mm > 0.0, "(0, ∞)");
            }
            DamageShape::Rectangle(r) => {
                let pairs = [
                    (
                        "axial_start_fraction",
                        r.axial_start_fraction,
                        "axial_end_fraction",
                        r.axial_end_fraction,
                    ),
                    (
                        "height_start_fraction",
                        r.height_start_fraction,
                        "height_end_fraction",
                        r.height_end_fraction,
                    ),
                ];
                for (ka, a, kb, b) in pairs {
                    need(ka, a, unit(a) && a < 1.0, "[0, 1)");
                    need(kb, b, unit(b) && b > 0.0, "(0, 1]");
                    if a.is_finite() && b.is_finite() && a >= b {
                        order.push((kb, format!("must be greater than {ka} = {a}, got {b}")));
                    }
                }
            }
            DamageShape::Spall(s) => {
                need(
                    "axial_centre_fraction",
                    s.axial_centre_fraction,
                    unit(s.axial_centre_fraction),
                    "[0, 1]",
                );
                need(
                    "height_centre_fraction",
                    s.height_centre_fraction,
                    unit(s.height_centre_fraction),
                    "[0, 1]",
                );
                need(
                    "axial_size_fraction",
                    s.axial_size_fraction,
                    frac(s.axial_size_fraction),
                    "(0, 1]",
                );
                need(
                    "height_size_fraction",
                    s.height_size_fraction,
                    frac(s.height_size_fraction),
                    "(0, 1]",
                );
            }
        }
        out.extend(order);
        out
    }
}

impl ToothDamage for DamageShape {
    fn name(&self) -> &str {
        self.as_damage().name()
    }
    fn mask(&self, grid: &ToothGrid) -> DamageMask {
        self.as_damage().mask(grid)
    }
}

//! Multi-slice discretisation of the face width and the tooth grid on which damage masks live.

use crate::error::{GeomError, Result};
use crate::params::Member;

/// The face width cut into slices of equal width (the multi-slice method). Slice j is a spur pair whose
/// contact lags along the line of action by (z_j + b/2) tan β_b; in mesh cycles that is
/// (z_j + b/2) tan β_b / p_bt, and the lag across the whole face is b tan β_b / p_bt = ε_β.
#[derive(Debug, Clone, PartialEq)]
pub struct Slices {
    /// Width of one slice Δb = b / N_s, m.
    pub width_m: f64,
    /// Axial centre of slice j measured from the face centre, ascending, m.
    pub z_m: Vec<f64>,
    /// Lag of slice j's contact, in mesh cycles: (z_j + b/2) tan β_b / p_bt.
    pub lag_cycles: Vec<f64>,
    /// Lag across one slice width, Δb tan β_b / p_bt (so `n × lag_step_cycles` = ε_β and
    /// `lag_cycles[last] + lag_step_cycles / 2` = ε_β).
    pub lag_step_cycles: f64,
}

impl Slices {
    /// `n` ≥ 1 slices over face width `b`; `k` = tan β_b / p_bt (cycles per metre).
    pub(crate) fn new(b: f64, k: f64, n: usize) -> Self {
        let width = b / n as f64;
        let z_m: Vec<f64> = (0..n)
            .map(|j| -b / 2.0 + (j as f64 + 0.5) * width)
            .collect();
        let lag_cycles = z_m.iter().map(|z| (z + b / 2.0) * k).collect();
        Self {
            width_m: width,
            z_m,
            lag_cycles,
            lag_step_cycles: width * k,
        }
    }
    /// Number of slices.
    pub fn len(&self) -> usize {
        self.z_m.len()
    }
    /// Never true (at least one slice).
    pub fn is_empty(&self) -> bool {
        self.z_m.is_empty()
    }
    /// Total lag across the face, Σ_j lag step = ε_β, in mesh cycles.
    pub fn total_lag_cycles(&self) -> f64 {
        self.lag_step_cycles * self.len() as f64
    }
}

/// The grid over one tooth of a wheel: `n_slices` cells along the face width (slice j as in
/// [`Slices`], slice 0 at the end face z = −b/2) × `n_heights` cells of equal radial height
/// from the root radius r_f to the tip radius r_a.
///
/// Height convention: x = r − r_f, the height above the root circle; the tooth height
/// H = r_a − r_f (the whole depth). Axial convention: z' = z + b/2, measured from the end face
/// at slice 0.
#[derive(Debug, Clone, PartialEq)]
pub struct ToothGrid {
    member: Member,
    face_width_m: f64,
    root_radius_m: f64,
    tip_radius_m: f64,
    n_slices: usize,
    n_heights: usize,
}

impl ToothGrid {
    /// A grid over a tooth of `member` with face width `face_width_m` and radii
    /// `root_radius_m` < `tip_radius_m`.
    pub fn new(
        member: Member,
        face_width_m: f64,
        root_radius_m: f64,
        tip_radius_m: f64,
        n_slices: usize,
        n_heights: usize,
    ) -> Result<Self> {
        if n_slices == 0 {
            return Err(GeomError::EmptyGrid {
                what: "number of slices",
                value: n_slices,
            });
        }
        if n_heights == 0 {
            return Err(GeomError::EmptyGrid {
                what: "number of height cells",
                value: n_heights,
            });
        }
        if !(root_radius_m.is_finite() && tip_radius_m.is_finite() && tip_radius_m > root_radius_m)
        {
            return Err(GeomError::OutOfRange {
                what: "tip radius (m)",
                value: tip_radius_m,
                min: root_radius_m,
                max: f64::INFINITY,
            });
        }
        if !(face_width_m.is_finite() && face_width_m > 0.0) {
            return Err(GeomError::OutOfRange {
                what: "face width (m)",
                value: face_width_m,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        Ok(Self {
            member,
            face_width_m,
            root_radius_m,
            tip_radius_m,
            n_slices,
            n_heights,
        })
    }
    /// Number of slices along the face width.
    pub fn n_slices(&self) -> usize {
        self.n_slices
    }
    /// Number of height cells (root → tip).
    pub fn n_heights(&self) -> usize {
        self.n_heights
    }
    /// The wheel whose tooth this is.
    pub fn member(&self) -> Member {
        self.member
    }
    /// Face width b, m.
    pub fn face_width_m(&self) -> f64 {
        self.face_width_m
    }
    /// Root radius r_f (bottom of cell 0), m.
    pub fn root_radius_m(&self) -> f64 {
        self.root_radius_m
    }
    /// Tip radius r_a (top of the last cell), m.
    pub fn tip_radius_m(&self) -> f64 {
        self.tip_radius_m
    }
    /// Tooth height H = r_a − r_f, m.
    pub fn tooth_height_m(&self) -> f64 {
        self.tip_radius_m - self.root_radius_m
    }
    /// Radial height of one cell, m.
    pub fn cell_height_m(&self) -> f64 {
        self.tooth_height_m() / self.n_heights as f64
    }
    /// Axial width of one slice, m.
    pub fn slice_width_m(&self) -> f64 {
        self.face_width_m / self.n_slices as f64
    }
    /// Height cell containing radius `r` (root radius → tip radius; the tip radius itself is in
    /// the last cell), `None` outside the tooth or for non-finite `r`.
    pub fn height_index(&self, r: f64) -> Option<usize> {
        if !(r >= self.root_radius_m && r <= self.tip_radius_m) {
            return None;
        }
        let i = ((r - self.root_radius_m) / self.cell_height_m()).floor() as usize;
        Some(i.min(self.n_heights - 1))
    }
    /// Radius at the centre of height cell `i`, m.
    pub fn cell_radius(&self, i: usize) -> f64 {
        self.root_radius_m + (i as f64 + 0.5) * self.cell_height_m()
    }
    /// Height fraction x / H at the centre of height cell `i`.
    pub fn cell_height_fraction(&self, i: usize) -> f64 {
        (i as f64 + 0.5) / self.n_heights as f64
    }
    /// Axial fraction z' / W at the centre of slice `j`, measured from the end face at slice 0.
    pub fn slice_axial_fraction(&self, j: usize) -> f64 {
        (j as f64 + 0.5) / self.n_slices as f64
    }
}

//! Simple mesh models for checks, examples and benchmarks (the real one is in
//! `mesh-stiffness`).

use mesh_stiffness::{MeshModel, SliceContact};

/// A spur-like rectangular-wave mesh: tooth pair i is in contact for s ∈ [i, i + ε) with
/// stiffness `pair_stiffness_n_per_m` spread uniformly over `slices` slices of the face, so the
/// GMS alternates between 1 and 2 pairs (1 < ε < 2). Optionally gear tooth 0 is damaged: its
/// pair stiffness is multiplied by `1 − fault_depth` (once per gear revolution).
#[derive(Debug, Clone, PartialEq)]
pub struct RectangularMesh {
    /// A constant stiffness in parallel (0 for a pure rectangular wave), N/m.
    pub base_stiffness_n_per_m: f64,
    /// Stiffness of one tooth pair, N/m.
    pub pair_stiffness_n_per_m: f64,
    /// Contact ratio ε (1 < ε < 2).
    pub contact_ratio: f64,
    /// Number of slices across the face.
    pub slices: usize,
    /// Face width, m.
    pub face_width_m: f64,
    /// Teeth on the gear (period of the fault).
    pub teeth_gear: u32,
    /// Relative stiffness loss of gear tooth 0's pair (0 = healthy).
    pub fault_depth: f64,
}

impl RectangularMesh {
    /// A healthy mesh.
    pub fn healthy(pair_stiffness_n_per_m: f64, contact_ratio: f64, teeth_gear: u32) -> Self {
        Self {
            base_stiffness_n_per_m: 0.0,
            pair_stiffness_n_per_m,
            contact_ratio,
            slices: 1,
            face_width_m: 0.03,
            teeth_gear,
            fault_depth: 0.0,
        }
    }

    fn pair_factor(&self, pair: i64) -> f64 {
        if self.fault_depth > 0.0 && pair.rem_euclid(i64::from(self.teeth_gear)) == 0 {
            1.0 - self.fault_depth
        } else {
            1.0
        }
    }
}

impl MeshModel for RectangularMesh {
    fn name(&self) -> &str {
        if self.fault_depth > 0.0 {
            "rectangular-faulty"
        } else {
            "rectangular"
        }
    }

    fn contacts(&self, s: f64, out: &mut Vec<SliceContact>) {
        out.clear();
        let n = self.slices.max(1);
        if self.base_stiffness_n_per_m > 0.0 {
            out.push(SliceContact {
                stiffness_n_per_m: self.base_stiffness_n_per_m,
                z_m: 0.0,
                error_m: 0.0,
                off_path: false,
            });
        }
        let i = s.floor() as i64;
        for pair in [i, i - 1] {
            if s >= pair as f64 && s < pair as f64 + self.contact_ratio {
                let k = self.pair_stiffness_n_per_m * self.pair_factor(pair) / n as f64;
                for j in 0..n {
                    let z = if n == 1 {
                        0.0
                    } else {
                        ((j as f64 + 0.5) / n as f64 - 0.5) * self.face_width_m
                    };
                    out.push(SliceContact {
                        stiffness_n_per_m: k,
                        z_m: z,
                        error_m: 0.0,
                        off_path: false,
                    });
                }
            }
        }
    }

    fn period_cycles(&self) -> f64 {
        if self.fault_depth > 0.0 {
            f64::from(self.teeth_gear)
        } else {
            1.0
        }
    }

    fn discontinuities(&self, s0: f64, s1: f64) -> Vec<f64> {
        let mut v = Vec::new();
        let mut i = (s0 - self.contact_ratio).floor() as i64;
        while (i as f64) < s1 {
            for s in [i as f64, i as f64 + self.contact_ratio] {
                if s >= s0 && s < s1 {
                    v.push(s);
                }
            }
            i += 1;
        }
        v.sort_by(f64::total_cmp);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangular_mesh_alternates_one_and_two_pairs() {
        // Reference: with ε = 1.6, two pairs for s mod 1 < 0.6, one pair otherwise.
        let m = RectangularMesh::healthy(2.0e8, 1.6, 35);
        assert_eq!(m.stiffness(10.3), 4.0e8);
        assert_eq!(m.stiffness(10.7), 2.0e8);
        let d = m.discontinuities(10.0, 11.0);
        assert_eq!(d.len(), 2);
        assert!((d[0] - 10.0).abs() < 1e-12 && (d[1] - 10.6).abs() < 1e-12);
    }
}

/// A smooth mesh: GMS k(s) = k_0 (1 + a cos 2πs), at the face centre, optionally with a smooth
/// once-per-gear-revolution dip of relative depth `fault_depth` (a raised-cosine over
/// `fault_width_cycles` mesh cycles, centred on s ≡ 0 mod z_gear): a localized tooth fault
/// without stiffness jumps.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothMesh {
    /// Mean stiffness, N/m.
    pub mean_stiffness_n_per_m: f64,
    /// Relative amplitude of the mesh-frequency variation.
    pub variation: f64,
    /// Teeth on the gear (period of the fault).
    pub teeth_gear: u32,
    /// Relative depth of the fault dip (0: healthy).
    pub fault_depth: f64,
    /// Width of the dip, mesh cycles.
    pub fault_width_cycles: f64,
}

impl SmoothMesh {
    /// Stiffness at `s`.
    pub fn k(&self, s: f64) -> f64 {
        let mut k = self.mean_stiffness_n_per_m
            * (1.0 + self.variation * (std::f64::consts::TAU * s).cos());
        if self.fault_depth > 0.0 {
            let z = f64::from(self.teeth_gear);
            let x = s - (s / z).round() * z;
            let hw = 0.5 * self.fault_width_cycles;
            if x.abs() < hw {
                k *= 1.0 - self.fault_depth * 0.5 * (1.0 + (std::f64::consts::PI * x / hw).cos());
            }
        }
        k
    }
}

impl MeshModel for SmoothMesh {
    fn name(&self) -> &str {
        if self.fault_depth > 0.0 {
            "smooth-faulty"
        } else {
            "smooth"
        }
    }

    fn contacts(&self, s: f64, out: &mut Vec<SliceContact>) {
        out.clear();
        out.push(SliceContact {
            stiffness_n_per_m: self.k(s),
            z_m: 0.0,
            error_m: 0.0,
            off_path: false,
        });
    }

    fn period_cycles(&self) -> f64 {
        if self.fault_depth > 0.0 {
            f64::from(self.teeth_gear)
        } else {
            1.0
        }
    }
}

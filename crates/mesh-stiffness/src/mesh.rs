//! The multi-slice helical mesh with the damage-mask fault layer, tabulated once.
//!
//! ## Kinematics
//! The transverse path of contact runs from A (engagement) to E (separation), of length
//! g_α = ε_α p_bt. Tooth pair n (pinion tooth n mod z_p with gear tooth n mod z_g) touches in
//! slice j, whose contact lags by λ_j = (z_j + b/2) tan β_b / p_bt mesh cycles (docs/model.md, reference values),
//! at the roll position u = s − n − λ_j ∈ [0, ε_α] (mesh cycles since that slice engaged), i.e.
//! at l = l_A + u p_bt from T1. Only slices with u on the active path count. A pair is therefore
//! in contact for ε_γ = ε_α + ε_β cycles, and one gear revolution is z_g cycles in which a given
//! gear tooth passes once.
//!
//! ## Fault layer (the source paper's binary matrix)
//! The faulty tooth's damage mask (slice × tooth-height cell) multiplies each slice's stiffness
//! at the height where that slice touches, before the sum over slices and pairs:
//! K(s) = Σ_pairs Σ_slices mask · k_slice(u). A missing tooth removes the pair entirely.
//! Several teeth of either wheel may be damaged: each has its own layer, and a pair whose
//! pinion and gear teeth are both damaged touches only where both are present.
//!
//! ## Tabulation
//! The per-slice stiffness k(u) = Δb · k_pw(l(u)) is tabulated at `path_points` equally spaced
//! u and interpolated linearly; the mask becomes a piecewise-constant function of u per slice
//! with exact breakpoints at the height-cell boundaries. An evaluation is a lookup and a sum.

use gear_geom::{DamageMask, FaultState, GearPair, Member, ToothGrid};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::din3962::{PitchErrors, PitchTolerances, ProfileErrors};
use crate::error::{Result, StiffnessError};
use crate::iso6336::{self, IsoEstimate, IsoInput};
use crate::offpath::CornerTable;
use crate::params::{ErrorCoupling, SliceModelKind, StiffnessParams};
use crate::pem::{LineOfAction, Material, PemPairStiffness, ToothSection, rack_root_half_angle};
use crate::piecewise::{CHECK_POINT, Fitter, NC, PhaseGrid, horner, sample_points};
use crate::slice::{IsoConstantStiffness, SliceStiffness};
use crate::{MeshModel, MeshMoments, SliceContact};

/// The ISO 6336-1 method B estimate of a pair (C_M = 0.8, C_R = 1).
pub fn iso_estimate(pair: &GearPair) -> Result<IsoEstimate> {
    let p = pair.params();
    iso6336::method_b(&IsoInput {
        teeth_pinion: pair.pinion().teeth,
        teeth_gear: pair.gear().teeth,
        profile_shift_pinion: pair.pinion().profile_shift,
        profile_shift_gear: pair.gear().profile_shift,
        helix_angle_rad: pair.helix_angle_rad(),
        base_helix_angle_rad: pair.base_helix_angle_rad(),
        normal_pressure_angle_rad: pair.normal_pressure_angle_rad(),
        dedendum_factor: p.dedendum_factor,
        transverse_contact_ratio: pair.contact_ratio().transverse,
        face_width_m: pair.face_width_m(),
    })
}

/// The line of action of a pair.
pub fn line_of_action(pair: &GearPair) -> LineOfAction {
    let (start_m, end_m) = pair.path_of_contact_m();
    LineOfAction {
        tangent_length_m: pair.line_of_action_m(),
        start_m,
        end_m,
        base_pitch_m: pair.transverse_base_pitch_m(),
    }
}

/// The transverse tooth section of wheel `m` of a pair, for the potential-energy method.
pub fn tooth_section(pair: &GearPair, m: Member) -> Result<ToothSection> {
    let w = pair.wheel(m);
    let p = pair.params();
    let s = ToothSection {
        teeth: w.teeth,
        base_radius_m: w.base_radius_m,
        root_radius_m: w.root_radius_m,
        tip_radius_m: w.tip_radius_m,
        bore_radius_m: w.bore_radius_m,
        base_half_angle_rad: w.base_half_angle(),
        root_half_angle_rad: rack_root_half_angle(
            w.teeth,
            pair.normal_module_m(),
            pair.transverse_module_m(),
            pair.normal_pressure_angle_rad(),
            p.dedendum_factor,
            p.root_fillet_factor,
        ),
    };
    s.check()?;
    Ok(s)
}

/// The potential-energy pair stiffness of a pair's transverse section.
pub fn pem_model(pair: &GearPair, params: &StiffnessParams) -> Result<PemPairStiffness> {
    PemPairStiffness::new(
        tooth_section(pair, Member::Pinion)?,
        tooth_section(pair, Member::Gear)?,
        line_of_action(pair),
        Material {
            youngs_modulus_pa: params.youngs_modulus_pa(),
            poisson_ratio: params.poisson_ratio,
        },
    )
}

/// The slice model chosen by `params.model`.
pub fn slice_model(pair: &GearPair, params: &StiffnessParams) -> Result<Box<dyn SliceStiffness>> {
    Ok(match params.model {
        SliceModelKind::Pem => Box::new(pem_model(pair, params)?),
        SliceModelKind::Iso6336 => Box::new(IsoConstantStiffness::from_estimate(
            &iso_estimate(pair)?,
            pair.path_of_contact_m(),
        )?),
    })
}

/// A damage mask on one tooth, for [`TabulatedMesh::with_model`] (one tooth) and
/// [`TabulatedMesh::with_faults`] (any number of teeth of either wheel).
#[derive(Debug, Clone, Copy)]
pub struct FaultSpec<'a> {
    /// The wheel carrying the damaged tooth.
    pub member: Member,
    /// Index of the damaged tooth on that wheel.
    pub tooth: u32,
    /// The grid the mask lives on (must be the pair's grid for `member` with the mesh's slices).
    pub grid: &'a ToothGrid,
    /// The mask (true = material present).
    pub mask: &'a DamageMask,
}

/// The fault layer, reduced to a piecewise-constant presence per slice along u.
#[derive(Debug, Clone)]
struct FaultLayer {
    member: Member,
    tooth: u32,
    /// Interior breakpoints in u (ascending); interval i is [breaks[i-1], breaks[i]).
    breaks: Vec<f64>,
    /// present[j * n_intervals + i].
    present: Vec<bool>,
    n_intervals: usize,
    all_removed: bool,
    /// The slices with at least one removed interval (ascending).
    damaged: Vec<usize>,
    /// Per slice, 1 + the index of its start-side (gear tip) corner in [`OffPath::corners`]
    /// (0: none); empty without off-path contact.
    corner_start: Vec<u32>,
    /// The same for the end-side (pinion tip) corner.
    corner_end: Vec<u32>,
    /// Per slice, the hull [lo, hi] of the roll positions u at which one of its corners can
    /// list a candidate (empty: lo > hi), and the hull over all slices: a prefilter of the
    /// off-path list (empty without off-path contact).
    cand_window: Vec<[f64; 2]>,
    cand_hull: [f64; 2],
}

impl FaultLayer {
    #[inline]
    fn present(&self, j: usize, u: f64) -> bool {
        let i = self.breaks.partition_point(|&b| b <= u);
        self.present[j * self.n_intervals + i]
    }

    /// The layer of a pair touching only where both `self` and `other` are present (the union
    /// of the breakpoints; `member` and `tooth` are `self`'s).
    fn intersect(&self, other: &FaultLayer, n_slices: usize, eps_alpha: f64) -> FaultLayer {
        let mut breaks: Vec<f64> = self.breaks.iter().chain(&other.breaks).copied().collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let n_intervals = breaks.len() + 1;
        let mut bounds = Vec::with_capacity(n_intervals + 1);
        bounds.push(0.0);
        bounds.extend_from_slice(&breaks);
        bounds.push(eps_alpha);
        let mut present = Vec::with_capacity(n_slices * n_intervals);
        for j in 0..n_slices {
            for w in bounds.windows(2) {
                let u = 0.5 * (w[0] + w[1]);
                present.push(self.present(j, u) && other.present(j, u));
            }
        }
        let damaged = (0..n_slices)
            .filter(|&j| present[j * n_intervals..(j + 1) * n_intervals].contains(&false))
            .collect();
        FaultLayer {
            member: self.member,
            tooth: self.tooth,
            breaks,
            present,
            n_intervals,
            all_removed: self.all_removed || other.all_removed,
            damaged,
            corner_start: Vec::new(),
            corner_end: Vec::new(),
            cand_window: Vec::new(),
            cand_hull: [f64::INFINITY, f64::NEG_INFINITY],
        }
    }
}

/// The fault layers of all damaged teeth, looked up by a pair's (pinion tooth, gear tooth).
#[derive(Debug, Clone, Default)]
struct FaultLayers {
    /// One layer per damaged tooth (pinion and gear), in the order given.
    teeth: Vec<FaultLayer>,
    /// Per pinion tooth: 1 + index into `teeth`, 0 when intact (empty: no pinion damage).
    by_pinion: Vec<u32>,
    /// The same per gear tooth.
    by_gear: Vec<u32>,
    /// (pinion entry, gear entry, layer) for the pairs whose teeth are both damaged.
    both: Vec<(u32, u32, FaultLayer)>,
}

impl FaultLayers {
    /// The layers of `layers` (faulty ones only), layers of one tooth merged, with the
    /// combined layer of every damaged pinion tooth that meets a damaged gear tooth.
    fn new(layers: Vec<FaultLayer>, teeth: (u32, u32), n_slices: usize, eps_alpha: f64) -> Self {
        let mut out = Self::default();
        for l in layers {
            if !(l.all_removed || l.present.iter().any(|p| !p)) {
                continue;
            }
            match out
                .teeth
                .iter_mut()
                .find(|o| o.member == l.member && o.tooth == l.tooth)
            {
                Some(o) => *o = o.intersect(&l, n_slices, eps_alpha),
                None => out.teeth.push(l),
            }
        }
        for (k, l) in out.teeth.iter().enumerate() {
            let (table, z) = match l.member {
                Member::Pinion => (&mut out.by_pinion, teeth.0),
                Member::Gear => (&mut out.by_gear, teeth.1),
            };
            table.resize(z as usize, 0);
            if let Some(e) = table.get_mut(l.tooth as usize) {
                *e = k as u32 + 1;
            }
        }
        // Pinion tooth a meets gear tooth b in pair n iff n ≡ a (mod z_p) and n ≡ b (mod z_g),
        // i.e. iff a ≡ b (mod gcd(z_p, z_g)).
        let g = gcd(u64::from(teeth.0), u64::from(teeth.1)).max(1);
        for (ip, lp) in out.teeth.iter().enumerate() {
            for (ig, lg) in out.teeth.iter().enumerate() {
                if lp.member == Member::Pinion
                    && lg.member == Member::Gear
                    && u64::from(lp.tooth) % g == u64::from(lg.tooth) % g
                {
                    let c = lp.intersect(lg, n_slices, eps_alpha);
                    out.both.push((ip as u32 + 1, ig as u32 + 1, c));
                }
            }
        }
        out
    }

    /// The layer of the pair of pinion tooth `tp` and gear tooth `tg`, None when both intact.
    #[inline]
    fn of(&self, tp: usize, tg: usize) -> Option<&FaultLayer> {
        let ip = self.by_pinion.get(tp).copied().unwrap_or(0);
        let ig = self.by_gear.get(tg).copied().unwrap_or(0);
        match (ip, ig) {
            (0, 0) => None,
            (k, 0) | (0, k) => self.teeth.get(k as usize - 1),
            (a, b) => self
                .both
                .iter()
                .find(|c| c.0 == a && c.1 == b)
                .map(|c| &c.2),
        }
    }
}

/// One tip corner that may touch the mating flank off the path of contact.
#[derive(Debug, Clone)]
struct Corner {
    /// Roll position where the corner meets the line of action, cycles (0: the gear's tip at
    /// A; ε_α: the pinion's tip at E; between: the edge of a shortened tooth).
    u: f64,
    /// Start side (gear corner, candidates at u < `u`) or end side (pinion corner, u > `u`).
    start: bool,
    /// Stiffness of a slice loaded there (the slice stiffness at `u`), N/m.
    k: f64,
    /// Tip relief of the corner's wheel at the corner's radius, m.
    relief: f64,
    table: CornerTable,
}

impl Corner {
    /// How far inside the path a contact point still counts as at the corner: the half-step
    /// ramp `half` of an intact end (a corner at 0 or ε_α), none at a damaged tooth's edge.
    #[inline(always)]
    fn end_tol(&self, half: f64, eps_alpha: f64) -> f64 {
        let at_end = if self.start {
            self.u <= 0.0
        } else {
            self.u >= eps_alpha
        };
        if at_end { half } else { 0.0 }
    }
}

/// The off-path (tip-corner) contact candidates of a mesh.
#[derive(Debug, Clone)]
struct OffPath {
    corners: Vec<Corner>,
    /// Indices of the intact teeth's corners (gear tip at A, pinion tip at E) in `corners`.
    intact: [Option<usize>; 2],
    /// Lowest and highest roll position at which any corner has a candidate, cycles.
    reach: (f64, f64),
}

/// Where one pair sits in the table (the aligned moments' per-slice helper).
struct SliceAt<'a> {
    i0: i64,
    fr: f64,
    u0: f64,
    ep: &'a [[f64; 2]],
    eg: &'a [[f64; 2]],
    /// The slices touching the path, [j0, j1).
    j0: usize,
    j1: usize,
    /// The unclamped bounds of that range (the slices wholly on the path are lo_raw + 1 ..
    /// hi_raw − 1).
    lo_raw: i64,
    hi_raw: i64,
}

/// The exact piecewise-polynomial table of an aligned mesh's intact sums
/// ([`TabulatedMesh::moment_table`]).
#[derive(Debug, Clone)]
struct MomentTable {
    grid: PhaseGrid,
    /// Per interval: Σ k, Σ k z, Σ k z² of the intact pairs.
    k: Vec<[[f64; NC]; 3]>,
    /// Per interval: the intact pairs' z_min, z_max.
    zb: Vec<[f64; 2]>,
    /// Σ k e of the pinion's separations, row c · intervals + i for cycle c mod z_p (empty
    /// without errors).
    ep: Vec<[f64; NC]>,
    /// The same for the gear's, cycle c mod z_g.
    eg: Vec<[f64; NC]>,
}

/// One tooth pair's slices in contact at a mesh position.
struct PairSpan<'a> {
    n: i64,
    j0: usize,
    j1: usize,
    /// Roll position of slice 0 (slice j: u0 − j · lag step), cycles.
    u0: f64,
    /// Table index and fraction of slice 0 (slice j: index i0 − j m, same fraction).
    i0: i64,
    fr0: f64,
    fault: Option<&'a FaultLayer>,
    ep: &'a [[f64; 2]],
    eg: &'a [[f64; 2]],
}

impl PairSpan<'_> {
    #[inline]
    fn error(&self, i: usize, fr: f64) -> f64 {
        match (self.ep.get(i), self.eg.get(i)) {
            (Some([a, da]), Some([b, db])) => a + b + fr * (da + db),
            _ => 0.0,
        }
    }
}

/// What the mesh looks like at one mesh position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshState {
    /// Total mesh stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Tooth pairs with at least one slice in (load-carrying) contact.
    pub pairs_in_contact: usize,
    /// Total length of the contact lines (slices in contact × Δb / cos β_b), m.
    pub contact_length_m: f64,
    /// Stiffness-weighted mean axial position of the contact, from the face centre, m.
    pub load_centre_m: f64,
    /// Stiffness-weighted mean profile-error separation of the slices in contact, m.
    pub excitation_m: f64,
}

/// The multi-slice mesh of one health state, tabulated once; implements [`MeshModel`].
#[derive(Debug, Clone)]
pub struct TabulatedMesh {
    name: String,
    model_name: String,
    teeth: (u32, u32),
    /// 1 / z_p, 1 / z_g.
    inv_teeth: (f64, f64),
    eps_alpha: f64,
    eps_beta: f64,
    slice_width_m: f64,
    contact_length_per_slice_m: f64,
    z_m: Vec<f64>,
    lag0: f64,
    lag_step: f64,
    inv_lag_step: f64,
    inv_du: f64,
    /// 1 / m_step (0 when m_step = 0).
    inv_m: f64,
    /// Σ z_j, Σ z_j², Σ z_j³ and max z_j² over all slices (a spur pair touches with every
    /// slice at once).
    z_sums: [f64; 4],
    /// Table intervals per slice lag step (0: the grid is not aligned with the slices — spur,
    /// or slices finer than the tabulation — and each slice is located by its own u).
    m_step: usize,
    last: usize,
    k_tab: Vec<f64>,
    /// (k_i, k_{i+1} − k_i) per tabulation interval (the hot-path form of `k_tab`).
    k_lin: Vec<[f64; 2]>,
    /// Prefix sums along each residue class i ≡ r (mod m_step) of the table intervals, for the
    /// O(1) moments of a pair's bulk: (a, q a, q² a, b, q b, q² b) with (a, b) = `k_lin[i]` and
    /// q = i / m_step. Empty when the grid is not aligned (m_step = 0).
    pre_k: Vec<[f64; 6]>,
    /// The same for the error products of each pinion / gear tooth, `last` per tooth:
    /// (a e, a d + b e, b d) with (e, d) the tooth's error interval (the equivalent coupling
    /// needs only Σ k e).
    pre_ep: Vec<[f64; 3]>,
    pre_eg: Vec<[f64; 3]>,
    fault: FaultLayers,
    /// Off-path contact candidates (None: `off_path_contact = false`).
    off: Option<OffPath>,
    errors: Option<(ProfileErrors, ProfileErrors)>,
    pitch: Option<(PitchErrors, PitchErrors)>,
    /// Lead crowning of both wheels as the coefficient c of the separation c z² (m⁻¹; 0: none).
    crown_c: f64,
    /// Per tooth, (e_i, e_{i+1} − e_i) along u for the pinion and the gear (gear reversed:
    /// its ŝ = 1 − u/ε_α), `points − 1` intervals per tooth: the no-load separation of the
    /// tooth's profile error, pitch deviation and tip relief; empty without any of them.
    err_p: Vec<[f64; 2]>,
    err_g: Vec<[f64; 2]>,
    stiffness_period: u32,
    period: f64,
    error_coupling: ErrorCoupling,
    has_errors: bool,
    /// The exact table of the intact pairs' moment sums, built on first use.
    moment_table: std::sync::OnceLock<Option<Box<MomentTable>>>,
}

/// Σ over the residue chain lo, lo + m, …, hi of a prefix-summed table starting at `off`.
#[inline(always)]
fn prefix_range<const C: usize>(
    pre: &[[f64; C]],
    off: usize,
    lo: usize,
    hi: usize,
    m: usize,
) -> [f64; C] {
    let top = pre[off + hi];
    if lo >= m {
        let bot = pre[off + lo - m];
        std::array::from_fn(|c| top[c] - bot[c])
    } else {
        top
    }
}

/// ⌊x⌋ for finite |x| < 2^62 without a libm call (the hot path runs it several times per pair).
#[inline]
fn ffloor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// ⌈x⌉ for finite |x| < 2^62.
#[inline]
fn fceil(x: f64) -> f64 {
    -ffloor(-x)
}

/// n mod z in 0..z (`n.rem_euclid(z)`) for |n| < 2^50 and 0 < z < 2^20, from the float
/// quotient corrected exactly: the two integer divisions per evaluation were a visible share
/// of the hot paths.
#[inline]
fn rem_teeth(n: i64, z: usize, inv_z: f64) -> usize {
    let z = z as i64;
    let mut r = n - ffloor(n as f64 * inv_z) as i64 * z;
    if r < 0 {
        r += z;
    } else if r >= z {
        r -= z;
    }
    r as usize
}

/// Most coefficients one moment table may hold (32 MiB): a finer tabulation (`path_points`)
/// or a gear of very many teeth is evaluated pair by pair instead, at the speed of before.
const MOMENT_TABLE_MAX_VALUES: usize = 1 << 22;

/// Whether the moment table of `n` intervals per cycle fits [`MOMENT_TABLE_MAX_VALUES`]:
/// per interval 3 × 6 stiffness coefficients and 2 bounds, and with errors 6 per pinion and
/// per gear tooth.
fn moment_table_fits(n: usize, zp: usize, zg: usize, errors: bool) -> bool {
    let per = 3 * NC + 2 + if errors { (zp + zg) * NC } else { 0 };
    n.checked_mul(per)
        .is_some_and(|v| v <= MOMENT_TABLE_MAX_VALUES)
}

/// x mod z for x < 2 z (an integer division costs more than the rest of a lookup).
#[inline(always)]
fn wrap(x: usize, z: usize) -> usize {
    if x >= z { x - z } else { x }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

impl TabulatedMesh {
    /// The mesh of `pair` in health state `fault` (healthy or a catalogue fault), with the slice
    /// model, slices, tabulation and profile errors of `params`.
    pub fn new(pair: &GearPair, params: &StiffnessParams, fault: &FaultState) -> Result<Self> {
        params.validate()?;
        let model = slice_model(pair, params)?;
        // Every damaged tooth of the state, each on its wheel's grid.
        let teeth = fault.damaged_teeth();
        let grid_of = |m: Member| -> Result<Option<ToothGrid>> {
            Ok(if teeth.iter().any(|t| t.member == m) {
                Some(pair.tooth_grid(m, params.slices, params.mask_height_cells)?)
            } else {
                None
            })
        };
        let grids = (grid_of(Member::Pinion)?, grid_of(Member::Gear)?);
        let masks: Vec<(&gear_geom::DamagedTooth, &ToothGrid, DamageMask)> = teeth
            .iter()
            .filter_map(|t| {
                let g = match t.member {
                    Member::Pinion => grids.0.as_ref(),
                    Member::Gear => grids.1.as_ref(),
                }?;
                Some((t, g, t.mask(g)))
            })
            .collect();
        let specs: Vec<FaultSpec<'_>> = masks
            .iter()
            .map(|(t, grid, mask)| FaultSpec {
                member: t.member,
                tooth: t.tooth,
                grid,
                mask,
            })
            .collect();
        let mut m = Self::with_faults(pair, params, model.as_ref(), &specs)?;
        m.name = format!("{}/{}", model.name(), fault.name);
        Ok(m)
    }

    /// The healthy mesh of `pair`.
    pub fn healthy(pair: &GearPair, params: &StiffnessParams) -> Result<Self> {
        params.validate()?;
        let model = slice_model(pair, params)?;
        let mut m = Self::with_model(pair, params, model.as_ref(), None)?;
        m.name = format!("{}/healthy", model.name());
        Ok(m)
    }

    /// The mesh with any slice model and an optional damage mask. The mask must live on the
    /// pair's grid for its wheel with `params.slices` slices (a typed error otherwise).
    pub fn with_model(
        pair: &GearPair,
        params: &StiffnessParams,
        model: &dyn SliceStiffness,
        fault: Option<FaultSpec<'_>>,
    ) -> Result<Self> {
        Self::with_faults(pair, params, model, fault.as_slice())
    }

    /// The mesh with any slice model and damage masks on any number of teeth of either wheel
    /// (none: healthy). Each mask must live on the pair's grid for its wheel with
    /// `params.slices` slices (a typed error otherwise); two masks on one tooth combine (the
    /// tooth touches where both are present).
    pub fn with_faults(
        pair: &GearPair,
        params: &StiffnessParams,
        model: &dyn SliceStiffness,
        faults: &[FaultSpec<'_>],
    ) -> Result<Self> {
        params.validate()?;
        let cr = pair.contact_ratio();
        let eps_alpha = cr.transverse;
        let slices = pair.slices(params.slices)?;
        let (l_a, l_e) = pair.path_of_contact_m();
        let p_bt = pair.transverse_base_pitch_m();
        for (field, value) in [
            ("contact_ratio", eps_alpha),
            ("base_pitch", p_bt),
            ("path_start", l_a),
            ("path_end", l_e),
        ] {
            if !value.is_finite() {
                return Err(StiffnessError::NonFinite { field, value });
            }
        }
        // Tabulation grid u_i = i du. For a helical mesh du divides the slice lag step
        // (lag step = m du), so all slices of one pair share the interpolation fraction and
        // their table indices step by m: the hot loop has no float→index conversion per slice.
        let du_req = eps_alpha / (params.path_points - 1) as f64;
        let (du, m_step) = if slices.lag_step_cycles >= du_req {
            let m = (slices.lag_step_cycles / du_req).ceil().max(1.0);
            (slices.lag_step_cycles / m, m as usize)
        } else {
            (du_req, 0)
        };
        let last = ((eps_alpha / du - 1e-9).ceil() as usize).max(1);
        let n_pts = last + 1;
        let mut k_tab = Vec::with_capacity(n_pts);
        let k_of = |u: f64| -> Result<f64> {
            let l = (l_a + u * p_bt).min(l_e);
            let k = model.stiffness_per_width(l)? * slices.width_m;
            if k.is_finite() && k >= 0.0 {
                Ok(k)
            } else {
                Err(StiffnessError::NonFinite {
                    field: "slice_stiffness",
                    value: k,
                })
            }
        };
        for i in 0..last {
            k_tab.push(k_of(i as f64 * du)?);
        }
        // The last node may lie beyond ε_α: extend the last interval linearly through k(ε_α).
        let u_pen = (last - 1) as f64 * du;
        let k_end = k_of(eps_alpha)?;
        let k_pen = k_tab[last - 1];
        k_tab.push(k_pen + (k_end - k_pen) * du / (eps_alpha - u_pen).max(1e-300));
        let (zp, zg) = (pair.pinion().teeth, pair.gear().teeth);

        let layers = faults
            .iter()
            .map(|f| Self::fault_layer(pair, params, *f, eps_alpha))
            .collect::<Result<Vec<_>>>()?;
        let mut fault = FaultLayers::new(layers, (zp, zg), params.slices, eps_alpha);

        let errors = if params.profile_errors {
            let grade = pair.params().din_quality;
            let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
            let ep = ProfileErrors::generate(grade, zp, params.path_points, &mut rng)?;
            let eg = ProfileErrors::generate(grade, zg, params.path_points, &mut rng)?;
            Some((ep, eg))
        } else {
            None
        };
        let pitch = if params.pitch_errors {
            let grade = params.pitch_grade.unwrap_or(pair.params().din_quality);
            // Their own stream of the pair's seed: switching them on or off leaves the
            // profile errors of that seed unchanged.
            let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
            rng.set_stream(1);
            let mn = pair.normal_module_m();
            let draw = |w: &gear_geom::Wheel, rng: &mut ChaCha8Rng| -> Result<PitchErrors> {
                let tol = PitchTolerances::for_grade(grade, mn, 2.0 * w.pitch_radius_m)?;
                PitchErrors::generate(tol, w.teeth, rng)
            };
            let pp = draw(pair.pinion(), &mut rng)?;
            let pg = draw(pair.gear(), &mut rng)?;
            Some((pp, pg))
        } else {
            None
        };
        let mods = (
            pair.params().pinion_modification,
            pair.params().gear_modification,
        );
        let relief = !(mods.0.tip_relief_um == 0.0 && mods.1.tip_relief_um == 0.0);
        let b = pair.face_width_m();
        let crown_c = (mods.0.crowning_um + mods.1.crowning_um) * 1e-6 * 4.0 / (b * b);
        let stiffness_period = match (fault.by_pinion.is_empty(), fault.by_gear.is_empty()) {
            (true, true) => 1,
            (false, true) => zp,
            (true, false) => zg,
            (false, false) => (u64::from(zp) / gcd(u64::from(zp), u64::from(zg))) as u32 * zg,
        };
        let period = if errors.is_some() || pitch.is_some() {
            let (a, b) = (u64::from(zp), u64::from(zg));
            (a / gcd(a, b) * b) as f64
        } else {
            f64::from(stiffness_period)
        };
        let k_lin: Vec<[f64; 2]> = k_tab.windows(2).map(|w| [w[0], w[1] - w[0]]).collect();
        // The no-load separation of each tooth at the u grid's nodes: profile error (pinion
        // ŝ = u/ε_α, gear ŝ = 1 − u/ε_α), tip relief at the contact point's roll distance on
        // that wheel (pinion d = l, gear d = T − l), and the tooth's pitch deviation projected
        // onto the line of action (r_b δθ = cos α_t times the arc on the reference circle).
        let t_len = pair.line_of_action_m();
        // Unclamped beyond ε_α: the last node then carries the relief's own continuation, so a
        // linear relief is exact at the tip (the profile errors clamp ŝ themselves).
        let node_l = |i: usize| l_a + i as f64 * du * p_bt;
        let relief_p: Vec<f64> = (0..n_pts)
            .map(|i| mods.0.relief_at(pair.pinion(), node_l(i)))
            .collect();
        let relief_g: Vec<f64> = (0..n_pts)
            .map(|i| mods.1.relief_at(pair.gear(), t_len - node_l(i)))
            .collect();
        let cos_at = pair.transverse_pressure_angle_rad().cos();
        let tooth_table = |pe: Option<&ProfileErrors>,
                           pitch: Option<&PitchErrors>,
                           relief: &[f64],
                           t: usize,
                           gear: bool|
         -> Vec<[f64; 2]> {
            let offset = pitch.map_or(0.0, |p| p.at(t) * cos_at);
            let e: Vec<f64> = (0..n_pts)
                .map(|i| {
                    let sh = (i as f64 * du / eps_alpha).min(1.0);
                    let prof = pe.map_or(0.0, |pe| pe.at(t, if gear { 1.0 - sh } else { sh }));
                    prof + relief[i] + offset
                })
                .collect();
            e.windows(2).map(|w| [w[0], w[1] - w[0]]).collect()
        };
        let (mut err_p, mut err_g) = (Vec::new(), Vec::new());
        if errors.is_some() || pitch.is_some() || relief {
            let pe = errors.as_ref();
            let pi = pitch.as_ref();
            for t in 0..zp as usize {
                err_p.extend(tooth_table(
                    pe.map(|e| &e.0),
                    pi.map(|p| &p.0),
                    &relief_p,
                    t,
                    false,
                ));
            }
            for t in 0..zg as usize {
                err_g.extend(tooth_table(
                    pe.map(|e| &e.1),
                    pi.map(|p| &p.1),
                    &relief_g,
                    t,
                    true,
                ));
            }
        }
        let has_errors = !err_p.is_empty() || crown_c != 0.0;
        let off = if params.off_path_contact {
            let k_at_u = |u: f64| -> f64 {
                let x = u.clamp(0.0, eps_alpha) / du;
                let i = (x as usize).min(last - 1);
                let [a, b] = k_lin[i];
                a + (x - i as f64) * b
            };
            Some(Self::off_path_corners(
                pair, params, &mut fault, eps_alpha, &k_at_u,
            ))
        } else {
            None
        };
        let z_sums = [
            slices.z_m.iter().sum(),
            slices.z_m.iter().map(|z| z * z).sum(),
            slices.z_m.iter().map(|z| z * z * z).sum(),
            slices.z_m.iter().map(|z| z * z).fold(0.0, f64::max),
        ];
        let (pre_k, pre_ep, pre_eg) = if m_step > 0 {
            let m = m_step;
            fn chain<const C: usize>(vals: &mut [[f64; C]], base: usize, m: usize, last: usize) {
                for i in m..last {
                    let prev = vals[base + i - m];
                    for (v, p) in vals[base + i].iter_mut().zip(prev) {
                        *v += p;
                    }
                }
            }
            let mut pk: Vec<[f64; 6]> = k_lin
                .iter()
                .enumerate()
                .map(|(i, &[a, b])| {
                    let q = (i / m) as f64;
                    [a, q * a, q * q * a, b, q * b, q * q * b]
                })
                .collect();
            chain(&mut pk, 0, m, last);
            let products = |err: &[[f64; 2]]| -> Vec<[f64; 3]> {
                let mut out: Vec<[f64; 3]> = err
                    .iter()
                    .enumerate()
                    .map(|(idx, &[e, d])| {
                        let [a, b] = k_lin[idx % last];
                        [a * e, a * d + b * e, b * d]
                    })
                    .collect();
                for t in 0..err.len() / last {
                    chain(&mut out, t * last, m, last);
                }
                out
            };
            (pk, products(&err_p), products(&err_g))
        } else {
            (Vec::new(), Vec::new(), Vec::new())
        };
        Ok(Self {
            error_coupling: params.error_coupling,
            has_errors,
            name: model.name().to_string(),
            model_name: model.name().to_string(),
            teeth: (zp, zg),
            inv_teeth: (1.0 / f64::from(zp), 1.0 / f64::from(zg)),
            eps_alpha,
            eps_beta: slices.total_lag_cycles(),
            slice_width_m: slices.width_m,
            contact_length_per_slice_m: slices.width_m / pair.base_helix_angle_rad().cos(),
            lag0: slices.lag_cycles.first().copied().unwrap_or(0.0),
            lag_step: slices.lag_step_cycles,
            inv_lag_step: if slices.lag_step_cycles > 0.0 {
                1.0 / slices.lag_step_cycles
            } else {
                0.0
            },
            z_m: slices.z_m,
            inv_du: 1.0 / du,
            inv_m: if m_step > 0 { 1.0 / m_step as f64 } else { 0.0 },
            z_sums,
            m_step,
            last,
            k_tab,
            k_lin,
            pre_k,
            pre_ep,
            pre_eg,
            fault,
            off,
            errors,
            pitch,
            crown_c,
            err_p,
            err_g,
            stiffness_period,
            period,
            moment_table: std::sync::OnceLock::new(),
        }
        .with_candidate_windows())
    }

    /// Fills every fault layer's [`FaultLayer::cand_window`]: a corner c lists a candidate at
    /// u only where [`Self::beyond_corner`] holds and its table has the distance, i.e. for u in
    /// (c.u − window, c.u + tol) at a start corner and (c.u − tol, c.u + window) at an end
    /// corner (tol the half-step ramp at an intact end); widened by 1e-9 cycles against
    /// rounding.
    fn with_candidate_windows(mut self) -> Self {
        let Some(op) = self.off.as_ref() else {
            return self;
        };
        let half = 0.5 * self.lag_step;
        let eps_alpha = self.eps_alpha;
        let range = |ci: u32| -> Option<[f64; 2]> {
            let c = op.corners.get(ci.checked_sub(1)? as usize)?;
            let tol = c.end_tol(half, eps_alpha);
            Some(if c.start {
                [c.u - c.table.window, c.u + tol]
            } else {
                [c.u - tol, c.u + c.table.window]
            })
        };
        let fill = |fl: &mut FaultLayer| {
            let mut hull = [f64::INFINITY, f64::NEG_INFINITY];
            fl.cand_window = (0..fl.corner_start.len().max(fl.corner_end.len()))
                .map(|j| {
                    let mut w = [f64::INFINITY, f64::NEG_INFINITY];
                    for r in [
                        fl.corner_start.get(j).and_then(|&c| range(c)),
                        fl.corner_end.get(j).and_then(|&c| range(c)),
                    ]
                    .into_iter()
                    .flatten()
                    {
                        w = [w[0].min(r[0] - 1e-9), w[1].max(r[1] + 1e-9)];
                    }
                    hull = [hull[0].min(w[0]), hull[1].max(w[1])];
                    w
                })
                .collect();
            fl.cand_hull = hull;
        };
        let mut fault = std::mem::take(&mut self.fault);
        fault.teeth.iter_mut().for_each(fill);
        fault.both.iter_mut().for_each(|(_, _, fl)| fill(fl));
        self.fault = fault;
        self
    }

    /// The tip corners of the intact teeth and, per slice of each damaged tooth, the corner of
    /// its remaining material (the start of its first present stretch of the path is a gear
    /// corner, the end of its last one a pinion corner), attached to the fault layers.
    fn off_path_corners(
        pair: &GearPair,
        params: &StiffnessParams,
        fault: &mut FaultLayers,
        eps_alpha: f64,
        k_at_u: &dyn Fn(f64) -> f64,
    ) -> OffPath {
        let cap = params.off_path_max_separation_um * 1e-6;
        let (l_a, _) = pair.path_of_contact_m();
        let p_bt = pair.transverse_base_pitch_m();
        let mods = (
            pair.params().pinion_modification,
            pair.params().gear_modification,
        );
        let mut corners: Vec<Corner> = Vec::new();
        let corner_at = |u: f64, start: bool, corners: &mut Vec<Corner>| -> Option<usize> {
            if let Some(i) = corners.iter().position(|c| c.start == start && c.u == u) {
                return Some(i);
            }
            let (member, wheel, m) = if start {
                (Member::Gear, pair.gear(), &mods.1)
            } else {
                (Member::Pinion, pair.pinion(), &mods.0)
            };
            let r_t = pair.contact_radius(member, l_a + u * p_bt);
            let table = CornerTable::new(pair, member, r_t, u, cap)?;
            let rb = wheel.base_radius_m;
            let relief = m.relief_at(wheel, (r_t * r_t - rb * rb).max(0.0).sqrt());
            corners.push(Corner {
                u,
                start,
                k: k_at_u(u),
                relief,
                table,
            });
            Some(corners.len() - 1)
        };
        let intact = [
            corner_at(0.0, true, &mut corners),
            corner_at(eps_alpha, false, &mut corners),
        ];
        let n_slices = params.slices;
        let attach = |fl: &mut FaultLayer, corners: &mut Vec<Corner>| {
            let mut bounds = Vec::with_capacity(fl.n_intervals + 1);
            bounds.push(0.0);
            bounds.extend_from_slice(&fl.breaks);
            bounds.push(eps_alpha);
            let (mut cs, mut ce) = (vec![0u32; n_slices], vec![0u32; n_slices]);
            if !fl.all_removed {
                for j in 0..n_slices {
                    let row = &fl.present[j * fl.n_intervals..(j + 1) * fl.n_intervals];
                    let (Some(first), Some(last)) =
                        (row.iter().position(|&p| p), row.iter().rposition(|&p| p))
                    else {
                        continue;
                    };
                    let enc = |i: Option<usize>| i.map_or(0, |i| i as u32 + 1);
                    cs[j] = enc(corner_at(bounds[first], true, corners));
                    ce[j] = enc(corner_at(bounds[last + 1], false, corners));
                }
            }
            fl.corner_start = cs;
            fl.corner_end = ce;
        };
        for fl in fault.teeth.iter_mut() {
            attach(fl, &mut corners);
        }
        for (_, _, fl) in fault.both.iter_mut() {
            attach(fl, &mut corners);
        }
        let lo = corners
            .iter()
            .filter(|c| c.start)
            .map(|c| c.u - c.table.window)
            .fold(0.0, f64::min);
        let hi = corners
            .iter()
            .filter(|c| !c.start)
            .map(|c| c.u + c.table.window)
            .fold(eps_alpha, f64::max);
        OffPath {
            corners,
            intact,
            reach: (lo, hi),
        }
    }

    fn fault_layer(
        pair: &GearPair,
        params: &StiffnessParams,
        f: FaultSpec<'_>,
        eps_alpha: f64,
    ) -> Result<FaultLayer> {
        let wheel = pair.wheel(f.member);
        if f.tooth >= wheel.teeth {
            return Err(StiffnessError::ToothIndex {
                tooth: f.tooth,
                teeth: wheel.teeth,
            });
        }
        let g = f.grid;
        let shape_err = || StiffnessError::MaskShape {
            expected_slices: params.slices,
            expected_heights: g.n_heights(),
            got_slices: f.mask.n_slices(),
            got_heights: f.mask.n_heights(),
        };
        if f.mask.n_slices() != params.slices
            || g.n_slices() != params.slices
            || f.mask.n_heights() != g.n_heights()
        {
            return Err(shape_err());
        }
        let tol = 1e-9 * wheel.tip_radius_m;
        if g.member() != f.member
            || (g.root_radius_m() - wheel.root_radius_m).abs() > tol
            || (g.tip_radius_m() - wheel.tip_radius_m).abs() > tol
            || (g.face_width_m() - pair.face_width_m()).abs() > tol
        {
            return Err(StiffnessError::Geometry(format!(
                "damage-mask grid ({:?}, r {}..{} m, b {} m) is not the {:?}'s tooth grid \
                 (r {}..{} m, b {} m)",
                g.member(),
                g.root_radius_m(),
                g.tip_radius_m(),
                g.face_width_m(),
                f.member,
                wheel.root_radius_m,
                wheel.tip_radius_m,
                pair.face_width_m()
            )));
        }
        // u ↔ radius on the damaged wheel: l = l_A + u p_bt from T1.
        let (l_a, _) = pair.path_of_contact_m();
        let p_bt = pair.transverse_base_pitch_m();
        let t = pair.line_of_action_m();
        let rb = wheel.base_radius_m;
        let u_of_r = |r: f64| -> Option<f64> {
            if r <= rb {
                return None;
            }
            let d = (r * r - rb * rb).sqrt();
            let l = match f.member {
                Member::Pinion => d,
                Member::Gear => t - d,
            };
            Some((l - l_a) / p_bt)
        };
        let mut breaks: Vec<f64> = (1..g.n_heights())
            .filter_map(|i| u_of_r(g.root_radius_m() + i as f64 * g.cell_height_m()))
            .filter(|&u| u > 0.0 && u < eps_alpha)
            .collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let n_intervals = breaks.len() + 1;
        let mut bounds = Vec::with_capacity(n_intervals + 1);
        bounds.push(0.0);
        bounds.extend_from_slice(&breaks);
        bounds.push(eps_alpha);
        let mut present = Vec::with_capacity(params.slices * n_intervals);
        for j in 0..params.slices {
            for w in bounds.windows(2) {
                let u = 0.5 * (w[0] + w[1]);
                let r = pair.contact_radius(f.member, l_a + u * p_bt);
                let on = match g.height_index(r) {
                    Some(h) => f.mask.present(j, h),
                    None => !f.mask.is_all_removed(),
                };
                present.push(on);
            }
        }
        let damaged = (0..params.slices)
            .filter(|&j| present[j * n_intervals..(j + 1) * n_intervals].contains(&false))
            .collect();
        Ok(FaultLayer {
            member: f.member,
            tooth: f.tooth,
            breaks,
            present,
            damaged,
            n_intervals,
            all_removed: f.mask.is_all_removed(),
            corner_start: Vec::new(),
            corner_end: Vec::new(),
            cand_window: Vec::new(),
            cand_hull: [f64::INFINITY, f64::NEG_INFINITY],
        })
    }

    /// Model and state, e.g. `pem/BT3`.
    pub fn label(&self) -> &str {
        &self.name
    }

    /// The slice model's name (`pem`, `iso6336`, …).
    pub fn model_name(&self) -> &str {
        &self.model_name
    }

    /// Teeth (pinion, gear).
    pub fn teeth(&self) -> (u32, u32) {
        self.teeth
    }

    /// Transverse contact ratio ε_α (length of one slice's contact, in mesh cycles).
    pub fn transverse_contact_ratio(&self) -> f64 {
        self.eps_alpha
    }

    /// Overlap ratio ε_β (the lag across the face, in mesh cycles).
    pub fn overlap_ratio(&self) -> f64 {
        self.eps_beta
    }

    /// Total contact ratio ε_γ = ε_α + ε_β (how long one pair is in contact, mesh cycles).
    pub fn total_contact_ratio(&self) -> f64 {
        self.eps_alpha + self.eps_beta
    }

    /// Number of slices.
    pub fn n_slices(&self) -> usize {
        self.z_m.len()
    }

    /// Slice width Δb, m.
    pub fn slice_width_m(&self) -> f64 {
        self.slice_width_m
    }

    /// The tabulated per-slice stiffness (N/m) at u_i = i · [`table_step_cycles`]
    /// (the last node may lie just beyond ε_α, on the linear extension of the last interval).
    ///
    /// [`table_step_cycles`]: Self::table_step_cycles
    pub fn table(&self) -> &[f64] {
        &self.k_tab
    }

    /// Spacing of the tabulation in u, mesh cycles (at most ε_α / (path_points − 1); for a
    /// helical mesh an integer fraction of the slice lag step).
    pub fn table_step_cycles(&self) -> f64 {
        1.0 / self.inv_du
    }

    /// Period of the stiffness alone (1 healthy; z of the damaged wheel with a fault; the
    /// least common multiple of z_p and z_g with damage on both wheels), cycles.
    pub fn stiffness_period_cycles(&self) -> u32 {
        self.stiffness_period
    }

    /// The pair index n in [0, z) that carries the (first) damaged tooth (None when healthy).
    pub fn faulty_pair(&self) -> Option<i64> {
        self.fault.teeth.first().map(|f| i64::from(f.tooth))
    }

    /// The damaged teeth (wheel, tooth index) whose damage reaches the contact, in the order
    /// given (empty when healthy or when no damage meets the path of contact).
    pub fn damaged_teeth(&self) -> Vec<(Member, u32)> {
        self.fault
            .teeth
            .iter()
            .map(|f| (f.member, f.tooth))
            .collect()
    }

    /// The profile errors (pinion, gear), when switched on.
    pub fn profile_errors(&self) -> Option<&(ProfileErrors, ProfileErrors)> {
        self.errors.as_ref()
    }

    /// The pitch deviations (pinion, gear), when switched on.
    pub fn pitch_errors(&self) -> Option<&(PitchErrors, PitchErrors)> {
        self.pitch.as_ref()
    }

    /// The lead crowning of both wheels as the separation c z² it adds to a slice at axial
    /// position z: c, m⁻¹ (0 without crowning).
    pub fn crowning_coefficient(&self) -> f64 {
        self.crown_c
    }

    /// The no-load separation of tooth pair `n` at roll position `u` (mesh cycles, clamped to
    /// the path) and axial position `z_m`: profile errors, pitch deviations, tip relief and
    /// crowning of both teeth, m (the per-slice `error_m` of [`Self::contacts_per_slice`]).
    pub fn separation_m(&self, n: i64, u: f64, z_m: f64) -> f64 {
        let crown = self.crown(z_m);
        if self.err_p.is_empty() || !u.is_finite() {
            return crown;
        }
        let tp = n.rem_euclid(i64::from(self.teeth.0)) as usize;
        let tg = n.rem_euclid(i64::from(self.teeth.1)) as usize;
        let x = u.clamp(0.0, self.eps_alpha) * self.inv_du;
        let i = (x as usize).min(self.last - 1);
        let fr = x - i as f64;
        let [e1, d1] = self.err_p[tp * self.last + i];
        let [e2, d2] = self.err_g[tg * self.last + i];
        e1 + e2 + fr * (d1 + d2) + crown
    }

    /// The crowning separation of a slice at axial position z, m.
    #[inline(always)]
    fn crown(&self, z: f64) -> f64 {
        self.crown_c * z * z
    }

    #[inline]
    fn is_faulty(&self, n: i64) -> Option<&FaultLayer> {
        self.fault.of(
            n.rem_euclid(i64::from(self.teeth.0)) as usize,
            n.rem_euclid(i64::from(self.teeth.1)) as usize,
        )
    }

    /// The fault layer when the pair of pinion tooth `tp` and gear tooth `tg` carries a
    /// damaged tooth.
    #[inline]
    fn fault_of(&self, tp: usize, tg: usize) -> Option<&FaultLayer> {
        self.fault.of(tp, tg)
    }

    /// The range of slices j of pair `n` in contact at `s` (empty when none).
    #[inline]
    fn slice_range(&self, d: f64) -> (usize, usize) {
        let ns = self.z_m.len();
        let a = d - self.lag0; // u of slice 0
        if self.lag_step <= 0.0 {
            return if (0.0..=self.eps_alpha).contains(&a) {
                (0, ns)
            } else {
                (0, 0)
            };
        }
        // Slice j (centre u = a − j step) touches the path while −step/2 < u < ε_α + step/2
        // (see `entry_fraction`): (a − ε_α)/step − ½ ≤ j ≤ a/step + ½.
        let hi = a * self.inv_lag_step + 0.5;
        if hi < 0.0 {
            return (0, 0);
        }
        let lo = (fceil((a - self.eps_alpha) * self.inv_lag_step - 0.5) as i64).max(0) as usize;
        let hi = ((ffloor(hi) as i64 + 1) as usize).min(ns);
        (lo.min(hi), hi)
    }

    /// Calls `f` for every pair with slices in contact at `s` (damaged-away pairs skipped).
    #[inline]
    fn for_each_pair(&self, s: f64, mut f: impl FnMut(&PairSpan<'_>)) {
        if !s.is_finite() {
            return;
        }
        let half = 0.5 * self.lag_step;
        let n_hi = ffloor(s - self.lag0 + half) as i64;
        let n_lo = ffloor(s - self.lag0 - self.eps_alpha - self.eps_beta - half) as i64;
        let (zp, zg) = (self.teeth.0 as usize, self.teeth.1 as usize);
        // Tooth indices n mod z, stepped along n without a division per pair.
        let mut tp = rem_teeth(n_lo, zp, self.inv_teeth.0);
        let mut tg = rem_teeth(n_lo, zg, self.inv_teeth.1);
        let per = self.last;
        for n in n_lo..=n_hi {
            let (this_p, this_g) = (tp, tg);
            tp += 1;
            if tp == zp {
                tp = 0;
            }
            tg += 1;
            if tg == zg {
                tg = 0;
            }
            let d = s - n as f64;
            let (j0, j1) = self.slice_range(d);
            if j0 >= j1 {
                continue;
            }
            let fault = self.fault_of(this_p, this_g);
            if fault.is_some_and(|fl| fl.all_removed) {
                continue;
            }
            let (ep, eg): (&[[f64; 2]], &[[f64; 2]]) = if self.err_p.is_empty() {
                (&[], &[])
            } else {
                (
                    &self.err_p[this_p * per..(this_p + 1) * per],
                    &self.err_g[this_g * per..(this_g + 1) * per],
                )
            };
            let u0 = d - self.lag0;
            let x0 = u0 * self.inv_du;
            let i0 = ffloor(x0) as i64;
            f(&PairSpan {
                n,
                j0,
                j1,
                u0,
                i0,
                fr0: x0 - i0 as f64,
                fault,
                ep,
                eg,
            });
        }
    }

    /// Table interval and fraction of slice j of pair `p`.
    #[inline]
    fn locate(&self, p: &PairSpan<'_>, j: usize) -> (usize, f64) {
        if self.m_step == 0 {
            let x = self.u_of(p, j) * self.inv_du;
            let i = (x as usize).min(self.last - 1);
            return (i, x - i as f64);
        }
        let i = p.i0 - (j * self.m_step) as i64;
        if i >= 0 && (i as usize) < self.last {
            (i as usize, p.fr0)
        } else if i < 0 {
            (0, 0.0)
        } else {
            (self.last - 1, 1.0)
        }
    }

    /// The sub-range [ja, jb) of the pair's slices whose table index i0 − j m lies inside the
    /// table (the bulk, handled without per-slice index checks); slices outside it (at most
    /// one at each end, from rounding at u = 0 or ε_α) go through [`Self::locate`].
    #[inline]
    fn fast_range(&self, p: &PairSpan<'_>) -> (usize, usize) {
        if self.m_step == 0 || p.i0 < 0 {
            return (p.j1, p.j1);
        }
        let m = self.m_step as i64;
        let jb = ((self.div_m(p.i0) + 1) as usize).min(p.j1);
        let over = p.i0 - (self.last as i64 - 1);
        let ja = if over <= 0 {
            0
        } else {
            self.div_m(over + m - 1) as usize
        }
        .max(p.j0);
        // Only slices wholly on the path (fraction 1): step/2 ≤ u0 − j step ≤ ε_α − step/2.
        let full_lo = fceil((p.u0 - self.eps_alpha) * self.inv_lag_step + 0.5) as i64;
        let full_hi = ffloor(p.u0 * self.inv_lag_step - 0.5) as i64 + 1;
        let ja = ja.max(full_lo.max(0) as usize);
        let jb = jb.min(full_hi.max(0) as usize);
        if ja >= jb { (p.j1, p.j1) } else { (ja, jb) }
    }

    /// ⌊i / m_step⌋ for i ≥ 0 (m_step > 0) by a float estimate corrected exactly: an integer
    /// division per pair was a visible share of the moments' cost.
    #[inline]
    fn div_m(&self, i: i64) -> i64 {
        let m = self.m_step as i64;
        let mut q = (i as f64 * self.inv_m) as i64;
        while q * m > i {
            q -= 1;
        }
        while (q + 1) * m <= i {
            q += 1;
        }
        q
    }

    /// Table indices (lowest, highest) of the fast range [ja, jb), if not empty.
    #[inline]
    fn fast_indices(&self, p: &PairSpan<'_>, ja: usize, jb: usize) -> Option<(usize, usize)> {
        if jb <= ja {
            return None;
        }
        let hi = (p.i0 - (ja * self.m_step) as i64) as usize;
        let lo = hi - (jb - 1 - ja) * self.m_step;
        Some((lo, hi))
    }

    /// Roll position of slice j of pair `p`, clamped to the path, cycles.
    #[inline]
    fn u_of(&self, p: &PairSpan<'_>, j: usize) -> f64 {
        (p.u0 - j as f64 * self.lag_step).clamp(0.0, self.eps_alpha)
    }

    /// Weight of slice j of pair `p` on the path of contact. A slice spans one lag step of
    /// roll positions across its width (centre u = u0 − j step), so the contact line sweeps
    /// onto it over one lag step: the share x of the slice on the path goes 0 → 1 as the centre
    /// goes from −step/2 to +step/2, and back to 0 from ε_α − step/2 to ε_α + step/2. The
    /// weight is the C¹ smoothstep 3x² − 2x³ of that share (same area as x, so the mean
    /// stiffness is unchanged). The stiffness then has neither the slice-entry steps of a plain
    /// slicing (~Δb·k per slice, at 60 slices a 1.4 % staircase) nor slope jumps, and converges
    /// to the continuous contact line as the slices get finer. Spur meshes (no lag) keep their
    /// real whole-face steps.
    #[inline]
    fn entry_fraction(&self, p: &PairSpan<'_>, j: usize) -> f64 {
        if self.lag_step <= 0.0 {
            return 1.0;
        }
        let u = p.u0 - j as f64 * self.lag_step;
        let a = (u * self.inv_lag_step + 0.5).min((self.eps_alpha - u) * self.inv_lag_step + 0.5);
        let a = a.clamp(0.0, 1.0);
        a * a * (3.0 - 2.0 * a)
    }

    #[inline]
    fn k_at(&self, i: usize, fr: f64) -> f64 {
        let [a, b] = self.k_lin[i];
        a + fr * b
    }

    /// Visits every slice in contact at `s`: (pair n, slice j, stiffness N/m, error m).
    #[inline]
    fn visit(&self, s: f64, mut f: impl FnMut(i64, usize, f64, f64)) {
        self.for_each_pair(s, |p| {
            for j in p.j0..p.j1 {
                if let Some(fl) = p.fault
                    && !fl.present(j, self.u_of(p, j))
                {
                    continue;
                }
                let (i, fr) = self.locate(p, j);
                f(
                    p.n,
                    j,
                    self.k_at(i, fr) * self.entry_fraction(p, j),
                    p.error(i, fr) + self.crown(self.z_m[j]),
                );
            }
        });
    }

    /// Stiffness of pair `n` alone at `s` (the sum over its slices in contact), N/m.
    pub fn pair_stiffness(&self, n: i64, s: f64) -> f64 {
        let mut k = 0.0;
        self.visit(s, |m, _, kk, _| {
            if m == n {
                k += kk;
            }
        });
        k
    }

    /// Everything about the contact at `s`.
    pub fn eval(&self, s: f64) -> MeshState {
        let (mut k, mut kz, mut ke, mut slices) = (0.0, 0.0, 0.0, 0usize);
        let mut pairs = 0usize;
        let mut last_pair = None;
        self.visit(s, |n, j, kk, e| {
            k += kk;
            kz += kk * self.z_m[j];
            ke += kk * e;
            slices += 1;
            if last_pair != Some(n) {
                pairs += 1;
                last_pair = Some(n);
            }
        });
        let (zc, ex) = if k > 0.0 {
            (kz / k, ke / k)
        } else {
            (0.0, 0.0)
        };
        MeshState {
            stiffness_n_per_m: k,
            pairs_in_contact: pairs,
            contact_length_m: slices as f64 * self.contact_length_per_slice_m,
            load_centre_m: zc,
            excitation_m: ex,
        }
    }

    /// The stiffness-weighted mean profile-error separation at `s`, m (the mesh displacement
    /// excitation; 0 without profile errors).
    pub fn excitation_m(&self, s: f64) -> f64 {
        self.eval(s).excitation_m
    }

    /// Mean stiffness over one stiffness period, N/m (sampled at 512 points per cycle).
    pub fn mean_stiffness(&self) -> f64 {
        let n = 512 * self.stiffness_period as usize;
        let sum: f64 = (0..n)
            .map(|i| self.stiffness((i as f64 + 0.5) / 512.0))
            .sum();
        sum / n as f64
    }
}

impl MeshModel for TabulatedMesh {
    fn name(&self) -> &str {
        &self.name
    }

    fn contacts(&self, s: f64, out: &mut Vec<SliceContact>) {
        self.contacts_per_slice(s, out);
        let mut e = 0.0;
        if self.error_coupling == ErrorCoupling::Equivalent && self.has_errors {
            let (mut k, mut ke) = (0.0, 0.0);
            for c in out.iter() {
                k += c.stiffness_n_per_m;
                ke += c.stiffness_n_per_m * c.error_m;
            }
            e = if k > 0.0 { ke / k } else { 0.0 };
            for c in out.iter_mut() {
                c.error_m = e;
            }
        }
        self.off_path_contacts(s, e, out);
    }

    fn moments_and_off_path(&self, s: f64, out: &mut Vec<SliceContact>) -> Option<MeshMoments> {
        out.clear();
        let m = self.moments_at(s);
        if self.off.is_some() {
            self.off_path_contacts(s, self.off_path_mean_error(&m), out);
        }
        Some(m)
    }

    fn max_abs_z_m(&self) -> f64 {
        TabulatedMesh::max_abs_z_m(self)
    }

    fn off_path_below(
        &self,
        s: f64,
        m: &MeshMoments,
        reach_m: f64,
        out: &mut Vec<SliceContact>,
    ) -> f64 {
        out.clear();
        if self.off.is_none() {
            return f64::INFINITY;
        }
        self.off_path_contacts_below(s, self.off_path_mean_error(m), reach_m, out);
        reach_m
    }

    fn stiffness(&self, s: f64) -> f64 {
        self.stiffness_sum(s)
    }

    fn moments(&self, s: f64) -> Option<MeshMoments> {
        Some(self.moments_at(s))
    }

    fn period_cycles(&self) -> f64 {
        self.period_cycles_impl()
    }

    fn discontinuities(&self, s0: f64, s1: f64) -> Vec<f64> {
        self.discontinuities_impl(s0, s1)
    }
}

impl TabulatedMesh {
    /// The mean separation the off-path candidates add to their gaps (equivalent coupling:
    /// the stiffness-weighted mean of the slices on the path in `m`; else 0).
    #[inline]
    fn off_path_mean_error(&self, m: &MeshMoments) -> f64 {
        if self.error_coupling == ErrorCoupling::Equivalent && self.has_errors && m.k > 0.0 {
            m.ke / m.k
        } else {
            0.0
        }
    }

    /// Whether the mesh lists off-path (tip-corner) candidates (`off_path_contact`).
    pub fn has_off_path_contact(&self) -> bool {
        self.off.is_some()
    }

    /// The no-load tip-corner separation of the intact teeth at `du` mesh cycles beyond the
    /// path (gear corner before A when `start`, pinion corner after E otherwise), m, with the
    /// corner's tip relief; None beyond the candidate window or without off-path contact.
    pub fn corner_separation_m(&self, start: bool, du: f64) -> Option<f64> {
        let op = self.off.as_ref()?;
        let c = &op.corners[op.intact[usize::from(!start)]?];
        c.table.at(du).map(|g| g + c.relief)
    }

    /// Appends to `out` the off-path candidates at `s`: for every slice of every pair whose
    /// roll position lies beyond a tip corner (before A, after E, or before the first remaining
    /// material of a shortened tooth), within the window where the corner's no-load separation
    /// is below `off_path_max_separation_um`: stiffness the slice stiffness at the corner times
    /// the share of the slice off the path (1 − its entry weight), separation the corner gap
    /// plus `e_mean` and the corner's relief (equivalent coupling: `e_mean` is the mean
    /// separation of the slices on the path) or plus the pair's own separation at the corner and
    /// the crowning (per-slice coupling). Nothing without off-path contact.
    pub fn off_path_contacts(&self, s: f64, e_mean: f64, out: &mut Vec<SliceContact>) {
        // The slice-by-slice loop for every pair (the reference the fast path is tested on).
        self.off_path_list(s, e_mean, f64::INFINITY, false, out);
    }

    /// Largest |z_j| of the slices, m: every contact and candidate has d₀ + z d₁ ≤ d₀ + this · |d₁|.
    pub fn max_abs_z_m(&self) -> f64 {
        self.z_m.iter().fold(0.0, |m, z| m.max(z.abs()))
    }

    /// How far the contact point at roll position `u` lies beyond corner `c`, in cycles, or
    /// `None` when it is not beyond it. The half-step ramp of an intact end (a corner at 0 or
    /// ε_α) counts as at the corner. The one test both candidate lists use.
    #[inline(always)]
    fn beyond_corner(&self, c: &Corner, u: f64) -> Option<f64> {
        let tol = c.end_tol(0.5 * self.lag_step, self.eps_alpha);
        let (du, inside) = if c.start {
            (c.u - u, u < c.u + tol)
        } else {
            (u - c.u, u > c.u - tol)
        };
        inside.then_some(du)
    }

    /// Pushes slice j's candidate at corner `c` (the slice's contact point at roll position u,
    /// `e` the separation added to the corner gap) when it is beyond the corner, within the
    /// corner's table, below `reach_m` and partly off the path (as
    /// [`Self::off_path_contacts_below`]'s general loop does for an intact pair).
    #[inline(always)]
    fn push_corner(
        &self,
        c: &Corner,
        j: usize,
        u: f64,
        e: f64,
        reach_m: f64,
        out: &mut Vec<SliceContact>,
    ) {
        let Some(g) = self.beyond_corner(c, u).and_then(|du| c.table.at(du)) else {
            return;
        };
        let sep = g + e;
        if sep.is_nan() || sep >= reach_m {
            return;
        }
        let a = (u * self.inv_lag_step + 0.5)
            .min((self.eps_alpha - u) * self.inv_lag_step + 0.5)
            .clamp(0.0, 1.0);
        let share = 1.0 - a * a * (3.0 - 2.0 * a);
        if share <= 0.0 {
            return;
        }
        out.push(SliceContact {
            stiffness_n_per_m: c.k * share,
            z_m: self.z_m[j],
            error_m: sep,
            off_path: true,
        });
    }

    /// [`Self::off_path_contacts`] restricted to the candidates whose whole no-load separation
    /// is below `reach_m`: exactly that list with the others left out, in the same order. A
    /// candidate closes only where d₀ + z d₁ exceeds its separation, so for deflections that
    /// stay below `reach_m` over the face the short list closes the same candidates. The tip
    /// corner tables bound how far beyond a corner the gap can still be below the reach
    /// (`CornerTable::reach_du`), so the slices farther out are never visited.
    pub fn off_path_contacts_below(
        &self,
        s: f64,
        e_mean: f64,
        reach_m: f64,
        out: &mut Vec<SliceContact>,
    ) {
        self.off_path_list(s, e_mean, reach_m, true, out);
    }

    /// [`Self::off_path_contacts_below`], with the intact pairs' direct slice ranges when
    /// `fast_ok` (else every pair goes through the slice-by-slice loop).
    fn off_path_list(
        &self,
        s: f64,
        e_mean: f64,
        reach_m: f64,
        fast_ok: bool,
        out: &mut Vec<SliceContact>,
    ) {
        let Some(op) = self.off.as_ref() else {
            return;
        };
        if !s.is_finite() || reach_m.is_nan() {
            return;
        }
        let ns = self.z_m.len();
        let step = self.lag_step;
        let half = 0.5 * step;
        let base = s - self.lag0;
        let (lo, hi) = (op.reach.0 - half, op.reach.1 + half);
        let n_hi = ffloor(base - lo) as i64;
        let n_lo = fceil(base - hi - (ns - 1) as f64 * step) as i64;
        let per_slice = self.error_coupling == ErrorCoupling::PerSlice;
        // The smallest crowning separation of any slice (≤ 0 only for a negative coefficient).
        let crown_min = self.crown_c.min(0.0) * self.z_sums[3];
        let (zp, zg) = (i64::from(self.teeth.0), i64::from(self.teeth.1));
        // With the equivalent coupling the intact corners' reach beyond the path is the same for
        // every pair: found once (a binary search per pair was most of the cost).
        let intact_reach = |i: usize, extra: f64| {
            op.intact[i].and_then(|ci| op.corners[ci].table.reach_du(reach_m - extra))
        };
        let shared = (!per_slice).then(|| {
            [
                intact_reach(
                    0,
                    e_mean + op.intact[0].map_or(0.0, |c| op.corners[c].relief),
                ),
                intact_reach(
                    1,
                    e_mean + op.intact[1].map_or(0.0, |c| op.corners[c].relief),
                ),
            ]
        });
        let span = (ns - 1) as f64 * step;
        // The intact pairs' fast path (equivalent coupling, helical, the two ends' stretches
        // of slices apart).
        let fast = fast_ok && shared.is_some() && step > 0.0 && self.eps_alpha > 2.0 * step;
        let mut tp = rem_teeth(n_lo, zp as usize, self.inv_teeth.0);
        let mut tg = rem_teeth(n_lo, zg as usize, self.inv_teeth.1);
        for n in n_lo..=n_hi {
            let (this_p, this_g) = (tp, tg);
            tp = if tp + 1 == zp as usize { 0 } else { tp + 1 };
            tg = if tg + 1 == zg as usize { 0 } else { tg + 1 };
            let u0 = base - n as f64;
            let fault = self.fault_of(this_p, this_g);
            if let (None, Some([ds, de]), true) = (fault, shared, fast) {
                // An intact pair (slices at u0 − j step, j < ns): the slices between the gear
                // tip corner's reach and the end of its ramp (−D_s ≤ u ≤ step/2), then those of
                // the pinion tip corner (ε_α − step/2 ≤ u ≤ ε_α + D_e). With ε_α > step the two
                // stretches are apart, so each slice has at most one corner (the general loop
                // below tries both, in this order).
                let inv = self.inv_lag_step;
                let range = |u_hi: f64, u_lo: f64| {
                    let ja = (fceil((u0 - u_hi) * inv).max(0.0) as usize).min(ns);
                    let jb = ((ffloor((u0 - u_lo) * inv) + 1.0).max(0.0) as usize).min(ns);
                    ja..jb
                };
                if let (Some(d), Some(ci)) = (ds, op.intact[0])
                    && u0 >= -d
                    && u0 - span <= half
                {
                    let c = &op.corners[ci];
                    for j in range(half, op.reach.0.max(-d)) {
                        self.push_corner(
                            c,
                            j,
                            u0 - j as f64 * step,
                            e_mean + c.relief,
                            reach_m,
                            out,
                        );
                    }
                }
                if let (Some(d), Some(ci)) = (de, op.intact[1])
                    && u0 >= self.eps_alpha - half
                    && u0 - span <= self.eps_alpha + d
                {
                    let c = &op.corners[ci];
                    for j in range(op.reach.1.min(self.eps_alpha + d), self.eps_alpha - half) {
                        self.push_corner(
                            c,
                            j,
                            u0 - j as f64 * step,
                            e_mean + c.relief,
                            reach_m,
                            out,
                        );
                    }
                }
                continue;
            }
            if fault.is_some_and(|f| f.all_removed) {
                continue;
            }
            let (ep, eg): (&[[f64; 2]], &[[f64; 2]]) = if self.err_p.is_empty() {
                (&[], &[])
            } else {
                let per = self.last;
                (
                    &self.err_p[this_p * per..(this_p + 1) * per],
                    &self.err_g[this_g * per..(this_g + 1) * per],
                )
            };
            let err_at = |u: f64| -> f64 {
                let x = u.clamp(0.0, self.eps_alpha) * self.inv_du;
                let i = (x as usize).min(self.last - 1);
                let fr = x - i as f64;
                match (ep.get(i), eg.get(i)) {
                    (Some([a, da]), Some([b, db])) => a + b + fr * (da + db),
                    _ => 0.0,
                }
            };
            // The separation a candidate of corner c has beyond its gap: the gap must stay
            // below reach − this for the candidate to be listed.
            let extra = |c: &Corner| {
                if per_slice {
                    err_at(c.u) + crown_min
                } else {
                    e_mean + c.relief
                }
            };
            // The slices whose roll position may be off the path: near either end (as far out
            // as a gap below the reach allows), or all of them for a damaged tooth.
            let j_of = |u: f64| (u0 - u) * if step > 0.0 { self.inv_lag_step } else { 0.0 };
            let ranges: [(usize, usize); 2] =
                if let Some(fl) = fault.filter(|fl| step > 0.0 && fl.cand_window.len() == ns) {
                    // A damaged tooth: only the slices whose roll position can be in some slice's
                    // candidate window.
                    let [lo, hi] = fl.cand_hull;
                    if lo > hi {
                        [(0, 0), (0, 0)]
                    } else {
                        let clamp = |x: f64| (x.max(0.0) as usize).min(ns);
                        [
                            (clamp(fceil(j_of(hi))), clamp(ffloor(j_of(lo)) + 1.0)),
                            (0, 0),
                        ]
                    }
                } else if fault.is_some() || step <= 0.0 {
                    [(0, ns), (0, 0)]
                } else {
                    let clamp = |x: f64| (x.max(0.0) as usize).min(ns);
                    let reach_of = |i: usize| match shared {
                        Some(r) => r[i],
                        None => op.intact[i].and_then(|ci| {
                            let c = &op.corners[ci];
                            c.table.reach_du(reach_m - extra(c))
                        }),
                    };
                    let start = match reach_of(0) {
                        Some(d) => (
                            clamp(fceil(j_of(half))),
                            clamp(ffloor(j_of(op.reach.0.max(-d))) + 1.0),
                        ),
                        None => (0, 0),
                    };
                    let end = match reach_of(1) {
                        Some(d) => (
                            clamp(fceil(j_of(op.reach.1.min(self.eps_alpha + d)))),
                            clamp(ffloor(j_of(self.eps_alpha - half)) + 1.0),
                        ),
                        None => (0, 0),
                    };
                    [start, end]
                };
            for (ja, jb) in ranges {
                for j in ja..jb {
                    let u = u0 - j as f64 * step;
                    if let Some(w) = fault.and_then(|fl| fl.cand_window.get(j))
                        && !(u >= w[0] && u <= w[1])
                    {
                        continue;
                    }
                    let (cs, ce) = match fault {
                        None => (op.intact[0], op.intact[1]),
                        Some(fl) => {
                            let dec = |v: &[u32]| {
                                v.get(j).and_then(|&i| i.checked_sub(1)).map(|i| i as usize)
                            };
                            (dec(&fl.corner_start), dec(&fl.corner_end))
                        }
                    };
                    // The share of the slice off the path (1 − its entry weight; the whole
                    // slice where its on-path contact point is on removed material), computed
                    // once, when a corner candidate passes.
                    let mut off_share: Option<f64> = None;
                    let z = self.z_m[j];
                    for ci in [cs, ce].into_iter().flatten() {
                        let c = &op.corners[ci];
                        let Some(g) = self.beyond_corner(c, u).and_then(|du| c.table.at(du)) else {
                            continue;
                        };
                        let e = if per_slice {
                            err_at(c.u) + self.crown(z)
                        } else {
                            e_mean + c.relief
                        };
                        let sep = g + e;
                        if sep.is_nan() || sep >= reach_m {
                            continue;
                        }
                        let share = *off_share.get_or_insert_with(|| {
                            let on = if step > 0.0 {
                                let a = (u * self.inv_lag_step + 0.5)
                                    .min((self.eps_alpha - u) * self.inv_lag_step + 0.5)
                                    .clamp(0.0, 1.0);
                                a * a * (3.0 - 2.0 * a)
                            } else if (0.0..=self.eps_alpha).contains(&u) {
                                1.0
                            } else {
                                0.0
                            };
                            let on = match fault {
                                Some(fl) if !fl.present(j, u.clamp(0.0, self.eps_alpha)) => 0.0,
                                _ => on,
                            };
                            1.0 - on
                        });
                        if share <= 0.0 {
                            break;
                        }
                        out.push(SliceContact {
                            stiffness_n_per_m: c.k * share,
                            z_m: z,
                            error_m: sep,
                            off_path: true,
                        });
                    }
                }
            }
        }
    }

    /// The quasi-static loaded transmission error at `s`: the mesh deflection δ along the line
    /// of action (no tilt) at which the slices in contact, off-path candidates included,
    /// carry the normal load `load_n`: Σ k_j max(δ − e_j, 0) = W, m (solved exactly on the
    /// piecewise-linear force; NaN with nothing that can touch).
    pub fn loaded_transmission_error_m(&self, s: f64, load_n: f64) -> f64 {
        let mut c = Vec::new();
        self.contacts(s, &mut c);
        let mut pts: Vec<(f64, f64)> = c
            .iter()
            .filter(|c| c.stiffness_n_per_m > 0.0)
            .map(|c| (c.error_m, c.stiffness_n_per_m))
            .collect();
        if pts.is_empty() {
            return f64::NAN;
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Walk the breakpoints: between e_i and e_{i+1} the force is K_i (δ − ē_i).
        let (mut k, mut ke) = (0.0, 0.0);
        for (i, &(e, kk)) in pts.iter().enumerate() {
            k += kk;
            ke += kk * e;
            let delta = (load_n.max(0.0) + ke) / k;
            if pts.get(i + 1).is_none_or(|&(next, _)| delta <= next) {
                return delta;
            }
        }
        f64::NAN
    }

    /// Every slice in contact at `s` with its own profile-error separation (before the
    /// [`ErrorCoupling`] is applied).
    pub fn contacts_per_slice(&self, s: f64, out: &mut Vec<SliceContact>) {
        out.clear();
        self.for_each_pair(s, |p| match p.fault {
            None => {
                let slow = |j: usize| {
                    let (i, fr) = self.locate(p, j);
                    SliceContact {
                        stiffness_n_per_m: self.k_at(i, fr) * self.entry_fraction(p, j),
                        z_m: self.z_m[j],
                        error_m: p.error(i, fr),
                        off_path: false,
                    }
                };
                let (ja, jb) = self.fast_range(p);
                out.extend((p.j0..ja).map(slow));
                if let Some((_, hi)) = self.fast_indices(p, ja, jb) {
                    let m = self.m_step;
                    let fr = p.fr0;
                    if p.ep.is_empty() {
                        out.extend((ja..jb).map(|j| {
                            let [a, b] = self.k_lin[hi - (j - ja) * m];
                            SliceContact {
                                stiffness_n_per_m: a + fr * b,
                                z_m: self.z_m[j],
                                error_m: 0.0,
                                off_path: false,
                            }
                        }));
                    } else {
                        out.extend((ja..jb).map(|j| {
                            let i = hi - (j - ja) * m;
                            let [a, b] = self.k_lin[i];
                            let [e1, d1] = p.ep[i];
                            let [e2, d2] = p.eg[i];
                            SliceContact {
                                stiffness_n_per_m: a + fr * b,
                                z_m: self.z_m[j],
                                error_m: e1 + e2 + fr * (d1 + d2),
                                off_path: false,
                            }
                        }));
                    }
                }
                out.extend((jb.max(ja)..p.j1).map(slow));
            }
            Some(fl) => {
                for j in p.j0..p.j1 {
                    if fl.present(j, self.u_of(p, j)) {
                        let (i, fr) = self.locate(p, j);
                        out.push(SliceContact {
                            stiffness_n_per_m: self.k_at(i, fr) * self.entry_fraction(p, j),
                            z_m: self.z_m[j],
                            error_m: p.error(i, fr),
                            off_path: false,
                        });
                    }
                }
            }
        });
        if self.crown_c != 0.0 {
            for c in out.iter_mut() {
                c.error_m += self.crown(c.z_m);
            }
        }
    }

    /// The [`MeshMoments`] at `s` in one pass over the slices in contact (the hot path of the
    /// dynamics: nothing is materialised), with the [`ErrorCoupling`] applied.
    pub fn moments_at(&self, s: f64) -> MeshMoments {
        if self.aligned() && s.is_finite() {
            return self.moments_aligned(s);
        }
        let mut a = MeshMoments::default();
        self.for_each_pair(s, |p| {
            a.z_min = a.z_min.min(self.z_m[p.j0]);
            a.z_max = a.z_max.max(self.z_m[p.j1 - 1]);
            self.pair_moments(p, &mut a);
            if let Some(fl) = p.fault {
                // The damaged tooth: the healthy sums minus the slices whose contact point lies
                // in a removed cell (the bounds z_min, z_max, e_max stay valid, if wider).
                self.removed_slices(fl, p.j0, p.j1, p.u0, |j| {
                    let (i, fr) = self.locate(p, j);
                    let k = self.k_at(i, fr) * self.entry_fraction(p, j);
                    let z = self.z_m[j];
                    a.add(-k, z, p.error(i, fr) + self.crown(z));
                });
            }
        });
        if !self.has_errors {
            a.e_max = 0.0;
        } else if self.error_coupling == ErrorCoupling::Equivalent {
            let e = if a.k > 0.0 { a.ke / a.k } else { 0.0 };
            a.ke = a.k * e;
            a.kze = a.kz * e;
            a.e_max = e;
        }
        a
    }

    /// Whether [`Self::moments_at`] takes the aligned path: a helical mesh whose table grid
    /// divides the slice lag step, with the equivalent coupling or no separations.
    #[inline(always)]
    fn aligned(&self) -> bool {
        self.m_step > 0
            && self.lag_step > 0.0
            && (!self.has_errors || self.error_coupling == ErrorCoupling::Equivalent)
    }

    /// [`Self::moments_at`] for the common case (helical, aligned table, equivalent or no
    /// profile errors): from the mesh's exact piecewise-polynomial table of the intact pairs'
    /// sums ([`Self::moment_table`]) with the damaged teeth's pairs corrected, or, where no
    /// table could be built, summed pair by pair ([`Self::aligned_sums`]).
    fn moments_aligned(&self, s: f64) -> MeshMoments {
        if let Some(t) = self.moment_table() {
            return self.moments_tabled(t, s);
        }
        let (a, e) = self.aligned_sums(s, true);
        self.finish_aligned(a, e[0] + e[1])
    }

    /// The moments with Σ k e = `e_acc` before the crowning, under the equivalent coupling
    /// (every slice carries the mean separation e = Σ k e / Σ k).
    #[inline(always)]
    fn finish_aligned(&self, mut a: MeshMoments, mut e_acc: f64) -> MeshMoments {
        // Crowning adds c z_j² to every slice: Σ k_j c z_j² = c Σ k z² (exact, damage included).
        e_acc += self.crown_c * a.kzz;
        let e = if (!self.err_p.is_empty() || self.crown_c != 0.0) && a.k > 0.0 {
            e_acc / a.k
        } else {
            0.0
        };
        a.ke = a.k * e;
        a.kze = a.kz * e;
        a.e_max = e;
        a
    }

    /// The first and last index of the pairs that may touch at `s = lag0 + base`.
    #[inline(always)]
    fn pair_bounds(&self, base: f64) -> (i64, i64) {
        let half = 0.5 * self.lag_step;
        (
            ffloor(base - self.eps_alpha - self.eps_beta - half) as i64,
            ffloor(base + half) as i64,
        )
    }

    /// The pairs that may touch at `s = lag0 + base`: the first and last pair index and the
    /// pinion and gear tooth of the first.
    #[inline(always)]
    fn pair_range(&self, base: f64) -> (i64, i64, usize, usize) {
        let (n_lo, n_hi) = self.pair_bounds(base);
        let tp = rem_teeth(n_lo, self.teeth.0 as usize, self.inv_teeth.0);
        let tg = rem_teeth(n_lo, self.teeth.1 as usize, self.inv_teeth.1);
        (n_lo, n_hi, tp, tg)
    }

    /// The sums over the pairs at `s`, pair by pair: per pair two roundings locate the slice
    /// range, the ramp slices at its two ends are summed one by one, the bulk comes from the
    /// prefix sums, and (with `faults`) a damaged tooth subtracts its removed slices. Returns
    /// the moments (without ke, kze, e_max) and Σ k e of the pinion's and of the gear's
    /// separations.
    fn aligned_sums(&self, s: f64, faults: bool) -> (MeshMoments, [f64; 2]) {
        let mut a = MeshMoments::default();
        let mut e = [0.0; 2];
        let (zp, zg) = (self.teeth.0 as usize, self.teeth.1 as usize);
        let base = s - self.lag0;
        let (n_lo, n_hi, mut tp, mut tg) = self.pair_range(base);
        for n in n_lo..=n_hi {
            let (this_p, this_g) = (tp, tg);
            tp = if tp + 1 == zp { 0 } else { tp + 1 };
            tg = if tg + 1 == zg { 0 } else { tg + 1 };
            let fault = if faults {
                self.fault_of(this_p, this_g)
            } else {
                None
            };
            if fault.is_some_and(|fl| fl.all_removed) {
                continue;
            }
            let u0 = base - n as f64;
            let Some(at) = self.aligned_pair(u0, this_p, this_g, 1.0, &mut a, &mut e) else {
                continue;
            };
            if let Some(fl) = fault {
                self.subtract_removed(fl, &at, this_p, this_g, &mut a, &mut e);
            }
        }
        (a, e)
    }

    /// Where pair (`this_p`, `this_g`) at roll position `u0` (of its slice 0) sits in the table,
    /// with its slices touching the path; None when none does.
    #[inline(always)]
    fn slice_at(&self, u0: f64, this_p: usize, this_g: usize) -> Option<SliceAt<'_>> {
        let ns = self.z_m.len();
        let last = self.last;
        // Slices touching the path: (u0 − ε_α)/δ − ½ < j < u0/δ + ½.
        let lo_raw = fceil((u0 - self.eps_alpha) * self.inv_lag_step - 0.5) as i64;
        let hi_raw = ffloor(u0 * self.inv_lag_step + 0.5) as i64 + 1;
        let j0 = lo_raw.max(0) as usize;
        let j1 = hi_raw.clamp(0, ns as i64) as usize;
        if j0 >= j1 {
            return None;
        }
        let x0 = u0 * self.inv_du;
        let i0f = ffloor(x0);
        let (ep, eg): (&[[f64; 2]], &[[f64; 2]]) = if self.err_p.is_empty() {
            (&[], &[])
        } else {
            (
                &self.err_p[this_p * last..(this_p + 1) * last],
                &self.err_g[this_g * last..(this_g + 1) * last],
            )
        };
        Some(SliceAt {
            i0: i0f as i64,
            fr: x0 - i0f,
            u0,
            ep,
            eg,
            j0,
            j1,
            lo_raw,
            hi_raw,
        })
    }

    /// Adds `sign` times the sums of one pair (as [`Self::aligned_sums`] does, the bounds only
    /// for `sign` > 0) and returns where it sits; None when no slice touches the path.
    #[inline(always)]
    fn aligned_pair(
        &self,
        u0: f64,
        this_p: usize,
        this_g: usize,
        sign: f64,
        a: &mut MeshMoments,
        e: &mut [f64; 2],
    ) -> Option<SliceAt<'_>> {
        let at = self.slice_at(u0, this_p, this_g)?;
        let (j0, j1) = (at.j0, at.j1);
        if sign > 0.0 {
            a.z_min = a.z_min.min(self.z_m[j0]);
            a.z_max = a.z_max.max(self.z_m[j1 - 1]);
        }
        // Wholly on the path: one slice in from each end.
        let ja = (at.lo_raw + 1).max(j0 as i64) as usize;
        let jb = ((at.hi_raw - 1).max(ja as i64) as usize).min(j1);
        if !self.bulk_ok(&at, ja, jb) {
            for j in j0..j1 {
                self.one_slice(&at, a, e, j, sign);
            }
            return Some(at);
        }
        for j in (j0..ja).chain(jb..j1) {
            self.one_slice(&at, a, e, j, sign);
        }
        self.add_bulk(&at, ja, jb, this_p, this_g, sign, a, e);
        Some(at)
    }

    /// Whether slices [ja, jb) of the pair at `at` all have valid table indices (the
    /// condition of [`Self::add_bulk`]; ja < jb).
    #[inline(always)]
    fn bulk_ok(&self, at: &SliceAt<'_>, ja: usize, jb: usize) -> bool {
        let m = self.m_step;
        ja < jb
            && at.i0 - ((jb - 1) * m) as i64 >= 0
            && ((at.i0 - (ja * m) as i64) as usize) < self.last
    }

    /// Adds `sign` times the sums of slices [ja, jb) of the pair at `at` (wholly on the path,
    /// valid table indices: [`Self::bulk_ok`]) from the prefix sums, in O(1).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn add_bulk(
        &self,
        at: &SliceAt<'_>,
        ja: usize,
        jb: usize,
        this_p: usize,
        this_g: usize,
        sign: f64,
        a: &mut MeshMoments,
        e: &mut [f64; 2],
    ) {
        let m = self.m_step;
        let last = self.last;
        let fr = at.fr;
        let hi = (at.i0 - (ja * m) as i64) as usize;
        let lo = hi - (jb - 1 - ja) * m;
        let r = prefix_range(&self.pre_k, 0, lo, hi, m);
        let k = sign * (r[0] + fr * r[3]);
        let k1 = sign * (r[1] + fr * r[4]);
        let k2 = sign * (r[2] + fr * r[5]);
        let dz = if self.z_m.len() > 1 {
            self.z_m[1] - self.z_m[0]
        } else {
            0.0
        };
        let zz = self.z_m[ja] + self.div_m(hi as i64) as f64 * dz;
        a.k += k;
        a.kz += zz * k - dz * k1;
        a.kzz += zz * zz * k - 2.0 * zz * dz * k1 + dz * dz * k2;
        if !self.err_p.is_empty() {
            let p = prefix_range(&self.pre_ep, this_p * last, lo, hi, m);
            let g = prefix_range(&self.pre_eg, this_g * last, lo, hi, m);
            e[0] += sign * (p[0] + fr * p[1] + fr * fr * p[2]);
            e[1] += sign * (g[0] + fr * g[1] + fr * fr * g[2]);
        }
    }

    /// Subtracts the removed slices of the damaged pair at `at` (layer `fl`): runs of
    /// consecutive removed slices wholly on the path from the prefix sums, the rest one by one.
    #[inline]
    fn subtract_removed(
        &self,
        fl: &FaultLayer,
        at: &SliceAt<'_>,
        this_p: usize,
        this_g: usize,
        a: &mut MeshMoments,
        e: &mut [f64; 2],
    ) {
        let ja = (at.lo_raw + 1).max(at.j0 as i64) as usize;
        let jb = ((at.hi_raw - 1).max(ja as i64) as usize).min(at.j1);
        let flush = |r0: usize, r1: usize, a: &mut MeshMoments, e: &mut [f64; 2]| {
            let (b0, b1) = (r0.max(ja), r1.min(jb));
            if b1 >= b0 + 2 && self.bulk_ok(at, b0, b1) {
                for j in (r0..b0).chain(b1..r1) {
                    self.one_slice(at, a, e, j, -1.0);
                }
                self.add_bulk(at, b0, b1, this_p, this_g, -1.0, a, e);
            } else {
                for j in r0..r1 {
                    self.one_slice(at, a, e, j, -1.0);
                }
            }
        };
        let mut run: Option<(usize, usize)> = None;
        self.removed_slices(fl, at.j0, at.j1, at.u0, |j| match run {
            Some((r0, r1)) if r1 == j => run = Some((r0, j + 1)),
            Some((r0, r1)) => {
                flush(r0, r1, a, e);
                run = Some((j, j + 1));
            }
            None => run = Some((j, j + 1)),
        });
        if let Some((r0, r1)) = run {
            flush(r0, r1, a, e);
        }
    }

    /// The exact piecewise-polynomial table of the intact pairs' sums, built on first use
    /// (None where it could not be built or did not check out: the sums are then taken pair by
    /// pair).
    fn moment_table(&self) -> Option<&MomentTable> {
        self.moment_table
            .get_or_init(|| self.build_moment_table().map(Box::new))
            .as_deref()
    }

    /// Builds the table of [`Self::moment_table`]. Between the phases where a slice of some
    /// pair crosses a table node (u = i du), a ramp end (u = ±δ/2, ε_α ± δ/2) or the table's
    /// clamp, each intact pair's sums are polynomials of degree ≤ 5 in the phase (see
    /// [`crate::piecewise`]); all of these crossings lie on the grids q du/2 and ε_α + q du/2
    /// (δ = m du). The stiffness moments repeat every mesh cycle, the pinion's separations every
    /// z_p cycles and the gear's every z_g. Each interval is fitted from six samples of
    /// [`Self::aligned_sums`] and checked at a seventh point; a miss beyond 1e-9 of the
    /// component's scale discards the table.
    fn build_moment_table(&self) -> Option<MomentTable> {
        if self.m_step == 0 || self.lag_step <= 0.0 || self.inv_du.is_nan() || self.inv_du <= 0.0 {
            return None;
        }
        let h = 0.5 / self.inv_du;
        let (u_lo, u_hi) = (
            -self.lag_step,
            self.eps_alpha + self.eps_beta + self.lag_step,
        );
        let mut offsets = vec![0.0, self.eps_alpha];
        if self.eps_alpha < 2.0 * self.lag_step {
            offsets.push(0.5 * self.eps_alpha);
        }
        let mut pts = Vec::new();
        for off in offsets {
            let q0 = ((u_lo - off) / h).floor() as i64 - 1;
            let q1 = ((u_hi - off) / h).ceil() as i64 + 1;
            if q1 - q0 > 1_000_000 {
                return None;
            }
            pts.extend((q0..=q1).map(|q| off + q as f64 * h));
        }
        let grid = PhaseGrid::new(pts, 200_000)?;
        let n = grid.len();
        let errors = !self.err_p.is_empty();
        let (zp, zg) = (self.teeth.0 as usize, self.teeth.1 as usize);
        if !moment_table_fits(n, zp, zg, errors) {
            return None;
        }
        let cycles = if errors { zp.max(zg) } else { 1 };
        let fitter = Fitter::default();
        let t = sample_points();
        let mut k = vec![[[0.0; NC]; 3]; n];
        let mut zb = vec![[0.0; 2]; n];
        let (mut ep, mut eg) = if errors {
            (vec![[0.0; NC]; zp * n], vec![[0.0; NC]; zg * n])
        } else {
            (Vec::new(), Vec::new())
        };
        let mut scale = [0.0_f64; 5];
        let mut worst = [0.0_f64; 5];
        for c in 0..cycles {
            for i in 0..n {
                let at = |x: f64| {
                    let (m, e) = self.aligned_sums(self.lag0 + c as f64 + grid.phase(i, x), false);
                    [m.k, m.kz, m.kzz, e[0], e[1]]
                };
                let v: [[f64; 5]; NC] = std::array::from_fn(|q| at(t[q]));
                let fits: [[f64; NC]; 5] =
                    std::array::from_fn(|comp| fitter.fit(&std::array::from_fn(|q| v[q][comp])));
                let check = at(CHECK_POINT);
                for comp in 0..5 {
                    for row in &v {
                        scale[comp] = scale[comp].max(row[comp].abs());
                    }
                    let miss = (horner(&fits[comp], CHECK_POINT) - check[comp]).abs();
                    if !miss.is_finite() {
                        return None;
                    }
                    worst[comp] = worst[comp].max(miss);
                }
                if c == 0 {
                    k[i] = [fits[0], fits[1], fits[2]];
                    let (m, _) = self.aligned_sums(self.lag0 + grid.phase(i, 0.0), false);
                    zb[i] = [m.z_min, m.z_max];
                }
                if errors {
                    if c < zp {
                        ep[c * n + i] = fits[3];
                    }
                    if c < zg {
                        eg[c * n + i] = fits[4];
                    }
                }
            }
        }
        let ok = (0..5).all(|comp| worst[comp] <= 1e-9 * scale[comp].max(f64::MIN_POSITIVE));
        ok.then_some(MomentTable {
            grid,
            k,
            zb,
            ep,
            eg,
        })
    }

    /// [`Self::moments_aligned`] from the table: the intact sums at the phase, the pinion's and
    /// gear's separation sums of the teeth in mesh, then the damaged teeth's removed slices
    /// subtracted (while a wholly removed tooth is in mesh, the pairs are summed directly).
    #[inline]
    fn moments_tabled(&self, t: &MomentTable, s: f64) -> MeshMoments {
        // s is finite here (`moments_at` takes the aligned path only then).
        let base = s - self.lag0;
        let fl = ffloor(base);
        let (i, x) = t.grid.locate(base - fl);
        let kr = &t.k[i];
        let mut a = MeshMoments {
            k: horner(&kr[0], x),
            kz: horner(&kr[1], x),
            kzz: horner(&kr[2], x),
            z_min: t.zb[i][0],
            z_max: t.zb[i][1],
            ..MeshMoments::default()
        };
        let mut e = [0.0; 2];
        let faults = !self.fault.teeth.is_empty();
        if t.ep.is_empty() && !faults {
            return self.finish_aligned(a, 0.0);
        }
        // The teeth in mesh at cycle c: pair c holds pinion tooth c mod z_p, gear tooth c mod z_g.
        let c = fl as i64;
        let cp = rem_teeth(c, self.teeth.0 as usize, self.inv_teeth.0);
        let cg = rem_teeth(c, self.teeth.1 as usize, self.inv_teeth.1);
        if !t.ep.is_empty() {
            let n = t.grid.len();
            e[0] = horner(&t.ep[cp * n + i], x);
            e[1] = horner(&t.eg[cg * n + i], x);
        }
        if faults && !self.fault_corrections(base, (c, cp, cg), &mut a, &mut e) {
            let (a, e) = self.aligned_sums(s, true);
            return self.finish_aligned(a, e[0] + e[1]);
        }
        self.finish_aligned(a, e[0] + e[1])
    }

    /// The damaged teeth's share of [`Self::moments_tabled`]: their removed slices subtracted.
    /// False (and nothing changed) when a wholly removed tooth is in mesh: the caller then sums
    /// the pairs directly.
    fn fault_corrections(
        &self,
        base: f64,
        (c, cp, cg): (i64, usize, usize),
        a: &mut MeshMoments,
        e: &mut [f64; 2],
    ) -> bool {
        let (zp, zg) = (self.teeth.0 as usize, self.teeth.1 as usize);
        let (n_lo, n_hi) = self.pair_bounds(base);
        // The teeth of pair n_lo from those of pair c (n_lo ≤ c, a few cycles back).
        let back = (c - n_lo) as usize;
        let (tp0, tg0) = if back <= zp.min(zg) {
            (wrap(cp + zp - back, zp), wrap(cg + zg - back, zg))
        } else {
            (
                rem_teeth(n_lo, zp, self.inv_teeth.0),
                rem_teeth(n_lo, zg, self.inv_teeth.1),
            )
        };
        // Pair n_lo + k holds pinion tooth (tp0 + k) mod z_p and gear tooth (tg0 + k) mod z_g,
        // so each damaged tooth is in at most one of the pairs at s (fewer pairs than teeth):
        // found directly, without walking the pairs.
        let span = (n_hi - n_lo + 1).max(0) as usize;
        let mut hits = [0usize; 8];
        let mut n_hits = 0;
        let direct = span <= zp.min(zg) && self.fault.teeth.len() <= hits.len();
        if direct {
            for l in &self.fault.teeth {
                let (z, t0) = match l.member {
                    Member::Pinion => (zp, tp0),
                    Member::Gear => (zg, tg0),
                };
                if l.tooth as usize >= z {
                    continue; // never in mesh (the mesh refuses such a tooth on build)
                }
                // tooth < z and t0 < z: no division.
                let k = wrap(l.tooth as usize + z - t0, z);
                if k < span && !hits[..n_hits].contains(&k) {
                    hits[n_hits] = k;
                    n_hits += 1;
                }
            }
        }
        // The damaged pairs at s: (k, pinion tooth, gear tooth) with their layer.
        let mut pairs: [(usize, usize, usize, Option<&FaultLayer>); 8] = [(0, 0, 0, None); 8];
        let mut n_pairs = 0;
        let mut listed = true;
        let mut visit = |k: usize, tp: usize, tg: usize| {
            if let Some(fl) = self.fault_of(tp, tg) {
                if n_pairs == pairs.len() {
                    listed = false;
                } else {
                    pairs[n_pairs] = (k, tp, tg, Some(fl));
                    n_pairs += 1;
                }
            }
        };
        if direct {
            for &k in &hits[..n_hits] {
                visit(k, wrap(tp0 + k, zp), wrap(tg0 + k, zg));
            }
        } else {
            let (mut tp, mut tg) = (tp0, tg0);
            for k in 0..span {
                visit(k, tp, tg);
                tp = if tp + 1 == zp { 0 } else { tp + 1 };
                tg = if tg + 1 == zg { 0 } else { tg + 1 };
            }
        }
        // A wholly removed tooth in mesh: the pairs left are summed directly (subtracting a
        // whole pair from the intact sum would leave its rounding where little is in contact).
        let pairs = &pairs[..n_pairs];
        if !listed || pairs.iter().any(|p| p.3.is_some_and(|f| f.all_removed)) {
            return false;
        }
        for &(k, this_p, this_g, fl) in pairs {
            let Some(fl) = fl else { continue };
            let u0 = base - (n_lo + k as i64) as f64;
            if let Some(at) = self.slice_at(u0, this_p, this_g) {
                self.subtract_removed(fl, &at, this_p, this_g, a, e);
            }
        }
        true
    }

    /// Whether [`Self::moments_at`] runs from the exact piecewise-polynomial table (built on
    /// first use; helical aligned meshes with equivalent or no profile errors), and its
    /// number of intervals per mesh cycle.
    pub fn moment_table_intervals(&self) -> Option<usize> {
        if !self.aligned() {
            return None;
        }
        self.moment_table().map(|t| t.grid.len())
    }

    /// [`Self::moments_at`] summed pair by pair, without the table (the reference the table is
    /// tested on; the same as `moments_at` where no table applies).
    pub fn moments_summed(&self, s: f64) -> MeshMoments {
        if self.aligned() && s.is_finite() {
            let (a, e) = self.aligned_sums(s, true);
            return self.finish_aligned(a, e[0] + e[1]);
        }
        self.moments_at(s)
    }

    /// Calls `f` for every slice j in [j0, j1) of the damaged tooth whose contact point (at
    /// roll position u0 − j · lag step) lies in a removed cell. The slices' u decrease with j,
    /// so one cursor walks the break intervals.
    #[inline]
    fn removed_slices(
        &self,
        fl: &FaultLayer,
        j0: usize,
        j1: usize,
        u0: f64,
        mut f: impl FnMut(usize),
    ) {
        let mut cursor = fl.breaks.len();
        for &j in &fl.damaged {
            if j < j0 || j >= j1 {
                continue;
            }
            let u = (u0 - j as f64 * self.lag_step).clamp(0.0, self.eps_alpha);
            while cursor > 0 && fl.breaks[cursor - 1] > u {
                cursor -= 1;
            }
            if !fl.present[j * fl.n_intervals + cursor] {
                f(j);
            }
        }
    }

    /// Adds slice j of the pair at `at` (its own table index, clamped at the path's ends, and
    /// its entry weight) with `sign` to the moments and to Σ k e.
    #[inline(always)]
    fn one_slice(
        &self,
        at: &SliceAt<'_>,
        a: &mut MeshMoments,
        e: &mut [f64; 2],
        j: usize,
        sign: f64,
    ) {
        let m = self.m_step;
        let last = self.last;
        let i = at.i0 - (j * m) as i64;
        let (i, f) = if i < 0 {
            (0, 0.0)
        } else if i as usize >= last {
            (last - 1, 1.0)
        } else {
            (i as usize, at.fr)
        };
        let [x, y] = self.k_lin[i];
        let u = at.u0 - j as f64 * self.lag_step;
        let w = (u * self.inv_lag_step + 0.5)
            .min((self.eps_alpha - u) * self.inv_lag_step + 0.5)
            .clamp(0.0, 1.0);
        let k = sign * (x + f * y) * w * w * (3.0 - 2.0 * w);
        let z = self.z_m[j];
        let kz = k * z;
        a.k += k;
        a.kz += kz;
        a.kzz += kz * z;
        if let (Some([e1, d1]), Some([e2, d2])) = (at.ep.get(i), at.eg.get(i)) {
            e[0] += k * (e1 + f * d1);
            e[1] += k * (e2 + f * d2);
        }
    }

    /// Adds the moments of every slice of pair `p` in contact, as if intact.
    #[inline]
    fn pair_moments(&self, p: &PairSpan<'_>, a: &mut MeshMoments) {
        if self.lag_step <= 0.0 && p.j0 == 0 && p.j1 == self.z_m.len() {
            // No lag: every slice of the pair at the same roll position, so one stiffness and
            // one error for all of them (either coupling).
            let (i, fr) = self.locate(p, 0);
            let k = self.k_at(i, fr);
            let e = p.error(i, fr);
            let n = self.z_m.len() as f64;
            let [sz, szz, szzz, zz_max] = self.z_sums;
            let c = self.crown_c;
            a.k += n * k;
            a.kz += k * sz;
            a.kzz += k * szz;
            a.ke += n * k * e + c * k * szz;
            a.kze += k * sz * e + c * k * szzz;
            a.e_max = a.e_max.max(e + c * zz_max);
            return;
        }
        let (ja, jb) = self.fast_range(p);
        for j in (p.j0..ja).chain(jb.max(ja)..p.j1) {
            let (i, fr) = self.locate(p, j);
            let k = self.k_at(i, fr) * self.entry_fraction(p, j);
            let z = self.z_m[j];
            a.add(k, z, p.error(i, fr) + self.crown(z));
        }
        // (The prefix-sum bulk of aligned meshes is `moments_aligned`'s; this path serves the
        // per-slice coupling and unaligned tables.)
        let Some((_, hi)) = self.fast_indices(p, ja, jb) else {
            return;
        };
        let m = self.m_step;
        let fr = p.fr0;
        let zs = &self.z_m[ja..jb];
        if p.ep.is_empty() {
            for (t, &z) in zs.iter().enumerate() {
                let [x, y] = self.k_lin[hi - t * m];
                a.add(x + fr * y, z, self.crown(z));
            }
        } else {
            for (t, &z) in zs.iter().enumerate() {
                let i = hi - t * m;
                let [x, y] = self.k_lin[i];
                let [e1, d1] = p.ep[i];
                let [e2, d2] = p.eg[i];
                a.add(x + fr * y, z, e1 + e2 + fr * (d1 + d2) + self.crown(z));
            }
        }
    }

    fn stiffness_sum(&self, s: f64) -> f64 {
        let mut k = 0.0;
        self.for_each_pair(s, |p| match p.fault {
            None if self.lag_step <= 0.0 => {
                let (i, fr) = self.locate(p, 0);
                k += (p.j1 - p.j0) as f64 * self.k_at(i, fr);
            }
            None => {
                let (ja, jb) = self.fast_range(p);
                for j in (p.j0..ja).chain(jb.max(ja)..p.j1) {
                    let (i, fr) = self.locate(p, j);
                    k += self.k_at(i, fr) * self.entry_fraction(p, j);
                }
                if let Some((lo, hi)) = self.fast_indices(p, ja, jb) {
                    let (sa, sb) = self.k_lin[lo..=hi]
                        .iter()
                        .rev()
                        .step_by(self.m_step)
                        .fold((0.0, 0.0), |(x, y), &[a, b]| (x + a, y + b));
                    k += sa + p.fr0 * sb;
                }
            }
            Some(fl) => {
                for j in p.j0..p.j1 {
                    if fl.present(j, self.u_of(p, j)) {
                        let (i, fr) = self.locate(p, j);
                        k += self.k_at(i, fr) * self.entry_fraction(p, j);
                    }
                }
            }
        });
        k
    }

    fn period_cycles_impl(&self) -> f64 {
        self.period
    }

    fn discontinuities_impl(&self, s0: f64, s1: f64) -> Vec<f64> {
        let mut out = Vec::new();
        if !(s0.is_finite() && s1.is_finite() && s1 > s0) {
            return out;
        }
        // Spur-like meshes (no lag): every pair enters and leaves with its whole face width.
        if self.lag_step <= 0.0 {
            let n0 = (s0 - self.lag0 - self.eps_alpha).floor() as i64;
            let n1 = (s1 - self.lag0).ceil() as i64;
            for n in n0..=n1 {
                if self.is_faulty(n).is_some_and(|f| f.all_removed) {
                    continue;
                }
                for s in [n as f64 + self.lag0, n as f64 + self.lag0 + self.eps_alpha] {
                    if s >= s0 && s < s1 {
                        out.push(s);
                    }
                }
            }
        }
        // Each damaged tooth: where a slice's presence flips (a pair with two damaged teeth flips
        // at a subset of the union of both teeth's flips).
        for f in &self.fault.teeth {
            let z = i64::from(match f.member {
                Member::Pinion => self.teeth.0,
                Member::Gear => self.teeth.1,
            });
            let span = self.eps_alpha + self.eps_beta + self.lag0;
            let k0 = ((s0 - span - f64::from(f.tooth)) / z as f64).floor() as i64;
            let k1 = ((s1 - f64::from(f.tooth)) / z as f64).ceil() as i64;
            for kk in k0..=k1 {
                let n = i64::from(f.tooth) + kk * z;
                for j in 0..self.z_m.len() {
                    let base = n as f64 + self.lag0 + j as f64 * self.lag_step;
                    let row = &f.present[j * f.n_intervals..(j + 1) * f.n_intervals];
                    if self.lag_step <= 0.0 && j > 0 {
                        break;
                    }
                    let mut push = |s: f64| {
                        if s >= s0 && s < s1 {
                            out.push(s);
                        }
                    };
                    for (i, b) in f.breaks.iter().enumerate() {
                        if row[i] != row[i + 1] {
                            push(base + b);
                        }
                    }
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's memory cap: the paper's rig (2,202 intervals, 18 + 35 teeth, errors) fits
    /// with room; 16 times finer tabulation does not; without errors only the stiffness part
    /// counts.
    #[test]
    fn moment_table_memory_cap() {
        assert!(moment_table_fits(2202, 18, 35, true));
        assert!(!moment_table_fits(16 * 2202, 18, 35, true));
        assert!(moment_table_fits(16 * 2202, 18, 35, false));
        assert!(!moment_table_fits(usize::MAX / 4, 18, 35, false));
        // Exactly at the cap: (18 + 2 + 53 · 6) = 338 values per interval.
        let n = MOMENT_TABLE_MAX_VALUES / 338;
        assert!(moment_table_fits(n, 18, 35, true));
        assert!(!moment_table_fits(n + 1, 18, 35, true));
    }

    /// The damaged teeth's candidate-window prefilter leaves the off-path list unchanged:
    /// against the same mesh with the windows removed (every slice of a damaged pair visited),
    /// element for element, for chipped, broken and missing teeth with and without errors.
    #[test]
    #[allow(clippy::unwrap_used)]
    fn candidate_windows_leave_the_off_path_list_unchanged() {
        let cat = gear_geom::FaultCatalogue::embedded().unwrap();
        let pair = gear_geom::GearPairParams::paper_rig().check().unwrap();
        for (errors, state) in [(false, "CT4"), (false, "BT6"), (false, "MT"), (true, "BT3")] {
            let params = StiffnessParams {
                off_path_contact: true,
                profile_errors: errors,
                pitch_errors: errors,
                ..StiffnessParams::default()
            };
            {
                let mesh = TabulatedMesh::new(&pair, &params, cat.get(state).unwrap()).unwrap();
                let mut bare = mesh.clone();
                for fl in bare.fault.teeth.iter_mut() {
                    fl.cand_window.clear();
                }
                let windows: usize = mesh.fault.teeth.iter().map(|f| f.cand_window.len()).sum();
                assert!(windows > 0, "{state}: no windows");
                let (mut a, mut b) = (Vec::new(), Vec::new());
                // Two gear revolutions (70 mesh cycles) at an irrational step.
                for i in 0..1_500 {
                    let s = -36.0 + i as f64 * 0.046_7;
                    for reach in [f64::INFINITY, 2e-5] {
                        mesh.off_path_contacts_below(s, 1e-6, reach, &mut a);
                        bare.off_path_contacts_below(s, 1e-6, reach, &mut b);
                        assert_eq!(a, b, "{state} errors {errors} s {s} reach {reach}");
                    }
                }
            }
        }
    }

    #[test]
    fn rem_teeth_is_the_euclidean_remainder() {
        // Reference: i64::rem_euclid, over negative, small and large n and the tooth counts
        // of real wheels.
        for z in [1usize, 2, 7, 18, 35, 97, 150, 1000] {
            let inv = 1.0 / z as f64;
            let big = 1i64 << 49;
            for n in (-3000..3000)
                .chain(big - 3000..big)
                .chain(-big..-big + 3000)
            {
                assert_eq!(
                    rem_teeth(n, z, inv),
                    n.rem_euclid(z as i64) as usize,
                    "{n} mod {z}"
                );
            }
        }
    }
}

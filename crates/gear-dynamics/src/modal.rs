//! The modal exponential integrator (`solver = "modal"`, the default): exact for the
//! cycle-averaged linear system, implicit in the time-varying, unilateral part of the mesh.
//!
//! # The split
//! With K̄ = K_const + mean(Σ k_j v_j v_jᵀ) the cycle-averaged stiffness and Φ its mass-normalised
//! modes (Φᵀ M Φ = I, Φᵀ K̄ Φ = Ω², and Φᵀ C Φ = diag(2ζω) exactly, because C is built as modal
//! damping), the equations of motion of the deformation ũ = Φ (q_s + η) are 13 decoupled
//! oscillators driven by three scalar signals:
//!
//! η̈_k + 2ζω_k η̇_k + ω_k² η_k = p_k(t) = −b0_k g0(t) − b1_k g1(t) − c_k a_m(t),
//!
//! with q_s the static solution of the averaged system (Ω² q_s = Φᵀ F_s), b0 = Φᵀ v_0,
//! b1 = Φᵀ w, c = Φᵀ M n (n the nominal-acceleration pattern of the drive, a_m the motor's
//! angular acceleration) and g = (g0, g1) the mesh force's departure from the averaged mesh:
//!
//! g0 = Σ_j f_j − k̄0 d0 − k̄1 d1 + ē0,  g1 = Σ_j f_j z_j − k̄1 d0 − k̄2 d1 + ē1,
//! f_j = k_j max(d0 + z_j d1 − e_j, 0),  d0 = v_0ᵀ ũ, d1 = wᵀ ũ.
//!
//! # The step
//! Over a step [t_n, t_n + h] each modal force p_k is replaced by the polynomial through its
//! values at the newest nodes (order 1: t_n, t_{n+1}; order 2 adds t_{n−1}; order 3 adds t_{n−2})
//! and the oscillator is integrated exactly (variation of constants):
//!
//! x_k(t_n + h) = e^{A_k h} x_k(t_n) + Σ_m J_{k,m}(h) a_{k,m},  J_m = ∫₀ʰ e^{A(h−τ)} B (τ/h)^m dτ,
//!
//! with a_{k,m} the monomial coefficients of the interpolant. This is an exponential
//! Adams–Moulton method (Hochbruck & Ostermann, "Exponential integrators", Acta Numerica 19,
//! 2010, §2.5): there is no stability limit from the stiff tilt modes (they are integrated
//! exactly), and the only approximation is the interpolation of g, whose error is O(h^{p+1}).
//! The value at t_{n+1} depends on the unknown g(t_{n+1}) only through the deflections
//! d = (d0, d1), so each step solves a 2 × 2 piecewise-linear system d = d_pred + S g(d) by
//! semi-smooth Newton iteration. While every slice is closed (the usual case) the system is
//! linear and needs only the mesh's one-pass [`MeshMoments`]; the slice contacts are fetched only
//! when the moments' bounds cannot prove that.
//!
//! The steps are aligned with the samples: each sample interval is cut into equal steps of at
//! most `modal_step_s` and [`MAX_PHASE_PER_STEP`] / ω_max. With `stop_at_discontinuities` a step
//! is split at the mesh model's stiffness jumps (order 1 on the two pieces, the history restarts
//! after the jump).
//!
//! Checks (tests/convergence.rs, tests/simulate.rs): free decay equals the closed-form modal
//! solution to 1e-9; on the paper's rig halving the step changes the first 30 GM harmonics by
//! < 0.6 % and tsit45 at rtol 1e-7 agrees within 0.4 % on every harmonic above 1 % of the
//! largest; benchmark `simulate`: ~13× (healthy) and ~11.5× (BT3) faster than real time.

use mesh_stiffness::{MeshMoments, SliceContact};

use crate::error::{DynError, Result};
use crate::linalg::N;
use crate::model::dof;
use crate::params::SimulationParams;
use crate::solve::{DiscontinuityQueue, Eval, NS, Observer, Rhs, SampleGrid, Stats};

/// Highest interpolation order of the modal integrator.
pub const MAX_ORDER: usize = 3;

/// Largest phase ω_max h of the stiffest mode over one step, rad. The oscillators are
/// integrated exactly at any step, but the mesh force is sampled at the nodes: once the
/// stiffest modes (the tilt modes, 120–135 kHz on the paper's rig) turn more than ~π/(4/3) per
/// step, their motion in the deflections aliases into the mesh force and the gearmesh
/// harmonics stop converging (paper rig, order 2: halving the step moves them by 1.7 % at
/// ω_max h = 3.4, 0.8 % at 2.8, 0.5 % at 2.4).
pub const MAX_PHASE_PER_STEP: f64 = 2.4;

/// The step bound actually used: `modal_step_s`, capped at [`MAX_PHASE_PER_STEP`] / ω_max.
pub fn step_limit(basis: &Basis, modal_step_s: f64) -> f64 {
    let w_max = basis.omega.iter().fold(0.0_f64, |m, &w| m.max(w));
    if w_max > 0.0 {
        modal_step_s.min(MAX_PHASE_PER_STEP / w_max)
    } else {
        modal_step_s
    }
}

/// Transition matrix e^{A h} of the damped oscillator x = (η, η̇), A = [[0, 1], [−ω², −2ζω]]
/// (closed form, 0 ≤ ζ < 1), row-major.
pub fn transition(omega: f64, zeta: f64, h: f64) -> [f64; 4] {
    let a = zeta * omega;
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let ex = (-a * h).exp();
    let (s, c) = (wd * h).sin_cos();
    // sin(ω_d h)/ω_d, written to stay exact for tiny ω_d h.
    let s_over = if wd * h < 1e-8 { h } else { s / wd };
    [
        ex * (c + a * s_over),
        ex * s_over,
        -ex * omega * omega * s_over,
        ex * (c - a * s_over),
    ]
}

/// The response integrals J_m = ∫₀ʰ e^{A(h−τ)} B (τ/h)^m dτ, B = (0, 1), for m = 0..=m_max:
/// J_m = Σ_k A^k B h^{k+1} m! / (k+m+1)! (Taylor series) for small ω h, else the recursion
/// J_0 = A⁻¹(e^{Ah} − I) B, J_m = A⁻¹ ((m/h) J_{m−1} − B). The recursion loses about
/// (ω h)^{−m_max} of the precision to cancellation, so it is used from ω h > 0.05 (m_max ≤ 1),
/// 0.25 (2) or 0.5 (3): at most ~1e-13 relative, with few Taylor terms below.
pub fn response_integrals(omega: f64, zeta: f64, h: f64, m_max: usize) -> [[f64; 2]; 4] {
    let mut out = [[0.0; 2]; 4];
    let m_max = m_max.min(3);
    let w2 = omega * omega;
    let c = 2.0 * zeta * omega;
    let switch = match m_max {
        0 | 1 => 0.05,
        2 => 0.25,
        _ => 0.5,
    };
    if omega * h <= switch {
        // A^k B by repeated multiplication; x = A x with A = [[0, 1], [−ω², −c]].
        for m in 0..=m_max {
            let mut x = [0.0, 1.0];
            // m! / (k+m+1)! h^{k+1}, k = 0: m!/(m+1)! h = h/(m+1).
            let mut coef = h / (m as f64 + 1.0);
            let mut acc = [0.0; 2];
            for k in 0..60 {
                let t0 = coef * x[0];
                let t1 = coef * x[1];
                acc[0] += t0;
                acc[1] += t1;
                if k > 4 && t0.abs() <= 1e-17 * acc[0].abs() && t1.abs() <= 1e-17 * acc[1].abs() {
                    break;
                }
                x = [x[1], -w2 * x[0] - c * x[1]];
                coef *= h / (k as f64 + m as f64 + 2.0);
            }
            out[m] = acc;
        }
    } else {
        let e = transition(omega, zeta, h);
        // A⁻¹ = (1/ω²) [[−c, −1], [ω², 0]].
        let ainv = |v: [f64; 2]| [(-c * v[0] - v[1]) / w2, v[0]];
        out[0] = ainv([e[1], e[3] - 1.0]);
        for m in 1..=m_max {
            let p = &out[m - 1];
            let r = [m as f64 / h * p[0], m as f64 / h * p[1] - 1.0];
            out[m] = ainv(r);
        }
    }
    out
}

/// Monomial coefficients (in σ = (t − t_n)/h) of the Lagrange basis polynomial of node `i` for
/// the nodes σ = 1, 0, −1, −2 (newest first) of an order-`p` interpolant.
fn lagrange_monomials(p: usize, i: usize) -> [f64; 4] {
    let nodes = [1.0, 0.0, -1.0, -2.0];
    let mut poly = [0.0; 4];
    poly[0] = 1.0;
    let mut deg = 0;
    let mut denom = 1.0;
    for j in 0..=p {
        if j == i {
            continue;
        }
        // poly *= (σ − σ_j)
        let mut next = [0.0; 4];
        for d in 0..=deg {
            next[d + 1] += poly[d];
            next[d] -= nodes[j] * poly[d];
        }
        poly = next;
        deg += 1;
        denom *= nodes[i] - nodes[j];
    }
    poly.map(|c| c / denom)
}

/// The step coefficients for one step length and order (structure of arrays over the modes):
/// the transition e^{A h} and the weights of the node values (newest first) on (η, η̇), and the
/// sensitivity S of the new deflections to the new mesh-force departure.
#[derive(Debug, Clone)]
struct Coeffs {
    order: usize,
    /// e^{A h} entries (00, 01, 10, 11) per mode.
    e: [[f64; N]; 4],
    /// `w[i][0][k]`, `w[i][1][k]`: weight of node i on η_k and η̇_k.
    w: [[[f64; N]; 2]; MAX_ORDER + 1],
    s: [[f64; 2]; 2],
}

impl Coeffs {
    fn new(basis: &Basis, h: f64, order: usize) -> Self {
        let mut e = [[0.0; N]; 4];
        let mut w = [[[0.0; N]; 2]; MAX_ORDER + 1];
        let lag: [[f64; 4]; MAX_ORDER + 1] = std::array::from_fn(|i| {
            if i <= order {
                lagrange_monomials(order, i)
            } else {
                [0.0; 4]
            }
        });
        for k in 0..N {
            let om = basis.omega[k];
            let t = transition(om, basis.zeta, h);
            for (c, v) in t.iter().enumerate() {
                e[c][k] = *v;
            }
            let j = response_integrals(om, basis.zeta, h, order);
            for (i, l) in lag.iter().enumerate().take(order + 1) {
                for c in 0..2 {
                    w[i][c][k] = (0..=order).map(|m| l[m] * j[m][c]).sum();
                }
            }
        }
        let mut s = [[0.0; 2]; 2];
        for k in 0..N {
            let b = [basis.b0[k], basis.b1[k]];
            for a in 0..2 {
                for c in 0..2 {
                    s[a][c] -= b[a] * w[0][0][k] * b[c];
                }
            }
        }
        Self { order, e, w, s }
    }
}

/// The modal basis of a model and the constant parts of the modal equations.
#[derive(Debug, Clone)]
pub struct Basis {
    /// Natural circular frequencies ω_k, rad/s.
    pub omega: [f64; N],
    /// Modal damping ratio.
    pub zeta: f64,
    /// Mass-normalised mode shapes, `phi[k][i]` = DOF i of mode k.
    pub phi: [[f64; N]; N],
    /// b0 = Φᵀ v_0.
    pub b0: [f64; N],
    /// b1 = Φᵀ w.
    pub b1: [f64; N],
    /// c = Φᵀ M n (nominal-acceleration pattern).
    pub c: [f64; N],
    /// Static modal coordinates q_s (Ω² q_s = Φᵀ F_s).
    pub q_s: [f64; N],
    /// Mass diagonal.
    mass: [f64; N],
}

impl Basis {
    /// The basis of `rhs`'s model under its brake torque.
    pub fn new(rhs: &Rhs<'_>) -> Self {
        let m = rhs.model;
        let mut phi = [[0.0; N]; N];
        let mut omega = [0.0; N];
        for (k, (f, shape)) in m
            .modes
            .frequencies_hz
            .iter()
            .zip(&m.modes.shapes)
            .enumerate()
        {
            omega[k] = std::f64::consts::TAU * f;
            phi[k] = *shape;
        }
        let mut n = [0.0; N];
        n[dof::TP] = 1.0;
        n[dof::TG] = rhs.inv_ratio;
        n[dof::TB] = rhs.inv_ratio;
        let mut fs = m.static_force(0.0);
        fs[dof::TB] += rhs.force[dof::TB];
        let dot = |a: &[f64; N], b: &[f64; N]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut b0 = [0.0; N];
        let mut b1 = [0.0; N];
        let mut c = [0.0; N];
        let mut q_s = [0.0; N];
        for k in 0..N {
            b0[k] = dot(&phi[k], &m.v0);
            b1[k] = dot(&phi[k], &m.w);
            let mut cm = 0.0;
            for i in 0..N {
                cm += phi[k][i] * m.mass[i] * n[i];
            }
            c[k] = cm;
            q_s[k] = dot(&phi[k], &fs) / (omega[k] * omega[k]);
        }
        Self {
            omega,
            zeta: m.damping_ratio,
            phi,
            b0,
            b1,
            c,
            q_s,
            mass: m.mass,
        }
    }

    /// Modal coordinates of a physical state: q = Φᵀ M ũ (and the same for the velocity).
    fn to_modal(&self, u: &[f64]) -> [f64; N] {
        std::array::from_fn(|k| (0..N).map(|i| self.phi[k][i] * self.mass[i] * u[i]).sum())
    }

    /// Physical vector Φ q.
    fn to_physical(&self, q: &[f64; N], out: &mut [f64]) {
        let mut acc = [0.0; N];
        for (phi, &qk) in self.phi.iter().zip(q) {
            for (a, p) in acc.iter_mut().zip(phi) {
                *a += p * qk;
            }
        }
        out[..N].copy_from_slice(&acc);
    }
}

/// The moments of the slices active (closed) at deflections d, and the GMS of all of them
/// (off-path candidates: always unilateral, counted only when closed).
fn active_moments(buf: &[SliceContact], d: [f64; 2], unilateral: bool) -> (MeshMoments, f64) {
    let mut m = MeshMoments::default();
    let mut gms = 0.0;
    for c in buf {
        let closed = d[0] + c.z_m * d[1] - c.error_m > 0.0;
        if !c.off_path || closed {
            gms += c.stiffness_n_per_m;
        }
        if (!unilateral && !c.off_path) || closed {
            m.add(c.stiffness_n_per_m, c.z_m, c.error_m);
        }
    }
    (m, gms)
}

/// The moments `m` of the slices on the path plus the off-path candidates of `off` closed at
/// d, the stiffness those add and how many they are.
fn with_off_path(m: &MeshMoments, off: &[SliceContact], d: [f64; 2]) -> (MeshMoments, f64, usize) {
    let mut t = *m;
    let (mut k, mut n) = (0.0, 0usize);
    for c in off {
        if d[0] + c.z_m * d[1] - c.error_m > 0.0 {
            t.add(c.stiffness_n_per_m, c.z_m, c.error_m);
            k += c.stiffness_n_per_m;
            n += 1;
        }
    }
    (t, k, n)
}

/// The mesh evaluated at one node: the departure g, the total normal force and the GMS.
#[derive(Debug, Clone, Copy)]
struct MeshAt {
    g: [f64; 2],
    force: f64,
    gms: f64,
}

struct Solver<'r, 'a> {
    rhs: &'r Rhs<'a>,
    basis: Basis,
    kbar: [f64; 3],
    ebar: [f64; 2],
    d_s: [f64; 2],
    buf: Vec<SliceContact>,
    /// Off-path candidates at the current node (not in the moments): every candidate whose
    /// no-load separation is below `off_reach`.
    off: Vec<SliceContact>,
    /// The reach of `off`, m (−∞: not listed yet at this node).
    off_reach: f64,
    /// The mesh's bound on |z| of its slices, m.
    z_abs: f64,
    newton_iterations: u64,
    contact_loads: u64,
    moment_evals: u64,
}

impl Solver<'_, '_> {
    /// The modal forces p_k = −b0_k g0 − b1_k g1 − c_k a_m(t).
    fn modal_force(&self, g: [f64; 2], t: f64) -> [f64; N] {
        let a = self.rhs.motor.acceleration(t);
        let b = &self.basis;
        std::array::from_fn(|k| -b.b0[k] * g[0] - b.b1[k] * g[1] - b.c[k] * a)
    }

    /// The mesh force and its departure g from the averaged mesh at deflections `d`, with the
    /// moments `m` of the active slices (`gms`: the stiffness of all slices in contact).
    fn mesh_departure(&self, m: &MeshMoments, gms: f64, d: [f64; 2]) -> MeshAt {
        let [k0, k1, k2] = self.kbar;
        let f0 = m.k * d[0] + m.kz * d[1] - m.ke;
        let f1 = m.kz * d[0] + m.kzz * d[1] - m.kze;
        MeshAt {
            g: [
                f0 - k0 * d[0] - k1 * d[1] + self.ebar[0],
                f1 - k1 * d[0] - k2 * d[1] + self.ebar[1],
            ],
            force: f0,
            gms,
        }
    }

    /// The solution of d = dp + S g(d) while the active slices are those of `m`: g is then
    /// linear, g = ΔK d + c, so (I − S ΔK) d = dp + S c (None when singular).
    fn linear_solution(
        &self,
        m: &MeshMoments,
        dp: [f64; 2],
        sm: &[[f64; 2]; 2],
    ) -> Option<[f64; 2]> {
        let [k0, k1, k2] = self.kbar;
        let dk = [[m.k - k0, m.kz - k1], [m.kz - k1, m.kzz - k2]];
        let c = [self.ebar[0] - m.ke, self.ebar[1] - m.kze];
        let a = [
            [
                1.0 - sm[0][0] * dk[0][0] - sm[0][1] * dk[1][0],
                -sm[0][0] * dk[0][1] - sm[0][1] * dk[1][1],
            ],
            [
                -sm[1][0] * dk[0][0] - sm[1][1] * dk[1][0],
                1.0 - sm[1][0] * dk[0][1] - sm[1][1] * dk[1][1],
            ],
        ];
        let r = [
            dp[0] + sm[0][0] * c[0] + sm[0][1] * c[1],
            dp[1] + sm[1][0] * c[0] + sm[1][1] * c[1],
        ];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        (det.is_finite() && det.abs() > 1e-300).then(|| {
            [
                (a[1][1] * r[0] - a[0][1] * r[1]) / det,
                (-a[1][0] * r[0] + a[0][0] * r[1]) / det,
            ]
        })
    }

    fn load_contacts(&mut self, s: f64) {
        self.contact_loads += 1;
        self.rhs.mesh.contacts(s, &mut self.buf);
    }

    /// The moments at `s`: the mesh model's fast path, or the sums of its contacts (then left
    /// in the buffer; the flag says so).
    fn moments(&mut self, s: f64) -> (MeshMoments, bool) {
        self.moment_evals += 1;
        match self.rhs.mesh.moments(s) {
            Some(m) => {
                // The off-path candidates are listed on demand ([`Self::ensure_off`]).
                self.off.clear();
                self.off_reach = f64::NEG_INFINITY;
                (m, false)
            }
            None => {
                self.load_contacts(s);
                self.off.clear();
                self.off
                    .extend(self.buf.iter().filter(|c| c.off_path).copied());
                self.off_reach = f64::INFINITY;
                (MeshMoments::from_contacts(&self.buf), true)
            }
        }
    }

    /// Makes `off` hold every off-path candidate at `s` that can be closed at deflections `d`:
    /// a candidate closes only where d₀ + z d₁ exceeds its separation, and d₀ + |d₁| max|z|
    /// bounds that over the face, so the candidates beyond that reach stay open and are not
    /// listed (with 5 % headroom, so that the next iterates rarely need a new list). The closed
    /// set, and the order in which it is summed, are those of the whole list.
    fn ensure_off(&mut self, s: f64, m: &MeshMoments, d: [f64; 2]) {
        let need = d[0]
            + if d[1] == 0.0 {
                0.0
            } else {
                d[1].abs() * self.z_abs
            };
        if need <= self.off_reach {
            return;
        }
        let want = need + 0.05 * need.abs() + 1e-9;
        self.off_reach = self.rhs.mesh.off_path_below(s, m, want, &mut self.off);
    }

    /// The mesh at `s` and known deflections `d`.
    fn mesh_at(&mut self, s: f64, d: [f64; 2]) -> MeshAt {
        let (m, loaded) = self.moments(s);
        if !self.rhs.unilateral || m.all_closed(d[0], d[1]) {
            self.ensure_off(s, &m, d);
            let (mt, k_off, _) = with_off_path(&m, &self.off, d);
            return self.mesh_departure(&mt, m.k + k_off, d);
        }
        if !loaded {
            self.load_contacts(s);
        }
        let (am, gms) = active_moments(&self.buf, d, self.rhs.unilateral);
        self.mesh_departure(&am, gms, d)
    }

    /// Solves d = dp + S g(d) at mesh position `s` (time `t`): linear while every slice is
    /// closed (the usual case, from the moments alone), else the active-set iteration on the
    /// slice contacts.
    fn solve_node(
        &mut self,
        s: f64,
        dp: [f64; 2],
        sm: &[[f64; 2]; 2],
        t: f64,
    ) -> Result<([f64; 2], MeshAt)> {
        let (m, loaded) = self.moments(s);
        let mut closed = self.linear_solution(&m, dp, sm);
        // The off-path candidates: the active-set iteration over them alone while every slice
        // on the path stays closed.
        let mut prev = (0usize, 0.0);
        for _ in 0..16 {
            let Some(d) = closed else { break };
            self.ensure_off(s, &m, d);
            let (mt, k_off, n) = with_off_path(&m, &self.off, d);
            if (n, k_off) == prev {
                if !self.rhs.unilateral || m.all_closed(d[0], d[1]) {
                    return Ok((d, self.mesh_departure(&mt, m.k + k_off, d)));
                }
                break;
            }
            prev = (n, k_off);
            closed = self.linear_solution(&mt, dp, sm);
        }
        if !loaded {
            self.load_contacts(s);
        }
        let guess = closed
            .filter(|d| d.iter().all(|x| x.is_finite()))
            .unwrap_or(dp);
        self.solve(dp, sm, guess, t)
    }

    /// Solves d = dp + S g(d) on the contacts in the buffer, from the guess `d`: the
    /// semi-smooth Newton iteration of this piecewise-linear system, i.e. the linear solution
    /// for the active set at d, until the active set no longer changes.
    fn solve(
        &mut self,
        dp: [f64; 2],
        s: &[[f64; 2]; 2],
        mut d: [f64; 2],
        t: f64,
    ) -> Result<([f64; 2], MeshAt)> {
        let mut prev: Option<MeshMoments> = None;
        for _ in 0..64 {
            self.newton_iterations += 1;
            let (am, gms) = active_moments(&self.buf, d, self.rhs.unilateral);
            if prev.is_some_and(|p| p.k == am.k && p.kz == am.kz && p.kzz == am.kzz) {
                return Ok((d, self.mesh_departure(&am, gms, d)));
            }
            let Some(next) = self.linear_solution(&am, dp, s) else {
                break;
            };
            d = next;
            prev = Some(am);
        }
        Err(DynError::Solver {
            solver: "modal".into(),
            time_s: t,
            message: "the contact (active-set) iteration did not converge".into(),
        })
    }
}

/// Modal forces at the newest nodes, a ring buffer (newest first through [`History::back`]).
#[derive(Debug, Clone)]
struct History {
    p: [[f64; N]; MAX_ORDER + 1],
    head: usize,
    /// Number of equally spaced nodes available (1 after a restart).
    len: usize,
}

impl History {
    fn back(&self, i: usize) -> &[f64; N] {
        &self.p[(self.head + MAX_ORDER + 1 - i) % (MAX_ORDER + 1)]
    }

    fn push(&mut self, p: [f64; N], uniform: bool) {
        self.head = (self.head + 1) % (MAX_ORDER + 1);
        self.p[self.head] = p;
        self.len = if uniform {
            (self.len + 1).min(MAX_ORDER + 1)
        } else {
            1
        };
    }
}

/// The modal state: η and η̇ per mode.
#[derive(Debug, Clone, Copy)]
struct State {
    pos: [f64; N],
    vel: [f64; N],
}

/// Integrates with the modal exponential integrator; see the module documentation.
pub fn run(
    rhs: &Rhs<'_>,
    sim: &SimulationParams,
    y0: &[f64; NS],
    grid: SampleGrid,
    obs: &mut Observer<'_>,
) -> Result<Stats> {
    let basis = Basis::new(rhs);
    let avg = rhs.model.mesh_average;
    let d_s = [
        (0..N).map(|k| basis.b0[k] * basis.q_s[k]).sum(),
        (0..N).map(|k| basis.b1[k] * basis.q_s[k]).sum(),
    ];
    let mut sv = Solver {
        rhs,
        kbar: [avg.k0, avg.k1, avg.k2],
        ebar: [avg.e0, avg.e1],
        d_s,
        buf: Vec::with_capacity(256),
        off: Vec::with_capacity(64),
        off_reach: f64::NEG_INFINITY,
        z_abs: rhs.mesh.max_abs_z_m(),
        newton_iterations: 0,
        contact_loads: 0,
        moment_evals: 0,
        basis,
    };
    let order = sim.modal_order.clamp(1, MAX_ORDER as u32) as usize;
    let n_sub = (grid.dt / step_limit(&sv.basis, sim.modal_step_s))
        .ceil()
        .max(1.0);
    let h = grid.dt / n_sub;
    let n_sub = n_sub as u64;
    let uniform: Vec<Coeffs> = (1..=order).map(|p| Coeffs::new(&sv.basis, h, p)).collect();

    // Initial modal state (deviation from the static solution).
    let q0 = sv.basis.to_modal(&y0[..N]);
    let qd0 = sv.basis.to_modal(&y0[N..]);
    let mut st = State {
        pos: std::array::from_fn(|k| q0[k] - sv.basis.q_s[k]),
        vel: qd0,
    };
    let mut d = sv.d_s;
    for k in 0..N {
        d[0] += sv.basis.b0[k] * st.pos[k];
        d[1] += sv.basis.b1[k] * st.pos[k];
    }

    let mut stats = Stats::default();
    let mut t = 0.0;
    let mut at = sv.mesh_at(rhs.mesh_position(t), d);
    let mut hist = History {
        p: [[0.0; N]; MAX_ORDER + 1],
        head: 0,
        len: 0,
    };
    hist.push(sv.modal_force(at.g, t), false);

    let t_end = grid.t(grid.n - 1);
    let total_steps = (t_end / h).round() as u64;
    let mut next_sample = 0usize;
    let mut emit = |t: f64, st: &State, p: &[f64; N], at: &MeshAt, b: &Basis| {
        let q: [f64; N] = std::array::from_fn(|k| b.q_s[k] + st.pos[k]);
        let qdd: [f64; N] = std::array::from_fn(|k| {
            let om = b.omega[k];
            p[k] - 2.0 * b.zeta * om * st.vel[k] - om * om * st.pos[k]
        });
        let mut y = [0.0; NS];
        let mut dy = [0.0; NS];
        b.to_physical(&q, &mut y[..N]);
        b.to_physical(&st.vel, &mut y[N..]);
        dy[..N].copy_from_slice(&y[N..]);
        b.to_physical(&qdd, &mut dy[N..]);
        obs(
            t,
            &y,
            &dy,
            Eval {
                gms: at.gms,
                mesh_force: at.force,
            },
        );
    };
    if grid.t0 <= 0.0 {
        emit(0.0, &st, hist.back(0), &at, &sv.basis);
        next_sample = 1;
    }
    let samples_start = (grid.t0 / grid.dt).round() as u64;
    let mut cuts = DiscontinuityQueue::new(rhs.mesh_position(0.0));
    let mut step_no: u64 = 0;
    let mut s_a = rhs.mesh_position(0.0);
    while step_no < total_steps {
        let t1 = (step_no + 1) as f64 * h;
        let (s_b, a_b) = rhs.mesh_position_and_acceleration(t1);
        let mut ta = t;
        let mut cut_here = false;
        if sim.stop_at_discontinuities {
            // Split at every mesh discontinuity strictly inside (t, t1): an order-1 step to the
            // jump with the mesh's left limit, then a restart on its right limit.
            let mut from = s_a;
            while let Some(sc) = cuts.next_in(rhs.mesh, from, s_b) {
                from = sc;
                let tc = rhs.time_of_mesh_position(sc);
                if !(tc > ta + 1e-12 && tc < t1 - 1e-12) {
                    continue;
                }
                let co = Coeffs::new(&sv.basis, tc - ta, 1);
                let a_c = rhs.motor.acceleration(tc);
                let (d_c, _, _) = step(&mut sv, &co, &mut st, &hist, sc - 1e-10, tc, a_c)?;
                stats.steps += 1;
                stats.discontinuity_stops += 1;
                at = sv.mesh_at(sc + 1e-10, d_c);
                hist.push(sv.modal_force(at.g, tc), false);
                ta = tc;
                cut_here = true;
            }
        }
        let odd;
        let co: &Coeffs = if cut_here {
            odd = Coeffs::new(&sv.basis, t1 - ta, 1);
            &odd
        } else {
            &uniform[hist.len.clamp(1, order) - 1]
        };
        let (_, a_new, p_new) = step(&mut sv, co, &mut st, &hist, s_b, t1, a_b)?;
        at = a_new;
        hist.push(p_new, !cut_here);
        stats.steps += 1;
        step_no += 1;
        t = t1;
        s_a = s_b;
        if step_no % n_sub == 0 {
            let k = step_no / n_sub;
            if k >= samples_start && next_sample < grid.n {
                if !st.pos.iter().chain(&st.vel).all(|x| x.is_finite()) {
                    return Err(DynError::NonFinite {
                        what: "state",
                        time_s: t,
                    });
                }
                emit(grid.t(next_sample), &st, hist.back(0), &at, &sv.basis);
                next_sample += 1;
            }
        }
        if stats.steps >= sim.max_steps {
            return Err(DynError::Solver {
                solver: "modal".into(),
                time_s: t,
                message: format!("reached simulation.max_steps = {}", sim.max_steps),
            });
        }
    }
    stats.rhs_evaluations = sv.moment_evals;
    Ok(stats)
}

/// One step to time `tb` (mesh position `s_b`, motor acceleration `a_new`) with coefficients
/// `co`: updates the state and returns the new deflections, the mesh there and the new node's
/// modal forces.
fn step(
    sv: &mut Solver<'_, '_>,
    co: &Coeffs,
    st: &mut State,
    hist: &History,
    s_b: f64,
    tb: f64,
    a_new: f64,
) -> Result<([f64; 2], MeshAt, [f64; N])> {
    let b = &sv.basis;
    // Predicted state without the new node's mesh departure (but with its drive term).
    let mut pp = [0.0; N];
    let mut pv = [0.0; N];
    for k in 0..N {
        pp[k] = co.e[0][k] * st.pos[k] + co.e[1][k] * st.vel[k];
        pv[k] = co.e[2][k] * st.pos[k] + co.e[3][k] * st.vel[k];
    }
    for i in 1..=co.order {
        let p = hist.back(i - 1);
        let [wp, wv] = &co.w[i];
        for k in 0..N {
            pp[k] += wp[k] * p[k];
            pv[k] += wv[k] * p[k];
        }
    }
    let [w0p, w0v] = &co.w[0];
    let mut dp = sv.d_s;
    for k in 0..N {
        let drive = -b.c[k] * a_new;
        pp[k] += w0p[k] * drive;
        pv[k] += w0v[k] * drive;
        dp[0] += b.b0[k] * pp[k];
        dp[1] += b.b1[k] * pp[k];
    }
    let (d, at) = sv.solve_node(s_b, dp, &co.s, tb)?;
    let b = &sv.basis;
    let mut p_new = [0.0; N];
    for k in 0..N {
        let g = -b.b0[k] * at.g[0] - b.b1[k] * at.g[1];
        st.pos[k] = pp[k] + w0p[k] * g;
        st.vel[k] = pv[k] + w0v[k] * g;
        p_new[k] = g - b.c[k] * a_new;
    }
    Ok((d, at, p_new))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: composite Simpson quadrature of ∫₀ʰ e^{A(h−τ)} B (τ/h)^m dτ with the closed-form
    /// e^{At} B = e^{−ζωt} (sin ω_d t / ω_d, cos ω_d t − ζω sin ω_d t / ω_d).
    fn simpson(omega: f64, zeta: f64, h: f64, m: i32) -> [f64; 2] {
        let n = 20_000;
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let f = |tau: f64| {
            let t = h - tau;
            let ex = (-zeta * omega * t).exp();
            let s = (wd * t).sin() / wd;
            let c = (wd * t).cos();
            let w = (tau / h).powi(m);
            [ex * s * w, ex * (c - zeta * omega * s) * w]
        };
        let mut acc = [0.0; 2];
        for i in 0..=n {
            let wgt = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let v = f(h * i as f64 / n as f64);
            acc[0] += wgt * v[0];
            acc[1] += wgt * v[1];
        }
        acc.map(|a| a * h / n as f64 / 3.0)
    }

    #[test]
    fn response_integrals_match_quadrature_on_both_branches() {
        for &(om, z, h) in &[
            (300.0, 0.05, 5e-6),
            (2e4, 0.05, 4e-5),
            (2e4, 0.05, 5e-5),
            (8e5, 0.05, 5e-6),
            (8e5, 0.0, 5e-6),
            (1e3, 0.3, 1e-3),
            // Either side of the branch switches (ω h = 0.05, 0.25, 0.5).
            (1e4, 0.05, 4e-6),
            (1e4, 0.05, 6e-6),
            (1e4, 0.05, 2.4e-5),
            (1e4, 0.05, 2.6e-5),
            (1e4, 0.05, 4.9e-5),
            (1e4, 0.05, 5.1e-5),
        ] {
            for m_max in 1..=3 {
                let j = response_integrals(om, z, h, m_max);
                for m in 0..=m_max {
                    let r = simpson(om, z, h, m as i32);
                    for c in 0..2 {
                        let scale = r[0].abs().max(r[1].abs() / om).max(1e-300);
                        let err = if c == 0 {
                            (j[m][0] - r[0]).abs() / scale
                        } else {
                            (j[m][1] - r[1]).abs() / om / scale
                        };
                        assert!(
                            err < 1e-9,
                            "ω {om} h {h} m {m} c {c}: {:?} vs {r:?} ({err:e})",
                            j[m]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn lagrange_bases_interpolate_their_nodes() {
        let nodes: [f64; 4] = [1.0, 0.0, -1.0, -2.0];
        for p in 1..=3 {
            for i in 0..=p {
                let l = lagrange_monomials(p, i);
                for (j, &x) in nodes.iter().enumerate().take(p + 1) {
                    let v: f64 = (0..4).map(|m| l[m] * x.powi(m as i32)).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((v - want).abs() < 1e-12, "p {p} i {i} node {j}: {v}");
                }
            }
        }
    }

    #[test]
    fn transition_is_the_free_response() {
        // Closed form vs composition: e^{A 2h} = e^{A h} e^{A h}.
        let (om, z, h) = (5e4, 0.05, 7e-6);
        let a = transition(om, z, h);
        let b = transition(om, z, 2.0 * h);
        let sq = [
            a[0] * a[0] + a[1] * a[2],
            a[0] * a[1] + a[1] * a[3],
            a[2] * a[0] + a[3] * a[2],
            a[2] * a[1] + a[3] * a[3],
        ];
        for i in 0..4 {
            assert!(
                (sq[i] - b[i]).abs() < 1e-12 * b[i].abs().max(1.0),
                "{i}: {} vs {}",
                sq[i],
                b[i]
            );
        }
    }
}

//! Time integration of M ũ'' + C ũ' + K(s) ũ = F: the modal exponential integrator
//! ([`crate::modal`], the default), or in first-order form with diffsol (tsit45, bdf) or the
//! crate's own fixed-step RK4.
//!
//! The state is the deformation ũ = u − u_n relative to the nominal rigid kinematics
//! u_n (θ_p = φ_m(t), θ_g = θ_brake = φ_m(t) z_p / z_g, everything else 0), with φ_m the
//! prescribed motor angle. The nominal motion does not strain any spring (r_bp/r_bg = z_p/z_g
//! and the input shaft's far end is the motor), so K u_n = 0 and only the inertia of the
//! nominal acceleration, −M ü_n, enters. Modal damping acts on the deformation only: the
//! constrained drivetrain has no rigid mode (the motor angle is prescribed through the input
//! shaft spring), so applying C to the full velocity would brake the nominal rotation.
//!
//! The mesh position is the nominal one, s = z_p φ_m(t) / 2π, so that the stiffness
//! discontinuities are known times. Mesh force (docs/model.md, reference values): with d_0 = v_0ᵀ ũ and d_1 = wᵀ ũ,
//! f_j = k_j max(d_0 + z_j d_1 − e_j, 0), F = (Σ f_j) v_0 + (Σ f_j z_j) w.

use std::cell::{Cell, RefCell};

use diffsol::{
    FaerLU, FaerMat, FaerVec, OdeBuilder, OdeEquations, OdeSolverMethod, OdeSolverStopReason,
    Vector,
};
use mesh_stiffness::{MeshModel, SliceContact};

use crate::drive::MotorProfile;
use crate::error::{DynError, Result};
use crate::linalg::N;
use crate::model::{Model, check_contact, dof};
use crate::params::{SimulationParams, SolverKind};

/// Size of the first-order state [ũ, ũ'].
pub const NS: usize = 2 * N;

/// The right-hand side of the first-order system and its bookkeeping.
pub struct Rhs<'a> {
    pub(crate) model: &'a Model,
    pub(crate) mesh: &'a dyn MeshModel,
    pub(crate) motor: &'a MotorProfile,
    pub(crate) force: [f64; N],
    inv_mass: [f64; N],
    zp_over_tau: f64,
    pub(crate) inv_ratio: f64,
    pub(crate) unilateral: bool,
    buf: RefCell<Vec<SliceContact>>,
    evals: Cell<u64>,
    bad: Cell<Option<f64>>,
    segment: Cell<(f64, f64)>,
}

/// Guard band at the ends of a segment between two mesh discontinuities, s: the mesh is
/// evaluated at least this far inside, so each side of a jump sees its own one-sided limit.
const SEGMENT_GUARD_S: f64 = 1e-11;

/// What the right-hand side reports besides the derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eval {
    /// Total mesh stiffness in contact (Σ k_j over the slices), N/m.
    pub gms: f64,
    /// Total mesh force along the normal line of action, N.
    pub mesh_force: f64,
}

impl<'a> Rhs<'a> {
    /// The system for `model` driven by `motor` with the brake torque `load_nm`.
    pub fn new(
        model: &'a Model,
        mesh: &'a dyn MeshModel,
        motor: &'a MotorProfile,
        load_nm: f64,
        unilateral: bool,
    ) -> Self {
        let mut force = [0.0; N];
        force[dof::TB] = -load_nm;
        Self {
            model,
            mesh,
            motor,
            force,
            inv_mass: std::array::from_fn(|i| 1.0 / model.mass[i]),
            zp_over_tau: f64::from(model.geometry.teeth_pinion) / std::f64::consts::TAU,
            inv_ratio: 1.0 / model.geometry.ratio(),
            unilateral,
            buf: RefCell::new(Vec::with_capacity(256)),
            evals: Cell::new(0),
            bad: Cell::new(None),
            segment: Cell::new((f64::NEG_INFINITY, f64::INFINITY)),
        }
    }

    /// Restricts the mesh evaluation to the segment (t0, t1) between two discontinuities: times
    /// outside (or within 1e-11 s of its ends) are clamped inside, giving one-sided limits.
    pub fn set_segment(&self, t0: f64, t1: f64) {
        self.segment.set((t0, t1));
    }

    fn mesh_time(&self, t: f64) -> f64 {
        let (lo, hi) = self.segment.get();
        if hi - lo > 4.0 * SEGMENT_GUARD_S {
            t.clamp(lo + SEGMENT_GUARD_S, hi - SEGMENT_GUARD_S)
        } else {
            t
        }
    }

    /// Nominal mesh position at time `t`, mesh cycles.
    pub fn mesh_position(&self, t: f64) -> f64 {
        self.zp_over_tau * self.motor.angle(t)
    }

    /// Nominal mesh position (mesh cycles) and motor angular acceleration (rad/s²) at `t` from
    /// one evaluation of the motor profile: [`Self::mesh_position`] and
    /// [`MotorProfile::acceleration`] bit for bit.
    pub fn mesh_position_and_acceleration(&self, t: f64) -> (f64, f64) {
        let (angle, acc) = self.motor.angle_and_acceleration(t);
        (self.zp_over_tau * angle, acc)
    }

    /// Time at which the nominal mesh position reaches `s`.
    pub fn time_of_mesh_position(&self, s: f64) -> f64 {
        self.motor.time_of_angle(s / self.zp_over_tau)
    }

    /// Number of right-hand-side evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evals.get()
    }

    /// The motor profile.
    pub fn motor(&self) -> &MotorProfile {
        self.motor
    }

    /// Evaluates dy/dt at (t, y). O(slices) scalar work for the mesh.
    pub fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) -> Eval {
        self.evals.set(self.evals.get() + 1);
        let (u, v) = y.split_at(N);
        let m = self.model;
        let s = self.mesh_position(self.mesh_time(t));
        let mut buf = self.buf.borrow_mut();
        self.mesh.contacts(s, &mut buf);
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for i in 0..N {
            d0 += m.v0[i] * u[i];
            d1 += m.w[i] * u[i];
        }
        let (mut f0, mut f1, mut gms) = (0.0, 0.0, 0.0);
        for c in buf.iter() {
            let d = d0 + c.z_m * d1 - c.error_m;
            let f = if (self.unilateral || c.off_path) && d <= 0.0 {
                0.0
            } else {
                c.stiffness_n_per_m * d
            };
            f0 += f;
            f1 += f * c.z_m;
            if !c.off_path || d > 0.0 {
                gms += c.stiffness_n_per_m;
            }
        }
        if !(f0.is_finite() && f1.is_finite()) && self.bad.get().is_none() {
            self.bad.set(Some(t));
        }
        let nominal_acc = self.motor.acceleration(t);
        dy[..N].copy_from_slice(v);
        for i in 0..N {
            let mut r = self.force[i] - f0 * m.v0[i] - f1 * m.w[i];
            let kr = &m.k_const[i];
            let cr = &m.damping[i];
            for j in 0..N {
                r -= kr[j] * u[j] + cr[j] * v[j];
            }
            dy[N + i] = r * self.inv_mass[i];
        }
        dy[N + dof::TP] -= nominal_acc;
        dy[N + dof::TG] -= nominal_acc * self.inv_ratio;
        dy[N + dof::TB] -= nominal_acc * self.inv_ratio;
        Eval {
            gms,
            mesh_force: f0,
        }
    }

    /// Jacobian-vector product of the right-hand side (for the implicit solvers).
    pub fn jac_vec(&self, t: f64, y: &[f64], x: &[f64], out: &mut [f64]) {
        let (u, _) = y.split_at(N);
        let (xu, xv) = x.split_at(N);
        let m = self.model;
        let s = self.mesh_position(self.mesh_time(t));
        let mut buf = self.buf.borrow_mut();
        self.mesh.contacts(s, &mut buf);
        let (mut d0, mut d1, mut a0, mut a1) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..N {
            d0 += m.v0[i] * u[i];
            d1 += m.w[i] * u[i];
            a0 += m.v0[i] * xu[i];
            a1 += m.w[i] * xu[i];
        }
        let (mut f0, mut f1) = (0.0, 0.0);
        for c in buf.iter() {
            let d = d0 + c.z_m * d1 - c.error_m;
            if !(self.unilateral || c.off_path) || d > 0.0 {
                let f = c.stiffness_n_per_m * (a0 + c.z_m * a1);
                f0 += f;
                f1 += f * c.z_m;
            }
        }
        out[..N].copy_from_slice(xv);
        for i in 0..N {
            let mut r = -f0 * m.v0[i] - f1 * m.w[i];
            for j in 0..N {
                r -= m.k_const[i][j] * xu[j] + m.damping[i][j] * xv[j];
            }
            out[N + i] = r * self.inv_mass[i];
        }
    }

    fn check_finite(&self) -> Result<()> {
        match self.bad.get() {
            Some(t) => Err(DynError::NonFinite {
                what: "mesh force",
                time_s: t,
            }),
            None => Ok(()),
        }
    }
}

/// Uniform sample times t_k = t0 + k dt, k < n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleGrid {
    /// First sample time, s.
    pub t0: f64,
    /// Sample interval, s.
    pub dt: f64,
    /// Number of samples.
    pub n: usize,
}

impl SampleGrid {
    /// Time of sample `k`.
    pub fn t(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.dt
    }
}

/// Solver statistics of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Stops on mesh discontinuities.
    pub discontinuity_stops: u64,
}

/// Observer of the solution at the sample times: (t, state [ũ, ũ'], its derivative, eval).
pub type Observer<'o> = dyn FnMut(f64, &[f64], &[f64], Eval) + 'o;

/// The mesh discontinuities ahead, in mesh cycles, fetched from the mesh model a few cycles at
/// a time (both the adaptive solvers' stops and the modal integrator's step splits).
pub(crate) struct DiscontinuityQueue {
    pending: std::collections::VecDeque<f64>,
    s_done: f64,
}

impl DiscontinuityQueue {
    /// Cycles fetched from the mesh model at once.
    const CHUNK: f64 = 8.0;

    /// A queue of the discontinuities from mesh position `s0` on.
    pub(crate) fn new(s0: f64) -> Self {
        Self {
            pending: std::collections::VecDeque::new(),
            s_done: s0,
        }
    }

    /// The next discontinuity in (s_a, s_b), if any (earlier ones are dropped).
    pub(crate) fn next_in(&mut self, mesh: &dyn MeshModel, s_a: f64, s_b: f64) -> Option<f64> {
        loop {
            while let Some(&c) = self.pending.front() {
                if c <= s_a {
                    self.pending.pop_front();
                } else {
                    return (c < s_b).then_some(c);
                }
            }
            if self.s_done >= s_b {
                return None;
            }
            let s0 = self.s_done.max(s_a);
            let s1 = s0 + Self::CHUNK;
            let mut ds = mesh.discontinuities(s0, s1);
            ds.retain(|s| s.is_finite());
            ds.sort_by(f64::total_cmp);
            self.pending.extend(ds);
            self.s_done = s1;
        }
    }
}

struct Stops<'r, 'a> {
    rhs: &'r Rhs<'a>,
    enabled: bool,
    queue: DiscontinuityQueue,
    t_end: f64,
}

impl Stops<'_, '_> {
    /// Next stop time strictly after `t` (discontinuity or `t_end`).
    fn next_after(&mut self, t: f64) -> f64 {
        if !self.enabled {
            return self.t_end;
        }
        let eps = 1e-12_f64.max(t.abs() * 1e-13);
        let s_end = self.rhs.mesh_position(self.t_end);
        let mut from = self.rhs.mesh_position(t);
        while let Some(c) = self.queue.next_in(self.rhs.mesh, from, s_end) {
            let tc = self.rhs.time_of_mesh_position(c);
            if tc > t + eps {
                return tc.min(self.t_end);
            }
            from = c;
        }
        self.t_end
    }
}

/// Integrates from `y0` at t = 0 and calls `obs` at every sample time of `grid`.
pub fn integrate(
    rhs: &Rhs<'_>,
    sim: &SimulationParams,
    y0: &[f64; NS],
    grid: SampleGrid,
    obs: &mut Observer<'_>,
) -> Result<Stats> {
    if grid.n == 0 {
        return Ok(Stats::default());
    }
    let t_end = grid.t(grid.n - 1);
    let stops = Stops {
        rhs,
        enabled: sim.stop_at_discontinuities,
        queue: DiscontinuityQueue::new(rhs.mesh_position(0.0)),
        t_end,
    };
    let stats = match sim.solver {
        SolverKind::Rk4 => rk4(rhs, sim, y0, grid, obs),
        SolverKind::Modal => crate::modal::run(rhs, sim, y0, grid, obs),
        SolverKind::Tsit45 | SolverKind::Bdf => diffsol_run(rhs, sim, y0, grid, stops, obs),
    }?;
    rhs.check_finite()?;
    Ok(stats)
}

fn atol_vec(rhs: &Rhs<'_>, sim: &SimulationParams) -> Vec<f64> {
    // Velocity scale: displacement tolerance times the gearmesh angular frequency.
    let wgm = rhs.motor.omega0 * f64::from(rhs.model.geometry.teeth_pinion);
    (0..NS)
        .map(|i| {
            if i < N {
                sim.absolute_tolerance
            } else {
                sim.absolute_tolerance * wgm
            }
        })
        .collect()
}

fn solver_err(kind: &str, t: f64, e: impl std::fmt::Display) -> DynError {
    DynError::Solver {
        solver: kind.to_string(),
        time_s: t,
        message: e.to_string(),
    }
}

fn diffsol_run(
    rhs: &Rhs<'_>,
    sim: &SimulationParams,
    y0: &[f64; NS],
    grid: SampleGrid,
    stops: Stops<'_, '_>,
    obs: &mut Observer<'_>,
) -> Result<Stats> {
    type M = FaerMat<f64>;
    let name = match sim.solver {
        SolverKind::Bdf => "bdf",
        _ => "tsit45",
    };
    let init = *y0;
    // A first step well below the fastest period; the controller adapts from there.
    let h0 = 1e-7;
    let builder = OdeBuilder::<M>::new()
        .rtol(sim.relative_tolerance)
        .atol(atol_vec(rhs, sim))
        .h0(h0);
    let max_steps = usize::try_from(sim.max_steps).unwrap_or(usize::MAX);
    if sim.solver == SolverKind::Bdf {
        let mut problem = builder
            .rhs_implicit(
                |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
                    rhs.eval(t, x, y);
                },
                |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| rhs.jac_vec(t, x, v, y),
            )
            .init(
                move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&init),
                NS,
            )
            .build()
            .map_err(|e| solver_err(name, 0.0, e))?;
        problem.ode_options.max_number_timesteps = max_steps;
        let mut solver = problem
            .bdf::<FaerLU<f64>>()
            .map_err(|e| solver_err(name, 0.0, e))?;
        drive(&mut solver, name, rhs, sim, grid, stops, obs)
    } else {
        let mut problem = builder
            .rhs(|x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
                rhs.eval(t, x, y);
            })
            .init(
                move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&init),
                NS,
            )
            .build()
            .map_err(|e| solver_err(name, 0.0, e))?;
        problem.ode_options.max_number_timesteps = max_steps;
        let mut solver = problem.tsit45().map_err(|e| solver_err(name, 0.0, e))?;
        drive(&mut solver, name, rhs, sim, grid, stops, obs)
    }
}

fn drive<'a, Eqn, S>(
    solver: &mut S,
    name: &str,
    rhs: &Rhs<'_>,
    sim: &SimulationParams,
    grid: SampleGrid,
    mut stops: Stops<'_, '_>,
    obs: &mut Observer<'_>,
) -> Result<Stats>
where
    Eqn: OdeEquations<T = f64, V = FaerVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    let mut stats = Stats::default();
    let mut yv: FaerVec<f64> = solver.state().y.clone();
    let mut y = [0.0; NS];
    let mut dy = [0.0; NS];
    let mut k = 0;
    let t_end = grid.t(grid.n - 1);
    let t_start = solver.state().t;
    // Samples at (or before) the start.
    while k < grid.n && grid.t(k) <= t_start {
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = solver.state().y.get_index(i);
        }
        let e = rhs.eval(grid.t(k), &y, &mut dy);
        obs(grid.t(k), &y, &dy, e);
        k += 1;
    }
    if k >= grid.n {
        return Ok(stats);
    }
    let mut next_stop = stops.next_after(t_start);
    rhs.set_segment(t_start, next_stop);
    solver
        .set_stop_time(next_stop)
        .map_err(|e| solver_err(name, t_start, e))?;
    loop {
        let reason = solver
            .step()
            .map_err(|e| solver_err(name, solver.state().t, e))?;
        stats.steps += 1;
        let t = solver.state().t;
        while k < grid.n && grid.t(k) <= t {
            let tk = grid.t(k);
            solver
                .interpolate_inplace(tk, &mut yv)
                .map_err(|e| solver_err(name, tk, e))?;
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = yv.get_index(i);
            }
            if !y.iter().all(|v| v.is_finite()) {
                return Err(DynError::NonFinite {
                    what: "state",
                    time_s: tk,
                });
            }
            let e = rhs.eval(tk, &y, &mut dy);
            obs(tk, &y, &dy, e);
            k += 1;
        }
        if k >= grid.n || t >= t_end {
            break;
        }
        if matches!(reason, OdeSolverStopReason::TstopReached) {
            if next_stop < t_end {
                stats.discontinuity_stops += 1;
            }
            next_stop = stops.next_after(t);
            if next_stop > t {
                rhs.set_segment(t, next_stop);
                // Re-evaluate the solver's stored derivative (FSAL) on the new side of the jump.
                let st = solver.state_mut();
                for (i, yi) in y.iter_mut().enumerate() {
                    *yi = st.y.get_index(i);
                }
                rhs.eval(t, &y, &mut dy);
                for (i, d) in dy.iter().enumerate() {
                    st.dy.set_index(i, *d);
                }
                solver
                    .set_stop_time(next_stop)
                    .map_err(|e| solver_err(name, t, e))?;
            }
        }
        if stats.steps >= sim.max_steps {
            return Err(solver_err(
                name,
                t,
                format!("reached simulation.max_steps = {}", sim.max_steps),
            ));
        }
    }
    stats.rhs_evaluations = rhs.evaluations();
    Ok(stats)
}

/// Classical fixed-step Runge–Kutta 4 with the step `fixed_step_s` rounded down so that an
/// integer number of steps spans each sample interval (and the first sample time).
fn rk4(
    rhs: &Rhs<'_>,
    sim: &SimulationParams,
    y0: &[f64; NS],
    grid: SampleGrid,
    obs: &mut Observer<'_>,
) -> Result<Stats> {
    let h = sim.fixed_step_s.min(grid.dt);
    let mut stats = Stats::default();
    let mut y = *y0;
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) =
        ([0.0; NS], [0.0; NS], [0.0; NS], [0.0; NS], [0.0; NS]);
    let mut step = |t: f64, y: &mut [f64; NS], h: f64| {
        rhs.eval(t, y, &mut k1);
        for i in 0..NS {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        rhs.eval(t + 0.5 * h, &tmp, &mut k2);
        for i in 0..NS {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        rhs.eval(t + 0.5 * h, &tmp, &mut k3);
        for i in 0..NS {
            tmp[i] = y[i] + h * k3[i];
        }
        rhs.eval(t + h, &tmp, &mut k4);
        for i in 0..NS {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    };
    // Advance from ta to tb with steps of at most h, landing exactly on the mesh
    // discontinuities inside (ta, tb), like the adaptive path.
    let mut cuts: Vec<f64> = Vec::new();
    let mut advance = |ta: f64, tb: f64, y: &mut [f64; NS], steps: &mut u64| {
        cuts.clear();
        if sim.stop_at_discontinuities {
            let (sa, sb) = (rhs.mesh_position(ta), rhs.mesh_position(tb));
            for s in rhs.mesh.discontinuities(sa, sb) {
                let tc = rhs.time_of_mesh_position(s);
                if tc > ta + 1e-15 && tc < tb - 1e-15 {
                    cuts.push(tc);
                }
            }
            cuts.sort_by(f64::total_cmp);
        }
        cuts.push(tb);
        let mut t0 = ta;
        for &t1 in cuts.iter() {
            rhs.set_segment(t0, t1);
            let m = ((t1 - t0) / h).ceil().max(1.0);
            let hh = (t1 - t0) / m;
            for i in 0..m as u64 {
                step(t0 + i as f64 * hh, y, hh);
                *steps += 1;
            }
            t0 = t1;
        }
    };
    let mut t = 0.0;
    let mut dy = [0.0; NS];
    for k in 0..grid.n {
        let tk = grid.t(k);
        if tk > t {
            // Long stretches (the transient) in sample-sized pieces.
            let pieces = ((tk - t) / grid.dt).ceil().max(1.0);
            let dt = (tk - t) / pieces;
            for i in 0..pieces as u64 {
                let ta = t + i as f64 * dt;
                let tb = if i + 1 == pieces as u64 { tk } else { ta + dt };
                advance(ta, tb, &mut y, &mut stats.steps);
            }
            t = tk;
            if !y.iter().all(|v| v.is_finite()) {
                return Err(DynError::NonFinite {
                    what: "state",
                    time_s: t,
                });
            }
            if stats.steps >= sim.max_steps {
                return Err(solver_err(
                    "rk4",
                    t,
                    format!("reached simulation.max_steps = {}", sim.max_steps),
                ));
            }
        }
        let e = rhs.eval(t, &y, &mut dy);
        obs(t, &y, &dy, e);
    }
    stats.rhs_evaluations = rhs.evaluations();
    Ok(stats)
}

/// Mesh sanity: every contact finite and non-negative over a few positions.
pub fn check_mesh(mesh: &dyn MeshModel) -> Result<()> {
    let mut buf = Vec::new();
    for i in 0..64 {
        let s = i as f64 * 0.173;
        mesh.contacts(s, &mut buf);
        for c in &buf {
            check_contact(mesh, s, c)?;
        }
    }
    Ok(())
}

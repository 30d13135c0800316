//! Contact off the path of contact in the dynamics: the modal integrator's active-set handling
//! of the tip-corner candidates against diffsol's tsit45, which evaluates every contact at every
//! stage (an independent, error-controlled method).
#![allow(clippy::unwrap_used)]

use gear_dynamics::{
    DynamicsParams, Model, PairGeometry, RunInfo, SimulationParams, SolverKind, simulate,
};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{MeshModel, MeshMoments, SliceContact, StiffnessParams, TabulatedMesh};

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn modal_integrator_agrees_with_tsit45_when_tip_corners_carry_load() {
    // Reference: tsit45 at rtol 1e-7 on the same rig, missing tooth, 30 rps, over one gear
    // revolution after a transient (the missing tooth passes once). The modal integrator solves
    // the off-path candidates by its own active-set iteration; the two vertical accelerations
    // agree within 2 % RMS. The record's GMS counts closed candidates only, so with off-path
    // contact it exceeds the on-path GMS at some samples (the early engagement after the gap).
    let pair = GearPairParams::paper_rig().check().unwrap();
    let geom = PairGeometry::from_pair(&pair).unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    let sp = StiffnessParams {
        off_path_contact: true,
        ..StiffnessParams::default()
    };
    let healthy = TabulatedMesh::new(&pair, &sp, cat.get("healthy").unwrap()).unwrap();
    let model = Model::new(&DynamicsParams::default(), geom, &healthy).unwrap();
    let mt = TabulatedMesh::new(&pair, &sp, cat.get("MT").unwrap()).unwrap();
    let mt_path_only = TabulatedMesh::new(
        &pair,
        &StiffnessParams {
            off_path_contact: false,
            ..sp.clone()
        },
        cat.get("MT").unwrap(),
    )
    .unwrap();
    let fg = 30.0 * 18.0 / 35.0;
    let sim = SimulationParams {
        duration_s: 1.0 / fg,
        transient_s: 0.1,
        speed_rps: 30.0,
        sample_rate_hz: 51_840.0,
        ..SimulationParams::default()
    };
    let a = simulate(&model, &mt, &sim, &RunInfo::default()).unwrap();
    let tsit = SimulationParams {
        solver: SolverKind::Tsit45,
        relative_tolerance: 1e-7,
        absolute_tolerance: 1e-13,
        ..sim.clone()
    };
    let b = simulate(&model, &mt, &tsit, &RunInfo::default()).unwrap();
    let diff: Vec<f64> = a
        .vertical_g
        .iter()
        .zip(&b.vertical_g)
        .map(|(x, y)| x - y)
        .collect();
    let rel = rms(&diff) / rms(&b.vertical_g);
    println!(
        "MT 30 rps: modal vs tsit45 {:.3} % RMS; steps {} vs {}",
        rel * 100.0,
        a.meta.stats.steps,
        b.meta.stats.steps
    );
    assert!(rel < 0.02, "{rel}");
    let c = simulate(&model, &mt_path_only, &sim, &RunInfo::default()).unwrap();
    let extra = a
        .gms_n_per_m
        .iter()
        .zip(&c.gms_n_per_m)
        .map(|(x, y)| x - y)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        extra > 1e6,
        "no off-path stiffness in the record: {extra} N/m"
    );
}

/// The mesh as the modal integrator saw it before it listed only the candidates within reach
/// of the deflection: every method but the short list delegated, so the trait's default
/// (`off_path_below`: every candidate, reach ∞) applies.
struct WholeList<'a>(&'a TabulatedMesh);

impl MeshModel for WholeList<'_> {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn contacts(&self, s: f64, out: &mut Vec<SliceContact>) {
        self.0.contacts(s, out)
    }
    fn stiffness(&self, s: f64) -> f64 {
        self.0.stiffness(s)
    }
    fn period_cycles(&self) -> f64 {
        self.0.period_cycles()
    }
    fn moments(&self, s: f64) -> Option<MeshMoments> {
        self.0.moments(s)
    }
    fn moments_and_off_path(&self, s: f64, out: &mut Vec<SliceContact>) -> Option<MeshMoments> {
        self.0.moments_and_off_path(s, out)
    }
    fn discontinuities(&self, s0: f64, s1: f64) -> Vec<f64> {
        self.0.discontinuities(s0, s1)
    }
}

#[test]
fn candidates_within_reach_give_the_record_of_the_whole_list_bit_for_bit() {
    // Reference: the same simulation with the whole candidate list at every node (the modal
    // integrator before it asked only for the candidates the deflection can reach). Leaving
    // out candidates that cannot close changes neither the closed set nor the order it is
    // summed in, so the records are equal bit for bit: missing tooth (the next tooth's early
    // engagement), broken tooth (the corners of the shortened tooth) and the healthy pair, at
    // both speeds, with tip relief and crowning.
    let mut params = GearPairParams::paper_rig();
    params.pinion_modification.tip_relief_um = 6.0;
    params.pinion_modification.tip_relief_start_roll_deg = Some(30.0);
    params.gear_modification.crowning_um = 4.0;
    let pair = params.check().unwrap();
    let geom = PairGeometry::from_pair(&pair).unwrap();
    let cat = FaultCatalogue::embedded().unwrap();
    let sp = StiffnessParams {
        off_path_contact: true,
        ..StiffnessParams::default()
    };
    let healthy = TabulatedMesh::new(&pair, &sp, cat.get("healthy").unwrap()).unwrap();
    let model = Model::new(&DynamicsParams::default(), geom, &healthy).unwrap();
    for (state, rps) in [("MT", 30.0), ("BT6", 45.0), ("healthy", 30.0)] {
        let mesh = TabulatedMesh::new(&pair, &sp, cat.get(state).unwrap()).unwrap();
        let sim = SimulationParams {
            duration_s: 0.08,
            transient_s: 0.02,
            speed_rps: rps,
            ..SimulationParams::default()
        };
        let a = simulate(&model, &mesh, &sim, &RunInfo::default()).unwrap();
        let b = simulate(&model, &WholeList(&mesh), &sim, &RunInfo::default()).unwrap();
        assert_eq!(a.vertical_g, b.vertical_g, "{state} {rps} rps");
        assert_eq!(a.gms_n_per_m, b.gms_n_per_m, "{state} {rps} rps");
        // The off-path candidates did carry load in this record.
        let path_only = TabulatedMesh::new(
            &pair,
            &StiffnessParams {
                off_path_contact: false,
                ..sp.clone()
            },
            cat.get(state).unwrap(),
        )
        .unwrap();
        let c = simulate(&model, &path_only, &sim, &RunInfo::default()).unwrap();
        assert_ne!(
            a.vertical_g, c.vertical_g,
            "{state}: off-path contact changed nothing"
        );
    }
}

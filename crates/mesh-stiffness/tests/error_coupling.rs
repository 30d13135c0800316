//! The profile-error coupling: the default gives every slice in contact the stiffness-weighted
//! mean error (the mesh displacement excitation of issue 3; docs/model.md); `per_slice` keeps
//! each slice's own separation.

use gear_geom::GearPairParams;
use mesh_stiffness::{ErrorCoupling, MeshModel, StiffnessParams, TabulatedMesh};

#[test]
fn equivalent_coupling_is_the_stiffness_weighted_mean_of_the_slices() {
    let pair = GearPairParams::paper_rig().check().unwrap();
    let params = StiffnessParams::default();
    assert_eq!(params.error_coupling, ErrorCoupling::Equivalent);
    assert!(params.profile_errors);
    let mesh = TabulatedMesh::healthy(&pair, &params).unwrap();
    let per_slice = TabulatedMesh::healthy(
        &pair,
        &StiffnessParams {
            error_coupling: ErrorCoupling::PerSlice,
            ..params.clone()
        },
    )
    .unwrap();
    let (mut a, mut b, mut raw) = (Vec::new(), Vec::new(), Vec::new());
    let mut spread_seen = false;
    for i in 0..200 {
        let s = 0.137 + i as f64 * 0.731;
        mesh.contacts(s, &mut a);
        per_slice.contacts(s, &mut b);
        mesh.contacts_per_slice(s, &mut raw);
        assert_eq!(a.len(), raw.len());
        assert_eq!(b, raw, "per_slice must keep each slice's own error");
        let k: f64 = raw.iter().map(|c| c.stiffness_n_per_m).sum();
        let ke: f64 = raw.iter().map(|c| c.stiffness_n_per_m * c.error_m).sum();
        let mean = ke / k;
        for (x, r) in a.iter().zip(&raw) {
            assert_eq!(x.stiffness_n_per_m, r.stiffness_n_per_m);
            assert_eq!(x.z_m, r.z_m);
            assert!((x.error_m - mean).abs() <= 1e-15 + 1e-12 * mean.abs());
        }
        // The excitation reported by `eval` is the same weighted mean.
        assert!((mesh.excitation_m(s) - mean).abs() <= 1e-12 * mean.abs().max(1e-9));
        let (lo, hi) = raw
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| {
                (l.min(c.error_m), h.max(c.error_m))
            });
        spread_seen |= hi - lo > 1e-7;
    }
    assert!(
        spread_seen,
        "the slices' own errors should differ (DIN 7 errors are µm)"
    );
}

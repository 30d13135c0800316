//! `gms_eval`: one mesh evaluation (contacts / stiffness / the one-pass moments the dynamics
//! uses) of the paper's helical rig with 60 slices (BT3), and the tabulation of a mesh. Targets (issue 3): evaluation < 0.5 µs, tabulation
//! < 20 ms.

#![allow(clippy::expect_used)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gear_geom::{FaultCatalogue, GearPairParams};
use mesh_stiffness::{MeshModel, StiffnessParams, TabulatedMesh};

fn bench(c: &mut Criterion) {
    let pair = GearPairParams::paper_rig().check().expect("paper rig");
    let cat = FaultCatalogue::embedded().expect("catalogue");
    let bt3 = cat.get("BT3").expect("BT3");
    let params = StiffnessParams::default(); // 60 slices, 256 path points, profile errors on
    let mesh = TabulatedMesh::new(&pair, &params, bt3).expect("mesh");
    let mut g = c.benchmark_group("gms_eval");
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(2));

    // Mesh positions spread over the faulty tooth's passage and elsewhere.
    let positions: Vec<f64> = (0..1024).map(|i| i as f64 * 0.0342).collect();
    let mut buf = Vec::with_capacity(512);
    let mut i = 0usize;
    g.bench_function("contacts_60_slices", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            mesh.contacts(black_box(positions[i]), &mut buf);
            black_box(buf.len())
        })
    });
    let mut i = 0usize;
    g.bench_function("stiffness_60_slices", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(mesh.stiffness(black_box(positions[i])))
        })
    });
    let mut i = 0usize;
    g.bench_function("moments_60_slices", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(mesh.moments(black_box(positions[i])))
        })
    });
    g.bench_function("tabulate_pem_60_slices", |b| {
        b.iter(|| TabulatedMesh::new(black_box(&pair), black_box(&params), bt3).expect("mesh"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

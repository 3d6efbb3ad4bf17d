//! One full model evaluation (forward kinematics, CoM, four contact points
//! and Jacobians, gravity torques of every joint) for ANYmal B.
//! Anchor: Pinocchio does this in about a microsecond.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use ffp::{Case, Workspace, statics};

fn model_evaluation(c: &mut Criterion) {
    for (label, file) in [
        ("anymal_b", "tests/cases/b01_nominal_LF.json"),
        ("anymal_c", "tests/cases/c01_nominal_LF.json"),
    ] {
        let case = Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(file)).unwrap();
        let mut ws = Workspace::new(&case.model);
        c.bench_function(&format!("model_evaluation/{label}"), |b| {
            b.iter(|| {
                statics::evaluate(black_box(&case.model), &mut ws, black_box(&case.config));
                black_box(ws.gravity_torques[0])
            })
        });
    }
}

criterion_group!(benches, model_evaluation);
criterion_main!(benches);

//! One full model evaluation (forward kinematics, CoM, four contact points
//! and Jacobians, gravity torques of every joint) for ANYmal B and C, and
//! the floating-base dynamics (M and h, 18 coordinates) after it.
//! Anchors: Pinocchio does the statics in about a microsecond, M and h of
//! an 18-DoF quadruped in ~1-2 us.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use ffp::dynamics::{self, Dynamics};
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
        let dyn_file = file
            .replace("cases/", "cases/dynamics/")
            .replace(".json", "_dyn.json");
        let case = Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(dyn_file)).unwrap();
        statics::evaluate(&case.model, &mut ws, &case.config);
        let mut dy = Dynamics::new(&case.model);
        c.bench_function(&format!("dynamics_m_h/{label}"), |b| {
            b.iter(|| {
                dynamics::evaluate(
                    black_box(&case.model),
                    black_box(&ws),
                    &mut dy,
                    black_box(&case.config.v),
                    &case.config.gravity,
                );
                black_box(dy.nonlinear[0])
            })
        });
    }
}

criterion_group!(benches, model_evaluation);
criterion_main!(benches);

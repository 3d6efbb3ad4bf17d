//! The dense QP on instances of the controller's size (12 torques, their
//! 24 box rows and 27 friction-pyramid-like rows), cold start each time.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ffp_control::qp::Qp;

fn qp(c: &mut Criterion) {
    let n = 12;
    let mut seed = 7u64;
    let mut unit = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let x0: Vec<f64> = (0..n).map(|_| 10.0 * unit()).collect();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in 0..n {
        for s in [1.0, -1.0] {
            let mut r = vec![0.0; n];
            r[i] = s;
            a.extend_from_slice(&r);
            b.push(s * x0[i] + 40.0 + 10.0 * unit());
        }
    }
    for _ in 0..27 {
        let r: Vec<f64> = (0..n).map(|_| unit()).collect();
        let ax: f64 = r.iter().zip(&x0).map(|(p, q)| p * q).sum();
        a.extend_from_slice(&r);
        b.push(ax + 5.0 * unit().abs());
    }
    let cost: Vec<f64> = (0..n).map(|_| 30.0 * unit()).collect();
    let mut solver = Qp::new();
    c.bench_function("qp/12_vars_51_rows", |bch| {
        bch.iter(|| {
            let s = solver.solve(n, black_box(&cost), black_box(&a), black_box(&b));
            black_box((s, solver.x()[0]))
        })
    });
}

criterion_group!(benches, qp);
criterion_main!(benches);

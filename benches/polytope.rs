//! Polytope engine benchmarks (issue #3). Anchors measured on this machine
//! kind: scipy/Qhull 3-D hull of 4096 points in a cube 1.0 ms, on a sphere
//! 8.4 ms; 6-D H->V of 60 random halfspaces (3161 vertices) cdd float 108 ms,
//! Qhull 8.5 ms.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ffp::polytope::convert::{h_to_v, v_to_h, v_to_h_dd};
use ffp::polytope::{HRep, VRep};
use ffp::tolerance::Tolerances;

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        // Box-Muller.
        let (u, v) = (self.unit().max(1e-300), self.unit());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn cube_points(n: usize, seed: u64) -> VRep {
    let mut r = Rng(seed);
    let mut v = VRep::new(3);
    for _ in 0..n {
        v.push(&[
            r.unit() * 2.0 - 1.0,
            r.unit() * 2.0 - 1.0,
            r.unit() * 2.0 - 1.0,
        ]);
    }
    v
}

fn sphere_points(n: usize, seed: u64) -> VRep {
    let mut r = Rng(seed);
    let mut v = VRep::new(3);
    for _ in 0..n {
        let p = [r.normal(), r.normal(), r.normal()];
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        v.push(&[p[0] / l, p[1] / l, p[2] / l]);
    }
    v
}

fn random_halfspaces(d: usize, m: usize, seed: u64) -> HRep {
    let mut r = Rng(seed);
    let mut h = HRep::new(d);
    for _ in 0..m {
        let a: Vec<f64> = (0..d).map(|_| r.normal()).collect();
        let l = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        let a: Vec<f64> = a.iter().map(|x| x / l).collect();
        h.push(&a, 1.0);
    }
    h
}

fn hulls(c: &mut Criterion) {
    let tol = Tolerances::default();
    let cube = cube_points(4096, 1);
    let sphere = sphere_points(4096, 2);
    let pc = v_to_h(&cube, &tol).unwrap();
    let ps = v_to_h(&sphere, &tol).unwrap();
    eprintln!(
        "cube hull: {} vertices {} facets; sphere hull: {} vertices {} facets",
        pc.n_vertices(),
        pc.n_facets(),
        ps.n_vertices(),
        ps.n_facets()
    );
    c.bench_function("hull3/cube_4096", |b| {
        b.iter(|| v_to_h(black_box(&cube), &tol).unwrap())
    });
    c.bench_function("hull3/sphere_4096", |b| {
        b.iter(|| v_to_h(black_box(&sphere), &tol).unwrap())
    });
    let small = cube_points(512, 3);
    c.bench_function("hull_dd/cube_512_3d", |b| {
        b.iter(|| v_to_h_dd(black_box(&small), &tol).unwrap())
    });
}

fn enumeration(c: &mut Criterion) {
    let tol = Tolerances::default();
    let h = random_halfspaces(6, 60, 7);
    let p = h_to_v(&h, &tol).unwrap();
    eprintln!(
        "6-D, 60 halfspaces: {} vertices, {} facets, exact {}",
        p.n_vertices(),
        p.n_facets(),
        p.exact
    );
    let mut g = c.benchmark_group("h_to_v");
    g.sample_size(20);
    g.bench_function("6d_60_halfspaces", |b| {
        b.iter(|| h_to_v(black_box(&h), &tol).unwrap())
    });
    g.finish();
    // 12-D with 6 equalities and 39 inequalities: the lift of ANYmal B's
    // nominal stance with a 4-face pyramid (case b05).
    let case = ffp::Case::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/cases/b05_nominal_LF_m4.json"),
    )
    .unwrap();
    let mut ws = ffp::Workspace::new(&case.model);
    ffp::statics::evaluate(&case.model, &mut ws, &case.config);
    let lift = ffp::solver::Problem::new(&case.model, &ws, &case.config).lifted_hrep();
    let p = h_to_v(&lift, &tol).unwrap();
    eprintln!(
        "12-D lift: {} inequalities, {} equalities, {} vertices",
        lift.len(),
        lift.n_eq(),
        p.n_vertices()
    );
    c.bench_function("h_to_v/12d_6eq_39ineq_b05", |b| {
        b.iter(|| h_to_v(black_box(&lift), &tol).unwrap())
    });
}

criterion_group!(benches, hulls, enumeration);
criterion_main!(benches);

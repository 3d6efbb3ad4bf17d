//! Table query latency (issue #5): `margin` with nearest, interpolated,
//! simplex and bounded lookup on the bundled ANYmal B table. Goal: p99 <= 1 us.
//! Criterion gives the typical time; a second pass times 10^5 single
//! queries to print the median and p99 (Instant's overhead, ~20 ns, included).

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use ffp::sweep::{self, Spec};
use ffp::table::encode;
use ffp::tolerance::Tolerances;
use ffp_lookup::Table;

fn keys(n: usize) -> Vec<[f64; 5]> {
    let mut s = 1u64;
    let mut u = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            [
                0.35 + 0.25 * u(),
                0.15 + 0.2 * u(),
                -0.5 + 0.2 * u(),
                -0.15 + 0.3 * u(),
                -0.15 + 0.3 * u(),
            ]
        })
        .collect()
}

fn percentiles(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[t.len() * 99 / 100])
}

fn lookup(c: &mut Criterion) {
    let spec =
        Spec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweeps/anymal_b_lf.toml"))
            .unwrap();
    let r = sweep::run(&spec, &Tolerances::default(), &|_| {});
    let plain = encode(&r.header, &r.cells).unwrap();
    // With the grid boxes' bounds, as `ffp sweep` writes it.
    let cal = sweep::calibrate(
        &spec,
        &Table::from_bytes(&plain).unwrap(),
        spec.box_samples,
        &Tolerances::default(),
    );
    let bytes =
        ffp::table::encode_with_bounds(&r.header, &r.cells, &cal.codes, &cal.shape).unwrap();
    let t = Table::from_bytes(&bytes).unwrap();
    let ks = keys(1024);
    let f = [10.0, -5.0, -60.0];
    let mut i = 0;
    c.bench_function("lookup/margin_nearest", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(t.margin(black_box(&ks[i]), &f))
        })
    });
    c.bench_function("lookup/margin_interpolated", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(t.margin_interpolated(black_box(&ks[i]), &f))
        })
    });
    c.bench_function("lookup/margin_simplex", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(t.margin_simplex(black_box(&ks[i]), &f))
        })
    });
    c.bench_function("lookup/margin_bounded", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(t.margin_bounded(black_box(&ks[i]), &f))
        })
    });
    for (name, mode) in [
        ("nearest", 0),
        ("simplex", 1),
        ("interpolated", 2),
        ("bounded", 3),
    ] {
        let mut times = Vec::with_capacity(100_000);
        for n in 0..100_000 {
            let k = &ks[n & 1023];
            let s = Instant::now();
            let a = match mode {
                0 => t.margin(k, &f),
                1 => t.margin_simplex(k, &f),
                2 => t.margin_interpolated(k, &f),
                _ => t.margin_bounded(k, &f),
            };
            times.push(s.elapsed().as_secs_f64() * 1e9);
            black_box(a).ok();
        }
        let (p50, p99) = percentiles(times);
        eprintln!(
            "lookup/margin_{name}: median {p50:.0} ns, p99 {p99:.0} ns (10^5 single queries)"
        );
    }
    // The haptic bound's cycle (issue #7, goal p99 <= 2 us including the
    // table query): walls, CoM bound over three feet, feedback on.
    use ffp_lookup::bound::{Bound, Input, MAX_FEET, Output, Source};
    let mut feet = [[0.0; 2]; MAX_FEET];
    feet[0] = [0.33, -0.24];
    feet[1] = [-0.33, 0.24];
    feet[2] = [-0.33, -0.24];
    let mut bound = Bound::default();
    let mut out = Output::default();
    for (name, interpolate) in [("nearest", false), ("simplex", true)] {
        let inp = |n: usize| Input {
            position: [0.001 * (n % 37) as f64, -0.0005 * (n % 23) as f64, 0.0],
            velocity: [0.01, 0.0, 0.0],
            gripper: true,
            source: Source::Table {
                table: &t,
                key: &ks[n & 1023],
                interpolate,
            },
            foot_error: [0.01, 0.02, -0.03],
            com: [0.0, 0.0],
            com_map: [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0]],
            feet,
            n_feet: 3,
        };
        c.bench_function(&format!("bound/update_{name}"), |b| {
            b.iter(|| {
                i = (i + 1) & 1023;
                black_box(bound.update(black_box(&inp(i)), &mut out))
            })
        });
        let mut times = Vec::with_capacity(100_000);
        for n in 0..100_000 {
            let x = inp(n);
            let s = Instant::now();
            let st = bound.update(&x, &mut out);
            times.push(s.elapsed().as_secs_f64() * 1e9);
            black_box(st);
        }
        let (p50, p99) = percentiles(times);
        eprintln!("bound/update_{name}: median {p50:.0} ns, p99 {p99:.0} ns (10^5 single updates)");
    }
}

criterion_group!(benches, lookup);
criterion_main!(benches);

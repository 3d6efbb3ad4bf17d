//! One controller update (issue #18; goal p99 <= 100 us on one core, with
//! the QP): ANYmal B and C holding a moving state, the foot commanded 1 cm
//! off, with the CoM map (and once without it). Criterion gives the typical time; a second pass
//! times 2 x 10^4 single updates to print the median and p99 (Instant's
//! overhead, ~20 ns, included).

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use ffp::Case;
use ffp_control::{Controller, Output, Settings, State};

fn percentiles(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[t.len() * 99 / 100])
}

fn controller(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (stem, com_map) in [
        ("b17_roll_p02_LF", true),
        ("c01_nominal_LF", true),
        ("b17_roll_p02_LF", false),
    ] {
        let case = Case::load(&root.join(format!("tests/cases/{stem}.json"))).unwrap();
        let settings = Settings {
            com_map,
            ..Settings::default()
        };
        let stem = if com_map {
            stem.to_string()
        } else {
            format!("{stem}_without_com_map")
        };
        let mut ctl = Controller::new(&case.model, &case.config, settings).unwrap();
        let mut out = Output::new(&ctl);
        let nv = 6 + case.model.nq();
        // A small, varying velocity so that no update repeats the last.
        let velocity = |i: usize| -> Vec<f64> {
            (0..nv)
                .map(|j| 0.01 * (((i * 7 + j * 13) % 17) as f64 - 8.0))
                .collect()
        };
        let v0 = velocity(0);
        let state = State {
            world_from_base: case.config.world_from_base,
            q: &case.config.q,
            v: &v0,
        };
        let mut cmd = ctl.hold_command(&state).unwrap();
        cmd.foot_position.z += 0.01;
        let vs: Vec<Vec<f64>> = (0..64).map(velocity).collect();
        let mut i = 0;
        c.bench_function(&format!("controller/update_{stem}"), |b| {
            b.iter(|| {
                let v = &vs[i % vs.len()];
                i += 1;
                let st = State {
                    world_from_base: case.config.world_from_base,
                    q: &case.config.q,
                    v,
                };
                black_box(ctl.update(black_box(&st), &cmd, &mut out))
            })
        });
        let mut times = Vec::with_capacity(20_000);
        for k in 0..20_000 {
            let st = State {
                world_from_base: case.config.world_from_base,
                q: &case.config.q,
                v: &vs[k % vs.len()],
            };
            let t0 = Instant::now();
            black_box(ctl.update(&st, &cmd, &mut out));
            times.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        let (p50, p99) = percentiles(times);
        println!(
            "controller/update_{stem}: median {p50:.1} us, p99 {p99:.1} us (2 x 10^4 single updates, {} QP iterations last)",
            out.qp_iterations
        );
    }
}

criterion_group!(benches, controller);
criterion_main!(benches);

//! One full solve per reference case (model evaluation included, file
//! parsing excluded), by the default lifted route: the figure behind the
//! 400 Hz goal (median <= 50 us with an 8-face pyramid, <= 20 us with 4).
//! `ffp bench` times the same solve with medians and tails; this is its
//! criterion counterpart. The binary's allocator (mimalloc) is used here
//! too, so both measure the same code.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use ffp::solver::{self, Method};
use ffp::tolerance::Tolerances;
use ffp::{Case, Workspace};

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn solve(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let tol = Tolerances::default();
    for file in files {
        let case = Case::load(&file).unwrap();
        let name = file.file_stem().unwrap().to_string_lossy().into_owned();
        let mut ws = Workspace::new(&case.model);
        c.bench_function(&format!("solve/{name}"), |b| {
            b.iter(|| {
                solver::solve(
                    black_box(&case.model),
                    &mut ws,
                    black_box(&case.config),
                    Method::Lifted,
                    &tol,
                )
                .unwrap()
            })
        });
    }
}

criterion_group!(benches, solve);
criterion_main!(benches);

//! The C API from C: `tests/c/replay.c`, compiled with the system C
//! compiler against the static library and the committed header, runs 10^5
//! bound updates and margin queries on a real table (the bundled ANYmal B
//! sweep); every result must equal the Rust API's, bit for bit.

use std::path::{Path, PathBuf};
use std::process::Command;

use ffp_lookup::bound::{Bound, Input, MAX_FEET, Output, Settings, Source, Status};
use ffp_lookup::{CellStatus, QueryError, Table};

struct SplitMix(u64);

impl SplitMix {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / 9007199254740992.0
    }
}

fn bound_code(s: Status) -> i32 {
    match s {
        Status::Ok => 0,
        Status::BadInput => 4,
        Status::NoPolytope(CellStatus::Empty) => 5,
        Status::NoPolytope(_) => 6,
        Status::KeyLength => 7,
        Status::TooManyRows => 8,
    }
}

fn query_code(e: QueryError) -> i32 {
    match e {
        QueryError::NanKey | QueryError::BadForce => 4,
        QueryError::NoPolytope(CellStatus::Empty) => 5,
        QueryError::NoPolytope(_) => 6,
        QueryError::KeyLength => 7,
        QueryError::Corrupt => 3,
        QueryError::NoBound => 11,
    }
}

/// What the C program prints, computed through the Rust API.
fn expected(t: &Table<'_>, n: usize) -> Vec<String> {
    let mut rng = SplitMix(0x5eed);
    let axes = t.axes();
    let mut bound = Bound::new(Settings::default());
    let mut feet = [[0.0; 2]; MAX_FEET];
    feet[0] = [0.33, -0.24];
    feet[1] = [-0.33, 0.24];
    feet[2] = [-0.33, -0.24];
    let mut lines = Vec::with_capacity(n);
    for i in 0..n {
        let key: Vec<f64> = axes
            .iter()
            .map(|a| a.lo + (a.hi - a.lo) * (1.2 * rng.unit() - 0.1))
            .collect();
        let (mut pos, mut vel, mut err) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for j in 0..3 {
            pos[j] = 0.08 * rng.unit() - 0.04;
            vel[j] = 0.2 * rng.unit() - 0.1;
            err[j] = 0.04 * rng.unit() - 0.02;
        }
        let gripper = rng.unit() < 0.5;
        let interpolate = i % 2 == 0;
        let com = [0.02 * rng.unit() - 0.01, 0.02 * rng.unit() - 0.01];
        let inp = Input {
            position: pos,
            velocity: vel,
            gripper,
            source: Source::Table {
                table: t,
                key: &key,
                interpolate,
            },
            foot_error: err,
            com,
            com_map: [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0]],
            feet,
            n_feet: 3,
        };
        let mut out = Output::default();
        let st = bound_code(bound.update(&inp, &mut out));
        let f = [
            200.0 * rng.unit() - 100.0,
            200.0 * rng.unit() - 100.0,
            -150.0 * rng.unit(),
        ];
        let a = if interpolate {
            t.margin_simplex(&key, &f)
        } else {
            t.margin(&key, &f)
        };
        let (sm, clamped, margin) = match a {
            Ok(a) => (0, i32::from(a.clamped), a.value),
            Err(e) => (query_code(e), 0, 0.0),
        };
        // The bounded blend (`interpolate` 2 in C).
        let (sb, bounded) = match t.margin_bounded(&key, &f) {
            Ok(a) => (0, a.value),
            Err(e) => (query_code(e), 0.0),
        };
        let b = |x: f64| format!("{:016x}", x.to_bits());
        lines.push(format!(
            "{st} {sm} {clamped} {} {sb} {} {} {} {} {} {} {} {}",
            b(margin),
            b(bounded),
            b(out.device_force[0]),
            b(out.device_force[1]),
            b(out.device_force[2]),
            b(out.foot_offset[0]),
            b(out.foot_offset[1]),
            b(out.foot_offset[2]),
            b(out.force_margin)
        ));
    }
    lines
}

/// The static library cargo built with this test (in `deps/` beside the
/// test executable; `cargo build` also copies it one folder up).
fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [deps, deps.parent().unwrap()]
        .iter()
        .map(|d| d.join("libffp_lookup_c.a"))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("libffp_lookup_c.a not built near {}", deps.display()))
}

#[test]
fn c_program_gives_the_rust_answers() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = crate_dir.join("../..");
    let dir = tempfile::tempdir().unwrap();
    // A real table: the bundled ANYmal B sweep.
    let spec = ffp::sweep::Spec::load(&root.join("data/sweeps/anymal_b_lf.toml")).unwrap();
    let tol = ffp::tolerance::Tolerances::default();
    let r = ffp::sweep::run(&spec, &tol, &|_| {});
    // With its grid boxes' bounds, as `ffp sweep` writes it.
    let plain = ffp::table::encode(&r.header, &r.cells).unwrap();
    let cal = ffp::sweep::calibrate(
        &spec,
        &Table::from_bytes(&plain).unwrap(),
        spec.box_samples,
        &tol,
    );
    let bytes =
        ffp::table::encode_with_bounds(&r.header, &r.cells, &cal.codes, &cal.shape).unwrap();
    let table = dir.path().join("t.ffpt");
    std::fs::write(&table, &bytes).unwrap();
    let exe = dir.path().join("replay");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = Command::new(&cc)
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(crate_dir.join("include"))
        .arg(crate_dir.join("tests/c/replay.c"))
        .arg(static_lib())
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("run the C compiler");
    assert!(
        o.status.success(),
        "{cc}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let n = 100_000;
    let o = Command::new(&exe)
        .arg(&table)
        .arg(n.to_string())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "replay: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let got = String::from_utf8(o.stdout).unwrap();
    let got: Vec<&str> = got.lines().collect();
    let t = Table::from_bytes(&bytes).unwrap();
    let want = expected(&t, n);
    assert_eq!(got.len(), n);
    let mut ok_updates = 0;
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g, w, "update {i} differs");
        ok_updates += usize::from(g.starts_with("0 "));
    }
    // Most updates succeed; keys outside the grid are clamped, not errors.
    assert!(ok_updates > n / 2, "only {ok_updates} updates succeeded");
    // Opening a file that is not a table is a code and a message.
    std::fs::write(dir.path().join("bad.ffpt"), b"not a table").unwrap();
    let bad = std::ffi::CString::new(dir.path().join("bad.ffpt").to_str().unwrap()).unwrap();
    let mut p = std::ptr::null_mut();
    // SAFETY: a valid C string and out pointer.
    let st = unsafe { ffp_lookup_c::ffp_table_open(bad.as_ptr(), &mut p) };
    assert_eq!(st, ffp_lookup_c::FfpStatus::InvalidTable);
    assert!(p.is_null());
    // SAFETY: the message is a valid C string until the next call.
    let msg = unsafe { std::ffi::CStr::from_ptr(ffp_lookup_c::ffp_last_error()) };
    assert!(msg.to_str().unwrap().contains("not a valid ffp table"));
}

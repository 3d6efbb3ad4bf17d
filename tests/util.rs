//! Shared helpers: paths, case loading, a seeded RNG, running the binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ffp::Case;

/// The repository root.
pub fn root() -> PathBuf {
    // The tests belong to the command line's package, bin/ffp.
    let cli = Path::new(env!("CARGO_MANIFEST_DIR"));
    cli.parent()
        .and_then(Path::parent)
        .expect("bin/ffp sits two levels below the workspace root")
        .to_path_buf()
}

/// Every reference case under `tests/cases`, sorted by name.
pub fn case_paths() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("tests/cases"))
        .expect("tests/cases")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    assert!(v.len() >= 8, "reference cases missing");
    v
}

/// Load a reference case by file stem.
pub fn case(stem: &str) -> Case {
    Case::load(&root().join("tests/cases").join(format!("{stem}.json"))).expect("case loads")
}

/// SplitMix64: a small seeded generator, so tests are repeatable without a dependency.
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// Run the built `ffp` binary with `args` in `dir`.
pub fn ffp(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ffp"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run ffp")
}

/// Solve a case with default tolerances; also returns the evaluated workspace.
pub fn solve(case: &Case, method: ffp::solver::Method) -> (ffp::solver::Solution, ffp::Workspace) {
    let mut ws = ffp::Workspace::new(&case.model);
    let tol = ffp::tolerance::Tolerances::default();
    let s = ffp::solver::solve(&case.model, &mut ws, &case.config, method, &tol).expect("solve");
    (s, ws)
}

/// The bundled ANYmal B spec on a coarse grid (3 x 2 x 2 x 3 x 3 = 108
/// cells), written into `dir` with the URDF path made absolute.
pub fn small_spec(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("data/sweeps/anymal_b_lf.toml")).unwrap();
    let urdf = root().join("data/robots/anymal_b/anymal_b.urdf");
    let text = text
        .replace(
            "\"../robots/anymal_b/anymal_b.urdf\"",
            &format!("{:?}", urdf.display().to_string()),
        )
        .replace("count = 6", "count = 3")
        .replace("count = 5", "count = 2");
    let p = dir.join("spec.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Run the built `ffp` binary with `args` in `dir` and extra environment
/// variables (what a cluster engine sets for one task).
pub fn ffp_env(dir: &Path, env: &[(&str, String)], args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ffp"))
        .current_dir(dir)
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .args(args)
        .output()
        .expect("run ffp")
}

/// The coarse spec of [`small_spec`] in `dir`, swept unsharded into
/// `dir/full.ffpt`; its bytes.
pub fn small_full_table(dir: &Path) -> Vec<u8> {
    small_spec(dir);
    let o = ffp(
        dir,
        &["sweep", "spec.toml", "--out", "full.ffpt", "--quiet"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read(dir.join("full.ffpt")).unwrap()
}

/// A table header with one axis `axis` over `0..=hi` in `count` points
/// (robot "anymal", no spec, a zero sha256): the tables the tests build
/// from solved cells.
pub fn one_axis_header(axis: &str, hi: f64, count: u32) -> ffp::table::Header {
    ffp::table::Header {
        robot: "anymal".into(),
        urdf_sha256: [0; 32],
        spec: String::new(),
        axes: vec![ffp::table::AxisSpec {
            name: axis.into(),
            lo: 0.0,
            hi,
            count,
        }],
    }
}

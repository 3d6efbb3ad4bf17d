//! The CLI on bad input: one test per kind of mistake in a case file. Each
//! must exit non-zero with a message that names the field (and the value).

use std::path::Path;

use serde_json::{Value, json};

use crate::util;

/// Write a copy of the nominal case with `edit` applied into a temp folder,
/// with the URDF path made absolute, run `ffp model` on it, and return
/// (exit success, stderr).
fn run_edited(edit: impl FnOnce(&mut Value)) -> (bool, String) {
    let dir = tempfile::tempdir().unwrap();
    let text =
        std::fs::read_to_string(util::root().join("tests/cases/b01_nominal_LF.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let urdf = util::root().join("data/robots/anymal_b/anymal_b.urdf");
    v["input"]["urdf"] = json!(urdf.display().to_string());
    edit(&mut v);
    let path = dir.path().join("case.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    run_file(dir.path(), &path)
}

fn run_file(dir: &Path, path: &Path) -> (bool, String) {
    let out = util::ffp(dir, &["model", path.to_str().unwrap()]);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Assert failure and that stderr names every one of `needles`.
fn fails_naming(result: (bool, String), needles: &[&str]) {
    let (ok, err) = result;
    assert!(!ok, "expected failure, got success; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr does not name {n:?}: {err}");
    }
    assert!(
        err.contains("case.json"),
        "stderr does not name the file: {err}"
    );
}

#[test]
fn the_unedited_case_is_accepted() {
    let (ok, err) = run_edited(|_| {});
    assert!(ok, "{err}");
}

#[test]
fn unknown_joint() {
    fails_naming(
        run_edited(|v| v["input"]["joint_angles"]["LF_XYZ"] = json!(0.1)),
        &["input.joint_angles.LF_XYZ", "unknown joint"],
    );
}

#[test]
fn missing_joint() {
    fails_naming(
        run_edited(|v| {
            v["input"]["joint_angles"]
                .as_object_mut()
                .unwrap()
                .remove("RH_KFE");
        }),
        &["input.joint_angles.RH_KFE", "missing joint"],
    );
}

#[test]
fn unknown_leg() {
    fails_naming(
        run_edited(|v| v["input"]["manip_leg"] = json!("XX")),
        &["input.manip_leg", "\"XX\"", "unknown leg"],
    );
    fails_naming(
        run_edited(|v| v["input"]["stance_legs"] = json!(["RF", "LH", "QQ"])),
        &["input.stance_legs[2]", "\"QQ\"", "unknown leg"],
    );
}

#[test]
fn leg_in_both_roles() {
    fails_naming(
        run_edited(|v| v["input"]["stance_legs"] = json!(["RF", "LF", "RH"])),
        &["input.stance_legs[1]", "\"LF\"", "manip_leg"],
    );
}

#[test]
fn non_finite_number() {
    // JSON has no NaN or Infinity; a number out of f64 range is the way in.
    let dir = tempfile::tempdir().unwrap();
    let text =
        std::fs::read_to_string(util::root().join("tests/cases/b01_nominal_LF.json")).unwrap();
    let urdf = util::root().join("data/robots/anymal_b/anymal_b.urdf");
    let text = text
        .replace(
            "\"../../data/robots/anymal_b/anymal_b.urdf\"",
            &format!("{:?}", urdf.display().to_string()),
        )
        .replacen("0.48721425859328304", "1e999", 1);
    let path = dir.path().join("case.json");
    std::fs::write(&path, text).unwrap();
    fails_naming(
        run_file(dir.path(), &path),
        &["input.base_position[2]", "out of range"],
    );
}

#[test]
fn quaternion_far_from_unit() {
    fails_naming(
        run_edited(|v| v["input"]["base_quat_xyzw"] = json!([0.0, 0.0, 0.0, 1.01])),
        &["input.base_quat_xyzw", "1.01", "unit quaternion"],
    );
}

#[test]
fn quaternion_within_tolerance_is_normalised() {
    let (ok, err) =
        run_edited(|v| v["input"]["base_quat_xyzw"] = json!([0.0, 0.0, 0.0, 1.0000005]));
    assert!(ok, "{err}");
}

#[test]
fn mu_not_positive() {
    fails_naming(
        run_edited(|v| v["input"]["mu"]["LH"] = json!(0.0)),
        &["input.mu.LH", "mu must be > 0"],
    );
    fails_naming(
        run_edited(|v| v["input"]["mu"] = json!(-0.5)),
        &["input.mu", "-0.5"],
    );
}

#[test]
fn mu_missing_for_a_stance_leg() {
    fails_naming(
        run_edited(|v| {
            v["input"]["mu"].as_object_mut().unwrap().remove("RF");
        }),
        &["input.mu.RF", "missing"],
    );
}

#[test]
fn pyramid_with_fewer_than_three_faces() {
    fails_naming(
        run_edited(|v| v["input"]["pyramid_faces"] = json!(2)),
        &["input.pyramid_faces", "= 2", "at least 3"],
    );
}

#[test]
fn torque_limit_min_not_below_max() {
    fails_naming(
        run_edited(|v| v["input"]["torque_limits"]["LF_KFE"] = json!([5.0, 5.0])),
        &["input.torque_limits.LF_KFE", "[5, 5]", "min must be < max"],
    );
    fails_naming(
        run_edited(|v| v["input"]["torque_limits"]["base_to_base_inertia"] = json!([-1.0, 1.0])),
        &[
            "input.torque_limits.base_to_base_inertia",
            "not a leg joint",
        ],
    );
}

#[test]
fn empty_stance_set() {
    fails_naming(
        run_edited(|v| v["input"]["stance_legs"] = json!([])),
        &["input.stance_legs", "empty"],
    );
}

#[test]
fn zero_gravity() {
    fails_naming(
        run_edited(|v| v["input"]["gravity"] = json!([0.0, 0.0, 0.0])),
        &["input.gravity", "non-zero"],
    );
}

#[test]
fn urdf_missing() {
    fails_naming(
        run_edited(|v| v["input"]["urdf"] = json!("no/such/robot.urdf")),
        &["input.urdf", "no/such/robot.urdf", "cannot read"],
    );
}

#[test]
fn urdf_malformed() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("broken.urdf"),
        "<robot name=\"x\"><link name=\"a\">",
    )
    .unwrap();
    let text =
        std::fs::read_to_string(util::root().join("tests/cases/b01_nominal_LF.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["input"]["urdf"] = json!("broken.urdf");
    let path = dir.path().join("case.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let (ok, err) = run_file(dir.path(), &path);
    assert!(!ok);
    assert!(
        err.contains("broken.urdf") && err.contains("malformed URDF"),
        "{err}"
    );
}

#[test]
fn unknown_input_field() {
    fails_naming(
        run_edited(|v| v["input"]["friction"] = json!(0.5)),
        &["friction", "unknown field"],
    );
}

#[test]
fn unknown_foot_link_in_legs() {
    fails_naming(
        run_edited(|v| v["input"]["legs"]["LF"] = json!("LF_TOE")),
        &["input.legs.LF", "LF_TOE"],
    );
}

#[test]
fn zero_contact_normal_and_negative_radius() {
    fails_naming(
        run_edited(|v| v["input"]["contact_normals"]["RF"] = json!([0.0, 0.0, 0.0])),
        &["input.contact_normals.RF", "zero vector"],
    );
    fails_naming(
        run_edited(|v| v["input"]["foot_radius"] = json!(-0.01)),
        &["input.foot_radius", "-0.01"],
    );
}

#[test]
fn missing_case_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = util::ffp(dir.path(), &["model", "case.json"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("case.json") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn help_is_documentation() {
    let out = util::ffp(&util::root(), &["model", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("gravity torques") && text.contains("--json"),
        "{text}"
    );
}

#[test]
fn solve_plot_writes_svg_and_png_and_rejects_other_types() {
    let dir = tempfile::tempdir().unwrap();
    let case = util::root().join("tests/cases/b01_nominal_LF.json");
    let svg = dir.path().join("p.svg");
    let png = dir.path().join("p.png");
    for out in [&svg, &png] {
        let o = util::ffp(
            dir.path(),
            &[
                "solve",
                case.to_str().unwrap(),
                "--plot",
                out.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg") && text.contains("side view (x-z)") && text.contains("24 facets")
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // A bad extension is an error and leaves nothing behind.
    let bad = dir.path().join("p.bmp");
    let o = util::ffp(
        dir.path(),
        &[
            "solve",
            case.to_str().unwrap(),
            "--plot",
            bad.to_str().unwrap(),
        ],
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("p.bmp"));
    assert!(!bad.exists());
}

#[test]
fn solve_json_lines_and_rays() {
    let case = util::root().join("tests/cases/b01_nominal_LF.json");
    let o = util::ffp(
        &util::root(),
        &[
            "solve",
            "--json",
            "--ray",
            "0,0,-2",
            case.to_str().unwrap(),
            "tests/cases/b05_nominal_LF_m4.json",
        ],
    );
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    // --ray 0,0,-2 is the -z ray: 148.74 N (expected.ffp of b01).
    let r = lines[0]["ray_max"]["0,0,-2"].as_f64().unwrap();
    assert!((r - 148.7437390933881).abs() < 1e-6, "{r}");
    let o = util::ffp(
        &util::root(),
        &["solve", "--ray", "0,0,0", case.to_str().unwrap()],
    );
    assert!(!o.status.success());
}

/// Issue #16: numbers past their documented bounds are refused with the
/// field named, before they reach a hang or an allocation failure.
#[test]
fn numbers_past_their_bounds() {
    fails_naming(
        run_edited(|v| v["input"]["pyramid_faces"] = json!(1_000_000_000_000i64)),
        &["input.pyramid_faces", "1000000000000", "at most 256"],
    );
    fails_naming(
        run_edited(|v| v["input"]["mu"] = json!(1e300)),
        &["input.mu", "out of range"],
    );
    fails_naming(
        run_edited(|v| v["input"]["torque_limits"]["RF_KFE"] = json!([-1e300, 1e300])),
        &["input.torque_limits.RF_KFE", "out of range"],
    );
    fails_naming(
        run_edited(|v| v["input"]["gravity"] = json!([0.0, 0.0, -1e200])),
        &["input.gravity", "out of range"],
    );
}

/// Issue #16: a negative --ray is a direction, not an option; absurd
/// teleop and bench numbers are refused, not a panic.
#[test]
fn negative_rays_and_absurd_options() {
    let case = util::root().join("tests/cases/b01_nominal_LF.json");
    let case = case.to_str().unwrap();
    let out = util::ffp(&util::root(), &["solve", case, "--ray", "-1,0,0", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("\"-1,0,0\""));
    for (args, needle) in [
        (vec!["teleop", case, "--duration", "1e30"], "--duration"),
        (vec!["teleop", case, "--stiffness", "1e300"], "--stiffness"),
        (vec!["bench", case, "--runs", "100000000000"], "--runs"),
        (
            vec!["bench", case, "--max-seconds", "1e300"],
            "--max-seconds",
        ),
        (vec!["bench", case, "--random", "0"], "--random"),
        (
            vec!["bench", case, "--random", "5", "--repeat", "0"],
            "--repeat",
        ),
        (
            vec!["bench", case, "--random", "5", "--only", "5"],
            "--only",
        ),
        (vec!["bench", case, "--walk", "0"], "--walk"),
        (
            vec!["bench", case, "--walk", "5", "--step-scale", "-1"],
            "--step-scale",
        ),
    ] {
        let out = util::ffp(&util::root(), &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// Issue #21: `ffp bench --random N` times the real-time solver on N
/// seeded random configurations and accounts for every one of them.
#[test]
fn bench_random_times_the_real_time_solver() {
    let case = util::root().join("tests/cases/b01_nominal_LF.json");
    let args = ["bench", case.to_str().unwrap(), "--random", "300", "--json"];
    let runs: Vec<serde_json::Value> = (0..2)
        .map(|_| {
            let out = util::ffp(&util::root(), &args);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            serde_json::from_slice(&out.stdout).unwrap()
        })
        .collect();
    let v = &runs[0];
    let count = |k: &str| v[k].as_u64().unwrap();
    let total: u64 = ["ok", "empty", "degenerate", "overflow", "failed"]
        .iter()
        .map(|k| count(k))
        .sum();
    assert_eq!(total, 300, "{v}");
    assert!(count("ok") > 200, "{v}");
    // The refused ones are listed by index, each once, in order.
    let refused: Vec<u64> = v["failed_indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap())
        .collect();
    assert_eq!(refused.len() as u64, count("failed"), "{v}");
    assert!(refused.windows(2).all(|w| w[0] < w[1]) && refused.iter().all(|&i| i < 300));
    let (median, max) = (
        v["median_us"].as_f64().unwrap(),
        v["max_us"].as_f64().unwrap(),
    );
    assert!(
        median > 0.0 && max >= v["p999_us"].as_f64().unwrap() && max >= median,
        "{v}"
    );
    // Seeded: the same configurations, so the same statuses.
    for k in ["ok", "empty", "fallbacks", "merges"] {
        assert_eq!(runs[0][k], runs[1][k], "{k}");
    }
    // --repeat K keeps each configuration's fastest of K solves: the
    // same configurations and statuses, a tail without the plain solves'
    // maximum above the whole maximum.
    let mut repeated = args.to_vec();
    repeated.extend(["--repeat", "3"]);
    let out = util::ffp(&util::root(), &repeated);
    assert!(out.status.success());
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["repeat"], 3);
    for k in ["ok", "empty", "fallbacks", "merges"] {
        assert_eq!(r[k], v[k], "{k}");
    }
    assert!(r["plain_max_us"].as_f64().unwrap() <= r["max_us"].as_f64().unwrap());
    // --only I solves configuration I alone: the slowest one is a plain
    // solve, ok or empty.
    let i = r["slowest_plain_index"].as_u64().unwrap();
    assert!(i < 300 && r["median_index"].as_u64().unwrap() < 300, "{r}");
    let mut one = args.to_vec();
    let i = i.to_string();
    one.extend(["--only", i.as_str()]);
    let out = util::ffp(&util::root(), &one);
    assert!(out.status.success());
    let o: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(o["status"] == "ok" || o["status"] == "empty", "{o}");
    assert_eq!(o["fallback"], false, "{o}");
    // --case writes that configuration as a case file, which `ffp solve`
    // reads and solves the same way.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("one.json");
    let mut export = one.clone();
    export.extend(["--case", file.to_str().unwrap()]);
    let out = util::ffp(&util::root(), &export);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = util::ffp(&util::root(), &["solve", file.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let solved = String::from_utf8_lossy(&out.stdout);
    assert!(solved.contains(o["status"].as_str().unwrap()), "{solved}");
}

/// Issue #21: `ffp bench --walk N` solves the same N walk steps warm and
/// cold; standing still (`--step-scale 0`) every solve after the first is
/// warm, and a cold run never is; `--hits` replays the warm steps alone.
#[test]
fn bench_walk_times_warm_and_cold_solves() {
    let case = util::root().join("tests/cases/b17_roll_p02_LF.json");
    let c = case.to_str().unwrap();
    let lines = |args: &[&str]| -> Vec<serde_json::Value> {
        let out = util::ffp(&util::root(), args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let still = lines(&["bench", c, "--walk", "40", "--step-scale", "0", "--json"]);
    assert_eq!(still.len(), 2);
    let by_mode =
        |v: &[serde_json::Value], m: &str| v.iter().find(|x| x["mode"] == m).cloned().unwrap();
    assert_eq!(by_mode(&still, "warm")["warm_steps"], 39);
    assert_eq!(by_mode(&still, "cold")["warm_steps"], 0);
    let walk = lines(&["bench", c, "--walk", "40", "--json"]);
    let (w, k) = (by_mode(&walk, "warm"), by_mode(&walk, "cold"));
    assert_eq!(w["ok"], 40);
    assert_eq!(k["ok"], 40);
    assert_eq!(w["step_mm"], 1.0);
    let hits = w["warm_steps"].as_u64().unwrap();
    assert!(hits > 0 && hits < 40, "{w}");
    // --hits replays the warm run's warm steps, each after a cold solve
    // of the step before; those are warm again.
    let replay = lines(&["bench", c, "--walk", "40", "--hits", "--json"]);
    assert_eq!(replay.len(), 3);
    let h = by_mode(&replay, "hits");
    assert_eq!(h["replayed"].as_u64(), Some(hits), "{h}");
    assert_eq!(h["warm"].as_u64(), Some(hits), "{h}");
}

/// `ffp solve --write-lift`: the lift as a cddlib `.ine` file (12
/// variables, the six equilibrium equalities as linearity rows) that the
/// `.ine` reader takes back with every row; one case only.
#[test]
fn solve_writes_the_lift_for_other_tools() {
    let dir = tempfile::tempdir().unwrap();
    let case = util::root().join("tests/cases/b17_roll_p02_LF.json");
    let lift = dir.path().join("lift.ine");
    let out = util::ffp(
        dir.path(),
        &[
            "solve",
            case.to_str().unwrap(),
            "--write-lift",
            lift.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let h = ffp::polytope::cdd::read_ine(&std::fs::read_to_string(&lift).unwrap()).unwrap();
    assert_eq!(h.dim(), 12);
    assert_eq!(h.n_eq(), 6);
    // 6 manipulating-leg rows and the case's extra force bounds, 3 x (6
    // torque + 8 pyramid faces + the unilateral row) stance rows.
    let extra = ffp::Case::load(&case)
        .unwrap()
        .config
        .extra_force_halfspaces
        .len();
    assert_eq!(h.len(), 6 + extra + 3 * 15);
    let two = util::ffp(
        dir.path(),
        &[
            "solve",
            case.to_str().unwrap(),
            case.to_str().unwrap(),
            "--write-lift",
            lift.to_str().unwrap(),
        ],
    );
    assert_eq!(two.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&two.stderr).contains("--write-lift"));
}

/// `ffp convert`: a cddlib `.ine` cube to its vertices and back, the
/// written `.ext` read by the same reader; an unbounded input and a
/// missing file fail naming the file, and leave an existing output intact.
#[test]
fn convert_between_cddlib_representations() {
    let dir = tempfile::tempdir().unwrap();
    let ine = dir.path().join("cube.ine");
    std::fs::write(
        &ine,
        "* the unit cube\nH-representation\nbegin\n 6 4 integer\n\
         1 -1 0 0\n1 1 0 0\n1 0 -1 0\n1 0 1 0\n1 0 0 -1\n1 0 0 1\nend\n",
    )
    .unwrap();
    let o = util::ffp(dir.path(), &["convert", "cube.ine", "--out", "cube.ext"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("H -> V: full, dimension 3, 8 vertices, 6 facets"),
        "{text}"
    );
    let o = util::ffp(dir.path(), &["convert", "cube.ext"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("V -> H: full, dimension 3, 8 vertices, 6 facets"),
        "{text}"
    );
    let ext = ffp::polytope::cdd::read_ext(
        &std::fs::read_to_string(dir.path().join("cube.ext")).unwrap(),
    )
    .unwrap();
    assert_eq!(ext.len(), 8);

    std::fs::write(
        dir.path().join("half.ine"),
        "H-representation\nbegin\n 1 3 integer\n0 1 0\nend\n",
    )
    .unwrap();
    let before = std::fs::read(dir.path().join("cube.ext")).unwrap();
    let o = util::ffp(dir.path(), &["convert", "half.ine", "--out", "cube.ext"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("half.ine") && err.contains("unbounded"),
        "{err}"
    );
    assert_eq!(std::fs::read(dir.path().join("cube.ext")).unwrap(), before);
    let o = util::ffp(dir.path(), &["convert", "missing.ine"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.ine"));
}

/// Issue #18: the velocities are checked like every other field, and
/// `ffp dynamics --json` prints the `expected.dynamics` schema.
#[test]
fn velocities_are_checked_and_dynamics_prints_the_schema() {
    fails_naming(
        run_edited(|v| v["input"]["base_velocity"] = json!([0.0, 0.0, 0.0, 0.0, 0.0, 1e9])),
        &["input.base_velocity", "1000000000"],
    );
    fails_naming(
        run_edited(|v| v["input"]["base_velocity"] = json!([0.0, 0.0, 0.0])),
        &["base_velocity"],
    );
    fails_naming(
        run_edited(|v| v["input"]["joint_velocities"] = json!({"XX_KFE": 1.0})),
        &["input.joint_velocities.XX_KFE", "unknown joint"],
    );
    let root = util::root();
    let o = util::ffp(
        &root,
        &[
            "dynamics",
            "tests/cases/dynamics/b01_nominal_LF_dyn.json",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "M",
            "contacts",
            "coordinates",
            "gravity_forces",
            "h",
            "manip_foot_frame_jacobian"
        ]
    );
    assert_eq!(v["M"].as_array().unwrap().len(), 18);
    let o = util::ffp(
        &root,
        &["dynamics", "tests/cases/dynamics/b01_nominal_LF_dyn.json"],
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("base_wz"));
}

/// `ffp control CASE --hold --json`: one line per case with exactly
/// status, tau (every joint) and contact_forces (every stance leg, summing
/// to the robot's weight); "infeasible" where the FFP excludes f = 0;
/// --hold is required; a bad file is an error naming it.
#[test]
fn control_hold_prints_torques_and_stance_forces() {
    let root = util::root();
    let o = util::ffp(
        &root,
        &[
            "control",
            "tests/cases/b17_roll_p02_LF.json",
            "tests/cases/b26_empty_tiny_torque.json",
            "--hold",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    let case = util::case("b17_roll_p02_LF");
    let v = &lines[0];
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["contact_forces", "status", "tau"]);
    assert_eq!(v["status"], "ok");
    for j in case.model.joints() {
        assert!(
            v["tau"][&j.name].as_f64().unwrap().is_finite(),
            "{}",
            j.name
        );
    }
    let forces = v["contact_forces"].as_object().unwrap();
    assert_eq!(forces.len(), 3);
    let fz: f64 = forces.values().map(|f| f[2].as_f64().unwrap()).sum();
    let weight = case.model.total_mass() * 9.81;
    assert!((fz - weight).abs() < 1e-6 * weight, "{fz} vs {weight}");
    assert_eq!(lines[1]["status"], "infeasible");

    let o = util::ffp(&root, &["control", "tests/cases/b17_roll_p02_LF.json"]);
    assert_eq!(o.status.code(), Some(2), "--hold is required");
    let o = util::ffp(&root, &["control", "no/such.json", "--hold"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such.json"));
    let o = util::ffp(
        &root,
        &["control", "tests/cases/b17_roll_p02_LF.json", "--hold"],
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("status      ok") && text.contains("CoM response"),
        "{text}"
    );
}

/// Issue #21: random ANYmal C configurations whose projections the result
/// checks refused (the grouping of near-coplanar triangles at the LP's
/// coarser tolerance put vertices 1e-4 N off their facet), solved since
/// the grouping stays within the checks' tolerance; with the exact
/// fallback off, so that a refusal shows.
#[test]
fn once_refused_random_configurations_solve() {
    for i in ["8416", "15462", "17232", "55503"] {
        solves_alone("c01_nominal_LF", 100_000, i, None);
    }
}

/// `ffp bench --random N --no-fallback --only I` around the case `base`
/// (exported to `export` if given) must solve by the projection alone.
fn solves_alone(base: &str, n: usize, i: &str, export: Option<&std::path::Path>) {
    let case = util::root().join(format!("tests/cases/{base}.json"));
    let n = n.to_string();
    let mut args = vec![
        "bench",
        case.to_str().unwrap(),
        "--random",
        &n,
        "--no-fallback",
        "--only",
        i,
        "--json",
    ];
    if let Some(path) = export {
        args.extend(["--case", path.to_str().unwrap()]);
    }
    let out = util::ffp(&util::root(), &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "ok", "{base} #{i}: {v}");
    assert_eq!(v["fallback"], false, "{base} #{i}: {v}");
}

/// Random configurations whose FFP has a facet thinner than the rank test's
/// slack (three corners within ~1e-5 N of a line, 6 in 2 x 10^6): each was
/// refused by every lifted route ("facet holds too few independent
/// vertices") until the checks measured such a facet's face. Each solves
/// now by the projection alone; two, exported, solve by all three methods,
/// which agree, and an independent LP (Clarabel) confirms the result.
#[test]
fn thin_facet_random_configurations_solve_by_every_method() {
    let dir = tempfile::tempdir().unwrap();
    let runs = [
        ("b01_nominal_LF", "262616"),
        ("b01_nominal_LF", "504620"),
        ("b01_nominal_LF", "537454"),
        ("c01_nominal_LF", "208211"),
        ("c01_nominal_LF", "612478"),
        ("c01_nominal_LF", "970886"),
    ];
    for (k, (base, i)) in runs.into_iter().enumerate() {
        let export = dir.path().join(format!("thin_{i}.json"));
        solves_alone(base, 1_000_000, i, (k % 3 == 0).then_some(&*export));
        if k % 3 == 0 {
            let out = util::ffp(
                &util::root(),
                &[
                    "solve",
                    "--method",
                    "both",
                    "--verify",
                    export.to_str().unwrap(),
                ],
            );
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{base} #{i}: {err}");
            assert!(err.contains("lifted and per-leg agree"), "{err}");
            assert!(err.contains("verified"), "{err}");
            let out = util::ffp(
                &util::root(),
                &["solve", "--method", "lifted-dd", export.to_str().unwrap()],
            );
            assert!(
                out.status.success(),
                "{base} #{i} by vertex enumeration: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
}

#[test]
fn an_empty_ffp_names_the_constraints_that_cannot_hold_together() {
    // B random configuration #112 of 400 (`ffp bench --random 400 --only
    // 112`): no balance; its certificate leans on LH's friction, LF's knee
    // torque and the manipulating RF's hip torques.
    let case = util::root().join("tests/configs/empty_no_balance.json");
    let out = util::ffp(&util::root(), &["solve", case.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for want in [
        "status    empty",
        "why       no stance forces balance the robot",
        "conflict  these cannot hold together",
        "stance leg LH: friction pyramid faces",
        "stance leg LF: LF_KFE upper torque limit",
        "manipulating leg RF: RF_HAA upper torque limit",
    ] {
        assert!(text.contains(want), "{want:?} missing:\n{text}");
    }
    let out = util::ffp(&util::root(), &["solve", case.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "empty");
    assert!(
        v["reason"]
            .as_str()
            .unwrap()
            .contains("cannot hold together")
    );
    let cert = &v["certificate"];
    assert!(cert["violation"].as_f64().unwrap() > 1.0, "{cert}");
    let rows = cert["rows"].as_array().unwrap();
    let total: f64 = rows.iter().map(|r| r["weight"].as_f64().unwrap()).sum();
    assert!((total - 1.0).abs() < 1e-9, "{cert}");
    assert!(
        rows.iter()
            .any(|r| r["kind"] == "torque_upper" && r["joint"] == "LF_KFE"),
        "{cert}"
    );
    assert!(
        rows.iter()
            .all(|r| r["leg"].is_string() && r["role"].is_string() && r["weight"].is_number()),
        "{cert}"
    );
    // A solvable case carries neither.
    let case = util::root().join("tests/cases/b01_nominal_LF.json");
    let out = util::ffp(&util::root(), &["solve", case.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        v.get("certificate").is_none() && v.get("reason").is_none(),
        "{v}"
    );
}

#[test]
fn limits_name_what_caps_each_facet() {
    let case = util::root().join("data/cases/anymal_b_nominal_LF.json");
    let out = util::ffp(
        &util::root(),
        &["solve", case.to_str().unwrap(), "--limits"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let section = text
        .split("limits    what caps each facet")
        .nth(1)
        .unwrap_or("");
    assert_eq!(
        section.lines().filter(|l| l.contains("stance leg")).count(),
        24,
        "{text}"
    );
    assert!(!section.contains("unknown"), "{text}");
    // The smallest infeasible force (lifting the foot) comes with what
    // stops it.
    assert!(
        text.contains(
            "smallest infeasible force: 0.8240 N along (0.000, -0.000, 1.000)\nbecause   the RH foot would unload (lift: the robot tips)\n"
        ),
        "{text}"
    );
    // Facet 1 (lifting the foot) unloads RH: faces 0, 2 and 5 of its
    // pyramid meet only at the apex.
    assert!(
        section.lines().nth(1).is_some_and(|l| l.ends_with(
            "stance leg RH: friction pyramid faces 0, 2, 5 -> the RH foot would unload (lift: the robot tips)"
        )),
        "{text}"
    );
    let out = util::ffp(
        &util::root(),
        &["solve", case.to_str().unwrap(), "--limits", "--json"],
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (facets, limits) = (
        v["facets"].as_array().unwrap(),
        v["limits"].as_array().unwrap(),
    );
    assert_eq!(facets.len(), limits.len());
    for (f, l) in facets.iter().zip(limits) {
        let (b, s) = (
            f["offset"].as_f64().unwrap(),
            l["support"].as_f64().unwrap(),
        );
        assert!((b - s).abs() <= 1e-6 * b.abs().max(1.0), "{f} {l}");
        let rows = l["rows"].as_array().unwrap();
        assert!(
            !rows.is_empty() && rows.iter().all(|r| r["kind"].is_string()),
            "{l}"
        );
        let effects = l["effects"].as_array().unwrap();
        assert!(
            !effects.is_empty()
                && effects.iter().all(|e| ["slips", "unloads"]
                    .contains(&e["effect"].as_str().unwrap_or(""))
                    && e["leg"].is_string()),
            "{l}"
        );
        assert!(
            l["cause"].as_str().is_some_and(|c| c.contains("would")),
            "{l}"
        );
    }
    assert_eq!(
        limits[0]["effects"],
        serde_json::json!([{"effect": "unloads", "leg": "RH"}])
    );
    assert_eq!(
        v["min_force_cause"],
        serde_json::json!("the RH foot would unload (lift: the robot tips)")
    );
}

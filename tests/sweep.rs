//! The sweep (issue #5): spec errors name the field; cells come out equal to
//! a direct solve of the same configuration; the bytes do not depend on the
//! thread count.

use ffp::Workspace;
use ffp::solver::{self, Method};
use ffp::sweep::{self, Spec};
use ffp::table::{CellData, encode};
use ffp::tolerance::Tolerances;
use ffp_lookup::Table;

use crate::util;

#[test]
fn sweep_cells_equal_direct_solves_and_do_not_depend_on_threads() {
    let dir = tempfile::tempdir().unwrap();
    let spec = Spec::load(&util::small_spec(dir.path())).unwrap();
    assert_eq!(spec.n_cells(), 3 * 2 * 2 * 3 * 3);
    let tol = Tolerances::default();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| sweep::run(&spec, &tol, &|_| {}))
    };
    let one = run(1);
    let two = run(2);
    let b1 = encode(&one.header, &one.cells).unwrap();
    let b2 = encode(&two.header, &two.cells).unwrap();
    assert_eq!(b1, b2, "thread count changed the table");
    let t = Table::from_bytes(&b1).unwrap();
    assert_eq!(t.n_cells() as usize, spec.n_cells());
    // Every cell equals a direct solve of its configuration.
    let model = &spec.model;
    let mut ws = Workspace::new(model);
    let (ground, foot0) = spec.nominal_points();
    for i in 0..spec.n_cells() {
        let key = spec.key(i);
        let Some(cfg) = sweep::cell_config(&spec, &mut ws, &key, &ground, &foot0) else {
            assert_eq!(one.cells[i].status, ffp_lookup::CellStatus::Unreachable);
            continue;
        };
        // The manipulating foot is where the key puts it (base frame).
        ffp::statics::evaluate(model, &mut ws, &cfg);
        let foot = cfg.world_from_base.inverse() * nalgebra::Point3::from(ws.contacts[0]);
        assert!(
            (foot.x - key[0]).abs() < 1e-8
                && (foot.y - key[1]).abs() < 1e-8
                && (foot.z - key[2]).abs() < 1e-8
        );
        let s = solver::solve(model, &mut ws, &cfg, Method::Lifted, &tol).unwrap();
        assert_eq!(CellData::from_solution(&s), one.cells[i], "cell {i}");
        // The table's nearest-cell lookup finds this cell from its own key.
        assert_eq!(t.nearest(&key).unwrap(), (i as u64, false));
    }
}

#[test]
fn spec_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let p = util::small_spec(dir.path());
    let text = std::fs::read_to_string(&p).unwrap();
    for (from, to, field) in [
        ("manip_leg = \"LF\"", "manip_leg = \"XX\"", "manip_leg"),
        ("mu = 0.6", "mu = -1.0", "mu"),
        ("name = \"roll\"", "name = \"yaw\"", "axis[3].name"),
        ("pyramid_faces = 8", "pyramid_faces = 2", "pyramid_faces"),
        ("LF_KFE = -0.8, ", "", "nominal.joint_angles.LF_KFE"),
        ("mu = 0.6", "mu = 0.6\nfriction = 1", "friction"),
        // 3 x 2 x 2 x 3 x 3 cells become 3e9 x 2 x 2 x 3 x 3: past the
        // grid's bound of 1e9 cells.
        (
            "count = 3",
            "count = 3000000000",
            "at most 1000000000 cells",
        ),
    ] {
        std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
        let e = Spec::load(&p).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains("spec.toml"), "{field}: {e}");
        let o = util::ffp(dir.path(), &["sweep", "spec.toml", "--out", "t.ffpt"]);
        assert!(!o.status.success());
        assert!(
            !dir.path().join("t.ffpt").exists(),
            "a failed sweep must not write a table"
        );
    }
}

#[test]
fn interpolated_margin_is_the_worst_corner_and_check_reports_rates() {
    let dir = tempfile::tempdir().unwrap();
    let spec = Spec::load(&util::small_spec(dir.path())).unwrap();
    let r = sweep::run(&spec, &Tolerances::default(), &|_| {});
    // Every cell solved by the projection itself (issue #16).
    assert_eq!(r.fallbacks, 0);
    let bytes = encode(&r.header, &r.cells).unwrap();
    let t = Table::from_bytes(&bytes).unwrap();
    let f = [5.0, -3.0, -40.0];
    for i in 0..spec.n_cells() as u64 {
        let key = spec.key(i as usize);
        // On a grid point: that cell alone.
        for other in [
            t.margin_interpolated(&key, &f),
            t.margin_simplex(&key, &f),
            t.margin_blend(&key, &f),
        ] {
            match (t.margin(&key, &f), other) {
                (Ok(a), Ok(b)) => assert!((a.value - b.value).abs() < 1e-12),
                (a, b) => assert_eq!(a.is_ok(), b.is_ok()),
            }
        }
    }
    // Off the grid: the simplex visits a subset of the box's corners and
    // both include the lower corner.
    let mut s = 7u64;
    let mut unit = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..200 {
        let key: Vec<f64> = spec
            .axes
            .iter()
            .map(|a| a.lo + (a.hi - a.lo) * unit())
            .collect();
        let (Ok(bx), Ok(sx)) = (t.margin_interpolated(&key, &f), t.margin_simplex(&key, &f)) else {
            continue;
        };
        assert!(
            bx.value <= sx.value + 1e-12,
            "box {} > simplex {}",
            bx.value,
            sx.value
        );
        let low = t.cell(bx.cell).unwrap().margin(&f).unwrap();
        assert!(sx.value <= low + 1e-12);
        // The blend averages the simplex's corner margins: between the
        // smallest (the simplex query) and the largest.
        let blend = t.margin_blend(&key, &f).unwrap().value;
        let corners = t.simplex_cells(&key).unwrap();
        let most = corners
            .cells()
            .iter()
            .map(|&c| t.cell(c).unwrap().margin(&f).unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(sx.value <= blend + 1e-9 && blend <= most + 1e-9);
    }
    // The simplex's corners are the ones Kuhn's rule names: from the lower
    // corner, up one axis at a time by decreasing fraction.
    let fracs = [0.3, 0.7, 0.1, 0.9, 0.5];
    let at = |idx: &[u32]| -> Vec<f64> {
        spec.axes
            .iter()
            .zip(idx)
            .zip(fracs)
            .map(|((a, &i), t)| {
                let step = (a.hi - a.lo) / f64::from(a.count - 1);
                a.lo + step * (f64::from(i) + t)
            })
            .collect()
    };
    let point = |idx: &[u32]| -> Vec<f64> {
        spec.axes
            .iter()
            .zip(idx)
            .map(|(a, &i)| a.lo + (a.hi - a.lo) * f64::from(i) / f64::from(a.count - 1))
            .collect()
    };
    let mut idx = vec![0u32; 5];
    let mut expect = t.margin(&point(&idx), &f).unwrap().value;
    for k in [3, 1, 4, 0, 2] {
        idx[k] += 1;
        expect = expect.min(t.margin(&point(&idx), &f).unwrap().value);
    }
    let got = t.margin_simplex(&at(&[0; 5]), &f).unwrap().value;
    assert!(
        (got - expect).abs() < 1e-12,
        "simplex {got} vs corners {expect}"
    );
    assert_eq!(
        t.margin_simplex(&spec.key(0), &[f64::NAN, 0.0, 0.0]),
        Err(ffp_lookup::QueryError::BadForce)
    );
    assert_eq!(
        t.margin(&spec.key(0), &[0.0, f64::INFINITY, 0.0]),
        Err(ffp_lookup::QueryError::BadForce)
    );
    // Between two grid points on the first axis: at most either neighbour.
    let mut key = spec.key(0);
    let mut other = key.clone();
    other[0] = spec.key(2 * 2 * 3 * 3)[0];
    key[0] = 0.5 * (key[0] + other[0]);
    let mid = t.margin_interpolated(&key, &f).unwrap().value;
    let a = t.margin(&spec.key(0), &f).unwrap().value;
    let b = t.margin(&other, &f).unwrap().value;
    assert!(mid <= a.min(b) + 1e-12);
    let rep = sweep::check(&spec, &t, 40, &Tolerances::default());
    assert!(rep.keys > 0 && rep.forces > 0);
    assert_eq!(rep.rates.len(), 10);
    assert_eq!(rep.margin_errors.len(), 5);
    // Each mode's worst error is where the report says: the table answers
    // the reported margin there, that far from the exact one.
    assert!(
        !rep.margin_errors[0].key.is_empty(),
        "nearest never answered"
    );
    for e in rep.margin_errors.iter().filter(|e| !e.key.is_empty()) {
        assert_eq!(e.key.len(), spec.axes.len(), "{}", e.mode);
        let again = match e.mode.as_str() {
            "nearest" => t.margin(&e.key, &e.force),
            "simplex" => t.margin_simplex(&e.key, &e.force),
            "interpolated" => t.margin_interpolated(&e.key, &e.force),
            "blend" => t.margin_blend(&e.key, &e.force),
            _ => t.margin_bounded(&e.key, &e.force),
        }
        .unwrap()
        .value;
        assert_eq!(again, e.table, "{}", e.mode);
        assert!(
            ((e.table - e.exact).abs() - e.worst).abs() < 1e-12,
            "{}",
            e.mode
        );
        // The overstatement where the answer said feasible, and the
        // error inside the FFP, are parts of all.
        assert!(e.optimism_feasible <= e.optimism, "{e:?}");
        assert!(e.worst_inside <= e.worst && e.worst_inside > 0.0, "{e:?}");
    }
    // The simplex query never called a force feasible with a margin its
    // exact FFP does not have (beyond rounding).
    let simplex = &rep.margin_errors[1];
    assert!(
        simplex.optimism_feasible.is_finite() && simplex.optimism_feasible < 1e-6,
        "{simplex:?}"
    );
}

/// The bounded blend on the small grid (3 x 2 x 2 x 2 x 2 points, 8 boxes):
/// exact on grid points, below the blend by its box's bound in between,
/// never feasible where the exact FFP is not (at keys the calibration did
/// not use), and refused where the table has no bounds.
#[test]
fn bounded_blend_is_below_the_blend_by_its_bound_and_never_false_feasible() {
    let dir = tempfile::tempdir().unwrap();
    let spec = Spec::load(&util::small_spec(dir.path())).unwrap();
    assert_eq!(spec.box_samples, sweep::spec::DEFAULT_BOX_SAMPLES);
    let tol = Tolerances::default();
    let r = sweep::run(&spec, &tol, &|_| {});
    let plain = encode(&r.header, &r.cells).unwrap();
    let t0 = Table::from_bytes(&plain).unwrap();
    let cal = sweep::calibrate(&spec, &t0, spec.box_samples, &tol);
    assert_eq!(cal.boxes, 8);
    // Per box its samples, four per axis at its edges (two to weigh the
    // axes, the same two again for the box's bound), and two per axis
    // weighing more than an even share at its faces.
    assert_eq!(cal.shape.len(), 5);
    let heavy = cal.shape.iter().filter(|&&w| w > 1.0 / 5.0).count();
    assert!(heavy >= 1, "{cal:?}");
    assert_eq!(cal.solves, 8 * (spec.box_samples + 4 * 5 + 2 * heavy));
    assert!(
        (cal.shape.iter().sum::<f64>() - 1.0).abs() < 1e-12,
        "{cal:?}"
    );
    let least = sweep::calibrate::MIN_SHARE / 5.0;
    assert!(cal.shape.iter().all(|&w| w >= least - 1e-12), "{cal:?}");
    // The coarse grid's boxes are large: some errors pass the largest
    // code, and the bounds run to newtons.
    assert!(cal.bounded >= 3, "{cal:?}");
    for &(e, r) in &cal.bounds {
        assert!(
            (0.0..=12.5).contains(&e) && (0.0..=0.06).contains(&r),
            "{e} {r}"
        );
    }
    let bytes =
        ffp::table::encode_with_bounds(&r.header, &r.cells, &cal.codes, &cal.shape).unwrap();
    // The bounds take no bytes: the cell entry lost its row count for them.
    assert_eq!(bytes.len(), plain.len());
    let t = Table::from_bytes(&bytes).unwrap();
    assert_eq!(t.shape_weights(), &cal.shape[..]);
    let f = [5.0, -3.0, -40.0];
    for i in 0..spec.n_cells() {
        let key = spec.key(i);
        match (t.margin(&key, &f), t.margin_bounded(&key, &f)) {
            (Ok(a), Ok(b)) => assert_eq!(a.value, b.value),
            (a, b) => assert_eq!(a.is_ok(), b.is_ok()),
        }
    }
    let mut s = 99u64;
    let mut unit = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut compared, mut negative) = (0, 0);
    for _ in 0..300 {
        let key: Vec<f64> = spec
            .axes
            .iter()
            .map(|a| a.lo + (a.hi - a.lo) * unit())
            .collect();
        let g = [
            200.0 * unit() - 100.0,
            200.0 * unit() - 100.0,
            -150.0 * unit(),
        ];
        let Ok(blend) = t.margin_blend(&key, &g) else {
            continue;
        };
        let (bx, psi) = t.box_of(&key).unwrap();
        match (t.margin_bounded(&key, &g), t.box_bounds(bx)) {
            (Ok(b), Some((e, r))) => {
                let c = t.curvature_correction(&key).unwrap();
                let norm = ffp_lookup::force_norm::force_norm(&g);
                let base = blend.value - c - psi * e;
                let pulled = base - psi * r * norm;
                // Past the boundary the relative bound only decides the
                // sign: a negative answer is `base`, at most `pulled / 2`.
                let want = if pulled >= 0.0 {
                    pulled
                } else {
                    base.min(0.5 * pulled)
                };
                assert!((b.value - want).abs() < 1e-9, "{} {want}", b.value);
                assert_eq!(b.value < 0.0, pulled < 0.0, "{} {pulled}", b.value);
                negative += usize::from(pulled < 0.0 && base < 0.5 * pulled);
                compared += 1;
            }
            (Err(ffp_lookup::QueryError::NoBound), None) => {}
            (a, b) => panic!("{a:?} with bounds {b:?}"),
        }
    }
    assert!(compared > 100 && negative > 10, "{compared} {negative}");
    // Against exact solves at keys of its own: no false-feasible answer.
    // (On this coarse grid half the boxes have no bound and refuse, so it
    // refuses about as much as the simplex query; on the bundled grid about
    // half as much: BENCHMARKS.md.)
    let rep = sweep::check::check_seeded(&spec, &t, 300, 12345, &tol);
    let rate = |mode: &str, sh: f64| {
        rep.rates
            .iter()
            .find(|x| x.mode == mode && x.shrink == sh)
            .unwrap()
            .clone()
    };
    for sh in [1.0, 0.8] {
        let b = rate("bounded", sh);
        assert_eq!(b.false_feasible, 0, "shrink {sh}");
        assert!(b.false_infeasible < rep.forces, "{b:?}");
    }
    // Without calibration: the grid points answer, the boxes refuse.
    let key: Vec<f64> = spec.axes.iter().map(|a| 0.5 * (a.lo + a.hi)).collect();
    assert_eq!(
        t0.margin_bounded(&key, &f),
        Err(ffp_lookup::QueryError::NoBound)
    );
    assert!(t0.margin_bounded(&spec.key(0), &f).is_ok());
}

#[test]
fn joint_angle_axes_and_torque_limits() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(util::small_spec(dir.path())).unwrap();
    let head = &base[..base.find("[[axis]]").unwrap()];
    let head = head.replace(
        "pyramid_faces = 8",
        "pyramid_faces = 8\ntorque_limits = { RH_KFE = [-30.0, 30.0] }",
    );
    let text = format!(
        "{head}[[axis]]\nname = \"LF_HFE\"\nlo = 0.2\nhi = 0.6\ncount = 3\n\n[[axis]]\nname = \"LF_KFE\"\nlo = -1.2\nhi = -0.6\ncount = 2\n\n[[axis]]\nname = \"pitch\"\nlo = -0.1\nhi = 0.1\ncount = 2\n"
    );
    let p = dir.path().join("joints.toml");
    std::fs::write(&p, &text).unwrap();
    let spec = Spec::load(&p).unwrap();
    let rh_kfe = spec.model.joint_index("RH_KFE").unwrap();
    assert_eq!(spec.nominal.torque_limits[rh_kfe], [-30.0, 30.0]);
    let tol = Tolerances::default();
    let r = sweep::run(&spec, &tol, &|_| {});
    let (ground, foot0) = spec.nominal_points();
    let mut ws = Workspace::new(&spec.model);
    let hfe = spec.model.joint_index("LF_HFE").unwrap();
    for i in 0..spec.n_cells() {
        let key = spec.key(i);
        let cfg = sweep::cell_config(&spec, &mut ws, &key, &ground, &foot0).unwrap();
        // The manipulating leg stands at the key's angles.
        assert_eq!(cfg.q[hfe], key[0]);
        assert_eq!(cfg.torque_limits[rh_kfe], [-30.0, 30.0]);
        let s = solver::solve(&spec.model, &mut ws, &cfg, Method::Lifted, &tol).unwrap();
        assert_eq!(r.cells[i], CellData::from_solution(&s), "cell {i}");
    }
    // The torque limit matters: the table differs from one without it.
    let p2 = dir.path().join("joints_no_limit.toml");
    std::fs::write(
        &p2,
        text.replace("torque_limits = { RH_KFE = [-30.0, 30.0] }\n", ""),
    )
    .unwrap();
    let r2 = sweep::run(&Spec::load(&p2).unwrap(), &tol, &|_| {});
    assert_ne!(r.cells, r2.cells);
    // Errors name the field.
    for (from, to, want) in [
        (
            "name = \"LF_HFE\"",
            "name = \"RH_HFE\"",
            "only the manipulating leg's joints",
        ),
        (
            "name = \"pitch\"",
            "name = \"foot_x\"",
            "foot_* axes and joint-angle axes",
        ),
        (
            "RH_KFE = [-30.0, 30.0]",
            "RH_KFE = [30.0, -30.0]",
            "torque_limits.RH_KFE",
        ),
        (
            "RH_KFE = [-30.0, 30.0]",
            "BASE_X = [-30.0, 30.0]",
            "not a leg joint",
        ),
    ] {
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, text.replace(from, to)).unwrap();
        let err = Spec::load(&bad).unwrap_err().to_string();
        assert!(err.contains(want), "{from} -> {to}: {err}");
    }
}

#[test]
fn the_throughput_benchmark_spec_has_a_million_cells() {
    // data/sweeps/anymal_b_lf_1m.toml is the bundled spec on a finer grid
    // (BENCHMARKS.md times it); it must stay loadable and that size.
    let dir = util::root().join("data/sweeps");
    let big = Spec::load(&dir.join("anymal_b_lf_1m.toml")).unwrap();
    let small = Spec::load(&dir.join("anymal_b_lf.toml")).unwrap();
    assert_eq!(big.n_cells(), 1_000_000);
    let ranges = |s: &Spec| {
        s.axes
            .iter()
            .map(|a| (a.name.clone(), a.lo, a.hi))
            .collect::<Vec<_>>()
    };
    assert_eq!(ranges(&big), ranges(&small));
}

#[test]
fn the_anymal_c_spec_sweeps_every_cell_ok() {
    // data/sweeps/anymal_c_lf.toml: the bundled grid for the other robot.
    // Every cell reachable and a full polytope (61 of them with the zero
    // force outside: standing on three feet needs a push there).
    let spec = Spec::load(&util::root().join("data/sweeps/anymal_c_lf.toml")).unwrap();
    assert!(
        spec.urdf_path.ends_with("anymal_c.urdf"),
        "{}",
        spec.urdf_path.display()
    );
    assert_eq!(spec.n_cells(), 1350);
    let r = sweep::run(&spec, &Tolerances::default(), &|_| {});
    assert_eq!(r.fallbacks, 0);
    let ok = r
        .cells
        .iter()
        .filter(|c| c.status == ffp_lookup::CellStatus::Ok)
        .count();
    assert_eq!(ok, 1350);
    let b = Spec::load(&util::root().join("data/sweeps/anymal_b_lf.toml")).unwrap();
    assert_ne!(b.urdf_sha256, spec.urdf_sha256);
}

/// Issue #16: the README's "no false-feasible answer" for the simplex
/// query, as `ffp check` measures it on the bundled default table.
#[test]
fn check_finds_no_false_feasible_simplex_answer_on_the_default_table() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("t.ffpt");
    let spec = util::root().join("data/sweeps/anymal_b_lf.toml");
    let (spec, table) = (spec.to_str().unwrap(), table.to_str().unwrap());
    let out = util::ffp(&util::root(), &["sweep", spec, "--out", table, "--quiet"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = util::ffp(
        &util::root(),
        &["check", table, "--spec", spec, "--samples", "300", "--json"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["forces"].as_u64().unwrap() > 1000, "{v}");
    let rates = v["rates"].as_array().unwrap();
    for shrink in [1.0, 0.8] {
        let r = rates
            .iter()
            .find(|r| r["mode"] == "simplex" && r["shrink"].as_f64() == Some(shrink))
            .unwrap_or_else(|| panic!("no simplex rate at shrink {shrink}: {v}"));
        assert_eq!(r["false_feasible"], 0, "shrink {shrink}: {r}");
    }
    // The blend estimate (issue #21) is closer to the exact margin than the
    // conservative simplex query.
    let worst = |mode: &str| {
        v["margin_errors"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["mode"] == mode)
            .unwrap()["worst_abs_n"]
            .as_f64()
            .unwrap()
    };
    assert!(worst("blend") < worst("simplex"), "{v}");
}

/// Issue #16: a spec takes the robot description a case file takes (legs,
/// foot radius, contact normals, gravity), checked by the same code, so a
/// robot without ANYmal's leg names can be swept.
#[test]
fn a_unitree_style_robot_sweeps_with_named_legs() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = util::root().join("tests/robots/quad_unitree_style.urdf");
    let mut joints = String::new();
    for leg in ["FR", "FL", "RR", "RL"] {
        joints +=
            &format!("{leg}_hip_joint = 0.0, {leg}_thigh_joint = 0.8, {leg}_calf_joint = -1.6, ");
    }
    let text = format!(
        r#"robot = {urdf:?}
legs = {{ FR = "FR_foot", FL = "FL_foot", RR = "RR_foot", RL = "RL_foot" }}
manip_leg = "RL"
stance_legs = ["FR", "FL", "RR"]
mu = 0.8
pyramid_faces = 4
foot_radius = 0.02
gravity = [0.0, 0.0, -9.81]

[nominal]
base_height = 0.31677
joint_angles = {{ {} }}

[[axis]]
name = "foot_x"
lo = -0.25
hi = -0.15
count = 3

[[axis]]
name = "foot_z"
lo = -0.30
hi = -0.25
count = 2
"#,
        joints.trim_end_matches(", ")
    );
    let p = dir.path().join("quad.toml");
    std::fs::write(&p, &text).unwrap();
    let spec = Spec::load(&p).unwrap();
    assert_eq!(spec.model.leg_index("RL"), Some(spec.nominal.manip_leg));
    assert_eq!(spec.nominal.foot_radius, 0.02);
    // The stance feet stand on the ground: contact points (radius below
    // the foot origin) at z = 0 within the nominal height's rounding.
    let (ground, _) = spec.nominal_points();
    for &l in &spec.nominal.stance_legs {
        assert!(ground[l].z.abs() < 1e-4, "leg {l}: {:?}", ground[l]);
    }
    let r = sweep::run(&spec, &Tolerances::default(), &|_| {});
    let ok = r
        .cells
        .iter()
        .filter(|c| c.status == ffp_lookup::CellStatus::Ok)
        .count();
    assert!(ok >= 4, "{ok} ok cells of {}", r.cells.len());
    // A bad foot link is named as a spec field.
    std::fs::write(&p, text.replace("RL = \"RL_foot\"", "RL = \"RL_toe\"")).unwrap();
    let e = Spec::load(&p).unwrap_err().to_string();
    assert!(e.contains("legs.RL") && e.contains("quad.toml"), "{e}");
    // And a bad radius as the case's check words it.
    std::fs::write(&p, text.replace("foot_radius = 0.02", "foot_radius = -1.0")).unwrap();
    let e = Spec::load(&p).unwrap_err().to_string();
    assert!(e.contains("`foot_radius`") && e.contains(">= 0"), "{e}");
}

/// A box with an unreachable corner is calibrated on the keys whose grid
/// simplex avoids that corner: those answer, the others refuse (the
/// blend needs the missing corner), and no answer is feasible where the
/// exact FFP is not.
#[test]
fn a_box_with_an_unreachable_corner_answers_where_its_simplex_is_full() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(util::small_spec(dir.path())).unwrap();
    // The foot out to 0.65 m at a low height: past the leg's reach.
    let head = &text[..text.find("[[axis]]").unwrap()];
    let mut text = head.to_string();
    for (name, lo, hi, count) in [
        ("foot_x", 0.55, 0.65, 3),
        ("foot_y", 0.15, 0.25, 2),
        ("foot_z", -0.52, -0.46, 3),
        ("roll", 0.0, 0.0, 1),
        ("pitch", 0.0, 0.0, 1),
    ] {
        text += &format!("[[axis]]\nname = \"{name}\"\nlo = {lo}\nhi = {hi}\ncount = {count}\n\n");
    }
    let path = dir.path().join("reach.toml");
    std::fs::write(&path, text).unwrap();
    let spec = Spec::load(&path).unwrap();
    let tol = Tolerances::default();
    let r = sweep::run(&spec, &tol, &|_| {});
    let plain = encode(&r.header, &r.cells).unwrap();
    let t0 = Table::from_bytes(&plain).unwrap();
    let cal = sweep::calibrate(&spec, &t0, spec.box_samples, &tol);
    let bytes =
        ffp::table::encode_with_bounds(&r.header, &r.cells, &cal.codes, &cal.shape).unwrap();
    let t = Table::from_bytes(&bytes).unwrap();
    let axes = t.axes();
    // A bounded box with a corner that holds no polytope.
    let partial = (0..t.n_cells()).find(|&i| {
        let mut idx = [0u32; 5];
        ffp_lookup::grid::grid_index(axes, i, &mut idx).unwrap();
        t.box_bounds(i).is_some()
            && (0..8u32).any(|c| {
                let mut j = idx;
                j[0] += c & 1;
                j[1] += c >> 1 & 1;
                j[2] += c >> 2 & 1;
                let k = ffp_lookup::grid::index_of(axes, &j);
                t.cell(k).map(|c| c.status) != Some(ffp_lookup::CellStatus::Ok)
            })
    });
    let lower = partial.expect("a bounded box with an unreachable corner");
    let mut idx = [0u32; 5];
    ffp_lookup::grid::grid_index(axes, lower, &mut idx).unwrap();
    let (mut answered, mut refused) = (0, 0);
    let f = [10.0, -5.0, -60.0];
    for u in 1..10 {
        for v in 1..10 {
            for w in [0.3, 0.7] {
                let frac = [f64::from(u) / 10.0, w, f64::from(v) / 10.0];
                let key: Vec<f64> = (0..3)
                    .map(|k| {
                        let a = &spec.axes[k];
                        let step = (a.hi - a.lo) / f64::from(a.count - 1);
                        a.lo + (f64::from(idx[k]) + frac[k]) * step
                    })
                    .chain([0.0, 0.0])
                    .collect();
                match (t.margin_blend(&key, &f), t.margin_bounded(&key, &f)) {
                    (Ok(b), Ok(m)) => {
                        // Below the corrected blend by the (non-negative) pull.
                        let c = t.curvature_correction(&key).unwrap();
                        assert!(m.value <= b.value - c + 1e-9, "{key:?}");
                        answered += 1;
                    }
                    (Err(_), Err(_)) => refused += 1,
                    (b, m) => panic!("{key:?}: blend {b:?}, bounded {m:?}"),
                }
            }
        }
    }
    assert!(answered > 0 && refused > 0, "{answered} {refused}");
    let rep = sweep::check::check_seeded(&spec, &t, 300, 4321, &tol);
    for x in rep.rates.iter().filter(|x| x.mode == "bounded") {
        assert_eq!(x.false_feasible, 0, "{x:?}");
    }
}

//! `ffp dump` (issue #6): the summary, every status kind of cell, the
//! `.ine` export read back, exported cases re-solved, maps, and errors.

use ffp::polytope::{cdd, convert};
use ffp::solver::{Method, report};
use ffp::sweep::{self, Spec};
use ffp::table::{self, AxisSpec, CellData, Header, encode};
use ffp::tolerance::Tolerances;
use ffp_lookup::{CellStatus, Table};

use crate::util;

/// A 5-cell table on one axis holding one cell of each status.
fn every_status_table(dir: &std::path::Path) {
    let ok = util::solve(&util::case("b01_nominal_LF"), Method::Lifted).0;
    let flat = util::solve(&util::case("b28_two_stance_flat"), Method::Lifted).0;
    let cells = vec![
        CellData::from_solution(&ok),
        CellData::without_polytope(CellStatus::Empty),
        CellData::from_solution(&flat),
        CellData::without_polytope(CellStatus::Unreachable),
        CellData::failed("numerical trouble: a made-up reason"),
    ];
    assert_eq!(cells[2].status, CellStatus::Degenerate);
    let header = Header {
        robot: "anymal".into(),
        urdf_sha256: [3; 32],
        spec: "manip_leg = \"LF\"\nmu = 0.6\n".into(),
        axes: vec![AxisSpec {
            name: "foot_x".into(),
            lo: 0.0,
            hi: 0.4,
            count: 5,
        }],
    };
    table::write_atomic(&dir.join("t.ffpt"), &encode(&header, &cells).unwrap()).unwrap();
}

fn json_of(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn dump_shows_every_status_kind() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    every_status_table(d);
    let v = json_of(&util::ffp(d, &["dump", "t.ffpt", "--json"]));
    for k in ["ok", "empty", "degenerate", "unreachable", "failed"] {
        assert_eq!(v[k], 1, "{k}: {v}");
    }
    // A failed cell keeps its reason (issue #16), in the summary too.
    assert_eq!(v["failures"][0]["cell"], 4, "{v}");
    assert_eq!(
        v["failures"][0]["reason"],
        "numerical trouble: a made-up reason"
    );
    assert!(v["min_force_n"]["min"].as_f64().unwrap() > 0.0);
    assert!(v["spec"].as_str().unwrap().contains("mu = 0.6"));
    let text = util::ffp(d, &["dump", "t.ffpt"]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("1 ok, 1 empty, 1 degenerate, 1 unreachable, 1 failed"),
        "{text}"
    );
    assert!(
        text.contains("failed cell 4: numerical trouble: a made-up reason"),
        "{text}"
    );
    assert!(text.contains("smallest infeasible force"), "{text}");
    let want = [
        ("ok", 3),
        ("empty", -1),
        ("degenerate", 2),
        ("unreachable", -1),
        ("failed", -1),
    ];
    for (i, (status, dim)) in want.iter().enumerate() {
        let v = json_of(&util::ffp(
            d,
            &["dump", "t.ffpt", "--cell", &i.to_string(), "--json"],
        ));
        assert_eq!(v["status"], *status);
        assert_eq!(v["dim"], *dim, "{status}");
        assert_eq!(v["cell"], i);
        let o = util::ffp(d, &["dump", "t.ffpt", "--cell", &i.to_string()]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success() && text.contains(&format!("status    {status}")),
            "{text}"
        );
    }
    // The degenerate cell reports its plane; --at picks the nearest point.
    let v = json_of(&util::ffp(
        d,
        &["dump", "t.ffpt", "--at", "foot_x=0.21", "--json"],
    ));
    assert_eq!(v["cell"], 2);
    assert_eq!(v["equalities"].as_array().unwrap().len(), 1);
    // No polytope, no .ine.
    let o = util::ffp(d, &["dump", "t.ffpt", "--cell", "3", "--format", "ine"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unreachable"));
    let v = json_of(&util::ffp(d, &["dump", "t.ffpt", "--cell", "4", "--json"]));
    assert_eq!(v["reason"], "numerical trouble: a made-up reason");
    let o = util::ffp(d, &["dump", "t.ffpt", "--cell", "4"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("status    failed: numerical trouble"),
        "{text}"
    );
}

#[test]
fn ine_export_reads_back_as_the_same_polytope() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    every_status_table(d);
    let bytes = std::fs::read(d.join("t.ffpt")).unwrap();
    let t = Table::from_bytes(&bytes).unwrap();
    let tol = Tolerances::default();
    for i in [0u64, 2] {
        let o = util::ffp(
            d,
            &[
                "dump",
                "t.ffpt",
                "--cell",
                &i.to_string(),
                "--format",
                "ine",
            ],
        );
        assert!(o.status.success());
        let h = cdd::read_ine(&String::from_utf8(o.stdout).unwrap()).unwrap();
        let back = convert::h_to_v(&h, &tol).unwrap();
        let stored = table::cell_solution(&t.cell(i).unwrap(), &tol)
            .unwrap()
            .unwrap();
        assert_eq!(back.aff_dim, stored.polytope.aff_dim);
        for u in report::fibonacci_directions() {
            let (a, b) = (back.support(&u), stored.polytope.support(&u));
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                "cell {i} along {u:?}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn exported_cells_resolve_to_the_stored_polytopes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let spec_path = util::small_spec(d);
    let spec = Spec::load(&spec_path).unwrap();
    let tol = Tolerances::default();
    let r = sweep::run(&spec, &tol, &|_| {});
    let bytes = encode(&r.header, &r.cells).unwrap();
    std::fs::write(d.join("t.ffpt"), &bytes).unwrap();
    let t = Table::from_bytes(&bytes).unwrap();
    let mut checked = 0;
    for i in (0..spec.n_cells() as u64).step_by(13) {
        let cell = t.cell(i).unwrap();
        // Grid indices of cell i, first axis slowest.
        let mut rest = i;
        let mut idx = vec![0u64; spec.axes.len()];
        for (k, a) in spec.axes.iter().enumerate().rev() {
            idx[k] = rest % u64::from(a.count);
            rest /= u64::from(a.count);
        }
        let idx: Vec<String> = idx.iter().map(u64::to_string).collect();
        let out = format!("cell{i}.json");
        let o = util::ffp(
            d,
            &[
                "dump",
                "t.ffpt",
                "--cell",
                &idx.join(","),
                "--case",
                &out,
                "--spec",
                "spec.toml",
            ],
        );
        if cell.status == CellStatus::Unreachable {
            assert!(!o.status.success());
            continue;
        }
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let case = ffp::Case::load(&d.join(&out)).unwrap();
        let (s, _) = util::solve(&case, Method::Lifted);
        let again = CellData::from_solution(&s);
        assert_eq!(again.status, cell.status, "cell {i}");
        assert_eq!(again.facets.len(), cell.facets().count(), "cell {i}");
        let stored = table::cell_solution(&cell, &tol).unwrap().unwrap();
        // Storage error: i16 normals and f32 offsets, ~0.005 N here.
        for u in report::fibonacci_directions() {
            let (a, b) = (s.polytope.support(&u), stored.polytope.support(&u));
            assert!((a - b).abs() <= 0.02, "cell {i} along {u:?}: {a} vs {b}");
        }
        // And `ffp solve` takes the file as it is.
        let o = util::ffp(d, &["solve", &out, "--json"]);
        let v = json_of(&o);
        assert_eq!(v["n_facets"], cell.facets().count());
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} cells checked");
}

#[test]
fn maps_and_cell_plots_are_drawn_and_bad_requests_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    util::small_spec(d);
    let o = util::ffp(d, &["sweep", "spec.toml", "--out", "t.ffpt", "--quiet"]);
    assert!(o.status.success());
    for (value, extra) in [
        ("min-force", vec![]),
        ("max-force", vec!["--dir", "0,0,-1"]),
        ("facets", vec![]),
        ("status", vec![]),
    ] {
        let mut a = vec![
            "dump",
            "t.ffpt",
            "--map",
            "foot_x,roll",
            "--value",
            value,
            "--out",
            "m.svg",
        ];
        a.extend(extra);
        a.extend(["--at", "pitch=0.15"]);
        let o = util::ffp(d, &a);
        assert!(
            o.status.success(),
            "{value}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let svg = std::fs::read_to_string(d.join("m.svg")).unwrap();
        // 3 x 3 cells, axis labels in units, the held axes named.
        assert_eq!(svg.matches("stroke=\"white\"").count(), 9, "{value}");
        assert!(svg.contains("foot_x (m)") && svg.contains("roll (rad)"));
        assert!(svg.contains("pitch = 0.15 rad"), "{value}");
    }
    let o = util::ffp(
        d,
        &["dump", "t.ffpt", "--map", "foot_x,foot_z", "--out", "m.png"],
    );
    assert!(o.status.success());
    assert!(
        std::fs::read(d.join("m.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );
    let o = util::ffp(
        d,
        &[
            "dump",
            "t.ffpt",
            "--cell",
            "1,0,1,1,1",
            "--plot",
            "c.svg",
            "--spec",
            "spec.toml",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read_to_string(d.join("c.svg"))
            .unwrap()
            .contains("side view")
    );
    // The table alone suffices (issue #16): the stored spec names the
    // URDF, checked by its sha256; another robot's URDF is refused.
    let o = util::ffp(
        d,
        &[
            "dump",
            "t.ffpt",
            "--cell",
            "1,0,1,1,1",
            "--case",
            "alone.json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let alone = ffp::Case::load(&d.join("alone.json")).unwrap();
    assert_eq!(alone.model.name(), "anymal");
    let other = util::root().join("data/robots/anymal_c/anymal_c.urdf");
    let o = util::ffp(
        d,
        &[
            "dump",
            "t.ffpt",
            "--cell",
            "1,0,1,1,1",
            "--case",
            "x.json",
            "--robot",
            other.to_str().unwrap(),
        ],
    );
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("sha256"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!d.join("x.json").exists());
    // Bad requests: each names what is wrong, exits non-zero, writes nothing.
    std::fs::write(d.join("bad.ffpt"), b"not a table").unwrap();
    for (args, want) in [
        (vec!["--at", "foot_x=0.9"], "outside the axis foot_x"),
        (vec!["--at", "foot_q=0.4"], "no axis \"foot_q\""),
        (vec!["--at", "foot_x=abc"], "not a finite number"),
        (
            vec!["--cell", "1,2"],
            "2 indices given, the table has 5 axes",
        ),
        (vec!["--cell", "9,0,0,0,0"], "outside the axis foot_x"),
        (
            vec![
                "--cell",
                "0,0,0,0,0",
                "--case",
                "x.json",
                "--robot",
                "../nowhere.urdf",
            ],
            "the robot of the spec stored in the table",
        ),
        (
            vec!["--map", "foot_x,nope", "--out", "x.svg"],
            "no axis \"nope\"",
        ),
        (
            vec!["--map", "foot_x,foot_x", "--out", "x.svg"],
            "must differ",
        ),
        (
            vec!["--map", "foot_x,roll", "--at", "roll=0", "--out", "x.svg"],
            "is a map axis",
        ),
        (
            vec!["--map", "foot_x,roll", "--out", "x.txt"],
            "unknown picture type",
        ),
    ] {
        let mut a = vec!["dump", "t.ffpt"];
        a.extend(args.iter().copied());
        let o = util::ffp(d, &a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
        assert!(!d.join("x.json").exists() && !d.join("x.svg").exists());
    }
    let o = util::ffp(d, &["dump", "bad.ffpt"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.ffpt: not a valid ffp table"));
}

#[test]
fn case_json_round_trips_every_field() {
    let dir = tempfile::tempdir().unwrap();
    for stem in ["b17_roll_p02_LF", "b28_two_stance_flat", "c01_nominal_LF"] {
        let case = util::case(stem);
        let urdf = case.urdf_path.display().to_string();
        let v = ffp::config::case_json(&case.model, &case.config, &urdf, stem, "round trip");
        let path = dir.path().join(format!("{stem}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        let back = ffp::Case::load(&path).unwrap();
        let (a, b) = (&case.config, &back.config);
        assert_eq!(a.q, b.q);
        assert_eq!(a.manip_leg, b.manip_leg);
        assert_eq!(a.stance_legs, b.stance_legs);
        assert_eq!(a.mu, b.mu);
        assert_eq!(a.pyramid_faces, b.pyramid_faces);
        assert_eq!(a.torque_limits, b.torque_limits);
        assert_eq!(a.contact_normals, b.contact_normals);
        assert_eq!(a.foot_radius, b.foot_radius);
        assert_eq!(a.gravity, b.gravity);
        assert!(
            (a.world_from_base.to_homogeneous() - b.world_from_base.to_homogeneous()).amax()
                < 1e-15
        );
        let (s, _) = util::solve(&case, Method::Lifted);
        let (t, _) = util::solve(&back, Method::Lifted);
        ffp::solver::agree(&s, &t).unwrap();
    }
}

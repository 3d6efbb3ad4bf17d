//! Sharded and resumable sweeps (issue #6): parts merge into the table of
//! the unsplit sweep byte for byte; bad part sets are rejected by name.

use ffp::shard::{self, Part};
use ffp::sweep::{self, Spec};
use ffp::table::encode;
use ffp::tolerance::Tolerances;

use crate::util;

#[test]
fn merged_shards_equal_the_single_run_for_1_2_7() {
    let dir = tempfile::tempdir().unwrap();
    let spec = Spec::load(&util::small_spec(dir.path())).unwrap();
    let tol = Tolerances::default();
    let whole = sweep::run(&spec, &tol, &|_| {});
    let single = encode(&whole.header, &whole.cells).unwrap();
    let n_cells = spec.n_cells() as u64;
    for n in [1u32, 2, 7] {
        let mut parts = Vec::new();
        let mut covered = 0;
        // Out of order on purpose: merge sorts by shard index.
        for k in (0..n).rev() {
            let range = shard::cell_range(n_cells, k, n);
            covered += range.end - range.start;
            let p = Part {
                header: spec.header(),
                index: k,
                count: n,
                cells: sweep::run_cells(&spec, &tol, range, &|_| {}, &Default::default()),
            };
            // Through the file format and back.
            let back = shard::decode(&shard::encode(&p).unwrap()).unwrap();
            assert_eq!(back, p);
            parts.push((format!("p{k}").into(), back));
        }
        assert_eq!(covered, n_cells);
        let (h, cells) = shard::merge(parts).unwrap();
        assert_eq!(encode(&h, &cells).unwrap(), single, "{n} shards");
    }
}

#[test]
fn bad_part_sets_are_rejected_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let spec = Spec::load(&util::small_spec(dir.path())).unwrap();
    let tol = Tolerances::default();
    let n_cells = spec.n_cells() as u64;
    let part = |spec: &Spec, k: u32, n: u32| Part {
        header: spec.header(),
        index: k,
        count: n,
        cells: sweep::run_cells(
            spec,
            &tol,
            shard::cell_range(n_cells, k, n),
            &|_| {},
            &Default::default(),
        ),
    };
    let (a, b, c) = (part(&spec, 0, 3), part(&spec, 1, 3), part(&spec, 2, 3));
    let named = |v: Vec<(&str, &Part)>| -> Vec<(std::path::PathBuf, Part)> {
        v.into_iter().map(|(s, p)| (s.into(), p.clone())).collect()
    };
    let err = shard::merge(named(vec![("a.ffpp", &a), ("c.ffpp", &c)])).unwrap_err();
    assert!(err.contains("missing shard(s) 1/3"), "{err}");
    let err =
        shard::merge(named(vec![("a.ffpp", &a), ("b.ffpp", &b), ("b2.ffpp", &b)])).unwrap_err();
    assert!(
        err.contains("b2.ffpp") && err.contains("given twice") && err.contains("b.ffpp"),
        "{err}"
    );
    // A part of another spec (another friction coefficient).
    let other_path = dir.path().join("other.toml");
    let text = std::fs::read_to_string(dir.path().join("spec.toml")).unwrap();
    std::fs::write(&other_path, text.replace("mu = 0.6", "mu = 0.5")).unwrap();
    let other = Spec::load(&other_path).unwrap();
    let foreign = part(&other, 1, 3);
    let err = shard::merge(named(vec![
        ("a.ffpp", &a),
        ("x.ffpp", &foreign),
        ("c.ffpp", &c),
    ]))
    .unwrap_err();
    assert!(
        err.contains("x.ffpp") && err.contains("another spec"),
        "{err}"
    );
    // Another split of the same spec.
    let half = part(&spec, 1, 2);
    let err = shard::merge(named(vec![("a.ffpp", &a), ("h.ffpp", &half)])).unwrap_err();
    assert!(
        err.contains("h.ffpp") && err.contains("split into 2"),
        "{err}"
    );
    assert!(shard::merge(Vec::new()).is_err());
    // Damaged part files: every truncation and byte flip is an error.
    let bytes = shard::encode(&b).unwrap();
    for cut in [0, 7, 12, bytes.len() / 2, bytes.len() - 1] {
        assert!(shard::decode(&bytes[..cut]).is_err(), "truncated at {cut}");
    }
    for at in (0..bytes.len()).step_by(97) {
        let mut d = bytes.clone();
        d[at] ^= 0x10;
        assert!(shard::decode(&d).is_err(), "flip at {at}");
    }
    // Through the CLI: the error names the file, no table is written.
    std::fs::write(dir.path().join("a.ffpp"), shard::encode(&a).unwrap()).unwrap();
    std::fs::write(dir.path().join("c.ffpp"), shard::encode(&c).unwrap()).unwrap();
    let o = util::ffp(
        dir.path(),
        &["merge", "a.ffpp", "c.ffpp", "--out", "t.ffpt"],
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing shard(s) 1/3"));
    assert!(!dir.path().join("t.ffpt").exists());
    let mut d = shard::encode(&b).unwrap();
    d[40] ^= 1;
    std::fs::write(dir.path().join("b.ffpp"), d).unwrap();
    let o = util::ffp(
        dir.path(),
        &["merge", "a.ffpp", "b.ffpp", "c.ffpp", "--out", "t.ffpt"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("b.ffpp") && err.contains("checksum"),
        "{err}"
    );
}

#[test]
fn cli_shards_from_slurm_variables_merge_to_the_table_and_resume_works() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let full = util::small_full_table(d);
    // The SLURM array recipe of docs/cluster.md, one task at a time.
    std::fs::create_dir(d.join("parts")).unwrap();
    for k in 0..3 {
        let out = format!("parts/part-{k}.ffpp");
        let o = util::ffp_env(
            d,
            &[
                ("SLURM_ARRAY_TASK_ID", k.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", "3".into()),
            ],
            &[
                "sweep",
                "spec.toml",
                "--shard-from-env",
                "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT",
                "--out",
                &out,
                "--quiet",
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = util::ffp(
        d,
        &[
            "merge",
            "parts",
            "--out",
            "merged.ffpt",
            "--spec",
            "spec.toml",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(d.join("merged.ffpt")).unwrap(), full);
    // Bad shard arguments name the problem.
    for (args, want) in [
        (vec!["--shard", "3/3"], "does not exist"),
        (vec!["--shard", "x/3"], "not a non-negative integer"),
        (
            vec!["--shard-from-env", "NO_SUCH_VAR_FFP/3"],
            "NO_SUCH_VAR_FFP is not set",
        ),
    ] {
        let mut a = vec!["sweep", "spec.toml", "--out", "bad.ffpp"];
        a.extend(args);
        let o = util::ffp(d, &a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{err}");
        assert!(!d.join("bad.ffpp").exists());
    }
    // A sweep stopped after 2 of 5 parts, then resumed: the same table,
    // and only the missing parts computed.
    let base = [
        "sweep",
        "spec.toml",
        "--out",
        "resumed.ffpt",
        "--checkpoint",
        "ck",
        "--parts",
        "5",
    ];
    let mut first = base.to_vec();
    first.extend(["--stop-after-parts", "2"]);
    let o = util::ffp(d, &first);
    assert_eq!(o.status.code(), Some(3));
    assert!(!d.join("resumed.ffpt").exists());
    let saved = std::fs::read_dir(d.join("ck")).unwrap().count();
    assert_eq!(saved, 2);
    let o = util::ffp(d, &base);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("2 read from an earlier run, 3 computed"),
        "{err}"
    );
    assert_eq!(std::fs::read(d.join("resumed.ffpt")).unwrap(), full);
    // A damaged checkpoint part is recomputed, not trusted.
    let p0 = d.join("ck").join(Part::file_name(0, 5));
    let mut bytes = std::fs::read(&p0).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0xff;
    std::fs::write(&p0, bytes).unwrap();
    let o = util::ffp(d, &base);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("4 read from an earlier run, 1 computed"),
        "{err}"
    );
    assert_eq!(std::fs::read(d.join("resumed.ffpt")).unwrap(), full);
}

#[test]
fn cluster_scripts_run_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let full = util::small_full_table(d);
    let scripts = util::root().join("docs/cluster");
    let run = |script: &str, env: &[(&str, String)]| {
        let o = std::process::Command::new("bash")
            .arg(scripts.join(script))
            .current_dir(d)
            .env("FFP", env!("CARGO_BIN_EXE_ffp"))
            .env("SPEC", "spec.toml")
            .env("PARTS", "parts")
            .env("TABLE", "slurm.ffpt")
            .envs(env.iter().map(|(k, v)| (*k, v.clone())))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{script}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        o
    };
    // What SLURM sets in each task of --array=0-3.
    for k in 0..4 {
        run(
            "sweep_array.sbatch",
            &[
                ("SLURM_ARRAY_TASK_ID", k.to_string()),
                ("SLURM_ARRAY_TASK_COUNT", "4".into()),
                ("SLURM_CPUS_PER_TASK", "1".into()),
            ],
        );
    }
    let o = run("merge.sbatch", &[]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("cells        108"));
    assert_eq!(std::fs::read(d.join("slurm.ffpt")).unwrap(), full);
    // The Indexed Job's command, N written in it, the index from Kubernetes.
    std::fs::create_dir(d.join("k8s")).unwrap();
    for k in 0..3 {
        let out = format!("k8s/part-{k}.ffpp");
        let o = util::ffp_env(
            d,
            &[("JOB_COMPLETION_INDEX", k.to_string())],
            &[
                "sweep",
                "spec.toml",
                "--quiet",
                "--shard-from-env",
                "JOB_COMPLETION_INDEX/3",
                "--out",
                &out,
            ],
        );
        assert!(o.status.success());
    }
    let o = util::ffp(
        d,
        &[
            "merge",
            "k8s",
            "--out",
            "k8s.ffpt",
            "--quiet",
            "--spec",
            "spec.toml",
        ],
    );
    assert!(o.status.success());
    assert_eq!(std::fs::read(d.join("k8s.ffpt")).unwrap(), full);
}

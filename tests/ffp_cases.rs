//! The reference cases' `expected.ffp` reproduced by every method: same
//! status and facet count, facet normals within 1e-7, offsets and support
//! values within 1e-6 relative (of max(1 N, value)), vertices within 1e-6 N.

use ffp::solver::{self, Method, report};
use ffp::tolerance::Tolerances;
use ffp::{Case, Workspace};
use serde_json::Value;

use crate::util;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn v3(v: &Value) -> [f64; 3] {
    let a = v.as_array().unwrap();
    [
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    ]
}

fn maxdiff(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// Every difference between a computed `ffp` object and the expected one.
pub fn compare_ffp(name: &str, got: &Value, want: &Value) -> Vec<String> {
    let mut e = Vec::new();
    for k in ["status", "dim", "n_facets", "n_vertices", "zero_inside"] {
        if got[k] != want[k] {
            e.push(format!("{name}: {k} {} vs {}", got[k], want[k]));
        }
    }
    // Support values first: they do not depend on facet merging.
    let (gs, ws) = (&got["support"]["values"], &want["support"]["values"]);
    for (i, (g, w)) in gs
        .as_array()
        .unwrap()
        .iter()
        .zip(ws.as_array().unwrap())
        .enumerate()
    {
        match (g.as_f64(), w.as_f64()) {
            (Some(g), Some(w)) if rel(g, w) <= 1e-6 => {}
            (None, None) => {}
            (g, w) => e.push(format!("{name}: support[{i}] {g:?} vs {w:?}")),
        }
    }
    let facets = |v: &Value| -> Vec<([f64; 3], f64)> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|f| (v3(&f["normal"]), f["offset"].as_f64().unwrap()))
            .collect()
    };
    let (gf, wf) = (facets(&got["facets"]), facets(&want["facets"]));
    for (n, b) in &wf {
        if !gf
            .iter()
            .any(|(m, c)| maxdiff(m, n) <= 1e-7 && rel(*c, *b) <= 1e-6)
        {
            e.push(format!("{name}: expected facet {n:?} {b} not found"));
        }
    }
    let verts = |v: &Value| -> Vec<[f64; 3]> { v.as_array().unwrap().iter().map(v3).collect() };
    let (gv, wv) = (verts(&got["vertices"]), verts(&want["vertices"]));
    for w in &wv {
        if !gv.iter().any(|g| maxdiff(g, w) <= 1e-6) {
            e.push(format!("{name}: expected vertex {w:?} not found"));
        }
    }
    for k in ["+x", "-x", "+y", "-y", "+z", "-z"] {
        match (got["ray_max"][k].as_f64(), want["ray_max"][k].as_f64()) {
            (Some(g), Some(w)) if rel(g, w) <= 1e-6 => {}
            (None, None) => {}
            (g, w) => e.push(format!("{name}: ray_max {k} {g:?} vs {w:?}")),
        }
    }
    match (&got["min_offset"], &want["min_offset"]) {
        (Value::Null, Value::Null) => {}
        (g, w) if !g.is_null() && !w.is_null() => {
            let (gv, wv) = (g["value"].as_f64().unwrap(), w["value"].as_f64().unwrap());
            if rel(gv, wv) > 1e-6 {
                e.push(format!("{name}: min_offset {gv} vs {wv}"));
            }
        }
        (g, w) => e.push(format!("{name}: min_offset {g} vs {w}")),
    }
    e
}

fn check_method(method: Method) {
    let mut errors = Vec::new();
    for p in util::case_paths() {
        let case = Case::load(&p).unwrap();
        let mut ws = Workspace::new(&case.model);
        let tol = Tolerances::default();
        let s = solver::solve(&case.model, &mut ws, &case.config, method, &tol).unwrap();
        if let Some(why) = &s.fallback {
            errors.push(format!("{}: {method:?} fell back: {why}", case.name));
        }
        let got = report::ffp_json(&s);
        errors.extend(compare_ffp(
            &case.name,
            &got,
            &case.expected.as_ref().unwrap()["ffp"],
        ));
    }
    assert!(
        errors.is_empty(),
        "{} mismatches:\n{}",
        errors.len(),
        errors.join("\n")
    );
}

#[test]
fn lifted_dd_reproduces_every_case() {
    check_method(Method::LiftedDd);
}

#[test]
fn lifted_projection_reproduces_every_case() {
    check_method(Method::Lifted);
}

#[test]
fn per_leg_reproduces_every_case() {
    check_method(Method::PerLeg);
}

#[test]
fn every_case_passes_the_independent_lp_check() {
    for p in util::case_paths() {
        let case = Case::load(&p).unwrap();
        let (s, ws) = util::solve(&case, Method::Lifted);
        let problem = solver::Problem::new(&case.model, &ws, &case.config);
        let v = solver::verify::verify(&problem, &s, 16);
        assert!(v.failures.is_empty(), "{}: {:?}", case.name, v.failures);
        assert!(v.supports >= 16 || s.status == ffp::solver::FfpStatus::Empty);
    }
}

#[test]
fn the_lp_check_catches_a_wrong_polytope() {
    // Scale the polytope by 1.05: its support values no longer match the LP's.
    let case = util::case("b01_nominal_LF");
    let (mut s, ws) = util::solve(&case, Method::Lifted);
    let scale = 1.05;
    let pts: Vec<Vec<f64>> = s
        .polytope
        .v
        .points()
        .map(|x| x.iter().map(|v| v * scale).collect())
        .collect();
    s.polytope.v = ffp::polytope::VRep::from_points(3, pts);
    let problem = solver::Problem::new(&case.model, &ws, &case.config);
    let v = solver::verify::verify(&problem, &s, 8);
    assert!(!v.failures.is_empty());
}

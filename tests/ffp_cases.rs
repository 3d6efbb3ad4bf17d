//! The reference cases' `expected.ffp` reproduced by every method: same
//! status and counts; support values (all 64), facet and equality offsets,
//! ray maxima and the smallest offset within 1e-9 relative (of max(1 N,
//! value)); normals (facets, equalities, the smallest offset's direction)
//! within 1e-9; vertices within 1e-9 N, 1e-8 N for the per-leg route (its
//! Minkowski-sum facets are planes through vertex differences, one rounding
//! step more). The reference's own LP cross-check agrees to ~1e-13; 1e-9
//! leaves room for the 12-D eliminations.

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

/// Tolerances of a comparison with the reference, relative to
/// max(1 N, value) unless named absolute.
#[derive(Debug, Clone, Copy)]
pub struct Tol {
    /// Support values, ray maxima, the smallest offset, facet and equality offsets.
    pub value: f64,
    /// Facet and equality normals (component-wise, absolute).
    pub normal: f64,
    /// Vertices (component-wise, N).
    pub vertex: f64,
}

/// Every difference between a computed `ffp` object and the expected one:
/// status, counts, the support values (one per direction, as many as the
/// reference has), facets and equalities (normal and offset, as sets),
/// vertices (as sets), ray maxima, and the smallest offset with its
/// direction.
pub fn compare_ffp(name: &str, got: &Value, want: &Value, tol: Tol) -> Vec<String> {
    let mut e = Vec::new();
    for k in ["status", "dim", "n_facets", "n_vertices", "zero_inside"] {
        if got[k] != want[k] {
            e.push(format!("{name}: {k} {} vs {}", got[k], want[k]));
        }
    }
    // Support values first: they do not depend on facet merging.
    let (gs, ws) = (&got["support"]["values"], &want["support"]["values"]);
    match (gs.as_array(), ws.as_array()) {
        (Some(gs), Some(ws)) => {
            if gs.len() != ws.len() {
                e.push(format!(
                    "{name}: {} support values vs {}",
                    gs.len(),
                    ws.len()
                ));
            }
            for (i, (g, w)) in gs.iter().zip(ws).enumerate() {
                match (g.as_f64(), w.as_f64()) {
                    (Some(g), Some(w)) if rel(g, w) <= tol.value => {}
                    (None, None) => {}
                    (g, w) => e.push(format!("{name}: support[{i}] {g:?} vs {w:?}")),
                }
            }
        }
        (None, None) => {}
        _ => e.push(format!("{name}: support {gs} vs {ws}")),
    }
    let rows = |v: &Value| -> Vec<([f64; 3], f64)> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .map(|f| (v3(&f["normal"]), f["offset"].as_f64().unwrap()))
                    .collect()
            })
            .unwrap_or_default()
    };
    for key in ["facets", "equalities"] {
        let (gf, wf) = (rows(&got[key]), rows(&want[key]));
        if gf.len() != wf.len() {
            e.push(format!("{name}: {} {key} vs {}", gf.len(), wf.len()));
        }
        for (n, b) in &wf {
            // An equality may be written with either sign.
            let found = gf.iter().any(|(m, c)| {
                (maxdiff(m, n) <= tol.normal && rel(*c, *b) <= tol.value)
                    || (key == "equalities"
                        && maxdiff(m, &[-n[0], -n[1], -n[2]]) <= tol.normal
                        && rel(-*c, *b) <= tol.value)
            });
            if !found {
                e.push(format!("{name}: expected {key} row {n:?} {b} not found"));
            }
        }
    }
    let verts = |v: &Value| -> Vec<[f64; 3]> { v.as_array().unwrap().iter().map(v3).collect() };
    let (gv, wv) = (verts(&got["vertices"]), verts(&want["vertices"]));
    for w in &wv {
        if !gv.iter().any(|g| maxdiff(g, w) <= tol.vertex) {
            e.push(format!("{name}: expected vertex {w:?} not found"));
        }
    }
    for k in ["+x", "-x", "+y", "-y", "+z", "-z"] {
        match (got["ray_max"][k].as_f64(), want["ray_max"][k].as_f64()) {
            (Some(g), Some(w)) if rel(g, w) <= tol.value => {}
            (None, None) => {}
            (g, w) => e.push(format!("{name}: ray_max {k} {g:?} vs {w:?}")),
        }
    }
    match (&got["min_offset"], &want["min_offset"]) {
        (Value::Null, Value::Null) => {}
        (g, w) if !g.is_null() && !w.is_null() => {
            let (gv, wv) = (g["value"].as_f64().unwrap(), w["value"].as_f64().unwrap());
            if rel(gv, wv) > tol.value {
                e.push(format!("{name}: min_offset {gv} vs {wv}"));
            }
            // Facets whose offsets tie the smallest (b28: two parallel
            // sides of a sliver, 2e-15 N apart) may each be the one named.
            let (gd, wd) = (v3(&g["direction"]), v3(&w["direction"]));
            let tied = rows(&want["facets"])
                .iter()
                .any(|(n, b)| rel(*b, wv) <= tol.value && maxdiff(n, &gd) <= tol.normal);
            if maxdiff(&gd, &wd) > tol.normal && !tied {
                e.push(format!("{name}: min_offset direction {gd:?} vs {wd:?}"));
            }
        }
        (g, w) => e.push(format!("{name}: min_offset {g} vs {w}")),
    }
    e
}

fn check_method(method: Method, want: Tol) {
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
            want,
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
    check_method(Method::LiftedDd, TIGHT);
}

#[test]
fn lifted_projection_reproduces_every_case() {
    check_method(Method::Lifted, TIGHT);
}

#[test]
fn per_leg_reproduces_every_case() {
    check_method(
        Method::PerLeg,
        Tol {
            vertex: 1e-8,
            ..TIGHT
        },
    );
}

#[test]
fn every_case_passes_the_independent_lp_check() {
    for p in util::case_paths() {
        let case = Case::load(&p).unwrap();
        let (s, ws) = util::solve(&case, Method::Lifted);
        let problem = solver::Problem::new(&case.model, &ws, &case.config);
        let v = solver::verify::against_lp(&problem, &s, 16);
        assert!(v.failures.is_empty(), "{}: {:?}", case.name, v.failures);
        assert!(v.supports >= 16 || s.status == ffp::solver::SolveStatus::Empty);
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
    let v = solver::verify::against_lp(&problem, &s, 8);
    assert!(!v.failures.is_empty());
}

/// The lifted routes' tolerances (see the module doc).
const TIGHT: Tol = Tol {
    value: 1e-9,
    normal: 1e-9,
    vertex: 1e-9,
};

/// Issue #16: the per-leg route checks its own result by an LP over the
/// lift: a polytope that lost a facet (as a missed Minkowski-sum facet
/// would make it) has a vertex that is no feasible force, and one facet
/// pushed out by 1 N has the wrong support value.
#[test]
fn the_per_leg_certificate_catches_a_lost_or_moved_facet() {
    let case = util::case("b01_nominal_LF");
    let (_, ws) = util::solve(&case, Method::PerLeg);
    let problem = solver::Problem::new(&case.model, &ws, &case.config);
    let tol = Tolerances::default();
    let p = solver::per_leg::solve_per_leg(&problem, &tol).unwrap();
    solver::per_leg::certify(&problem, &p).unwrap();
    let without = |drop: usize, push: f64| {
        let mut h = ffp::polytope::HRep::new(3);
        for (k, (a, b)) in p.h.rows().enumerate() {
            if k != drop {
                h.push(a, b);
            } else if push > 0.0 {
                h.push(a, b + push);
            }
        }
        ffp::polytope::convert::h_to_v(&h, &tol)
    };
    // A facet whose loss leaves a bounded polytope, and one facet moved.
    let lost = (0..p.n_facets())
        .find_map(|k| without(k, 0.0).ok())
        .expect("some facet can go");
    assert!(
        solver::per_leg::certify(&problem, &lost).is_err(),
        "lost facet"
    );
    let moved = without(0, 1.0).unwrap();
    assert!(
        solver::per_leg::certify(&problem, &moved).is_err(),
        "moved facet"
    );
}

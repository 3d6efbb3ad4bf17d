//! The reference cases of `tests/cases` (computed independently with
//! Pinocchio) reproduced: every `expected.model` number within 1e-9.

use ffp::{Case, Workspace, model_report, statics};
use serde_json::Value;

use crate::util;

/// Compare `got` with `want` leaf by leaf; the key sets must be equal.
fn compare(path: &str, got: &Value, want: &Value, tol: f64, errors: &mut Vec<String>) {
    match (got, want) {
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            if (g - w).abs() > tol {
                errors.push(format!(
                    "{path}: got {g}, want {w} (diff {:e})",
                    (g - w).abs()
                ));
            }
        }
        (Value::Array(g), Value::Array(w)) => {
            if g.len() != w.len() {
                errors.push(format!("{path}: length {} vs {}", g.len(), w.len()));
                return;
            }
            for (i, (a, b)) in g.iter().zip(w).enumerate() {
                compare(&format!("{path}[{i}]"), a, b, tol, errors);
            }
        }
        (Value::Object(g), Value::Object(w)) => {
            let mut gk: Vec<&String> = g.keys().collect();
            let mut wk: Vec<&String> = w.keys().collect();
            gk.sort();
            wk.sort();
            if gk != wk {
                errors.push(format!("{path}: keys {gk:?} vs {wk:?}"));
                return;
            }
            for (k, b) in w {
                compare(&format!("{path}.{k}"), &g[k], b, tol, errors);
            }
        }
        (g, w) if g == w => {}
        (g, w) => errors.push(format!("{path}: got {g}, want {w}")),
    }
}

fn model_of(case: &Case) -> Value {
    let mut ws = Workspace::new(&case.model);
    statics::evaluate(&case.model, &mut ws, &case.config);
    model_report::model_json(&case.model, &ws, &case.config)
}

#[test]
fn every_case_model_matches_reference() {
    let mut errors = Vec::new();
    for p in util::case_paths() {
        let case = Case::load(&p).unwrap();
        let want = &case.expected.as_ref().expect("expected")["model"];
        compare(&case.name, &model_of(&case), want, 1e-9, &mut errors);
    }
    assert!(
        errors.is_empty(),
        "{} mismatches:\n{}",
        errors.len(),
        errors.join("\n")
    );
}

#[test]
fn cli_model_json_equals_library_and_reference() {
    // One JSON line per case, in argument order, equal to expected.model.
    let paths = util::case_paths();
    let args: Vec<String> = std::iter::once("model".to_string())
        .chain(std::iter::once("--json".to_string()))
        .chain(paths.iter().map(|p| p.display().to_string()))
        .collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = util::ffp(&util::root(), &args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), paths.len());
    let mut errors = Vec::new();
    for (line, p) in lines.iter().zip(&paths) {
        let got: Value = serde_json::from_str(line).unwrap();
        let case = Case::load(p).unwrap();
        compare(
            &case.name,
            &got,
            &case.expected.as_ref().unwrap()["model"],
            1e-9,
            &mut errors,
        );
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

#[test]
fn anymal_masses_match_the_urdf_readme() {
    // Totals of every <mass> in the files (shared/data/robots/README.md).
    let b = util::case("b01_nominal_LF");
    assert!((b.model.total_mass() - 30.421396462).abs() < 1e-9);
    let c = util::case("c01_nominal_LF");
    assert!((c.model.total_mass() - 52.13485).abs() < 1e-9);
    assert_eq!(b.model.nq(), 12);
    assert_eq!(c.model.nq(), 12);
    // Mass-less links are reported, not hidden.
    assert!(b.model.massless_links().iter().any(|l| l == "LF_FOOT"));
    assert!(b.warnings.iter().any(|w| w.contains("carry no mass")));
}

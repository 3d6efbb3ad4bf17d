//! The feasible force polytope of one configuration.
//!
//! [`solve`] evaluates the model, builds the static [`Problem`] and computes
//! the FFP by the chosen [`Method`]; the outcome is a [`Solution`] with a
//! status (`ok`, `empty`, `degenerate`), never a crash. Named `solver`
//! rather than `ffp` so that paths read `ffp::solver::solve`.

pub mod certificate;
pub mod lifted;
pub mod limits;
pub mod per_leg;
pub mod problem;
pub mod project;
pub mod realtime;
pub mod report;
pub mod verify;
pub mod warm;

use nalgebra::Vector3;

pub use problem::Problem;
pub use realtime::{Capacity, Output, Solver};

use crate::config::Config;
use crate::kinematics::Workspace;
use crate::polytope::{Polytope, PolytopeError, Status};
use crate::robot::Model;
use crate::statics;
use crate::tolerance::Tolerances;

/// Most pyramid faces the cross-check methods ([`Method::LiftedDd`],
/// [`Method::PerLeg`]) take.
pub const CROSS_CHECK_MAX_FACES: usize = 16;

/// Why an FFP is empty when its stance legs cannot balance the robot.
pub const NO_BALANCE: &str =
    "no stance forces balance the robot within the torque limits and friction cones";

/// How to compute the FFP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The lift in `(f, lambda)` projected onto `f` by incremental
    /// projection (support queries on a warm-started simplex): the default.
    Lifted,
    /// The same lift projected by enumerating all its vertices (double
    /// description), then hulling their images: slower, independent.
    LiftedDd,
    /// The paper's route: per-leg force polytopes, their Minkowski sum in
    /// wrench space, its preimage (independent of the lift).
    PerLeg,
}

/// The three outcomes of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// A full-dimensional polytope.
    Ok,
    /// No feasible force: the robot cannot stand on the stance set, or a
    /// free leg cannot hold itself.
    Empty,
    /// Lower-dimensional (two stance legs, a pinched torque box): the
    /// polytope lies in the affine hull given by its equalities.
    Degenerate,
}

impl SolveStatus {
    /// The status of a solved polytope.
    pub fn of(p: &Polytope) -> SolveStatus {
        match p.status() {
            Status::Empty => SolveStatus::Empty,
            Status::Full => SolveStatus::Ok,
            Status::Flat(_) => SolveStatus::Degenerate,
        }
    }
}

/// The FFP of one configuration, with what a report needs beside it.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Ok, empty or degenerate.
    pub status: SolveStatus,
    /// The polytope (forces `f` the foot applies to the environment, N),
    /// near-coplanar facets merged as `docs/case-format.md` defines.
    pub polytope: Polytope,
    /// Why it is empty, when it is.
    pub reason: Option<String>,
    /// When it is empty by the default method's LP: the constraints that
    /// cannot hold together, checked (see [`certificate`]).
    pub certificate: Option<certificate::Certificate>,
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass, world (m).
    pub com: Vector3<f64>,
    /// Tolerances used.
    pub tol: Tolerances,
    /// Why the requested method's own checks failed, when its answer was
    /// recomputed by another (the projection redone by vertex enumeration):
    /// `None` when the requested method produced the answer. Reports show
    /// it, and the tests require it to be `None` on every input they solve.
    pub fallback: Option<String>,
}

impl Solution {
    /// Feasibility slack in newtons: `tol.feasibility` times the polytope's scale.
    pub fn slack(&self) -> f64 {
        self.tol.feasibility * self.polytope.scale()
    }
}

/// Solve for the FFP of `config`. `ws` must fit `model`.
pub fn solve(
    model: &Model,
    ws: &mut Workspace,
    config: &Config,
    method: Method,
    tol: &Tolerances,
) -> Result<Solution, PolytopeError> {
    statics::evaluate(model, ws, config);
    let problem = Problem::new(model, ws, config);
    solve_problem(&problem, method, tol, model)
}

/// Solve an already built problem.
pub fn solve_problem(
    problem: &Problem,
    method: Method,
    tol: &Tolerances,
    model: &Model,
) -> Result<Solution, PolytopeError> {
    tol.check().map_err(PolytopeError::InvalidTolerance)?;
    let done = |polytope: Polytope,
                reason: Option<String>,
                fallback: Option<String>,
                certificate: Option<certificate::Certificate>| {
        let status = SolveStatus::of(&polytope);
        let certificate = certificate.filter(|_| status == SolveStatus::Empty);
        let reason = reason.or_else(|| {
            (status == SolveStatus::Empty).then(|| match &certificate {
                Some(c) => format!(
                    "{NO_BALANCE}: these cannot hold together: {} ({})",
                    c.describe(model),
                    c.violation_words()
                ),
                None => NO_BALANCE.to_string(),
            })
        });
        Solution {
            status,
            polytope,
            reason,
            certificate,
            mass: problem.mass,
            com: problem.com,
            tol: *tol,
            fallback,
        }
    };
    if let Some(l) = problem.unsupported_free_leg {
        return Ok(done(
            Polytope::empty(3),
            Some(format!(
                "leg {} neither stands nor manipulates and cannot hold its own weight within its torque limits",
                model.legs()[l].name
            )),
            None,
            None,
        ));
    }
    // The cross-check routes enumerate every vertex of the lift (or every
    // face tuple of the sum): past 16 pyramid faces that takes seconds to
    // minutes (32 faces: 13 s and > 100 s on ANYmal B), where the default
    // route takes milliseconds.
    if method != Method::Lifted && problem.pyramid_faces > CROSS_CHECK_MAX_FACES {
        return Err(PolytopeError::TooLarge(format!(
            "{} pyramid faces: the {} method takes at most {CROSS_CHECK_MAX_FACES} (the default method takes up to {})",
            problem.pyramid_faces,
            if method == Method::PerLeg {
                "per-leg"
            } else {
                "lifted-dd"
            },
            crate::config::limits::MAX_PYRAMID_FACES
        )));
    }
    let (p, fallback, cert) = match method {
        Method::Lifted => {
            let mut p = Polytope::empty(3);
            let (fallback, cert) = project::with_thread_scratch(|s| {
                let fallback = lifted_into(problem, tol, s, &mut p, true)?;
                let (keys, violation) = s.empty_certificate();
                let cert = (fallback.is_none() && !keys.is_empty())
                    .then(|| certificate::Certificate::from_keys(problem, keys, violation))
                    .flatten();
                Ok::<_, PolytopeError>((fallback, cert))
            })?;
            (p, fallback, cert)
        }
        Method::LiftedDd => (lifted::solve_dd(problem, tol)?, None, None),
        Method::PerLeg => (per_leg::solve_per_leg(problem, tol)?, None, None),
    };
    Ok(done(p, None, fallback, cert))
}

/// The default method into `out` on the buffers `s`: the projection, and
/// when its result fails its checks, the polytope redone by vertex
/// enumeration (with its own checks and exact fallback; this allocates).
/// Returns why the projection was not used, if it was not. Both
/// [`solve`] and [`Solver`] take this path.
pub(crate) fn lifted_into(
    problem: &Problem,
    tol: &Tolerances,
    s: &mut project::Scratch,
    out: &mut Polytope,
    fallback: bool,
) -> Result<Option<String>, PolytopeError> {
    let projected = project::solve_projection_in(problem, tol, s, out);
    let feasible = s.found_feasible();
    fall_back(projected, problem, tol, feasible, out, fallback)
}

/// What [`lifted_into`] makes of the projection's outcome `projected`:
/// nothing to do, or (for numerical trouble, `fallback` on) the polytope
/// by vertex enumeration into `out` and the projection's trouble as the
/// reason; other errors pass. `feasible`: the projection's LPs found
/// feasible forces (see [`unless_contradicted`]). Apart from the
/// projection so that a unit test can feed it a failure: no input the
/// projection fails on is known any more (0 of 4 x 10^6 random ANYmal
/// configurations, BENCHMARKS.md, session 25).
fn fall_back(
    projected: Result<(), PolytopeError>,
    problem: &Problem,
    tol: &Tolerances,
    feasible: bool,
    out: &mut Polytope,
    fallback: bool,
) -> Result<Option<String>, PolytopeError> {
    match projected {
        Ok(()) => Ok(None),
        Err(PolytopeError::Numerical(why)) if fallback => {
            let p = unless_contradicted(lifted::solve_dd(problem, tol)?, feasible, &why)?;
            out.copy_from(&p);
            Ok(Some(why))
        }
        Err(e) => Err(e),
    }
}

/// The exact fallback's polytope `p`, unless it is empty where the
/// projection's LPs found feasible forces (`feasible`): a floating-point
/// "empty" that contradicts them is refused. A guard: it has been seen only
/// with tolerances that [`Tolerances::check`] refuses (feasibility 0, where
/// the enumeration's reduction of the equalities met rounding and called
/// the ANYmal lifts empty).
fn unless_contradicted(p: Polytope, feasible: bool, why: &str) -> Result<Polytope, PolytopeError> {
    if feasible && p.is_empty() {
        return Err(PolytopeError::Numerical(format!(
            "{why}; vertex enumeration then found no feasible force where the projection's \
             LPs found some"
        )));
    }
    Ok(p)
}

/// Whether two solutions describe the same polytope: the same status, and
/// support values within 1e-6 relative (of max(1 N, value)) on the
/// report's 64 directions. Where the facet or vertex counts differ, the
/// supports must also agree along every facet normal of either polytope,
/// all within 1e-7 of the scale (the result checks' feasibility slack): two
/// corners or facets closer than that may be resolved by one method and
/// merged by the other (6 of 2 x 10^6 random ANYmal configurations hold
/// such a cluster, BENCHMARKS.md, session 25), and are one corner of the
/// same polytope. `Err` says what differs.
pub fn agree(a: &Solution, b: &Solution) -> Result<(), String> {
    if a.status != b.status {
        return Err(format!("status {:?} vs {:?}", a.status, b.status));
    }
    let (p, q) = (&a.polytope, &b.polytope);
    if p.is_empty() || q.is_empty() {
        return if p.is_empty() == q.is_empty() {
            Ok(())
        } else {
            Err(format!("{} vertices vs {}", p.n_vertices(), q.n_vertices()))
        };
    }
    let counts = format!(
        "{} facets / {} vertices vs {} / {}",
        p.n_facets(),
        p.n_vertices(),
        q.n_facets(),
        q.n_vertices()
    );
    let same_counts = p.n_facets() == q.n_facets() && p.n_vertices() == q.n_vertices();
    let eps = 1e-7 * p.scale().max(q.scale());
    for u in report::fibonacci_directions() {
        let (x, y) = (p.support(&u), q.support(&u));
        let off = (x - y).abs();
        if off > 1e-6 * y.abs().max(1.0) || (!same_counts && off > eps) {
            let why = format!("support along {u:?}: {x} vs {y}");
            return Err(if same_counts {
                why
            } else {
                format!("{counts}, {why}")
            });
        }
    }
    if same_counts {
        return Ok(());
    }
    for (x, y) in [(p, q), (q, p)] {
        for (n, off) in x.h.rows() {
            let u = [n[0], n[1], n[2]];
            let s = y.support(&u);
            if (s - off).abs() > eps {
                return Err(format!("{counts}, facet {u:?}: {off} vs {s}"));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_fallback_that_contradicts_the_lps_is_refused() {
        let mut h = crate::polytope::HRep::new(3);
        for j in 0..3 {
            for sign in [1.0, -1.0] {
                let mut a = [0.0; 3];
                a[j] = sign;
                h.push(&a, 1.0);
            }
        }
        let cube = crate::polytope::convert::h_to_v(&h, &Tolerances::default()).unwrap();
        let e = unless_contradicted(Polytope::empty(3), true, "checks").unwrap_err();
        assert!(e.to_string().contains("found no feasible force"), "{e}");
        assert!(unless_contradicted(Polytope::empty(3), false, "checks").is_ok());
        let kept = unless_contradicted(cube.clone(), true, "checks").unwrap();
        assert_eq!(kept.n_vertices(), 8);
    }

    /// A projection that failed its checks: the polytope comes from vertex
    /// enumeration and the trouble is the reason; with the fallback off it
    /// is the error; other errors pass either way.
    #[test]
    fn a_failed_projection_falls_back_to_vertex_enumeration_or_is_refused() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/cases/b01_nominal_LF.json");
        let case = crate::Case::load(&path).unwrap();
        let mut ws = Workspace::new(&case.model);
        statics::evaluate(&case.model, &mut ws, &case.config);
        let problem = Problem::new(&case.model, &ws, &case.config);
        let tol = Tolerances::default();
        let want = lifted::solve_dd(&problem, &tol).unwrap();
        let trouble = || Err(PolytopeError::Numerical("injected".into()));
        let mut out = Polytope::empty(3);
        let why = fall_back(trouble(), &problem, &tol, true, &mut out, true).unwrap();
        assert_eq!(why.as_deref(), Some("injected"));
        assert_eq!(out.n_facets(), want.n_facets());
        assert_eq!(out.n_vertices(), want.n_vertices());
        assert!(out.n_facets() > 10);
        let mut out = Polytope::empty(3);
        let e = fall_back(trouble(), &problem, &tol, true, &mut out, false).unwrap_err();
        assert_eq!(e, PolytopeError::Numerical("injected".into()));
        let big = || Err(PolytopeError::TooLarge("rows".into()));
        for on in [true, false] {
            let e = fall_back(big(), &problem, &tol, true, &mut out, on).unwrap_err();
            assert!(matches!(e, PolytopeError::TooLarge(_)));
        }
        assert_eq!(
            fall_back(Ok(()), &problem, &tol, true, &mut out, true).unwrap(),
            None
        );
    }
}

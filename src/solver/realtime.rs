//! The FFP inside a control loop: [`Solver`] owns every buffer a solve
//! needs, sized once by [`Capacity`], and writes into a caller-owned
//! [`Output`]. After construction a solve of a full-dimensional FFP with
//! three stance feet makes no heap allocation (the counting-allocator test
//! covers 10^5 random configurations, near-coplanar facets merged or not);
//! the rare paths that still allocate say so in the output
//! ([`Output::fallback`], which [`Solver::set_exact_fallback`] turns off)
//! or are named where they are (other stance sets than three feet spanning
//! a triangle, flat FFPs, error messages).
//!
//! The same code as [`super::solve`]: both go through the crate's `lifted_into`,
//! so the CLI, the sweep and this object give the same polytope.
//!
//! Bounded work: the projection makes at most 20 000 LP solves (then it
//! refuses with a numerical error), each LP at most `50 (k + m) + 100` pivots
//! ([`crate::polytope::lp::Simplex`]), the mesh at most one insertion per
//! solve; on ANYmal about one LP per vertex, three pivots each.

use nalgebra::Vector3;

use super::problem::Problem;
use super::project::Scratch;
use super::{SolveStatus, lifted_into};
use crate::config::Config;
use crate::kinematics::Workspace;
use crate::polytope::{Polytope, PolytopeError};
use crate::robot::Model;
use crate::statics;
use crate::tolerance::Tolerances;

/// The sizes a [`Solver`] allocates for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capacity {
    /// Most vertices of an FFP (ANYmal: 20-60).
    pub vertices: usize,
    /// Most facets of an FFP (ANYmal: 12-40).
    pub facets: usize,
    /// Most rows of the lift's LP: `6 + extra + 3 (6 + pyramid faces)`
    /// for three stance feet (ANYmal with 8 faces: 48).
    pub lp_rows: usize,
}

impl Default for Capacity {
    /// Four times the largest FFP seen on ANYmal, pyramids up to 16 faces.
    fn default() -> Self {
        Capacity {
            vertices: 256,
            facets: 256,
            lp_rows: 6 + 16 + 3 * (6 + 16),
        }
    }
}

/// What a [`Solver::solve`] concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// A full-dimensional FFP in [`Output::polytope`].
    Ok,
    /// No feasible force ([`Output::empty_reason`] says why).
    Empty,
    /// A flat FFP (its equalities in the polytope's H-representation).
    Degenerate,
    /// The problem or its FFP is larger than the solver's [`Capacity`]:
    /// nothing trustworthy in the output.
    Overflow,
    /// The configuration does not fit the model, or the solve's checks
    /// failed and so did the fallback: [`Solver::error`] says why. Nothing
    /// trustworthy in the output.
    Failed,
}

/// Why an FFP is empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EmptyReason {
    /// No stance forces balance the robot within the torque limits and
    /// friction cones.
    NoBalance,
    /// This leg (model index) neither stands nor manipulates and cannot
    /// hold its own weight within its torque limits.
    FreeLegCannotHold(usize),
}

/// A solve's result, owned by the caller and reused from cycle to cycle.
#[derive(Debug, Clone)]
pub struct Output {
    /// The status of the last solve.
    pub status: Status,
    /// The FFP (forces the foot applies, N), near-coplanar facets merged;
    /// meaningful for [`Status::Ok`] and [`Status::Degenerate`].
    pub polytope: Polytope,
    /// Why it is empty, for [`Status::Empty`].
    pub empty_reason: Option<EmptyReason>,
    /// Whether the projection's checks failed and the polytope was
    /// recomputed by vertex enumeration (which allocates).
    pub fallback: bool,
    /// Whether near-coplanar facets were merged (about one solve in 10^5
    /// on random ANYmal configurations).
    pub merged: bool,
    /// Whether the polytope came from the previous solve's structure (a
    /// warm start, [`Solver::set_warm_start`]) rather than a projection.
    pub warm: bool,
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass, world (m).
    pub com: Vector3<f64>,
}

impl Output {
    /// An output with room for `capacity`'s polytope.
    pub fn new(capacity: &Capacity) -> Output {
        Output {
            status: Status::Failed,
            polytope: Polytope::with_capacity(3, capacity.vertices, capacity.facets, 8),
            empty_reason: None,
            fallback: false,
            merged: false,
            warm: false,
            mass: 0.0,
            com: Vector3::zeros(),
        }
    }
}

/// The real-time FFP solver of one robot model.
pub struct Solver {
    model: Model,
    ws: Workspace,
    problem: Problem,
    scratch: Box<Scratch>,
    tol: Tolerances,
    /// `tol.check()`'s verdict, made once (every solve refuses with it).
    tol_invalid: Option<String>,
    capacity: Capacity,
    error: Option<PolytopeError>,
    fallback: Option<String>,
    exact_fallback: bool,
    /// The legs and pyramid of the last solve (a warm start needs the
    /// same): manipulating leg, pyramid faces, then the stance legs.
    last_legs: Vec<usize>,
}

impl Solver {
    /// A solver for `model` with the default tolerances, every buffer
    /// allocated for `capacity`.
    pub fn new(model: &Model, capacity: Capacity) -> Solver {
        Solver::with_tolerances(model, capacity, Tolerances::default())
    }

    /// [`Solver::new`] with other tolerances.
    pub fn with_tolerances(model: &Model, capacity: Capacity, tol: Tolerances) -> Solver {
        let mut problem = Problem::default();
        problem.stance.reserve(model.legs().len());
        problem.extra.reserve(16);
        let mut scratch = Box::<Scratch>::default();
        scratch.reserve(capacity.lp_rows, capacity.vertices, capacity.facets);
        Solver {
            model: model.clone(),
            ws: Workspace::new(model),
            problem,
            scratch,
            tol,
            tol_invalid: tol.check().err(),
            capacity,
            error: None,
            fallback: None,
            exact_fallback: true,
            last_legs: Vec::with_capacity(model.legs().len() + 2),
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The capacity the solver was made for.
    pub fn capacity(&self) -> &Capacity {
        &self.capacity
    }

    /// Why the last solve returned [`Status::Failed`] or
    /// [`Status::Overflow`] (`None` after a solve that did not).
    pub fn error(&self) -> Option<&PolytopeError> {
        self.error.as_ref()
    }

    /// Whether a projection that fails its checks is redone by vertex
    /// enumeration (the default: every answer the free solve gives), or
    /// refused at once as [`Status::Failed`]. The redo takes milliseconds
    /// and allocates; about 6 configurations in 10^5 need it (BENCHMARKS.md).
    /// A controller that keeps its last polytope on a refusal bounds its
    /// worst case by turning it off.
    pub fn set_exact_fallback(&mut self, on: bool) {
        self.exact_fallback = on;
    }

    /// Whether a solve starts from the previous solve's structure (off by
    /// default): when the configuration moved a little, the same FFP
    /// vertices (the same LP bases, repaired by a few dual simplex pivots
    /// where a degenerate vertex split) and facets, confirmed on the new
    /// rows by the LP's own feasibility and optimality tests, without a
    /// projection ([`crate::solver::warm`]); otherwise, or when anything
    /// fails a test, the cold solve. The polytope is the cold solve's
    /// within its tolerances (not to the bit); its facets keep the
    /// previous solve's order. Off, every solve is cold and gives exactly
    /// the free solve's polytope, in its order.
    ///
    /// Worth it for small steps: on ANYmal B, 0.1 mm / 0.001 rad steps
    /// are about 85% warm and three times faster (median 33 us against
    /// 96 us); at 1 mm / 0.01 rad half the steps change the FFP's
    /// structure, and the failed attempts make the median slower than
    /// cold (figures in BENCHMARKS.md, `ffp bench --walk`).
    pub fn set_warm_start(&mut self, on: bool) {
        self.scratch.set_warm_start(on);
    }

    /// Why the last solve tried a warm start and solved cold instead
    /// (`None` after a warm solve or one that did not try).
    pub fn warm_miss(&self) -> Option<super::warm::Miss> {
        self.scratch.warm_miss()
    }

    /// When the last solve was [`Status::Empty`] for [`EmptyReason::NoBalance`]
    /// by the projection's LP: the rows of its checked Farkas certificate
    /// as LP row keys with weights (see
    /// [`super::project::Scratch::empty_certificate`]); allocation-free.
    /// Empty otherwise.
    pub fn empty_certificate_keys(&self) -> (&[(u32, f64)], f64) {
        self.scratch.empty_certificate()
    }

    /// [`Solver::empty_certificate_keys`] named by leg and constraint (this
    /// allocates: for reports, not the control loop).
    pub fn empty_certificate(&self) -> Option<super::certificate::Certificate> {
        let (keys, violation) = self.scratch.empty_certificate();
        if keys.is_empty() {
            return None;
        }
        super::certificate::Certificate::from_keys(&self.problem, keys, violation)
    }

    /// [`Solver::empty_certificate`] in words, without allocating (see
    /// [`super::certificate::KeysInWords`]); `None` when there is none.
    pub fn empty_certificate_words(&self) -> Option<super::certificate::KeysInWords<'_>> {
        let (keys, violation) = self.scratch.empty_certificate();
        (!keys.is_empty()).then_some(super::certificate::KeysInWords {
            problem: &self.problem,
            model: &self.model,
            keys,
            violation,
        })
    }

    /// Why the last solve's projection failed its checks, when
    /// [`Output::fallback`] is set.
    pub fn fallback_reason(&self) -> Option<&str> {
        self.fallback.as_deref()
    }

    /// The FFP of `config` into `out`. Never panics on a configuration
    /// that fits the model; one that does not is [`Status::Failed`].
    pub fn solve(&mut self, config: &Config, out: &mut Output) -> Status {
        self.error = None;
        self.fallback = None;
        out.empty_reason = None;
        out.fallback = false;
        out.merged = false;
        out.warm = false;
        out.status = self.solve_into(config, out);
        if out.status != Status::Ok {
            self.scratch.forget_warm();
        }
        out.status
    }

    /// Whether `config` has the legs and pyramid of the last solve; then
    /// remembers them.
    fn same_legs(&mut self, config: &Config) -> bool {
        let legs = [config.manip_leg, config.pyramid_faces]
            .into_iter()
            .chain(config.stance_legs.iter().copied());
        let same = legs.clone().eq(self.last_legs.iter().copied());
        if !same {
            self.last_legs.clear();
            self.last_legs.extend(legs);
        }
        same
    }

    fn solve_into(&mut self, config: &Config, out: &mut Output) -> Status {
        if let Some(why) = &self.tol_invalid {
            self.error = Some(PolytopeError::InvalidTolerance(why.clone()));
            return Status::Failed;
        }
        if let Err(why) = fits(&self.model, config) {
            self.error = Some(PolytopeError::Numerical(why));
            return Status::Failed;
        }
        let rows = 6
            + config.extra_force_halfspaces.len()
            + config.stance_legs.len() * (6 + config.pyramid_faces);
        if rows > self.capacity.lp_rows || config.extra_force_halfspaces.len() > 16 {
            self.error = Some(PolytopeError::TooLarge(format!(
                "{rows} LP rows, the solver's capacity is {}",
                self.capacity.lp_rows
            )));
            return Status::Overflow;
        }
        if !self.same_legs(config) {
            self.scratch.forget_warm();
        }
        statics::evaluate(&self.model, &mut self.ws, config);
        self.problem.update(&self.model, &self.ws, config);
        out.mass = self.problem.mass;
        out.com = self.problem.com;
        if let Some(l) = self.problem.unsupported_free_leg {
            out.polytope.reset_empty(3);
            out.empty_reason = Some(EmptyReason::FreeLegCannotHold(l));
            return Status::Empty;
        }
        match lifted_into(
            &self.problem,
            &self.tol,
            &mut self.scratch,
            &mut out.polytope,
            self.exact_fallback,
        ) {
            Ok(fallback) => {
                out.fallback = fallback.is_some();
                out.merged = self.scratch.merged();
                out.warm = self.scratch.warm_used();
                self.fallback = fallback;
            }
            Err(e) => {
                self.error = Some(e);
                return Status::Failed;
            }
        }
        let p = &out.polytope;
        if p.n_vertices() > self.capacity.vertices || p.n_facets() > self.capacity.facets {
            self.error = Some(PolytopeError::TooLarge(format!(
                "{} vertices and {} facets, the solver's capacity is {} and {}",
                p.n_vertices(),
                p.n_facets(),
                self.capacity.vertices,
                self.capacity.facets
            )));
            return Status::Overflow;
        }
        match SolveStatus::of(p) {
            SolveStatus::Ok => Status::Ok,
            SolveStatus::Degenerate => Status::Degenerate,
            SolveStatus::Empty => {
                out.empty_reason = Some(EmptyReason::NoBalance);
                Status::Empty
            }
        }
    }
}

/// Whether `config`'s lists fit `model` (the solve indexes them by joint
/// and leg); the message names the first that does not.
fn fits(model: &Model, config: &Config) -> Result<(), String> {
    let (nq, nl) = (model.nq(), model.legs().len());
    let lens = [
        ("q", config.q.len(), nq),
        ("torque_limits", config.torque_limits.len(), nq),
        ("mu", config.mu.len(), nl),
        ("contact_normals", config.contact_normals.len(), nl),
    ];
    for (name, len, want) in lens {
        if len != want {
            return Err(format!("config.{name} has {len} entries, the model {want}"));
        }
    }
    if config.manip_leg >= nl || config.stance_legs.iter().any(|&l| l >= nl) {
        return Err(format!("config names a leg past the model's {nl}"));
    }
    Ok(())
}

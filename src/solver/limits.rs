//! What caps the force along a direction: the binding constraints of the
//! support LP, named by leg, joint and friction face.
//!
//! A facet `a . f <= b` of the FFP is the optimum of `max a . f` over the
//! lift. LP duality names its cause exactly: the optimum's multipliers are
//! non-negative weights on a few rows whose weighted sum reads
//! `a . f <= b`. Those are the limits a force along `a` meets (a foot that
//! slips, a joint at its torque limit, several faces of one foot's pyramid
//! holding its force down to zero: it unloads). Relaxing limits one at a time
//! (as `teleop::cause` does) guesses at this with several solves; the
//! multipliers give it from one.

use serde::Serialize;

use super::certificate::{self, Conflict, Constraint};
use super::problem::{ForceRows, Problem};
use crate::polytope::lp::{LpError, Simplex};
use crate::polytope::{PolytopeError, reduce};
use crate::robot::Model;
use crate::tolerance::Tolerances;

/// The limits along one direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Limits {
    /// `max a . f` over the FFP (N).
    pub support: f64,
    /// The binding rows, weights (the multipliers scaled to sum 1) largest
    /// first. One friction face of a foot is a slip in that face's
    /// direction; several faces of one foot together bound its force
    /// between them, down to its normal force (the foot unloads and the
    /// robot tips) when they surround the normal.
    pub rows: Vec<Conflict>,
    /// What the rows mean for the robot, the leg with the largest total
    /// weight first ([`effects`]).
    pub effects: Vec<Effect>,
}

impl Limits {
    /// The limits in words by leg ("stance leg RH: friction pyramid faces
    /// 0, 1; manipulating leg LF: LF_KFE upper torque limit").
    pub fn describe(&self, model: &Model) -> String {
        certificate::describe_by_leg(&self.rows, model).join("; ")
    }

    /// What a force along the direction does at the FFP's boundary, in
    /// words, feet of one kind together ("the LH and RH feet would slip,
    /// LF_KFE would reach its upper torque limit").
    pub fn effect_words(&self, model: &Model) -> String {
        let name = |l: usize| model.leg_name(l).unwrap_or("?");
        let feet = |slips: bool| -> Vec<&str> {
            self.effects
                .iter()
                .filter_map(|e| match *e {
                    Effect::Slips { leg } if slips => Some(name(leg)),
                    Effect::Unloads { leg } if !slips => Some(name(leg)),
                    _ => None,
                })
                .collect()
        };
        let group = |legs: Vec<&str>, verb: &str| match legs.as_slice() {
            [one] => format!("the {one} foot would {verb}"),
            [rest @ .., last] => format!("the {} and {last} feet would {verb}", rest.join(", ")),
            [] => String::new(),
        };
        let mut parts = Vec::new();
        let (mut slipped, mut unloaded) = (false, false);
        for e in &self.effects {
            match e {
                Effect::Slips { .. } if !slipped => {
                    slipped = true;
                    parts.push(group(feet(true), "slip"));
                }
                Effect::Unloads { .. } if !unloaded => {
                    unloaded = true;
                    parts.push(group(feet(false), "unload (lift: the robot tips)"));
                }
                Effect::Slips { .. } | Effect::Unloads { .. } => {}
                e => parts.push(e.words(model)),
            }
        }
        parts.join(", ")
    }
}

/// What binding limits do to the robot: the physical reading of
/// [`Limits::rows`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "effect", rename_all = "snake_case")]
pub enum Effect {
    /// A stance foot slips: one face of its friction pyramid binds, or two
    /// adjacent ones (its force on the pyramid's edge between them).
    Slips {
        /// Model leg index.
        leg: usize,
    },
    /// A stance foot unloads, so the robot tips about the others: its
    /// contact row binds, or friction faces that only the pyramid's apex
    /// lies on together (two faces not adjacent, or three or more): its
    /// force is held at zero.
    Unloads {
        /// Model leg index.
        leg: usize,
    },
    /// A joint reaches a torque limit.
    Torque {
        /// Model leg index.
        leg: usize,
        /// The joint's place in its leg, 0-2 from the base outwards.
        joint: usize,
        /// The upper limit (else the lower).
        upper: bool,
    },
    /// The configuration's extra force half-space `index` binds.
    Halfspace {
        /// Index among the configuration's extra half-spaces.
        index: usize,
    },
}

impl Effect {
    /// In words: "the RH foot would slip", "the RH foot would unload (lift:
    /// the robot tips)", "LF_KFE would reach its upper torque limit", "the
    /// force would leave extra force half-space 0".
    pub fn words(&self, model: &Model) -> String {
        let leg = |l: usize| model.leg_name(l).unwrap_or("?");
        match *self {
            Effect::Slips { leg: l } => format!("the {} foot would slip", leg(l)),
            Effect::Unloads { leg: l } => {
                format!("the {} foot would unload (lift: the robot tips)", leg(l))
            }
            Effect::Torque {
                leg: l,
                joint,
                upper,
            } => {
                let name = model.leg_joint_name(l, joint).unwrap_or("?");
                let side = if upper { "upper" } else { "lower" };
                format!("{name} would reach its {side} torque limit")
            }
            Effect::Halfspace { index } => {
                format!("the force would leave extra force half-space {index}")
            }
        }
    }

    /// The leg it happens at (`None` for an extra half-space).
    pub fn leg(&self) -> Option<usize> {
        match *self {
            Effect::Slips { leg } | Effect::Unloads { leg } | Effect::Torque { leg, .. } => {
                Some(leg)
            }
            Effect::Halfspace { .. } => None,
        }
    }
}

/// The weight below which a binding row is read as rounding, not physics
/// ([`effects`]): the simplex leaves multipliers of 1e-11 on rows that are
/// active at its vertex but not at every optimum (measured on the nominal
/// ANYmal C stance, where such a row made a loaded foot read as unloading).
pub const EFFECT_WEIGHT: f64 = 1e-6;

/// The effects of binding `rows` (positive weights, so every one is active
/// at every optimum; those below [`EFFECT_WEIGHT`] are left out) on
/// pyramids of `faces` faces, the leg with the largest total weight first. Two faces of a pyramid hold a force together on
/// their common edge when they are adjacent (the foot slides along it),
/// and only at the apex otherwise: there the foot carries nothing.
pub fn effects(rows: &[Conflict], faces: usize) -> Vec<Effect> {
    let rows = || rows.iter().filter(|c| c.weight >= EFFECT_WEIGHT);
    let mut out = Vec::new();
    for (leg, stance) in certificate::legs_by_weight(rows()) {
        let mine = || rows().filter(|c| c.leg == leg && c.stance == stance);
        let mut on: Vec<usize> = mine()
            .filter_map(|c| match c.constraint {
                Constraint::FrictionFace { face } => Some(face),
                _ => None,
            })
            .collect();
        on.sort_unstable();
        on.dedup();
        let adjacent =
            |a: usize, b: usize| faces > 0 && ((a + 1) % faces == b || (b + 1) % faces == a);
        let unilateral = mine().any(|c| c.constraint == Constraint::Unilateral);
        let apex = match on.as_slice() {
            [] | [_] => false,
            [a, b] => !adjacent(*a, *b),
            _ => true,
        };
        if unilateral || apex {
            out.push(Effect::Unloads { leg });
        } else if !on.is_empty() {
            out.push(Effect::Slips { leg });
        }
        for c in mine() {
            match c.constraint {
                Constraint::TorqueUpper { joint } => out.push(Effect::Torque {
                    leg,
                    joint,
                    upper: true,
                }),
                Constraint::TorqueLower { joint } => out.push(Effect::Torque {
                    leg,
                    joint,
                    upper: false,
                }),
                Constraint::ForceHalfspace { index } => out.push(Effect::Halfspace { index }),
                Constraint::FrictionFace { .. } | Constraint::Unilateral => {}
            }
        }
    }
    out
}

/// The lift's rows in LP coordinates `z`, with keys and the map
/// `f = fmap z + f0`.
struct Rows {
    k: usize,
    normals: Vec<f64>,
    offsets: Vec<f64>,
    keys: Vec<u32>,
    fmap: Vec<f64>,
    f0: [f64; 3],
}

fn rows(problem: &Problem, tol: &Tolerances) -> Result<Option<Rows>, PolytopeError> {
    let (mut normals, mut offsets, mut keys, mut fmap) =
        (Vec::new(), Vec::new(), Vec::new(), [0.0; 18]);
    match problem.force_coordinate_rows_keyed(
        &mut normals,
        &mut offsets,
        &mut fmap,
        tol.feasibility,
        &mut keys,
    ) {
        ForceRows::Written => {
            return Ok(Some(Rows {
                k: 6,
                normals,
                offsets,
                keys,
                fmap: fmap.to_vec(),
                f0: [0.0; 3],
            }));
        }
        ForceRows::Empty { .. } => return Ok(None),
        ForceRows::NotServed => {}
    }
    let h = problem.lifted_hrep_pruned();
    let Some(red) = reduce::reduce(&h, tol)? else {
        return Ok(None);
    };
    let k = red.basis.ncols();
    let lifted = problem.lifted_pruned_keys();
    Ok(Some(Rows {
        k,
        keys: red.source.iter().map(|&i| lifted[i]).collect(),
        fmap: (0..3)
            .flat_map(|r| (0..k).map(move |j| (r, j)))
            .map(|(r, j)| red.basis[(r, j)])
            .collect(),
        f0: [red.x0[0], red.x0[1], red.x0[2]],
        normals: red.normals,
        offsets: red.offsets,
    }))
}

/// [`limits_along`] for a configuration of `model`: its statics evaluated
/// and its problem built here (for a caller with no solve at hand).
pub fn limits_of(
    model: &Model,
    config: &crate::config::Config,
    a: &[f64; 3],
    tol: &Tolerances,
) -> Result<Limits, PolytopeError> {
    let mut ws = crate::kinematics::Workspace::new(model);
    crate::statics::evaluate(model, &mut ws, config);
    limits_along(&Problem::new(model, &ws, config), a, tol)
}

/// The limits that cap the force along unit `a`: the support LP's binding
/// rows. Checked: the multipliers must be non-negative and their weighted
/// offsets must give the optimum (duality) within `feasibility` of the
/// scale; else an error. Errors too for an empty FFP, a flat one without
/// room along `a`, or an LP that fails.
pub fn limits_along(
    problem: &Problem,
    a: &[f64; 3],
    tol: &Tolerances,
) -> Result<Limits, PolytopeError> {
    let numerical = |why: String| PolytopeError::Numerical(format!("limits along {a:?}: {why}"));
    let Some(r) = rows(problem, tol)? else {
        return Err(numerical("the FFP is empty".into()));
    };
    let (k, m) = (r.k, r.offsets.len());
    if k == 0 || m == 0 {
        return Err(numerical("the lift has no free direction".into()));
    }
    let scale = r.offsets.iter().fold(1.0f64, |x, v| x.max(v.abs()));
    let mut lp = Simplex::new(tol);
    lp.start(k, &r.normals, &r.offsets, 1e4 * scale)
        .map_err(|e| match e {
            LpError::Infeasible => numerical("the FFP is empty".into()),
            e => numerical(format!("the LP's start: {e:?}")),
        })?;
    let c: Vec<f64> = (0..k)
        .map(|j| (0..3).map(|row| a[row] * r.fmap[row * k + j]).sum())
        .collect();
    let value = lp
        .maximize(&c)
        .map_err(|e| numerical(format!("the support LP: {e:?}")))?;
    let support = value + a[0] * r.f0[0] + a[1] * r.f0[1] + a[2] * r.f0[2];
    let mut y = Vec::new();
    lp.multipliers(&c, &mut y);
    let ymax = y.iter().fold(0.0f64, |x, &v| x.max(v.abs()));
    if y.iter().any(|&v| v < -1e-9 * ymax) {
        return Err(numerical(format!(
            "negative multipliers at the optimum: {y:?}"
        )));
    }
    // Duality: sum y_i b_i = c . z* at the optimum.
    let basis = lp.basis().to_vec();
    let dual: f64 = basis.iter().zip(&y).map(|(&i, &w)| w * r.offsets[i]).sum();
    let size: f64 = basis
        .iter()
        .zip(&y)
        .map(|(&i, &w)| (w * r.offsets[i]).abs())
        .sum::<f64>()
        .max(value.abs())
        .max(1.0);
    if (dual - value).abs() > tol.feasibility * size {
        return Err(numerical(format!(
            "the multipliers give {dual}, the optimum is {value}"
        )));
    }
    let total: f64 = y.iter().filter(|&&w| w > 1e-12 * ymax).sum();
    let rows = certificate::named_rows(
        problem,
        basis
            .iter()
            .zip(&y)
            .filter(|&(_, &w)| w > 1e-12 * ymax)
            .map(|(&i, &w)| (r.keys[i], w / total)),
    )
    .ok_or_else(|| numerical("a binding row names no constraint of the problem".into()))?;
    let effects = effects(&rows, problem.pyramid_faces);
    Ok(Limits {
        support,
        rows,
        effects,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(leg: usize, stance: bool, constraint: Constraint, weight: f64) -> Conflict {
        Conflict {
            leg,
            stance,
            constraint,
            weight,
        }
    }

    fn face(leg: usize, face: usize, weight: f64) -> Conflict {
        row(leg, true, Constraint::FrictionFace { face }, weight)
    }

    #[test]
    fn one_face_or_an_edge_slips_and_faces_meeting_only_at_the_apex_unload() {
        // One face, and the two faces on either side of face 0's wrap.
        assert_eq!(effects(&[face(3, 2, 1.0)], 8), [Effect::Slips { leg: 3 }]);
        assert_eq!(
            effects(&[face(3, 7, 0.6), face(3, 0, 0.4)], 8),
            [Effect::Slips { leg: 3 }]
        );
        // Faces 0 and 2 share only the apex; so do any three.
        assert_eq!(
            effects(&[face(3, 0, 0.5), face(3, 2, 0.5)], 8),
            [Effect::Unloads { leg: 3 }]
        );
        assert_eq!(
            effects(&[face(3, 0, 0.3), face(3, 1, 0.3), face(3, 2, 0.4)], 8),
            [Effect::Unloads { leg: 3 }]
        );
        // On a 3-face pyramid every pair is adjacent: two faces slip.
        assert_eq!(
            effects(&[face(1, 0, 0.5), face(1, 2, 0.5)], 3),
            [Effect::Slips { leg: 1 }]
        );
        assert_eq!(
            effects(&[row(1, true, Constraint::Unilateral, 1.0)], 8),
            [Effect::Unloads { leg: 1 }]
        );
    }

    #[test]
    fn torques_and_legs_come_heaviest_leg_first() {
        let rows = [
            row(0, false, Constraint::TorqueUpper { joint: 2 }, 0.2),
            face(3, 4, 0.5),
            row(2, true, Constraint::TorqueLower { joint: 1 }, 0.3),
        ];
        assert_eq!(
            effects(&rows, 8),
            [
                Effect::Slips { leg: 3 },
                Effect::Torque {
                    leg: 2,
                    joint: 1,
                    upper: false
                },
                Effect::Torque {
                    leg: 0,
                    joint: 2,
                    upper: true
                },
            ]
        );
        assert_eq!(effects(&[], 8), []);
    }
}

//! Why an FFP is empty, in the robot's terms: the constraints of the
//! projection's Farkas certificate, by leg, joint and friction face.
//!
//! When no stance forces balance the robot, the simplex's phase 1 proves it
//! by a certificate (`polytope::lp`): non-negative weights on a few rows
//! of the lift whose weighted sum reads `0 <= negative`, checked in floating
//! point with its rounding bounded. Those rows cannot hold together: they
//! are the reason, and a user wants them named ("RF's KFE torque upper
//! limit and LH's friction face 2"), not counted.

use std::fmt;

use serde::Serialize;

use super::problem::Problem;
use crate::polytope::HRep;
use crate::robot::Model;

/// One constraint of the lift, named by what it limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Constraint {
    /// A joint's upper torque limit.
    TorqueUpper {
        /// The joint's place in its leg, 0-2 from the base outwards (see
        /// [`crate::robot::Leg::joints`]).
        joint: usize,
    },
    /// A joint's lower torque limit.
    TorqueLower {
        /// The joint's place in its leg, 0-2 from the base outwards.
        joint: usize,
    },
    /// Face `face` of a stance foot's friction pyramid: the limit on
    /// sliding towards the angle `2 pi face / m` about the contact normal
    /// from the contact frame's first tangent (world x on the ground plane;
    /// `docs/ffp-model.md`).
    FrictionFace {
        /// Face index, 0 to m - 1.
        face: usize,
    },
    /// A stance foot's unilaterality (it can push, not pull).
    Unilateral,
    /// The configuration's extra force half-space `index`.
    ForceHalfspace {
        /// Index among the configuration's extra half-spaces.
        index: usize,
    },
}

/// A constraint of the certificate with the leg it belongs to and its
/// weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Conflict {
    /// Model leg index.
    pub leg: usize,
    /// Whether the leg stands (else it is the manipulating leg).
    pub stance: bool,
    /// What the row limits.
    pub constraint: Constraint,
    /// The row's weight in the certificate (the weights sum to 1): how much
    /// the contradiction leans on it.
    pub weight: f64,
}

/// An empty FFP's certificate: constraints that no stance forces satisfy
/// together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certificate {
    /// Every choice of forces on the feet that balances the robot (within
    /// the LP's search radius) lies at least this far outside one of the
    /// rows, measured in the stacked forces `(f, lambda_1, ...)` (N): the
    /// LP's rows are unit-normal in coordinates where that is the
    /// Euclidean distance. For a single row that no force moves, its own
    /// violation in its unit ([`super::problem::ForceRows::Empty`]).
    pub violation: f64,
    /// The constraints, largest weight first.
    pub rows: Vec<Conflict>,
}

impl Certificate {
    /// The certificate of LP rows with keys (see
    /// [`Problem::force_coordinate_rows_keyed`]) and weights, or `None`
    /// when a key names no row of `problem`.
    pub fn from_keys(problem: &Problem, keys: &[(u32, f64)], violation: f64) -> Option<Self> {
        let rows = named_rows(problem, keys.iter().copied())?;
        Some(Certificate { violation, rows })
    }

    /// The certificate's constraints alone, as rows of the lift in
    /// `x = (f, lambda_1, ...)` ([`Problem::lifted_hrep`]'s coordinates and
    /// row forms) with its six balance equalities: a set the certificate
    /// says is empty, for an independent check (exact enumeration, another
    /// LP). A few rows need not span the lift: an enumeration needs a box
    /// around them. `None` when a constraint names no row of `problem`.
    pub fn subsystem(&self, problem: &Problem) -> Option<HRep> {
        subsystem(&self.rows, problem)
    }

    /// The constraints in words, by leg (the leg with the largest total
    /// weight first): "stance leg RF: friction pyramid faces 1, 3;
    /// manipulating leg LF: LF_KFE upper torque limit".
    pub fn describe(&self, model: &Model) -> String {
        self.describe_by_leg(model).join("; ")
    }

    /// [`Certificate::describe`]'s parts, one per leg.
    pub fn describe_by_leg(&self, model: &Model) -> Vec<String> {
        describe_by_leg(&self.rows, model)
    }

    /// The certificate's bound in words.
    pub fn violation_words(&self) -> String {
        format!(
            "any balancing forces on the feet lie at least {:.4} N outside one of them",
            self.violation
        )
    }
}

/// Constraints alone, as rows of the lift in
/// `x = (f, lambda_1, ...)` ([`Problem::lifted_hrep`]'s coordinates and
/// row forms) with its six balance equalities, for an independent check (exact enumeration, another
/// LP). A few rows need not span the lift: an enumeration needs a box
/// around them. `None` when a constraint names no row of `problem`.
pub fn subsystem(rows: &[Conflict], problem: &Problem) -> Option<HRep> {
    let lift = problem.lifted_hrep();
    let d = lift.dim();
    let mut h = HRep::new(d);
    let (manip, m) = (problem.manip_rows(), problem.pyramid_faces);
    let mut row = vec![0.0; d];
    for c in rows {
        let index = match c.constraint {
            Constraint::TorqueUpper { joint } => joint,
            Constraint::TorqueLower { joint } => 3 + joint,
            Constraint::FrictionFace { face } => 6 + face,
            Constraint::Unilateral => 6 + m,
            Constraint::ForceHalfspace { index } => 6 + index,
        };
        row.fill(0.0);
        let b = if c.stance {
            let slot = problem.stance.iter().position(|s| s.leg == c.leg)?;
            let (a, b) = *problem.stance[slot].fcp_rows(m).get(index)?;
            row[3 + 3 * slot..6 + 3 * slot].copy_from_slice(a.as_slice());
            b
        } else {
            let (a, b) = *manip.get(index)?;
            row[..3].copy_from_slice(a.as_slice());
            b
        };
        h.push(&row, b);
    }
    for (a, b) in lift.eq_rows() {
        h.push_eq(a, b);
    }
    Some(h)
}

/// Rows in words by leg, the leg with the largest total weight first (see
/// [`Certificate::describe`]).
pub fn describe_by_leg(rows: &[Conflict], model: &Model) -> Vec<String> {
    legs_by_weight(rows.iter())
        .into_iter()
        .map(|(leg, stance)| {
            let mine: Vec<&Conflict> = rows
                .iter()
                .filter(|c| c.leg == leg && c.stance == stance)
                .collect();
            let mut faces: Vec<usize> = mine
                .iter()
                .filter_map(|c| match c.constraint {
                    Constraint::FrictionFace { face } => Some(face),
                    _ => None,
                })
                .collect();
            faces.sort_unstable();
            let mut what: Vec<String> = mine
                .iter()
                .filter(|c| !matches!(c.constraint, Constraint::FrictionFace { .. }))
                .map(|c| constraint_words(c, model))
                .collect();
            match faces.as_slice() {
                [] => {}
                [f] => what.push(format!("friction pyramid face {f}")),
                fs => what.push(format!(
                    "friction pyramid faces {}",
                    fs.iter()
                        .map(|f| f.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            }
            let role = if stance {
                "stance leg"
            } else {
                "manipulating leg"
            };
            let name = model.leg_name(leg).unwrap_or("?");
            format!("{role} {name}: {}", what.join(", "))
        })
        .collect()
}

/// The legs (index, whether it stands) that `rows` belong to, the largest
/// total weight first, the first met among equals.
pub(crate) fn legs_by_weight<'a>(rows: impl Iterator<Item = &'a Conflict>) -> Vec<(usize, bool)> {
    let mut legs: Vec<(usize, bool, f64)> = Vec::new();
    for c in rows {
        match legs.iter_mut().find(|l| l.0 == c.leg && l.1 == c.stance) {
            Some(l) => l.2 += c.weight,
            None => legs.push((c.leg, c.stance, c.weight)),
        }
    }
    legs.sort_by(|a, b| b.2.total_cmp(&a.2));
    legs.into_iter().map(|(l, s, _)| (l, s)).collect()
}

/// LP rows given by key and weight, named and sorted largest weight first;
/// `None` when a key names no row of `problem`.
pub(crate) fn named_rows(
    problem: &Problem,
    keys: impl Iterator<Item = (u32, f64)>,
) -> Option<Vec<Conflict>> {
    let mut rows = keys
        .map(|(key, weight)| {
            let (leg, stance, constraint) = decode(problem, key)?;
            Some(Conflict {
                leg,
                stance,
                constraint,
                weight,
            })
        })
        .collect::<Option<Vec<_>>>()?;
    rows.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    Some(rows)
}

/// What LP row `key` limits: its leg, whether it stands, the constraint.
pub(crate) fn decode(problem: &Problem, key: u32) -> Option<(usize, bool, Constraint)> {
    let (slot, i) = ((key >> 16) as usize, (key & 0xffff) as usize);
    // Torque rows 0-2 are the upper limits of joints 0-2, 3-5 the lower
    // ([`super::problem::LegStatics::torque_rows`]).
    let torque = |i: usize| {
        if i < 3 {
            Constraint::TorqueUpper { joint: i }
        } else {
            Constraint::TorqueLower { joint: i - 3 }
        }
    };
    if slot == 0 {
        let leg = problem.manip.leg;
        return match i {
            0..6 => Some((leg, false, torque(i))),
            _ if i - 6 < problem.extra.len() => {
                Some((leg, false, Constraint::ForceHalfspace { index: i - 6 }))
            }
            _ => None,
        };
    }
    let leg = problem.stance.get(slot - 1)?.leg;
    let m = problem.pyramid_faces;
    let c = match i {
        0..6 => torque(i),
        _ if i - 6 < m => Constraint::FrictionFace { face: i - 6 },
        _ if i - 6 == m => Constraint::Unilateral,
        _ => return None,
    };
    Some((leg, true, c))
}

/// One constraint in words, without its leg: "RF_KFE upper torque limit".
pub fn constraint_words(c: &Conflict, model: &Model) -> String {
    let mut s = String::new();
    // Writing to a String cannot fail.
    let _ = write_constraint(&mut s, c, model);
    s
}

/// [`constraint_words`] into `out`, without allocating.
fn write_constraint(out: &mut impl fmt::Write, c: &Conflict, model: &Model) -> fmt::Result {
    let joint = |j: usize| model.leg_joint_name(c.leg, j).unwrap_or("?");
    match c.constraint {
        Constraint::TorqueUpper { joint: j } => write!(out, "{} upper torque limit", joint(j)),
        Constraint::TorqueLower { joint: j } => write!(out, "{} lower torque limit", joint(j)),
        Constraint::FrictionFace { face } => write!(out, "friction pyramid face {face}"),
        Constraint::Unilateral => write!(out, "contact (the foot cannot pull)"),
        Constraint::ForceHalfspace { index } => write!(out, "extra force half-space {index}"),
    }
}

/// An empty FFP's certificate in words straight from the real-time
/// solver's row keys, without allocating (for a fixed buffer: the C API's
/// error message). The bound first, then the rows one by one, heaviest
/// first, so that a cut message loses the least.
#[derive(Debug, Clone, Copy)]
pub struct KeysInWords<'a> {
    /// The problem the keys name rows of.
    pub problem: &'a Problem,
    /// Its robot, for leg and joint names.
    pub model: &'a Model,
    /// Row keys and weights ([`super::project::Scratch::empty_certificate`]).
    pub keys: &'a [(u32, f64)],
    /// The certificate's bound ([`Certificate::violation`]).
    pub violation: f64,
}

impl fmt::Display for KeysInWords<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (any balancing forces on the feet lie at least {:.4} N outside one of these); heaviest first:",
            super::NO_BALANCE,
            self.violation
        )?;
        // Selection by weight over a bit mask: no buffer to sort in.
        let n = self.keys.len().min(64);
        let mut done = 0u64;
        for _ in 0..n {
            let Some(i) = (0..n)
                .filter(|&i| done >> i & 1 == 0)
                .max_by(|&a, &b| self.keys[a].1.total_cmp(&self.keys[b].1))
            else {
                break;
            };
            done |= 1 << i;
            let (key, weight) = self.keys[i];
            let Some((leg, stance, constraint)) = decode(self.problem, key) else {
                continue;
            };
            let c = Conflict {
                leg,
                stance,
                constraint,
                weight,
            };
            let role = if stance {
                "stance leg"
            } else {
                "manipulating leg"
            };
            let name = self.model.legs().get(leg).map_or("?", |l| l.name.as_str());
            write!(
                f,
                "{} {role} {name}: ",
                if done.count_ones() == 1 { "" } else { ";" }
            )?;
            write_constraint(f, &c, self.model)?;
        }
        Ok(())
    }
}

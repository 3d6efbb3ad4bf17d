//! The stance feet over a run: how far each slides along its ground and
//! whether it lifts off it.

use ffp::kinematics::Workspace;
use nalgebra::{Point3, Vector3};

use crate::world::{World, WorldError};

/// What happened to a stance foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    /// It slid more than the slip threshold along its ground.
    Slipped,
    /// It rose off its ground and lost contact.
    Lifted,
}

/// The stance feet's lowest points at the start and the largest slip since.
#[derive(Debug, Clone)]
pub struct StanceWatch {
    legs: Vec<usize>,
    start: Vec<Vector3<f64>>,
    geoms: Vec<usize>,
    /// Largest tangential slip of any stance foot so far (m).
    pub max_slip: f64,
}

impl StanceWatch {
    /// Watch `world`'s stance feet from now (`ws` at the current state).
    pub fn new(world: &World, ws: &Workspace) -> Result<StanceWatch, WorldError> {
        let legs = world.case.config.stance_legs.clone();
        let start = legs.iter().map(|&l| foot_lowest(world, ws, l)).collect();
        let geoms = legs
            .iter()
            .map(|&l| world.foot_geom_id(l))
            .collect::<Result<_, _>>()?;
        Ok(StanceWatch {
            legs,
            start,
            geoms,
            max_slip: 0.0,
        })
    }

    /// The first stance foot (leg index) that slid more than `slip` (m)
    /// along its ground, or rose more than `lift` (m) off it and touches
    /// nothing (a lightly loaded foot losing contact for an instant is not
    /// yet lifted), with `ws` at the current state.
    pub fn check(
        &mut self,
        world: &World,
        ws: &Workspace,
        slip: f64,
        lift: f64,
    ) -> Option<(Failure, usize)> {
        let cfg = &world.case.config;
        for (i, &l) in self.legs.iter().enumerate() {
            let d = foot_lowest(world, ws, l) - self.start[i];
            let n = cfg.contact_normals[l];
            let s = (d - n * n.dot(&d)).norm();
            self.max_slip = self.max_slip.max(s);
            if s > slip {
                return Some((Failure::Slipped, l));
            }
            if n.dot(&d) > lift && !world.touches_ground(self.geoms[i]) {
                return Some((Failure::Lifted, l));
            }
        }
        None
    }
}

/// A stance foot's lowest point along its normal (the foot sphere's, at
/// ffp's contact point when the case's pose holds), from `ws`.
fn foot_lowest(world: &World, ws: &Workspace, leg: usize) -> Vector3<f64> {
    let cfg = &world.case.config;
    let g = world
        .feet
        .iter()
        .find(|g| g.leg == leg)
        .map(|g| (g.body, g.centre, g.radius));
    match g {
        Some((body, centre, r)) => {
            (ws.world_from_body[body] * Point3::from(centre)).coords - cfg.contact_normals[leg] * r
        }
        None => Vector3::zeros(),
    }
}

//! The joystick side of every bound: how a world-frame constraint maps to
//! the device (`alpha R^T`), and the varying-impedance wall rendered at a
//! constraint's boundary (the paper's Sec. III-B). Shared by the force
//! facets ([`crate::bound`]) and the CoM edges ([`crate::com`]).

use crate::vec3::{dot, rt, scale};

/// The device's map to the world: a joystick offset `p` (m, device frame)
/// commands the foot offset `alpha R p` (m, world).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Device {
    /// `R`: device frame to world frame (rows).
    pub to_world: [[f64; 3]; 3],
    /// `alpha` (m of foot per m of joystick).
    pub scaling: f64,
}

impl Device {
    /// `alpha R^T w`: the joystick-space normal of a constraint `w . e`
    /// on the foot offset `e`.
    pub fn normal(&self, w: &[f64; 3]) -> [f64; 3] {
        scale(self.scaling, rt(&self.to_world, w))
    }
}

/// A wall's rendering: stiffness ramp over the margin, damping into it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wall {
    /// Joystick travel (m) before the boundary at which the wall starts.
    pub margin: f64,
    /// Stiffness reached at the boundary (N/m).
    pub stiffness: f64,
    /// Damping on the velocity into the wall (N s/m).
    pub damping: f64,
}

impl Wall {
    /// Add one wall's force to `force`: depth `x` (m) past the start of its
    /// margin, unit joystick normal `n`, plus damping on the velocity `v`
    /// into it; the force pushes back along `-n`.
    pub fn push(&self, force: &mut [f64; 3], n: &[f64; 3], x: f64, v: &[f64; 3]) {
        let vin = dot(n, v).max(0.0);
        let mag = wall_force(x, self.margin, self.stiffness) + self.damping * vin;
        for (f, nj) in force.iter_mut().zip(n) {
            *f -= mag * nj;
        }
    }
}

/// The wall's force magnitude at depth `x` (m) past the start of its
/// margin: the stiffness ramps from 0 to `k` over the margin and stays at
/// `k` beyond, so the force `k x min(x / margin, 1)` is zero at the start,
/// continuous, and grows monotonically.
pub fn wall_force(x: f64, margin: f64, k: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let ramp = if margin > 0.0 {
        (x / margin).min(1.0)
    } else {
        1.0
    };
    k * x * ramp
}

//! Every gain and tolerance of the controller, with its unit.

/// How the contact force on the manipulating foot is estimated from its
/// impedance (the paper's eq. 13).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimate {
    /// `K e` only: what the paper used in its experiments (Sec. IV-B; the
    /// velocity and acceleration were too noisy on the robot).
    Stiffness,
    /// `Lambda e_dd + D e_d + K e`, with `e_dd` the difference of `e_d`
    /// over [`Settings::period`]: exact while the foot moves, given clean
    /// measurements.
    Full,
}

/// How a task's damping `D` is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// Every mode of the task damped at ratio `zeta` on its own
    /// operational-space inertia, recomputed every update (the paper's
    /// "gains based on operational space inertia"): `D = 2 zeta S (S
    /// Lambda^{-1} S)^{-1/2} S`, `S = K^{1/2}`, the damping that shares the
    /// modes of `Lambda` and `K` (for a diagonal `Lambda` it is `2 zeta
    /// sqrt(K_ii Lambda_ii)` per row). The foot's inertia spans 0.8 to 13 kg
    /// across its rows on ANYmal B and couples them, so no fixed diagonal
    /// damps them all.
    Ratio(f64),
    /// The task's fixed diagonal damping fields.
    Fixed,
}

/// Gains of the two Cartesian impedances (eq. 10), the force estimate and
/// the solver's tolerances. Stiffness and damping are diagonal; the foot's
/// position rows are world x, y, z, its two orientation rows the tilt of
/// the foot frame's z axis (the shank) about the frame's own x and y axes
/// (yaw about the shank is free, as in the paper's Sec. IV); the base's
/// rows are world x, y, z of its origin, then its rotation about world x,
/// y, z.
///
/// The paper gives no controller gains; its values are used where it
/// gives them (the foot stiffness matches the haptic bound's 500 N/m, the
/// 5 N dead band, the 400 Hz period), the rest are chosen for ANYmal's
/// inertias (about critically damped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Foot position stiffness (N/m). Default 500 (the bound's `K`).
    pub foot_stiffness: [f64; 3],
    /// How the foot's damping is set. Default `Ratio(1.0)` (critical).
    pub foot_damping_mode: Damping,
    /// Foot position damping with [`Damping::Fixed`] (N s/m). Default 40.
    pub foot_damping: [f64; 3],
    /// Foot tilt stiffness (N m/rad). Default 20.
    pub foot_tilt_stiffness: [f64; 2],
    /// Foot tilt damping with [`Damping::Fixed`] (N m s/rad). Default 2.
    pub foot_tilt_damping: [f64; 2],
    /// Base position stiffness (N/m). Default 1500.
    pub base_stiffness: [f64; 3],
    /// How the base's damping is set. Default `Ratio(1.0)` (critical).
    pub base_damping_mode: Damping,
    /// Base position damping with [`Damping::Fixed`] (N s/m). Default 400.
    pub base_damping: [f64; 3],
    /// Base rotational stiffness (N m/rad). Default 600.
    pub base_rotational_stiffness: [f64; 3],
    /// Base rotational damping with [`Damping::Fixed`] (N m s/rad). Default 50.
    pub base_rotational_damping: [f64; 3],
    /// Estimated force components below this are reported as 0 (N; the
    /// paper's 5 N, "to discriminate non-contact error when swinging").
    pub dead_band: f64,
    /// Which terms of eq. 13 the estimate uses. Default [`Estimate::Stiffness`].
    pub estimate: Estimate,
    /// Control period (s), for the estimate's `e_dd`. Default 1/400 (the
    /// paper's 400 Hz loop).
    pub period: f64,
    /// A factorisation pivot below this fraction of the matrix's scale is
    /// a singularity (the stance legs, the foot or the base task lose rank).
    /// Default 1e-10.
    pub rank_tolerance: f64,
    /// When eq. 16 has no solution, violations of the torque limits (Nm)
    /// and of the friction pyramids (N) are traded against the constraint
    /// torque at this weight (per unit violation, relative to 1 Nm of
    /// constraint torque). Default 1e3: the least-violating torques within
    /// a micronewton.
    pub violation_weight: f64,
    /// Whether each update computes the CoM's response to the foot command
    /// ([`crate::Output::com_map`]). Default true.
    pub com_map: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            foot_stiffness: [500.0; 3],
            foot_damping_mode: Damping::Ratio(1.0),
            foot_damping: [40.0; 3],
            foot_tilt_stiffness: [20.0; 2],
            foot_tilt_damping: [2.0; 2],
            base_stiffness: [1500.0; 3],
            base_damping_mode: Damping::Ratio(1.0),
            base_damping: [400.0; 3],
            base_rotational_stiffness: [600.0; 3],
            base_rotational_damping: [50.0; 3],
            dead_band: 5.0,
            estimate: Estimate::Stiffness,
            period: 1.0 / 400.0,
            rank_tolerance: 1e-10,
            violation_weight: 1e3,
            com_map: true,
        }
    }
}

impl Settings {
    /// Whether every number is finite, gains, damping ratios and the dead
    /// band >= 0, the period and the weight > 0, the rank tolerance in (0, 1).
    pub fn valid(&self) -> bool {
        let gains = self
            .foot_stiffness
            .iter()
            .chain(&self.foot_damping)
            .chain(&self.foot_tilt_stiffness)
            .chain(&self.foot_tilt_damping)
            .chain(&self.base_stiffness)
            .chain(&self.base_damping)
            .chain(&self.base_rotational_stiffness)
            .chain(&self.base_rotational_damping)
            .chain(core::iter::once(&self.dead_band));
        let mut ok = true;
        for mode in [self.foot_damping_mode, self.base_damping_mode] {
            if let Damping::Ratio(z) = mode {
                ok &= z.is_finite() && z >= 0.0;
            }
        }
        for g in gains {
            ok &= g.is_finite() && *g >= 0.0;
        }
        ok && self.period.is_finite()
            && self.period > 0.0
            && self.violation_weight.is_finite()
            && self.violation_weight > 0.0
            && self.rank_tolerance > 0.0
            && self.rank_tolerance < 1.0
    }

    /// The foot task's stiffness, its five rows.
    pub fn foot_k(&self) -> [f64; 5] {
        let (p, t) = (self.foot_stiffness, self.foot_tilt_stiffness);
        [p[0], p[1], p[2], t[0], t[1]]
    }

    /// The foot task's fixed damping ([`Damping::Fixed`]), its five rows.
    pub fn foot_d(&self) -> [f64; 5] {
        let (p, t) = (self.foot_damping, self.foot_tilt_damping);
        [p[0], p[1], p[2], t[0], t[1]]
    }

    /// The base task's stiffness, its six rows.
    pub fn base_k(&self) -> [f64; 6] {
        let (p, r) = (self.base_stiffness, self.base_rotational_stiffness);
        [p[0], p[1], p[2], r[0], r[1], r[2]]
    }

    /// The base task's fixed damping ([`Damping::Fixed`]), its six rows.
    pub fn base_d(&self) -> [f64; 6] {
        let (p, r) = (self.base_damping, self.base_rotational_damping);
        [p[0], p[1], p[2], r[0], r[1], r[2]]
    }
}

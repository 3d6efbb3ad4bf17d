//! The haptic bound (the paper's Sec. III-C and IV): the feasible force
//! polytope mapped to the joystick, a varying-impedance wall at its
//! boundary, contact-force feedback, and a bound on the CoM.
//!
//! Frames and signs. The foot impedance controller makes the force
//! `f = K e` (N, world frame, the force the foot applies to the
//! environment, as in `ffp-model.md`) from the foot offset `e` (m). The
//! joystick position `p` (m, device frame, from its centre) commands
//! `e = alpha R p`, with `R` the device-to-world rotation and `alpha` the
//! workspace scaling. An FFP facet `a . f <= b` becomes the joystick facet
//! `(alpha R^T K a) . p <= s b` with safety shrink `s`; it is stored unit
//! normalised, so distances to it are metres of joystick travel.
//!
//! Everything here is allocation-free and panic-free, in fixed-capacity
//! arrays, in time linear in the number of rows ([`MAX_ROWS`] at most).
//! The walls and the device map are in [`crate::wall`], the CoM bound in
//! [`crate::com`].

use crate::com;
pub use crate::com::MAX_FEET;
use crate::format::{CellStatus, MAX_AXES};
use crate::table::{Cell, QueryError, Table};
use crate::vec3::{dot, finite3, neg, norm, rt, rv, scale, unit};
pub use crate::wall::wall_force;
use crate::wall::{Device, Wall};

/// Most force rows a bound holds (facets, both sides of equalities, and
/// the rows of every corner cell in simplex interpolation).
pub const MAX_ROWS: usize = 256;
/// Most violated facets the command's projection considers (the rest are
/// left to the radial pull-back).
pub const MAX_PROJECTED: usize = 16;
/// Sweeps of the projection over the violated facets.
pub const PROJECTION_SWEEPS: usize = 12;

/// Gains, limits and maps of the bound, with their units. The defaults are
/// the paper's where it gives them (shrink 0.8, dead band 5 N, the 500 N/m
/// force-to-displacement scaling of its Fig. 2) and a Sigma.7's (20 N).
///
/// Valid settings (else every update returns [`Status::BadInput`]): every
/// number finite; gains, margins, dampings and limits >= 0; `scaling` and
/// the stiffnesses > 0; `shrink` in (0, 1]; `device_to_world` a rotation
/// (orthonormal rows, determinant 1, within 1e-9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Foot impedance stiffness `K`, diagonal (N/m, world axes). Default 500.
    pub stiffness: [f64; 3],
    /// Workspace scaling `alpha`: metres of foot offset per metre of
    /// joystick travel. Default 1.
    pub scaling: f64,
    /// `R`: device frame to world frame (rows). Default identity.
    pub device_to_world: [[f64; 3]; 3],
    /// Safety shrink `s` of the FFP (paper: 0.8).
    pub shrink: f64,
    /// Joystick travel (m) before a facet at which its wall starts. Default 0.005.
    pub wall_margin: f64,
    /// Wall stiffness reached at the facet (N/m); it ramps from 0 at the
    /// margin's start. Default 3000.
    pub wall_stiffness: f64,
    /// Wall damping on the velocity into the wall (N s/m). Default 20.
    pub wall_damping: f64,
    /// Largest device force (N); the total is saturated to it. Default 20.
    pub force_limit: f64,
    /// Contact-force components below this are not rendered (N). Default 5.
    pub dead_band: f64,
    /// Device newtons per newton of contact force. Default 0.2.
    pub feedback_gain: f64,
    /// Spring pulling the device to its centre while the gripper is open
    /// (N/m). Default 200.
    pub centering_stiffness: f64,
    /// Damping of that spring (N s/m). Default 5.
    pub centering_damping: f64,
    /// How far inside the support polygon's edges the CoM must stay (m). Default 0.03.
    pub com_margin: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            stiffness: [500.0; 3],
            scaling: 1.0,
            device_to_world: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            shrink: 0.8,
            wall_margin: 0.005,
            wall_stiffness: 3000.0,
            wall_damping: 20.0,
            force_limit: 20.0,
            dead_band: 5.0,
            feedback_gain: 0.2,
            centering_stiffness: 200.0,
            centering_damping: 5.0,
            com_margin: 0.03,
        }
    }
}

/// Most row groups (one per corner cell of a simplex query).
pub const MAX_GROUPS: usize = MAX_AXES + 1;

/// A force polytope `{f : n_k . f <= b_k}` (N, world) in fixed capacity,
/// its rows in groups: one group per source polytope (a table query in
/// simplex interpolation intersects up to `axes + 1` cells). The wall
/// renders the most restrictive group rather than the sum over groups, so
/// a facet shared by neighbouring cells is not felt several times over.
#[derive(Debug, Clone)]
pub struct ForcePolytope {
    n: usize,
    normal: [[f64; 3]; MAX_ROWS],
    offset: [f64; MAX_ROWS],
    /// Row index where each group after the first starts.
    group_start: [usize; MAX_GROUPS],
    n_groups: usize,
}

impl Default for ForcePolytope {
    fn default() -> Self {
        ForcePolytope {
            n: 0,
            normal: [[0.0; 3]; MAX_ROWS],
            offset: [0.0; MAX_ROWS],
            group_start: [0; MAX_GROUPS],
            n_groups: 1,
        }
    }
}

impl ForcePolytope {
    /// No rows (the whole space).
    pub fn clear(&mut self) {
        self.n = 0;
        self.n_groups = 1;
    }

    /// Start a new group of rows (see the type's doc); a no-op when the
    /// current group is empty or there are [`MAX_GROUPS`] groups.
    pub fn new_group(&mut self) {
        let last = self
            .group_start
            .get(self.n_groups - 1)
            .copied()
            .unwrap_or(0);
        if self.n > last
            && let Some(g) = self.group_start.get_mut(self.n_groups)
        {
            *g = self.n;
            self.n_groups += 1;
        }
    }

    /// Rows of group `g`, as a range of row indices.
    fn group(&self, g: usize) -> core::ops::Range<usize> {
        let start = if g == 0 {
            0
        } else {
            self.group_start.get(g).copied().unwrap_or(self.n)
        };
        let end = if g + 1 < self.n_groups {
            self.group_start.get(g + 1).copied().unwrap_or(self.n)
        } else {
            self.n
        };
        start..end.max(start)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Row `k`: `(normal, offset)`.
    pub fn row(&self, k: usize) -> Option<([f64; 3], f64)> {
        if k >= self.n {
            return None;
        }
        Some((*self.normal.get(k)?, *self.offset.get(k)?))
    }

    /// Add `normal . f <= offset`; `Status::TooManyRows` when full,
    /// `Status::BadInput` when not finite.
    pub fn push(&mut self, normal: [f64; 3], offset: f64) -> Result<(), Status> {
        if !(finite3(&normal) && offset.is_finite()) {
            return Err(Status::BadInput);
        }
        let (Some(n), Some(b)) = (self.normal.get_mut(self.n), self.offset.get_mut(self.n)) else {
            return Err(Status::TooManyRows);
        };
        *n = normal;
        *b = offset;
        self.n += 1;
        Ok(())
    }

    /// Add a table cell's rows (an equality as two opposite rows).
    pub fn push_cell(&mut self, cell: &Cell<'_>) -> Result<(), Status> {
        match cell.status {
            CellStatus::Ok | CellStatus::Degenerate => {}
            s => return Err(Status::NoPolytope(s)),
        }
        for e in cell.equalities() {
            // An equality bounds from both sides.
            self.push(e.normal, e.offset)?;
            self.push(neg(e.normal), -e.offset)?;
        }
        for r in cell.facets() {
            self.push(r.normal, r.offset)?;
        }
        Ok(())
    }

    /// Replace the rows by the table's answer at `key`: the nearest cell,
    /// or (`interpolate`) the rows of every corner of the grid simplex
    /// around the key (their intersection, as `Table::margin_simplex`).
    /// Returns whether the key was outside the grid (clamped).
    pub fn set_from_table(
        &mut self,
        table: &Table<'_>,
        key: &[f64],
        interpolate: bool,
    ) -> Result<bool, Status> {
        self.clear();
        let mut cells = [0u64; MAX_AXES + 1];
        let (n, clamped) = if interpolate {
            let sc = table.simplex_cells(key).map_err(Status::from)?;
            for (o, i) in cells.iter_mut().zip(sc.cells()) {
                *o = *i;
            }
            (sc.cells().len(), sc.clamped)
        } else {
            let (i, clamped) = table.nearest(key).map_err(Status::from)?;
            cells[0] = i;
            (1, clamped)
        };
        for &i in cells.iter().take(n) {
            let cell = table.cell(i).ok_or(Status::BadInput)?;
            self.new_group();
            self.push_cell(&cell)?;
        }
        Ok(clamped)
    }
}

/// What an update says about its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The output is valid.
    Ok,
    /// A NaN, infinite or out-of-range input (position, velocity, key,
    /// foot error, CoM, feet: |value| above [`MAX_INPUT`]), settings out of
    /// their ranges (see [`Settings`]), or an output that would not be
    /// finite; the output is zero force and zero offset.
    BadInput,
    /// The table's cell has no polytope (empty or unreachable).
    NoPolytope(CellStatus),
    /// More rows than [`MAX_ROWS`].
    TooManyRows,
    /// The key has the wrong number of values.
    KeyLength,
}

impl From<QueryError> for Status {
    fn from(e: QueryError) -> Status {
        match e {
            QueryError::NoPolytope(s) => Status::NoPolytope(s),
            QueryError::KeyLength => Status::KeyLength,
            _ => Status::BadInput,
        }
    }
}

/// Where the force bound comes from in an update.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    /// A table query at a measured key (nearest cell, or simplex
    /// interpolation when `interpolate`).
    Table {
        /// The table.
        table: &'a Table<'a>,
        /// The measured key, in the table's axis order.
        key: &'a [f64],
        /// Conservative simplex interpolation instead of the nearest cell.
        interpolate: bool,
    },
    /// A polytope the caller computed (an online solve).
    Polytope(&'a ForcePolytope),
}

/// One cycle's inputs.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// Joystick position from its centre (m, device frame).
    pub position: [f64; 3],
    /// Joystick velocity (m/s, device frame).
    pub velocity: [f64; 3],
    /// Whether the operator presses the gripper (contact-force feedback on).
    pub gripper: bool,
    /// The force bound.
    pub source: Source<'a>,
    /// Measured foot position error `e_s` (m, world): the contact force is `K e_s`.
    pub foot_error: [f64; 3],
    /// The CoM's ground point at zero foot offset (m, world x, y).
    pub com: [f64; 2],
    /// How the CoM's ground point follows the foot offset: its displacement
    /// (m, world x, y) per foot offset (m, world), from the whole-body
    /// controller (`ffp-control`'s `Output::com_map`: the base settles in
    /// the foot task's null space). Zero: the joystick does not move the
    /// CoM, and only a CoM already outside the polygon is reported.
    pub com_map: [[f64; 3]; 2],
    /// Stance feet ground points (m, world x, y); the first `n_feet` count.
    pub feet: [[f64; 2]; MAX_FEET],
    /// Number of stance feet; fewer than 3 switches the CoM bound off.
    pub n_feet: usize,
}

/// One cycle's outputs (owned by the caller, rewritten by each update).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Force to render on the device (N, device frame).
    pub device_force: [f64; 3],
    /// Foot offset to command (m, world): `alpha R p`; when `p` is outside
    /// the bound, `alpha R q` with `q` the point of the bound nearest `p`
    /// (approximately; then pulled along the ray to the centre until inside).
    pub foot_offset: [f64; 3],
    /// Force rows whose wall acts (bit `k` for row `k`, rows 0..63; more
    /// in `active_count`).
    pub active_facets: u64,
    /// Number of rows whose wall acts.
    pub active_count: usize,
    /// Support-polygon edges whose CoM wall acts (bit per edge).
    pub active_com_edges: u64,
    /// Within a wall margin of some bound.
    pub near: bool,
    /// The joystick is outside the force bound (or the CoM bound).
    pub outside: bool,
    /// The key was outside the table's grid (clamped to it).
    pub extrapolated: bool,
    /// The centre of the joystick itself is outside the bound (f = 0 is
    /// not feasible): the foot offset is held at zero.
    pub origin_outside: bool,
    /// Force margin (N): `min_k (s b_k - a_k . f)` for the force `f` the
    /// joystick position commands; negative outside the shrunk FFP.
    pub force_margin: f64,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            device_force: [0.0; 3],
            foot_offset: [0.0; 3],
            active_facets: 0,
            active_count: 0,
            active_com_edges: 0,
            near: false,
            outside: false,
            extrapolated: false,
            origin_outside: false,
            force_margin: f64::INFINITY,
        }
    }
}

/// The bound's state: settings and the force rows of the last update (a
/// table query's, or a copy of the caller's polytope).
#[derive(Debug, Clone)]
pub struct Bound {
    /// The settings (may be changed between updates).
    pub settings: Settings,
    rows: ForcePolytope,
}

/// Largest |value| of a measured input (m, m/s, rad): far past any device or
/// robot, and small enough that products with gains and stiffnesses stay
/// finite (a 1e305 m joystick position once gave a NaN force marked Ok).
pub const MAX_INPUT: f64 = 1e6;

/// Finite and within [`MAX_INPUT`].
fn bounded3(v: &[f64; 3]) -> bool {
    finite3(v) && v.iter().all(|x| x.abs() <= MAX_INPUT)
}

/// A rotation matrix: `R R^T = I` and `det R = 1`, within 1e-9.
fn is_rotation(r: &[[f64; 3]; 3]) -> bool {
    let dot = |a: &[f64; 3], b: &[f64; 3]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let [r0, r1, r2] = r;
    let orthonormal = [(r0, r0, 1.0), (r1, r1, 1.0), (r2, r2, 1.0)]
        .iter()
        .chain(&[(r0, r1, 0.0), (r0, r2, 0.0), (r1, r2, 0.0)])
        .all(|(a, b, want)| (dot(a, b) - want).abs() <= 1e-9);
    // det R = r0 . (r1 x r2).
    let cross = [
        r1[1] * r2[2] - r1[2] * r2[1],
        r1[2] * r2[0] - r1[0] * r2[2],
        r1[0] * r2[1] - r1[1] * r2[0],
    ];
    orthonormal && (dot(r0, &cross) - 1.0).abs() <= 1e-9
}

impl Settings {
    /// The device's map to the world.
    fn device(&self) -> Device {
        Device {
            to_world: self.device_to_world,
            scaling: self.scaling,
        }
    }

    /// The walls' rendering.
    fn wall(&self) -> Wall {
        Wall {
            margin: self.wall_margin,
            stiffness: self.wall_stiffness,
            damping: self.wall_damping,
        }
    }

    /// `K a`.
    fn stiff(&self, a: &[f64; 3]) -> [f64; 3] {
        [
            self.stiffness[0] * a[0],
            self.stiffness[1] * a[1],
            self.stiffness[2] * a[2],
        ]
    }

    /// `alpha R^T K a`: the joystick-space normal of force row `a`.
    fn joystick_normal(&self, a: &[f64; 3]) -> [f64; 3] {
        self.device().normal(&self.stiff(a))
    }

    /// What the joystick at `p` commands: the foot offset `e = alpha R p`
    /// and the force `f = K e`.
    fn command(&self, p: &[f64; 3]) -> Command {
        let offset = scale(self.scaling, rv(&self.device_to_world, p));
        Command {
            offset,
            force: self.stiff(&offset),
        }
    }

    /// Every number in its range (see the type's doc).
    fn valid(&self) -> bool {
        let s = self;
        let scalars = [
            s.scaling,
            s.shrink,
            s.wall_margin,
            s.wall_stiffness,
            s.wall_damping,
            s.force_limit,
            s.dead_band,
            s.feedback_gain,
            s.centering_stiffness,
            s.centering_damping,
            s.com_margin,
        ];
        // Every scalar finite and >= 0 (gains, margins, limits); the
        // scaling and the stiffnesses > 0; the shrink in (0, 1].
        scalars.iter().all(|x| x.is_finite() && *x >= 0.0)
            && s.scaling > 0.0
            && s.shrink > 0.0
            && s.shrink <= 1.0
            && s.stiffness.iter().all(|k| k.is_finite() && *k > 0.0)
            && s.device_to_world.iter().all(finite3)
            && is_rotation(&s.device_to_world)
    }
}

/// A joystick position's command: foot offset (m, world) and force (N).
#[derive(Debug, Clone, Copy)]
struct Command {
    offset: [f64; 3],
    force: [f64; 3],
}

/// The facets the command violates, as joystick half-spaces `n . p <= d`
/// (unit `n`), for the projection of the command onto the bound.
struct Violated {
    rows: [([f64; 3], f64); MAX_PROJECTED],
    n: usize,
}

impl Violated {
    fn rows(&self) -> &[([f64; 3], f64)] {
        self.rows.get(..self.n).unwrap_or(&[])
    }
}

impl Input<'_> {
    /// Every measured input finite and within [`MAX_INPUT`].
    fn valid(&self) -> bool {
        let feet_ok = self
            .feet
            .iter()
            .take(self.n_feet.min(MAX_FEET))
            .all(|f| f.iter().all(|x| x.is_finite() && x.abs() <= MAX_INPUT));
        bounded3(&self.position)
            && bounded3(&self.velocity)
            && bounded3(&self.foot_error)
            && self
                .com
                .iter()
                .all(|x| x.is_finite() && x.abs() <= MAX_INPUT)
            && self.com_map.iter().all(bounded3)
            && feet_ok
    }
}

impl Default for Bound {
    fn default() -> Self {
        Bound::new(Settings::default())
    }
}

impl Bound {
    /// A bound with these settings.
    pub fn new(settings: Settings) -> Bound {
        Bound {
            settings,
            rows: ForcePolytope::default(),
        }
    }

    /// Number of force rows of the last update.
    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }

    /// Joystick facet `k` of the last update: `n . p <= d` with unit `n`
    /// (device frame) and `d` in metres, the image of force row `k`.
    /// `None` past the last row, or for a row the joystick cannot move
    /// along (zero stiffness or scaling).
    pub fn joystick_facet(&self, k: usize) -> Option<([f64; 3], f64)> {
        let (a, b) = self.rows.row(k)?;
        let (n, len) = unit(&self.settings.joystick_normal(&a))?;
        Some((n, self.settings.shrink * b / len))
    }

    /// One cycle: read `input`, write `out`. Bounded time, no allocation,
    /// no panic. On a status other than `Ok`, `out` holds zero force and
    /// zero offset (the safe output) with the flags cleared.
    ///
    /// The stages: check the inputs; load the force rows; the command of
    /// the joystick position; the force walls (the most restrictive group
    /// of facets) and the facets the command violates; the commanded foot
    /// offset, projected into the bound; the CoM walls; contact-force
    /// feedback or the centring spring; saturation to the device's limit.
    pub fn update(&mut self, input: &Input<'_>, out: &mut Output) -> Status {
        *out = Output::default();
        if !(input.valid() && self.settings.valid()) {
            return Status::BadInput;
        }
        if let Err(e) = self.load_rows(&input.source, out) {
            return e;
        }
        let s = self.settings;
        let cmd = s.command(&input.position);
        let mut violated = Violated {
            rows: [([0.0f64; 3], 0.0f64); MAX_PROJECTED],
            n: 0,
        };
        let walls = self.force_walls(&cmd, &input.velocity, &mut violated, out);
        let mut force = [0.0f64; 3];
        for (fi, w) in force.iter_mut().zip(walls) {
            *fi += w;
        }
        out.foot_offset = if out.origin_outside {
            [0.0; 3]
        } else {
            self.bounded_offset(&input.position, &cmd, &violated)
        };
        let support = com::Support {
            feet: input.feet.get(..input.n_feet.min(MAX_FEET)).unwrap_or(&[]),
            com: input.com,
            map: input.com_map,
            margin: s.com_margin,
        };
        let com_walls = com::walls(
            &support,
            &s.device(),
            &s.wall(),
            (&input.position, &input.velocity),
            &mut force,
        );
        out.outside |= com_walls.outside;
        out.near |= com_walls.near;
        out.active_com_edges = com_walls.edges;
        feedback(&s, input, &mut force);
        saturate(s.force_limit, &mut force);
        // Settings at their range ends (a huge stiffness times a large
        // offset) can still overflow: never hand out a non-finite number.
        // (The margin is +infinity when there are no rows.)
        if !(finite3(&force) && finite3(&out.foot_offset) && !out.force_margin.is_nan()) {
            *out = Output::default();
            return Status::BadInput;
        }
        out.device_force = force;
        Status::Ok
    }

    /// The force rows of this cycle: a table query's, or a copy of the
    /// caller's polytope.
    fn load_rows(&mut self, source: &Source<'_>, out: &mut Output) -> Result<(), Status> {
        match *source {
            Source::Table {
                table,
                key,
                interpolate,
            } => match self.rows.set_from_table(table, key, interpolate) {
                Ok(clamped) => out.extrapolated = clamped,
                Err(e) => {
                    self.rows.clear();
                    return Err(e);
                }
            },
            Source::Polytope(p) => {
                self.rows.n = p.n;
                self.rows.n_groups = p.n_groups;
                self.rows.group_start = p.group_start;
                for (d, s) in self.rows.normal.iter_mut().zip(&p.normal).take(p.n) {
                    *d = *s;
                }
                for (d, s) in self.rows.offset.iter_mut().zip(&p.offset).take(p.n) {
                    *d = *s;
                }
            }
        }
        Ok(())
    }

    /// The force walls for the command `cmd` with the joystick moving at
    /// `v`: each group's walls summed, the strongest group rendered. Sets
    /// the margin and the flags of `out` and the facets the command
    /// violates (in place: the list is 16 rows); returns the wall force.
    fn force_walls(
        &self,
        cmd: &Command,
        v: &[f64; 3],
        violated: &mut Violated,
        out: &mut Output,
    ) -> [f64; 3] {
        let s = &self.settings;
        let wall = s.wall();
        // A row's joystick distance is (a . f - s b) / |alpha R^T K a|, and
        // |alpha R^T K a| <= alpha max(K), so rows with a . f - s b below
        // -margin alpha max(K) are farther than the margin without a sqrt.
        let kmax = s.stiffness.iter().fold(0.0f64, |m, k| m.max(k.abs()));
        let far = -s.wall_margin * s.scaling.abs() * kmax;
        let mut best_wall = [0.0f64; 3];
        let mut best_norm = 0.0f64;
        for g in 0..self.rows.n_groups {
            let mut group_wall = [0.0f64; 3];
            for k in self.rows.group(g) {
                let (Some(a), Some(b)) = (self.rows.normal.get(k), self.rows.offset.get(k)) else {
                    break;
                };
                let sb = s.shrink * b;
                let raw = dot(a, &cmd.force) - sb;
                out.force_margin = out.force_margin.min(-raw);
                if sb < 0.0 {
                    out.origin_outside = true;
                }
                if raw > 0.0 {
                    out.outside = true;
                }
                if raw <= far {
                    continue;
                }
                let Some((n, len)) = unit(&s.joystick_normal(a)) else {
                    continue;
                };
                if raw > 0.0
                    && let Some(slot) = violated.rows.get_mut(violated.n)
                {
                    *slot = (n, sb / len);
                    violated.n += 1;
                }
                let x = raw / len + s.wall_margin;
                if x > 0.0 {
                    out.near = true;
                    if k < 64 {
                        out.active_facets |= 1u64 << k;
                    }
                    out.active_count += 1;
                    wall.push(&mut group_wall, &n, x, v);
                }
            }
            let wn = norm(&group_wall);
            if wn > best_norm {
                best_norm = wn;
                best_wall = group_wall;
            }
        }
        best_wall
    }

    /// The commanded foot offset: the joystick point `p` projected onto the
    /// bound (Dykstra's alternating projections over the violated facets,
    /// a fixed number of sweeps), then pulled back along the ray to the
    /// centre until every facet holds, so the command is inside even if
    /// the projection has not converged. `cmd` is `p`'s command (reused
    /// when nothing is violated).
    fn bounded_offset(&self, p: &[f64; 3], cmd: &Command, violated: &Violated) -> [f64; 3] {
        let s = &self.settings;
        let projected = if violated.n > 0 {
            let mut q = *p;
            let mut incr = [[0.0f64; 3]; MAX_PROJECTED];
            for _ in 0..PROJECTION_SWEEPS {
                for ((n, d), y) in violated.rows().iter().zip(incr.iter_mut()) {
                    let z = [q[0] + y[0], q[1] + y[1], q[2] + y[2]];
                    let over = (dot(n, &z) - d).max(0.0);
                    q = [z[0] - over * n[0], z[1] - over * n[1], z[2] - over * n[2]];
                    *y = [z[0] - q[0], z[1] - q[1], z[2] - q[2]];
                }
            }
            s.command(&q)
        } else {
            *cmd
        };
        let mut t = 1.0f64;
        for (a, b) in self
            .rows
            .normal
            .iter()
            .zip(&self.rows.offset)
            .take(self.rows.n)
        {
            let (sb, af) = (s.shrink * b, dot(a, &projected.force));
            if af > sb && af > 0.0 {
                t = t.min(sb / af);
            }
        }
        let t = t.clamp(0.0, 1.0);
        scale(t, projected.offset)
    }
}

/// Contact-force feedback while the gripper is pressed (the operator feels
/// the environment's reaction, `-K e_s`, in the device frame, without the
/// dead band), else the spring and damper to the device's centre.
fn feedback(s: &Settings, input: &Input<'_>, force: &mut [f64; 3]) {
    if input.gripper {
        let mut fc = s.stiff(&input.foot_error);
        for c in fc.iter_mut() {
            if c.abs() < s.dead_band {
                *c = 0.0;
            }
        }
        let fd = rt(&s.device_to_world, &fc);
        for (fi, x) in force.iter_mut().zip(fd) {
            *fi -= s.feedback_gain * x;
        }
    } else {
        for ((fi, x), vx) in force.iter_mut().zip(input.position).zip(input.velocity) {
            *fi -= s.centering_stiffness * x + s.centering_damping * vx;
        }
    }
}

/// Scale `force` down to at most `limit` (N) in norm.
fn saturate(limit: f64, force: &mut [f64; 3]) {
    let fl = norm(force);
    let limit = limit.max(0.0);
    if fl > limit && fl > 0.0 {
        let k = limit / fl;
        for fi in force.iter_mut() {
            *fi *= k;
        }
    }
}

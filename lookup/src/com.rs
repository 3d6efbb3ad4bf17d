//! The CoM bound (the paper's Sec. III-A): the robot stays statically
//! stable while its CoM's ground point stays inside the support polygon of
//! the stance feet, shrunk by a margin. The foot offset the joystick
//! commands moves the CoM (a 2x3 map `M` from foot offset to CoM
//! ground-point displacement, `c = c0 + M e`), so each polygon edge
//! `w . c <= h` becomes a joystick half-space, rendered as a wall like the
//! force facets.

use crate::vec3::{dot, norm};
use crate::wall::{Device, Wall};

/// Most stance feet of a support polygon.
pub const MAX_FEET: usize = 8;

/// One cycle's CoM bound.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Support<'a> {
    /// Stance feet ground points (m, world x, y).
    pub feet: &'a [[f64; 2]],
    /// The CoM's ground point at zero foot offset (m, world x, y).
    pub com: [f64; 2],
    /// `M`: foot offset (m, world) to CoM ground-point displacement (m).
    pub map: [[f64; 3]; 2],
    /// How far inside the edges the CoM must stay (m).
    pub margin: f64,
}

/// What the CoM walls found in a cycle.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Walls {
    /// The joystick is outside some edge's half-space (or the CoM is out
    /// of the polygon where the joystick cannot move it).
    pub outside: bool,
    /// Within a wall margin of some edge.
    pub near: bool,
    /// Edges whose wall acts (bit per edge).
    pub edges: u64,
}

/// Add the walls of the support polygon's edges to `force` (N, device
/// frame) for the joystick at `p` moving at `v`. Fewer than 3 feet: no
/// polygon, no walls.
pub(crate) fn walls(
    support: &Support<'_>,
    device: &Device,
    wall: &Wall,
    (p, v): (&[f64; 3], &[f64; 3]),
    force: &mut [f64; 3],
) -> Walls {
    let mut out = Walls::default();
    if support.feet.len() < 3 {
        return out;
    }
    let mut hull = [[0.0f64; 2]; MAX_FEET];
    let nh = convex_hull(support.feet, &mut hull);
    let m = &support.map;
    for j in 0..nh {
        let (Some(a), Some(b)) = (hull.get(j), hull.get((j + 1) % nh)) else {
            break;
        };
        // Counter-clockwise hull: the outward normal is (dy, -dx).
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = libm::sqrt(dx * dx + dy * dy);
        if len <= 0.0 {
            continue;
        }
        let w = [dy / len, -dx / len];
        let h = w[0] * a[0] + w[1] * a[1] - support.margin;
        // w . (c0 + M alpha R p) <= h  ->  g . p <= h - w . c0.
        let mw = [
            m[0][0] * w[0] + m[1][0] * w[1],
            m[0][1] * w[0] + m[1][1] * w[1],
            m[0][2] * w[0] + m[1][2] * w[1],
        ];
        let g = device.normal(&mw);
        let gl = norm(&g);
        let rhs = h - (w[0] * support.com[0] + w[1] * support.com[1]);
        if gl <= 1e-12 {
            // The joystick does not move the CoM: nothing to render.
            if rhs < 0.0 {
                out.outside = true;
            }
            continue;
        }
        let n = [g[0] / gl, g[1] / gl, g[2] / gl];
        let dist = dot(&n, p) - rhs / gl;
        if dist > 0.0 {
            out.outside = true;
        }
        let x = dist + wall.margin;
        if x > 0.0 {
            out.near = true;
            if j < 64 {
                out.edges |= 1u64 << j;
            }
            wall.push(force, &n, x, v);
        }
    }
    out
}

/// Counter-clockwise convex hull of up to [`MAX_FEET`] points (gift
/// wrapping: tiny inputs, no allocation); returns its size.
fn convex_hull(pts: &[[f64; 2]], out: &mut [[f64; 2]; MAX_FEET]) -> usize {
    let n = pts.len().min(MAX_FEET);
    if n == 0 {
        return 0;
    }
    // Start at the lowest-leftmost point.
    let mut start = 0;
    for (i, p) in pts.iter().enumerate().take(n) {
        let s = pts.get(start).copied().unwrap_or([0.0; 2]);
        if p[0] < s[0] || (p[0] == s[0] && p[1] < s[1]) {
            start = i;
        }
    }
    let mut len = 0;
    let mut cur = start;
    while let Some(c) = pts.get(cur).copied() {
        if let Some(o) = out.get_mut(len) {
            *o = c;
        }
        len += 1;
        // The next point: every other point is to its left.
        let mut next = (cur + 1) % n;
        for (i, q) in pts.iter().enumerate().take(n) {
            let nx = pts.get(next).copied().unwrap_or(c);
            let cross = (nx[0] - c[0]) * (q[1] - c[1]) - (nx[1] - c[1]) * (q[0] - c[0]);
            if cross < 0.0 {
                next = i;
            }
        }
        cur = next;
        if cur == start || len >= n {
            break;
        }
    }
    len
}

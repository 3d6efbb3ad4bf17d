//! Contact frames and the inscribed friction pyramid, as halfspaces on the
//! contact force `lambda` (the force the ground exerts on the foot, world).
//!
//! Conventions of `docs/ffp-model.md`: `(t1, t2, n)` is right-handed, `t1`
//! the unit projection of world x onto the tangent plane (world y if x is
//! parallel to n); face `k` of the m-face pyramid is
//! `(cos(2 pi k/m) t1 + sin(2 pi k/m) t2) . lambda <= mu cos(pi/m) (n . lambda)`,
//! and `n . lambda >= 0`.

use nalgebra::Vector3;

/// Right-handed contact frame `(t1, t2, n)` for unit normal `n`.
pub fn contact_frame(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let x = Vector3::x();
    let mut t1 = x - n * n.dot(&x);
    if t1.norm() < 1e-9 {
        let y = Vector3::y();
        t1 = y - n * n.dot(&y);
    }
    let t1 = t1.normalize();
    let t2 = n.cross(&t1);
    (t1, t2, *n)
}

/// The `m + 1` halfspaces `a . lambda <= 0` of the pyramid (m faces, then
/// unilaterality `-n . lambda <= 0`). Normals are not unit.
pub fn pyramid_rows(n: &Vector3<f64>, mu: f64, m: usize) -> impl Iterator<Item = Vector3<f64>> {
    let p = Pyramid::new(n, mu, m);
    let down = -p.n;
    (0..m).map(move |k| p.face(k)).chain(std::iter::once(down))
}

/// The `m`-face pyramid of one contact, its faces computed on demand
/// (no allocation: the sines and cosines are the thread's cached table).
#[derive(Debug, Clone)]
pub struct Pyramid {
    t1: Vector3<f64>,
    t2: Vector3<f64>,
    n: Vector3<f64>,
    circle: Circle,
    c: f64,
}

impl Pyramid {
    /// The pyramid of `m` faces for unit normal `n` and coefficient `mu`.
    pub fn new(n: &Vector3<f64>, mu: f64, m: usize) -> Pyramid {
        let (t1, t2, n) = contact_frame(n);
        let (circle, half) = unit_circle(m);
        Pyramid {
            t1,
            t2,
            n,
            circle,
            c: mu * half,
        }
    }

    /// Number of faces.
    pub fn faces(&self) -> usize {
        self.circle.len()
    }

    /// Face `k < m`: `a . lambda <= 0` (not unit), exactly as
    /// [`pyramid_rows`] gives it.
    pub fn face(&self, k: usize) -> Vector3<f64> {
        let [cos, sin] = self.circle[k];
        self.t1 * cos + self.t2 * sin - self.n * self.c
    }
}

/// Largest pyramid whose sines and cosines sit in the static table.
const STATIC_FACES: usize = 64;

/// `(cos, sin)` of `2 pi k / m` for `k < m <= STATIC_FACES` at `[m][k]`, and
/// `cos(pi / m)` at `[m]`: computed once per process into static memory
/// (no heap), so that a solve allocates nothing whatever its `m`.
type StaticCircles = (
    [[[f64; 2]; STATIC_FACES]; STATIC_FACES + 1],
    [f64; STATIC_FACES + 1],
);

fn static_circles() -> &'static StaticCircles {
    static TABLE: std::sync::OnceLock<StaticCircles> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = (
            [[[0.0; 2]; STATIC_FACES]; STATIC_FACES + 1],
            [0.0; STATIC_FACES + 1],
        );
        for m in 1..=STATIC_FACES {
            for k in 0..m {
                t.0[m][k] = circle_point(k, m);
            }
            t.1[m] = (std::f64::consts::PI / m as f64).cos();
        }
        t
    })
}

fn circle_point(k: usize, m: usize) -> [f64; 2] {
    let th = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
    [th.cos(), th.sin()]
}

/// The sines and cosines of one `m`: static for `m <= STATIC_FACES`, else
/// shared from the thread's cache.
#[derive(Debug, Clone)]
enum Circle {
    Static(&'static [[f64; 2]]),
    Shared(std::rc::Rc<[[f64; 2]]>),
}

impl std::ops::Deref for Circle {
    type Target = [[f64; 2]];

    fn deref(&self) -> &[[f64; 2]] {
        match self {
            Circle::Static(s) => s,
            Circle::Shared(s) => s,
        }
    }
}

/// `(cos, sin)` of `2 pi k / m` for `k < m`, and `cos(pi / m)`: the same
/// values the formulas give, computed once (a solve builds three
/// pyramids, and their sines and cosines showed in its profile; figures in
/// BENCHMARKS.md).
fn unit_circle(m: usize) -> (Circle, f64) {
    if m <= STATIC_FACES {
        let t = static_circles();
        return (Circle::Static(&t.0[m][..m]), t.1[m]);
    }
    type Table = Option<(usize, std::rc::Rc<[[f64; 2]]>, f64)>;
    thread_local! {
        static TABLE: std::cell::RefCell<Table> = const { std::cell::RefCell::new(None) };
    }
    TABLE.with(|t| {
        let mut t = t.borrow_mut();
        if let Some((tm, table, half)) = &*t
            && *tm == m
        {
            return (Circle::Shared(table.clone()), *half);
        }
        let table: std::rc::Rc<[[f64; 2]]> = (0..m).map(|k| circle_point(k, m)).collect();
        let half = (std::f64::consts::PI / m as f64).cos();
        *t = Some((m, table.clone(), half));
        (Circle::Shared(table), half)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_right_handed_and_follows_world_x() {
        for n in [
            Vector3::z(),
            Vector3::new(0.3, -0.2, 1.0).normalize(),
            Vector3::x(),
        ] {
            let (t1, t2, nn) = contact_frame(&n);
            assert!((t1.cross(&t2) - nn).norm() < 1e-12);
            assert!(t1.dot(&n).abs() < 1e-12 && (t1.norm() - 1.0).abs() < 1e-12);
        }
        let (t1, _, _) = contact_frame(&Vector3::z());
        assert_eq!(t1, Vector3::x());
        let (t1, _, _) = contact_frame(&Vector3::x());
        assert_eq!(t1, Vector3::y());
    }

    #[test]
    fn four_face_pyramid_is_the_box_of_the_model_doc() {
        // m = 4: |t1.l|, |t2.l| <= mu / sqrt(2) n.l.
        let rows: Vec<_> = pyramid_rows(&Vector3::z(), 0.6, 4).collect();
        assert_eq!(rows.len(), 5);
        let edge = Vector3::new(0.6 / 2f64.sqrt(), 0.0, 1.0);
        assert!(rows[0].dot(&edge).abs() < 1e-15);
        assert!(
            rows.iter()
                .all(|a| a.dot(&Vector3::new(0.0, 0.0, 1.0)) <= 0.0)
        );
    }
}

//! Seeded property tests of the polytope engine in d = 2..6: round trips,
//! support functions against brute force and an independent LP, Minkowski
//! sums and projections. `PROPTEST_CASES` raises the case count.

use ffp::polytope::convert::{h_to_v, v_to_h, v_to_h_dd};
use ffp::polytope::linalg;
use ffp::polytope::{HRep, Polytope, VRep, ops};
use ffp::tolerance::Tolerances;
use proptest::prelude::*;

use crate::lp;
use crate::polytope_basic::cube_h;
use crate::util::Rng;

fn tol() -> Tolerances {
    Tolerances::default()
}

/// The unit box cut by `k` random halfspaces through points at distance
/// 0.2..1 from the origin (so the origin is inside).
fn random_h(d: usize, k: usize, rng: &mut Rng) -> HRep {
    let mut h = cube_h(d, 1.0);
    for _ in 0..k {
        let a: Vec<f64> = (0..d).map(|_| rng.range(-1.0, 1.0)).collect();
        h.push(&a, rng.range(0.2, 1.0) * linalg::dot(&a, &a).sqrt());
    }
    h
}

/// Random points; with `discrete`, coordinates from {-1, 0, 1} (duplicates,
/// coplanar and collinear points on purpose).
fn random_v(d: usize, n: usize, discrete: bool, rng: &mut Rng) -> VRep {
    let mut v = VRep::new(d);
    for _ in 0..n {
        let p: Vec<f64> = (0..d)
            .map(|_| {
                if discrete {
                    (rng.range(0.0, 3.0).floor()) - 1.0
                } else {
                    rng.range(-1.0, 1.0)
                }
            })
            .collect();
        v.push(&p);
    }
    v
}

fn directions(d: usize, n: usize, rng: &mut Rng) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| (0..d).map(|_| rng.range(-1.0, 1.0)).collect())
        .collect()
}

/// Two polytopes are the same set: equal support in many directions, the
/// same numbers of vertices and facets.
fn same(a: &Polytope, b: &Polytope, rng: &mut Rng) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.aff_dim, b.aff_dim);
    prop_assert_eq!(a.n_vertices(), b.n_vertices());
    prop_assert_eq!(a.n_facets(), b.n_facets());
    for u in directions(a.dim, 30, rng) {
        let (x, y) = (a.support(&u), b.support(&u));
        prop_assert!(
            (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
            "support {} vs {}",
            x,
            y
        );
    }
    Ok(())
}

/// Support by brute force: every d-subset of rows, solved, kept if feasible.
fn brute_support(h: &HRep, u: &[f64]) -> f64 {
    let d = h.dim();
    let m = h.len();
    let mut best = f64::NEG_INFINITY;
    let mut idx: Vec<usize> = (0..d).collect();
    loop {
        let a: Vec<f64> = idx
            .iter()
            .flat_map(|&i| h.normal(i).iter().copied())
            .collect();
        let b: Vec<f64> = idx.iter().map(|&i| h.offset(i)).collect();
        if let Some(x) = linalg::solve(&a, &b, d)
            && h.violation(&x) < 1e-9
        {
            best = best.max(linalg::dot(u, &x));
        }
        // Next combination.
        let mut k = d;
        loop {
            if k == 0 {
                return best;
            }
            k -= 1;
            if idx[k] < m - d + k {
                idx[k] += 1;
                for j in k + 1..d {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

proptest! {
    // A fixed seed: the cases CI runs are the cases run here (a random
    // seed once drew a 6-D hull whose double description ran for minutes).
    #![proptest_config(ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(7),
        ..ProptestConfig::default()
    })]

    #[test]
    fn h_v_h_round_trip(seed in any::<u64>(), d in 2usize..=6, k in 0usize..14) {
        // The DD hull's intermediate facet count grows fast in 6-D; keep the
        // 6-D cases at a few hundred vertices.
        let k = if d == 6 { k.min(6) } else { k };
        let mut rng = Rng::new(seed);
        let h = random_h(d, k, &mut rng);
        let p = h_to_v(&h, &tol()).unwrap();
        let q = v_to_h(&p.v, &tol()).unwrap();
        same(&p, &q, &mut rng)?;
        let r = h_to_v(&q.h, &tol()).unwrap();
        same(&p, &r, &mut rng)?;
    }

    #[test]
    fn v_h_v_round_trip(seed in any::<u64>(), d in 2usize..=6, n in 1usize..40, discrete in any::<bool>()) {
        // 5-D and 6-D hulls of many points are the slow case (see
        // `degenerate_5d_hull_round_trip` below); keep them small.
        let n = if d >= 5 { n.min(16) } else { n };
        let mut rng = Rng::new(seed);
        let v = random_v(d, n, discrete, &mut rng);
        let p = v_to_h(&v, &tol()).unwrap();
        // Every input point is inside; the support equals the points' support.
        for x in v.points() {
            prop_assert!(p.h.violation(x) < 1e-9);
        }
        for u in directions(d, 20, &mut rng) {
            prop_assert!((p.support(&u) - v.support(&u)).abs() < 1e-12);
        }
        let q = h_to_v(&p.h, &tol()).unwrap();
        same(&p, &q, &mut rng)?;
        let r = v_to_h(&q.v, &tol()).unwrap();
        same(&p, &r, &mut rng)?;
        if d == 3 {
            // The exact 3-D hull and the general DD hull agree.
            same(&p, &v_to_h_dd(&v, &tol()).unwrap(), &mut rng)?;
        }
    }

    #[test]
    fn support_matches_brute_force_and_lp(seed in any::<u64>(), d in 2usize..=5, k in 0usize..6) {
        let mut rng = Rng::new(seed);
        let h = random_h(d, k, &mut rng);
        let p = h_to_v(&h, &tol()).unwrap();
        for u in directions(d, 5, &mut rng) {
            let s = p.support(&u);
            let brute = brute_support(&h, &u);
            prop_assert!((s - brute).abs() < 1e-9, "dd {} brute {}", s, brute);
            let l = lp::support(&h, &u).unwrap();
            prop_assert!((s - l).abs() < 1e-6 * (1.0 + s.abs()), "dd {} lp {}", s, l);
        }
    }

    #[test]
    fn minkowski_support_is_additive(seed in any::<u64>(), d in 2usize..=5, n in 2usize..12) {
        let mut rng = Rng::new(seed);
        let a = random_v(d, n, false, &mut rng);
        let b = random_v(d, n, seed % 3 == 0, &mut rng);
        let c = random_v(d, 3, false, &mut rng);
        let s = ops::minkowski_sum(&[&a, &b, &c], &tol()).unwrap();
        for u in directions(d, 20, &mut rng) {
            let want = a.support(&u) + b.support(&u) + c.support(&u);
            prop_assert!((s.support(&u) - want).abs() < 1e-9 * (1.0 + want.abs()));
        }
        // Its H-representation holds every sum of vertices.
        for x in a.points() {
            for y in b.points() {
                for z in c.points() {
                    let p: Vec<f64> = (0..d).map(|i| x[i] + y[i] + z[i]).collect();
                    prop_assert!(s.h.violation(&p) < 1e-9);
                }
            }
        }
    }

    #[test]
    fn projection_matches_lp(seed in any::<u64>(), d in 3usize..=6, k in 0usize..8) {
        let mut rng = Rng::new(seed);
        let h = random_h(d, k, &mut rng);
        let coords: Vec<usize> = vec![0, d - 1];
        let p = ops::project(&h, &coords, &tol()).unwrap();
        for u in directions(2, 6, &mut rng) {
            let mut lifted = vec![0.0; d];
            lifted[0] = u[0];
            lifted[d - 1] = u[1];
            let l = lp::support(&h, &lifted).unwrap();
            prop_assert!((p.support(&u) - l).abs() < 1e-6 * (1.0 + l.abs()));
        }
    }

    #[test]
    fn affine_preimage_and_image(seed in any::<u64>(), d in 2usize..=4) {
        let mut rng = Rng::new(seed);
        let h = random_h(d, 4, &mut rng);
        let m = nalgebra::DMatrix::from_fn(d, d, |i, j| if i == j { 2.0 } else { rng.range(-0.3, 0.3) });
        let t: Vec<f64> = (0..d).map(|_| rng.range(-1.0, 1.0)).collect();
        // {x : M x + t in P} mapped by x -> M x + t is P again.
        let pre = ops::affine_preimage(&h, &m, &t).unwrap();
        let pv = h_to_v(&pre, &tol()).unwrap();
        let img = ops::affine_image(&pv.v, &m, &t, &tol()).unwrap();
        let p = h_to_v(&h, &tol()).unwrap();
        same(&p, &img, &mut rng)?;
    }
}

/// A 5-D hull of 22 random points round-trips to its 21 vertices (issue
/// #3). The float H->V of its 166 rounded facets (up to 40 through each
/// vertex) fails its checks, and the exact fallback finds the rounded rows'
/// exact polytope: clusters of vertices a rounding error apart, merged back
/// to 21. Ignored because the exact path takes ~20 s here; run with
/// `cargo test --release -- --ignored`.
#[test]
#[ignore = "slow (~20 s): the exact H->V fallback on a 5-D degenerate polytope"]
fn degenerate_5d_hull_round_trip() {
    let mut rng = Rng::new(8985328905783991415);
    let v = random_v(5, 22, false, &mut rng);
    let p = v_to_h(&v, &tol()).unwrap();
    assert_eq!((p.n_facets(), p.n_vertices()), (166, 21));
    let q = h_to_v(&p.h, &tol()).unwrap();
    assert_eq!(q.n_vertices(), p.n_vertices());
    assert_eq!(q.n_facets(), p.n_facets());
}

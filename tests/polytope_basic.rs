//! The polytope engine on known polytopes and on the degenerate inputs of
//! issue #3 (cube and cross-polytope in 6-D, duplicates, coplanar and
//! cospherical points, flat and empty sets, nearly parallel planes, tiny rows).

use ffp::polytope::convert::{h_to_v, v_to_h, v_to_h_dd};
use ffp::polytope::enumerate::{certified_empty, h_to_v_exact, h_to_v_float};
use ffp::polytope::{HRep, PolytopeError, Status, VRep, cdd, ops};
use ffp::tolerance::Tolerances;

use crate::util::Rng;

pub fn cube_h(d: usize, r: f64) -> HRep {
    let mut h = HRep::new(d);
    for i in 0..d {
        for s in [1.0, -1.0] {
            let mut a = vec![0.0; d];
            a[i] = s;
            h.push(&a, r);
        }
    }
    h
}

pub fn cross_polytope_h(d: usize) -> HRep {
    let mut h = HRep::new(d);
    for mask in 0..(1u32 << d) {
        let a: Vec<f64> = (0..d)
            .map(|i| if mask >> i & 1 == 1 { -1.0 } else { 1.0 })
            .collect();
        h.push(&a, 1.0);
    }
    h
}

fn tol() -> Tolerances {
    Tolerances::default()
}

#[test]
fn cube_in_every_dimension() {
    for d in 1..=6 {
        let p = h_to_v(&cube_h(d, 1.0), &tol()).unwrap();
        assert_eq!(p.status(), Status::Full);
        assert_eq!(p.n_vertices(), 1 << d, "d = {d}");
        assert_eq!(p.n_facets(), 2 * d);
        for inc in &p.incidence {
            assert_eq!(inc.len(), d);
        }
        // Back: the hull of the vertices.
        let q = v_to_h(&p.v, &tol()).unwrap();
        assert_eq!(q.n_facets(), 2 * d);
        assert_eq!(q.n_vertices(), 1 << d);
    }
}

#[test]
fn cross_polytope_6d() {
    let p = h_to_v(&cross_polytope_h(6), &tol()).unwrap();
    assert_eq!(p.n_vertices(), 12);
    assert_eq!(p.n_facets(), 64);
    let q = v_to_h(&p.v, &tol()).unwrap();
    assert_eq!(q.n_facets(), 64);
    assert_eq!(q.n_vertices(), 12);
}

#[test]
fn hull_drops_duplicates_interior_and_face_points() {
    // Cube corners twice, face centres, edge midpoints, the centre.
    let mut v = VRep::new(3);
    for _ in 0..2 {
        for m in 0..8 {
            v.push(&[(m & 1) as f64, (m >> 1 & 1) as f64, (m >> 2 & 1) as f64]);
        }
    }
    for (a, b, c) in [
        (0.5, 0.5, 0.0),
        (0.5, 0.5, 1.0),
        (0.0, 0.5, 0.5),
        (0.5, 0.0, 0.5),
        (0.5, 0.5, 0.5),
        (0.5, 0.0, 0.0),
        (1.0, 1.0, 0.5),
    ] {
        v.push(&[a, b, c]);
    }
    for p in [v_to_h(&v, &tol()).unwrap(), v_to_h_dd(&v, &tol()).unwrap()] {
        assert_eq!(p.n_vertices(), 8);
        assert_eq!(
            p.n_facets(),
            6,
            "coplanar points must give one facet per plane"
        );
        for f in 0..6 {
            assert_eq!(p.facet_vertices(f).len(), 4);
        }
    }
}

#[test]
fn cospherical_points() {
    let mut rng = Rng::new(11);
    let mut v = VRep::new(3);
    for _ in 0..300 {
        let (z, phi): (f64, f64) = (rng.range(-1.0, 1.0), rng.range(0.0, std::f64::consts::TAU));
        let r = (1.0 - z * z).sqrt();
        v.push(&[r * phi.cos(), r * phi.sin(), z]);
    }
    let a = v_to_h(&v, &tol()).unwrap();
    let b = v_to_h_dd(&v, &tol()).unwrap();
    assert_eq!(a.n_vertices(), 300);
    assert_eq!(a.n_vertices(), b.n_vertices());
    assert_eq!(a.n_facets(), b.n_facets());
}

#[test]
fn flat_sets() {
    // A square in 3-D (z = 2): dimension 2, one equality.
    let v = VRep::from_points(
        3,
        [
            [0.0, 0.0, 2.0],
            [1.0, 0.0, 2.0],
            [0.0, 1.0, 2.0],
            [1.0, 1.0, 2.0],
            [0.5, 0.5, 2.0],
        ],
    );
    let p = v_to_h(&v, &tol()).unwrap();
    assert_eq!(p.status(), Status::Flat(2));
    assert_eq!(p.n_vertices(), 4);
    assert_eq!(p.n_facets(), 4);
    assert_eq!(p.h.n_eq(), 1);
    let e = p.h.eq_normal(0);
    assert!((e[2].abs() - 1.0).abs() < 1e-12 && (p.h.eq_offset(0) - 2.0 * e[2]).abs() < 1e-12);
    // A zero-volume H-set: the same square by inequalities z <= 2, -z <= -2.
    let mut h = cube_h(3, 1.0);
    h.push(&[0.0, 0.0, 1.0], 0.25);
    h.push(&[0.0, 0.0, -1.0], -0.25);
    let p = h_to_v(&h, &tol()).unwrap();
    assert_eq!(p.status(), Status::Flat(2));
    assert_eq!(p.n_vertices(), 4);
    assert_eq!(p.n_facets(), 4);
    // A segment and a point.
    let p = v_to_h(
        &VRep::from_points(3, [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 0.5, 0.5]]),
        &tol(),
    )
    .unwrap();
    assert_eq!(p.status(), Status::Flat(1));
    assert_eq!(p.n_vertices(), 2);
    let p = v_to_h(&VRep::from_points(6, [[1.0; 6], [1.0; 6]]), &tol()).unwrap();
    assert_eq!(p.status(), Status::Flat(0));
    assert_eq!(p.n_vertices(), 1);
    assert_eq!(p.h.n_eq(), 6);
}

#[test]
fn equalities_reduce_the_dimension() {
    // 12-D box cut by 6 equalities x_i = x_{i+6}: a 6-D cube.
    let mut h = cube_h(12, 1.0);
    for i in 0..6 {
        let mut a = vec![0.0; 12];
        a[i] = 1.0;
        a[i + 6] = -1.0;
        h.push_eq(&a, 0.0);
    }
    let p = h_to_v(&h, &tol()).unwrap();
    assert_eq!(p.status(), Status::Flat(6));
    assert_eq!(p.n_vertices(), 64);
    assert_eq!(p.n_facets(), 12);
    // Inconsistent equalities: empty.
    let mut h = cube_h(2, 1.0);
    h.push_eq(&[1.0, 0.0], 0.0);
    h.push_eq(&[1.0, 0.0], 0.5);
    assert!(h_to_v(&h, &tol()).unwrap().is_empty());
}

#[test]
fn empty_and_unbounded() {
    let mut h = cube_h(3, 1.0);
    h.push(&[1.0, 1.0, 1.0], -3.5);
    let p = h_to_v(&h, &tol()).unwrap();
    assert!(p.is_empty());
    assert_eq!(p.status(), Status::Empty);
    // Empty intersection of two cubes.
    let mut far = HRep::new(3);
    for (a, b) in cube_h(3, 1.0).rows() {
        let shift = 5.0 * a[0];
        far.push(a, b + shift);
    }
    assert!(
        ops::intersect(&cube_h(3, 1.0), &far, &tol())
            .unwrap()
            .is_empty()
    );
    // Unbounded: a half-space; and a slab with a line.
    let mut h = HRep::new(2);
    h.push(&[1.0, 0.0], 1.0);
    h.push(&[-1.0, 0.0], 1.0);
    h.push(&[0.0, -1.0], 1.0);
    assert_eq!(h_to_v(&h, &tol()), Err(PolytopeError::Unbounded));
    let mut h = HRep::new(2);
    h.push(&[1.0, 0.0], 1.0);
    h.push(&[-1.0, 0.0], 1.0);
    assert_eq!(h_to_v(&h, &tol()), Err(PolytopeError::Unbounded));
    // A line-containing set that is empty is empty, not unbounded.
    let mut h = HRep::new(2);
    h.push(&[1.0, 0.0], -1.0);
    h.push(&[-1.0, 0.0], -1.0);
    assert!(h_to_v(&h, &tol()).unwrap().is_empty());
}

#[test]
fn empty_verdicts_carry_certificates() {
    // A cube's corner cut off by x + y + z <= -3 -+ 1e-6: empty by a sliver,
    // or a tiny simplex left.
    for (cut, empty) in [(-3.0 - 1e-6, true), (-3.0 + 1e-6, false)] {
        let mut h = cube_h(3, 1.0);
        h.push(&[1.0, 1.0, 1.0], cut);
        assert_eq!(certified_empty(&h, &tol()), empty, "cut {cut}");
        assert_eq!(h_to_v(&h, &tol()).unwrap().is_empty(), empty, "cut {cut}");
    }
    // Empty by inconsistent equalities, by a line's two sides, by a single
    // point off a row; not empty: a half-space, a point on its rows.
    let mut h = cube_h(2, 1.0);
    h.push_eq(&[1.0, 0.0], 0.0);
    h.push_eq(&[1.0, 0.0], 0.5);
    assert!(certified_empty(&h, &tol()));
    let mut h = HRep::new(2);
    h.push(&[1.0, 0.0], -1.0);
    h.push(&[-1.0, 0.0], -1.0);
    assert!(certified_empty(&h, &tol()));
    for (b, empty) in [(-0.5, true), (0.5, false)] {
        let mut h = HRep::new(2);
        h.push_eq(&[1.0, 0.0], 0.0);
        h.push_eq(&[0.0, 1.0], 0.0);
        h.push(&[1.0, 1.0], b);
        assert_eq!(certified_empty(&h, &tol()), empty, "b {b}");
    }
    let mut h = HRep::new(2);
    h.push(&[1.0, 0.0], 1.0);
    assert!(!certified_empty(&h, &tol()));
    // Random sets in 3-6 D, about half empty: the certificate agrees with
    // the exact enumeration's verdict, and so does the checked conversion.
    let mut rng = Rng::new(91);
    let (mut empties, mut others) = (0, 0);
    for case in 0..300 {
        let d = 3 + case % 4;
        let mut h = cube_h(d, 1.0);
        for _ in 0..(2 * d) {
            let a: Vec<f64> = (0..d).map(|_| rng.range(-1.0, 1.0)).collect();
            let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
            h.push(&a, rng.range(-0.9, 0.6) * norm);
        }
        let exact = h_to_v_exact(&h, &tol()).unwrap().is_empty();
        assert_eq!(certified_empty(&h, &tol()), exact, "case {case}");
        assert_eq!(h_to_v(&h, &tol()).unwrap().is_empty(), exact, "case {case}");
        if exact { empties += 1 } else { others += 1 }
    }
    assert!(empties > 50 && others > 50, "{empties} empty, {others} not");
}

#[test]
fn tiny_rows_are_real_constraints() {
    // Rows of norm 1e-10 (cdd silently returns the empty set: pycddlib#86).
    let mut h = HRep::new(3);
    for (a, b) in cube_h(3, 1.0).rows() {
        let a: Vec<f64> = a.iter().map(|x| x * 1e-10).collect();
        h.push(&a, b * 1e-10);
    }
    let p = h_to_v(&h, &tol()).unwrap();
    assert_eq!(p.n_vertices(), 8);
    assert!((p.support(&[1.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
}

#[test]
fn nearly_parallel_planes() {
    // Two planes 1e-9 apart in offset and 1e-9 in angle cut a cube corner.
    let mut h = cube_h(3, 1.0);
    h.push(&[1.0, 1.0, 1.0], 2.0);
    h.push(&[1.0, 1.0, 1.0 + 1e-9], 2.0 + 1e-9);
    let p = h_to_v(&h, &tol()).unwrap();
    let s = p.support(&[1.0, 1.0, 1.0]);
    assert!((s - 2.0).abs() < 1e-8, "{s}");
    assert!(p.n_vertices() >= 10);
    // Within the sign threshold (1e-9 of the unit-scaled problem), a vertex
    // may sit on either plane: 1e-9 is the accuracy, not 0.
    for x in p.v.points() {
        assert!(h.violation(x) < 1e-8);
    }
}

#[test]
fn exact_path_agrees_with_float_path() {
    let mut rng = Rng::new(5);
    for d in 2..=5 {
        let mut h = cube_h(d, 1.0);
        for _ in 0..(3 * d) {
            let a: Vec<f64> = (0..d).map(|_| rng.range(-1.0, 1.0)).collect();
            h.push(&a, rng.range(0.3, 1.0));
        }
        let f = h_to_v_float(&h, &tol()).unwrap();
        let e = h_to_v_exact(&h, &tol()).unwrap();
        assert!(e.exact && !f.exact);
        assert_eq!(f.n_vertices(), e.n_vertices(), "d = {d}");
        assert_eq!(f.n_facets(), e.n_facets());
        for _ in 0..20 {
            let u: Vec<f64> = (0..d).map(|_| rng.range(-1.0, 1.0)).collect();
            assert!((f.support(&u) - e.support(&u)).abs() < 1e-9);
        }
    }
}

#[test]
fn cdd_round_trip() {
    let mut h = cube_h(3, 1.0);
    h.push_eq(&[1.0, -1.0, 0.0], 0.0);
    let text = cdd::write_ine(&h);
    assert!(text.contains("linearity 1 7"));
    let back = cdd::read_ine(&text).unwrap();
    assert_eq!(back, h);
    let p = h_to_v(&h, &tol()).unwrap();
    let ext = cdd::write_ext(&p.v);
    assert_eq!(cdd::read_ext(&ext).unwrap(), p.v);
    // A cddlib-style file with rationals and comments.
    let ine =
        "* a triangle\nH-representation\nbegin\n 3 3 rational\n 0 1 0\n 0 0 1\n 1/2 -1 -1\nend\n";
    let t = h_to_v(&cdd::read_ine(ine).unwrap(), &tol()).unwrap();
    assert_eq!(t.n_vertices(), 3);
    assert!((t.support(&[1.0, 0.0]) - 0.5).abs() < 1e-15);
    assert!(cdd::read_ine("H-representation\nbegin\n 2 3 real\n 1 2\nend\n").is_err());
    assert!(cdd::read_ext("V-representation\nbegin\n 1 3 real\n 0 1 0\nend\n").is_err());
}

#[test]
fn doubtful_float_result_is_recomputed_exactly() {
    // A corner of the cube cut off by a plane 1e-4 from the corner. With a
    // sign threshold of 1e-2 the floating-point DD cannot see the cut: the
    // checks notice, and the exact path gives the right polytope. Such a
    // threshold (above the feasibility slack) is refused by the checked
    // conversion, so the float enumeration is run alone here.
    let mut h = cube_h(3, 1.0);
    h.push(&[1.0, 1.0, 1.0], 3.0 - 1e-4);
    let sloppy = Tolerances {
        zero: 1e-2,
        ..Tolerances::default()
    };
    assert!(matches!(
        h_to_v(&h, &sloppy),
        Err(PolytopeError::InvalidTolerance(_))
    ));
    let float = ffp::polytope::enumerate::h_to_v_float(&h, &sloppy).unwrap();
    assert!(ffp::polytope::checks::verify(&float, Some(&h), &tol()).is_err());
    let p = ffp::polytope::enumerate::h_to_v_exact(&h, &tol()).unwrap();
    assert!(p.exact);
    assert_eq!(p.n_vertices(), 10);
    assert_eq!(p.n_facets(), 7);
    for x in p.v.points() {
        assert!(h.violation(x) < 1e-12);
    }
    // With the default tolerances the float path is right by itself.
    let q = h_to_v(&h, &tol()).unwrap();
    assert!(!q.exact);
    assert_eq!(q.n_vertices(), 10);
}

#[test]
fn near_coplanar_fans_merge_for_reports() {
    use ffp::polytope::clean::merge_close;
    // Two planes 1e-12 apart in angle, crossing along a line through the
    // middle of the corner cut: the exact polytope has both (8 facets, two
    // extra vertices where the crossing line meets the cube faces).
    let e = 1e-12;
    let mut h = cube_h(3, 1.0);
    h.push(&[1.0, 1.0, 1.0], 2.0);
    h.push(&[1.0 + e, 1.0 + e, 1.0 - 2.0 * e], 2.0);
    let p = h_to_v_exact(&h, &tol()).unwrap();
    assert_eq!(p.n_facets(), 8);
    assert_eq!(p.n_vertices(), 12);
    let m = merge_close(p.clone(), &tol());
    assert_eq!(m.n_facets(), 7);
    assert_eq!(m.n_vertices(), 10);
    for u in [[1.0, 1.0, 1.0], [0.3, -0.2, 1.0], [-1.0, 0.5, 0.2]] {
        assert!((m.support(&u) - p.support(&u)).abs() < 1e-9);
    }
}

#[test]
fn flat_six_d_sum_of_two_leg_polytopes() {
    // Two ANYmal stance legs' force polytopes mapped to wrench space: their
    // Minkowski sum is 5-dimensional in R^6 (pycapacity fails on it with
    // Qhull's QH6023). Vertex sum + hull and the face-tuple H-representation
    // must agree, and both report the one equality.
    use ffp::polytope::minkowski_h::minkowski_images_h;
    use ffp::{Workspace, solver, statics};
    let case = crate::util::case("b28_two_stance_flat");
    let mut ws = Workspace::new(&case.model);
    statics::evaluate(&case.model, &mut ws, &case.config);
    let problem = solver::Problem::new(&case.model, &ws, &case.config);
    let mut legs = Vec::new();
    let mut maps = Vec::new();
    let mut images = Vec::new();
    for s in &problem.stance {
        let mut h = HRep::new(3);
        for (a, b) in s.fcp_rows(problem.pyramid_faces) {
            h.push(a.as_slice(), b);
        }
        let p = h_to_v(&h, &tol()).unwrap();
        let p_ = s.p;
        let g = nalgebra::DMatrix::from_row_slice(
            6,
            3,
            &[
                1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -p_.z, p_.y, p_.z, 0.0, -p_.x,
                -p_.y, p_.x, 0.0,
            ],
        );
        let img = ops::affine_image(&p.v, &g, &[0.0; 6], &tol()).unwrap();
        assert_eq!(img.aff_dim, 3);
        images.push(img.v.clone());
        legs.push(p);
        maps.push(g);
    }
    let sum = ops::minkowski_sum(&[&images[0], &images[1]], &tol()).unwrap();
    assert_eq!(sum.status(), Status::Flat(5));
    assert_eq!(sum.h.n_eq(), 1);
    let parts: Vec<(&ffp::polytope::Polytope, &nalgebra::DMatrix<f64>)> =
        legs.iter().zip(&maps).collect();
    let h = minkowski_images_h(&parts, &tol()).unwrap();
    assert_eq!(h.n_eq(), 1);
    assert_eq!(h.len(), sum.n_facets());
    let back = h_to_v(&h, &tol()).unwrap();
    let mut rng = Rng::new(28);
    for _ in 0..50 {
        let u: Vec<f64> = (0..6).map(|_| rng.range(-1.0, 1.0)).collect();
        let (a, b) = (sum.support(&u), back.support(&u));
        assert!((a - b).abs() <= 1e-7 * a.abs().max(1.0), "{a} vs {b}");
        let want = images[0].support(&u) + images[1].support(&u);
        assert!((a - want).abs() <= 1e-7 * want.abs().max(1.0));
    }
}

#[test]
fn hull3_agrees_with_parry_on_points_in_general_position() {
    // parry (the user's named geometry crate) as an independent 3-D check.
    // Only on full, well-spread point sets: parry flattens thin hulls, which
    // is why it is not the engine.
    use parry3d_f64::math::Vector3 as PVec;
    let mut rng = Rng::new(31);
    for n in [10, 50, 400] {
        let mut v = VRep::new(3);
        let mut pv = Vec::new();
        for _ in 0..n {
            let p = [
                rng.range(-1.0, 1.0),
                rng.range(-2.0, 2.0),
                rng.range(-0.5, 0.5),
            ];
            v.push(&p);
            pv.push(PVec::new(p[0], p[1], p[2]));
        }
        let ours = v_to_h(&v, &tol()).unwrap();
        let (verts, tris) = parry3d_f64::transformation::convex_hull(&pv);
        assert_eq!(ours.n_vertices(), verts.len(), "n = {n}");
        // Points in general position: every facet is a triangle.
        assert_eq!(ours.n_facets(), tris.len());
        for _ in 0..20 {
            let u = [
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ];
            let theirs = verts
                .iter()
                .map(|p| u[0] * p.x + u[1] * p.y + u[2] * p.z)
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((ours.support(&u) - theirs).abs() < 1e-12);
        }
    }
}

#[test]
fn completeness_check_catches_missing_and_extra_vertices() {
    use ffp::polytope::convert::enumeration_complete as complete;
    // Cross-polytopes: every vertex lies on 2^(d-1) > d facets (degenerate),
    // where the vertex-degree check is weak and this one runs.
    for d in [3, 4, 5] {
        let p = h_to_v(&cross_polytope_h(d), &tol()).unwrap();
        assert_eq!(p.n_vertices(), 2 * d);
        assert_eq!(complete(&p, &tol()), Ok(()), "d = {d}");
        // One vertex dropped: every point left satisfies every facet.
        let mut missing = p.clone();
        let mut v = VRep::new(d);
        for k in 1..p.n_vertices() {
            v.push(p.v.point(k));
        }
        missing.v = v;
        missing.incidence.remove(0);
        assert!(
            complete(&missing, &tol()).is_err(),
            "d = {d}: missing vertex"
        );
        // A point that is no vertex (the centre) listed as one.
        let mut extra = p.clone();
        extra.v.push(&vec![0.0; d]);
        extra.incidence.push(Vec::new());
        assert!(complete(&extra, &tol()).is_err(), "d = {d}: extra point");
    }
    // A simple polytope (the cube) is left to the vertex-degree check.
    let cube = h_to_v(&cube_h(4, 1.0), &tol()).unwrap();
    let mut missing = cube.clone();
    missing.v = VRep::from_points(4, (1..16).map(|k| cube.v.point(k)));
    missing.incidence.remove(0);
    assert!(ffp::polytope::checks::verify(&missing, None, &tol()).is_err());
}

#[test]
fn edge_closure_check_catches_a_dropped_3d_vertex() {
    use ffp::polytope::checks::verify;
    // A cube and an octahedron (one-word facet sets; an octahedron's facets
    // also meet three others in a vertex only, which must not count) and a
    // prism over a 70-gon (72 facets: the counting path). Without one
    // vertex, every point left of the cube or prism satisfies every facet
    // and the incidences are true, but the facets through the lost vertex
    // meet one facet too few in an edge.
    let cube = h_to_v(&cube_h(3, 1.0), &tol()).unwrap();
    let octahedron = h_to_v(&cross_polytope_h(3), &tol()).unwrap();
    let n = 70;
    let ring = (0..n).flat_map(|k| {
        let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        [[a.cos(), a.sin(), -1.0], [a.cos(), a.sin(), 1.0]]
    });
    let prism = v_to_h(&VRep::from_points(3, ring), &tol()).unwrap();
    assert_eq!(prism.n_facets(), n + 2);
    assert_eq!(verify(&octahedron, None, &tol()), Ok(()));
    for p in [cube, prism] {
        assert_eq!(verify(&p, None, &tol()), Ok(()));
        let mut missing = p.clone();
        missing.v = VRep::from_points(3, (1..p.n_vertices()).map(|k| p.v.point(k)));
        missing.incidence.remove(0);
        let err = verify(&missing, None, &tol()).unwrap_err();
        assert!(err.0.contains("in an edge"), "{err}");
    }
}

#[test]
fn close_sign_calls_are_counted() {
    use ffp::polytope::dd::extreme_rays;
    // The square |x|, |y| <= 1 with a row x + y <= c, homogenised as
    // (a, -b) . (x, t) <= 0 with t >= 0.
    let rays = |c: f64| {
        let rows = [
            [1.0, 0.0, -1.0],
            [-1.0, 0.0, -1.0],
            [0.0, 1.0, -1.0],
            [0.0, -1.0, -1.0],
            [1.0, 1.0, -c],
            [0.0, 0.0, -1.0],
        ];
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        extreme_rays(&flat, 3, &[0, 1, 2, 3, 4, 5], &tol()).unwrap()
    };
    // Far from the corner (1, 1): every decision is clear.
    assert_eq!(rays(3.0).close_calls, 0);
    // 1e-10 past it: the corner's value on that row is a close call, so
    // h_to_v would also run its completeness check.
    assert!(rays(2.0 + 1e-10).close_calls > 0);
}

#[test]
fn solving_many_right_hand_sides_equals_solving_each() {
    use ffp::polytope::linalg::{solve, solve_many};
    let mut rng = Rng::new(17);
    for n in 1..=7 {
        for k in 1..=n {
            let a: Vec<f64> = (0..n * n).map(|_| rng.range(-1.0, 1.0)).collect();
            let rhs: Vec<f64> = (0..n * k).map(|_| rng.range(-1.0, 1.0)).collect();
            let all = solve_many(&a, &rhs, n, k).expect("random systems are regular");
            for q in 0..k {
                let col: Vec<f64> = (0..n).map(|i| rhs[i * k + q]).collect();
                let one = solve(&a, &col, n).expect("regular");
                for i in 0..n {
                    // The same operations in the same order: bit for bit.
                    assert_eq!(all[i * k + q].to_bits(), one[i].to_bits(), "n {n} k {k}");
                }
            }
        }
    }
    // A singular matrix is refused by both.
    let a = [1.0, 2.0, 2.0, 4.0];
    assert!(solve_many(&a, &[1.0, 0.0, 0.0, 1.0], 2, 2).is_none());
    assert!(solve(&a, &[1.0, 0.0], 2).is_none());
}

/// Issue #16: a row whose normal is rounding noise (a condition that holds
/// whatever x is, written with a ~1e-17 normal) has a normalised offset
/// ~1e16 times the others'; the floating-point enumeration, scaled by it,
/// once returned a single vertex, and its soundness checks passed. A result
/// flatter than its equalities leave it now goes to the exact path, which
/// finds the cube; without the fallback it is refused.
#[test]
fn a_noise_row_does_not_flatten_the_polytope() {
    let mut h = cube_h(3, 1.0);
    h.push(&[1e-17, -2e-17, 3e-17], 1.0);
    let p = h_to_v(&h, &tol()).unwrap();
    assert_eq!(p.status(), Status::Full);
    assert_eq!(p.n_vertices(), 8);
    assert_eq!(p.n_facets(), 6);
    let strict = Tolerances {
        exact_fallback: false,
        ..tol()
    };
    match h_to_v(&h, &strict) {
        Ok(p) => assert_eq!((p.aff_dim, p.n_vertices()), (3, 8)),
        Err(e) => assert!(matches!(e, PolytopeError::Numerical(_)), "{e}"),
    }
}

/// Points on the moment curve (t, t^2, ..., t^d), t = 1..n: the cyclic
/// polytope, n vertices, n / (n - m) * C(n - m, m) facets for d = 2m
/// (Gale's evenness condition). Its coordinates span ten orders of
/// magnitude in 10-D, where a flatness test on raw coordinates once called
/// it flat (issue #16).
fn moment_curve(d: usize, n: usize) -> VRep {
    let pts: Vec<Vec<f64>> = (1..=n)
        .map(|t| (1..=d as i32).map(|k| (t as f64).powi(k)).collect())
        .collect();
    VRep::from_points(d, pts)
}

fn binomial(n: usize, k: usize) -> usize {
    (0..k).fold(1, |acc, i| acc * (n - i) / (i + 1))
}

#[test]
fn cyclic_polytopes_in_even_dimensions() {
    let mut right = 0;
    for (d, n) in [(4, 8), (6, 10), (8, 11), (8, 12), (10, 12), (10, 13)] {
        let m = d / 2;
        let facets = n * binomial(n - m, m) / (n - m);
        let v = moment_curve(d, n);
        // Right, or (past what the floating-point rank tests resolve,
        // 8-D and up here) refused: never another polytope.
        match v_to_h(&v, &tol()) {
            Ok(p) => {
                assert_eq!(p.aff_dim, d as i32, "C({n}, {d})");
                assert_eq!(p.n_vertices(), n, "C({n}, {d})");
                assert_eq!(p.n_facets(), facets, "C({n}, {d})");
                right += 1;
            }
            Err(e) => {
                assert!(d >= 8, "C({n}, {d}) refused: {e}");
                assert!(matches!(e, PolytopeError::Numerical(_)), "C({n}, {d}): {e}");
            }
        }
    }
    assert!(right >= 2, "{right}");
}

/// Issue #16: cddlib's format is free: a row may wrap over lines, and text
/// before `begin` that is no option (cddlib's own output report) is
/// skipped. An integer beyond 2^53 cannot be a double exactly: refused.
#[test]
fn cdd_files_as_cddlib_reads_them() {
    let text = "* cddlib output report\nThe number of rows is 6\n\
                H-representation\nbegin\n 6 4 integer\n\
                1 -1 0\n 0\n1 1 0 0 1 0\n -1 0\n1 0 1 0 1 0\n 0 -1\n1 0 0 1\nend\n";
    let h = cdd::read_ine(text).unwrap();
    assert_eq!((h.dim(), h.len()), (3, 6));
    let p = h_to_v(&h, &tol()).unwrap();
    assert_eq!((p.n_vertices(), p.n_facets()), (8, 6));
    // A row short of numbers at the end is an error naming the count.
    let short = text.replace("1 0 0 1\nend", "1 0 0\nend");
    let e = cdd::read_ine(&short).unwrap_err();
    assert!(e.to_string().contains("23 numbers"), "{e}");
    let big = text.replace("1 -1 0\n 0", "9007199254740993 -1 0\n 0");
    let e = cdd::read_ine(&big).unwrap_err();
    assert!(e.to_string().contains("2^53"), "{e}");
    // 2^53 itself is exact.
    let ok = text.replace("1 -1 0\n 0", "9007199254740992 -1 0\n 0");
    assert!(cdd::read_ine(&ok).is_ok());
}

/// Issue #16: a thin product (triangle x [0, eps]) through the exact path:
/// the exact vertices decide the dimension and the facets, however thin.
#[test]
fn thin_products_through_the_exact_path() {
    let thin = |eps: f64| {
        let mut h = HRep::new(3);
        h.push(&[-1.0, 0.0, 0.0], 0.0);
        h.push(&[0.0, -1.0, 0.0], 0.0);
        h.push(&[1.0, 1.0, 0.0], 1.0);
        h.push(&[0.0, 0.0, -1.0], 0.0);
        h.push(&[0.0, 0.0, 1.0], eps);
        h
    };
    for eps in [1e-6, 1e-12, 1e-15] {
        let p = h_to_v_exact(&thin(eps), &tol()).unwrap();
        assert_eq!(
            (p.aff_dim, p.n_vertices(), p.n_facets()),
            (3, 6, 5),
            "{eps}"
        );
        assert!(p.exact);
    }
}

/// Issue #16, cddlib's kkd family: a slab `0 <= a . x <= 1` with integer
/// `a` of size ~1e13 (so 1e-13 of the cube thick) through the 4-cube. The
/// floating-point path sees a flat section; the exact path must return the
/// full-dimensional slab with both sections' vertices. Expected counts
/// come from integer arithmetic: the plane `a . x = c` meets the cube edge
/// along `x_i` (the other coordinates at signs `s_j`) inside iff
/// `|c - sum_{j != i} a_j s_j| < |a_i|`; the cube facet `x_i = s` is a facet
/// of the slab iff the slab meets its interior.
#[test]
fn a_thin_slab_is_full_dimensional_with_both_sections() {
    let ints: [[i64; 4]; 3] = [
        [
            3_976_210_973_720,
            -5_964_591_245_895,
            3_380_250_847_550,
            1_611_103_228_286,
        ],
        [
            7_000_000_000_001,
            2_999_999_999_999,
            -4_000_000_000_003,
            1_000_000_000_007,
        ],
        [
            1_234_567_890_123,
            2_345_678_901_234,
            3_456_789_012_345,
            -4_567_890_123_456,
        ],
    ];
    let mut exact_route = 0;
    for a in ints {
        let af: Vec<f64> = a.iter().map(|&x| x as f64).collect();
        let mut h = cube_h(4, 1.0);
        h.push(&af, 1.0);
        h.push(&af.iter().map(|x| -x).collect::<Vec<_>>(), 0.0);
        let mut vertices = 0;
        for c in [0i128, 1] {
            for i in 0..4 {
                for signs in 0..8u32 {
                    let mut rest = 0i128;
                    let mut bit = 0;
                    for (j, &aj) in a.iter().enumerate() {
                        if j != i {
                            let s = if signs >> bit & 1 == 1 { 1 } else { -1 };
                            rest += s * aj as i128;
                            bit += 1;
                        }
                    }
                    if (c - rest).abs() < (a[i] as i128).abs() {
                        vertices += 1;
                    }
                }
            }
        }
        let mut facets = 2;
        for i in 0..4 {
            let others: i128 = (0..4)
                .filter(|&j| j != i)
                .map(|j| (a[j] as i128).abs())
                .sum();
            for s in [1i128, -1] {
                let at = s * a[i] as i128;
                if at - others < 1 && at + others > 0 {
                    facets += 1;
                }
            }
        }
        let p = h_to_v_exact(&h, &tol()).unwrap();
        assert_eq!(
            (p.aff_dim, p.n_vertices(), p.n_facets()),
            (4, vertices, facets),
            "{a:?}"
        );
        // Both sections: every vertex on one of the slab's planes.
        for x in p.v.points() {
            let ax: f64 = x.iter().zip(&af).map(|(x, a)| x * a).sum();
            assert!(ax.abs() < 1e-2 || (ax - 1.0).abs() < 1e-2, "{a:?}: {ax}");
        }
        // With the floating-point path first: the exact slab (its flat
        // section failed a row, as kkd18_4's does), or (the documented
        // thinness rule) the flat section itself when it satisfies every
        // row, as close to the slab as rounding: never another polytope.
        let q = h_to_v(&h, &tol()).unwrap();
        if q.aff_dim == 4 {
            assert_eq!((q.n_vertices(), q.n_facets()), (vertices, facets), "{a:?}");
            assert!(q.exact, "{a:?}");
            exact_route += 1;
        } else {
            assert_eq!(q.aff_dim, 3, "{a:?}");
            for x in q.v.points() {
                assert!(h.violation(x) <= 1e-9, "{a:?}");
            }
            let mut rng = Rng::new(7);
            for _ in 0..100 {
                let u: Vec<f64> = (0..4).map(|_| rng.range(-1.0, 1.0)).collect();
                assert!((q.support(&u) - p.support(&u)).abs() < 1e-9, "{a:?}");
            }
        }
    }
    // The first is kkd18_4's slab direction; its flat section fails a row.
    assert!(exact_route >= 1);
}

/// The 600-cell's 120 vertices (unit length): the 8 permutations of
/// (+-1, 0, 0, 0), the 16 of (+-1/2, ...) and the 96 even permutations of
/// (+-phi, +-1, +-1/phi, 0) / 2.
fn six_hundred_cell() -> Vec<[f64; 4]> {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v = Vec::new();
    for i in 0..4 {
        for s in [1.0, -1.0] {
            let mut x = [0.0; 4];
            x[i] = s;
            v.push(x);
        }
    }
    for m in 0..16 {
        v.push(std::array::from_fn(|i| {
            if m >> i & 1 == 1 { 0.5 } else { -0.5 }
        }));
    }
    let base = [phi / 2.0, 0.5, 0.5 / phi, 0.0];
    let mut perm = [0usize, 1, 2, 3];
    let mut even = Vec::new();
    // Heap's algorithm over the 24 permutations, keeping the even ones.
    fn heap(k: usize, p: &mut [usize; 4], out: &mut Vec<[usize; 4]>) {
        if k == 1 {
            let inversions = (0..4)
                .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
                .filter(|&(i, j)| p[i] > p[j])
                .count();
            if inversions.is_multiple_of(2) {
                out.push(*p);
            }
            return;
        }
        for i in 0..k {
            heap(k - 1, p, out);
            let j = if k.is_multiple_of(2) { i } else { 0 };
            p.swap(j, k - 1);
        }
    }
    heap(4, &mut perm, &mut even);
    assert_eq!(even.len(), 12);
    for p in &even {
        for m in 0..8 {
            let signed = [
                if m & 1 == 1 { -base[0] } else { base[0] },
                if m & 2 == 2 { -base[1] } else { base[1] },
                if m & 4 == 4 { -base[2] } else { base[2] },
                0.0,
            ];
            v.push(std::array::from_fn(|i| signed[p[i]]));
        }
    }
    v
}

/// Issue #16, regular 4-polytopes: the 600-cell (120 vertices, 600
/// tetrahedra) and its polar the 120-cell (600 vertices, 120 dodecahedra,
/// cddlib's degenerate 600-vertex example). Cross-check between the two
/// directions: the 120-cell's vertices are the 600-cell's facets `a . x <=
/// b` as points `a / b`.
#[test]
fn the_600_cell_and_its_polar_the_120_cell() {
    let v = six_hundred_cell();
    assert_eq!(v.len(), 120);
    let cell600 = v_to_h(&VRep::from_points(4, v.iter()), &tol()).unwrap();
    assert_eq!(
        (cell600.aff_dim, cell600.n_vertices(), cell600.n_facets()),
        (4, 120, 600)
    );
    let mut h = HRep::new(4);
    for x in &v {
        h.push(x, 1.0);
    }
    let cell120 = h_to_v(&h, &tol()).unwrap();
    assert_eq!(
        (cell120.aff_dim, cell120.n_vertices(), cell120.n_facets()),
        (4, 600, 120)
    );
    for f in 0..cell600.n_facets() {
        let (a, b) = (cell600.h.normal(f), cell600.h.offset(f));
        let w: Vec<f64> = a.iter().map(|x| x / b).collect();
        let near = cell120
            .v
            .points()
            .any(|y| y.iter().zip(&w).all(|(p, q)| (p - q).abs() < 1e-9));
        assert!(
            near,
            "facet {f} of the 600-cell: {w:?} is no 120-cell vertex"
        );
    }
    // The 24-cell is self-dual: 24 vertices, 24 facets.
    let mut c24 = Vec::new();
    for i in 0..4 {
        for j in i + 1..4 {
            for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut x = [0.0; 4];
                x[i] = si;
                x[j] = sj;
                c24.push(x);
            }
        }
    }
    let p = v_to_h(&VRep::from_points(4, c24.iter()), &tol()).unwrap();
    assert_eq!((p.n_vertices(), p.n_facets()), (24, 24));
}

/// Issue #16: an unbounded 9-D set of 10^4 rows (every normal has a_0 <= 0,
/// so +e_0 recedes) is refused as unbounded by the LPs before the double
/// description (whose intermediate cone would grow past any budget); a
/// bounded set and an empty one in the same dimensions are unaffected.
#[test]
fn unbounded_high_dimensional_sets_are_refused_before_the_enumeration() {
    let mut rng = Rng::new(916);
    let mut h = HRep::new(9);
    for _ in 0..10_000 {
        let mut a: Vec<f64> = (0..9).map(|_| rng.range(-1.0, 1.0)).collect();
        a[0] = -a[0].abs();
        h.push(&a, rng.range(1.0, 2.0));
    }
    assert_eq!(h_to_v(&h, &tol()).unwrap_err(), PolytopeError::Unbounded);
    let p = h_to_v(&cube_h(9, 1.0), &tol()).unwrap();
    assert_eq!((p.n_vertices(), p.n_facets()), (512, 18));
    let p = h_to_v(&cross_polytope_h(8), &tol()).unwrap();
    assert_eq!((p.n_vertices(), p.n_facets()), (16, 256));
    // Empty although it recedes: x_0 >= 1 and x_0 <= -1, nothing on x_1..
    let mut e = HRep::new(9);
    e.push(&[-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], -1.0);
    e.push(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], -1.0);
    for i in 1..9 {
        let mut a = vec![0.0; 9];
        a[i] = 1.0;
        e.push(&a, 1.0);
        a[i] = -1.0;
        e.push(&a, 1.0);
    }
    assert!(h_to_v(&e, &tol()).unwrap().is_empty());
}

/// Issue #16: a hull whose double description passes `dd::MAX_RAYS`
/// intermediate rays (2000 random points on the 24-D sphere, as cddlib's
/// 24-D example with 3461 points) is refused as too large, within seconds,
/// instead of running for hours.
#[test]
fn a_hull_too_large_is_refused_early() {
    let mut rng = Rng::new(24);
    let mut v = VRep::new(24);
    for _ in 0..2000 {
        let x: Vec<f64> = (0..24).map(|_| rng.range(-1.0, 1.0)).collect();
        let n = x.iter().map(|a| a * a).sum::<f64>().sqrt();
        v.push(&x.iter().map(|a| a / n).collect::<Vec<_>>());
    }
    match v_to_h(&v, &tol()) {
        Err(PolytopeError::TooLarge(why)) => assert!(why.contains("intermediate rays"), "{why}"),
        other => panic!("{:?}", other.map(|p| p.n_facets())),
    }
}

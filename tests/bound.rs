//! The haptic bound (issue #7): the joystick bound is the mapped force
//! bound; walls are zero inside, grow monotonically past the margin and
//! never exceed the device limit; dead band and gripper gating; CoM
//! stiffening only toward an edge; bad inputs give a status.

use ffp::solver::Method;
use ffp::table::{CellData, encode};
use ffp_lookup::bound::{Bound, ForcePolytope, Input, MAX_FEET, Output, Settings, Source, Status};
use ffp_lookup::{CellStatus, Table};

use crate::util::{self, Rng};

/// The FFP of case b01 as a force polytope, each facet pushed out by
/// `grow` newtons (b01's +z facet is only 0.82 N from the origin).
pub fn b01_polytope_grown(grow: f64) -> ForcePolytope {
    let (s, _) = util::solve(&util::case("b01_nominal_LF"), Method::Lifted);
    let mut p = ForcePolytope::default();
    for (a, b) in s.polytope.h.rows() {
        p.push([a[0], a[1], a[2]], b + grow).unwrap();
    }
    p
}

/// The FFP of case b01 as a force polytope.
pub fn b01_polytope() -> ForcePolytope {
    b01_polytope_grown(0.0)
}

fn rotation(rng: &mut Rng) -> [[f64; 3]; 3] {
    // A random rotation from a random unit quaternion.
    let mut q = [0.0; 4];
    for x in q.iter_mut() {
        *x = rng.range(-1.0, 1.0);
    }
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn input<'a>(p: &'a ForcePolytope, pos: [f64; 3]) -> Input<'a> {
    Input {
        position: pos,
        velocity: [0.0; 3],
        gripper: true,
        source: Source::Polytope(p),
        foot_error: [0.0; 3],
        com: [0.0; 2],
        // The CoM's ground point moves by 0.1 of the horizontal foot offset.
        com_map: [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0]],
        feet: [[0.0; 2]; MAX_FEET],
        n_feet: 0,
    }
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `K alpha R p`: the force a joystick position commands.
fn force_of(s: &Settings, p: &[f64; 3]) -> [f64; 3] {
    let r = &s.device_to_world;
    let e: Vec<f64> = (0..3)
        .map(|i| s.scaling * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]))
        .collect();
    [
        s.stiffness[0] * e[0],
        s.stiffness[1] * e[1],
        s.stiffness[2] * e[2],
    ]
}

#[test]
fn joystick_facets_are_the_mapped_force_facets() {
    let fp = b01_polytope();
    let mut rng = Rng::new(41);
    for _ in 0..20 {
        let settings = Settings {
            stiffness: [
                rng.range(200.0, 2000.0),
                rng.range(200.0, 2000.0),
                rng.range(200.0, 2000.0),
            ],
            scaling: rng.range(0.5, 4.0),
            device_to_world: rotation(&mut rng),
            shrink: rng.range(0.5, 1.0),
            ..Settings::default()
        };
        let mut b = Bound::new(settings);
        let mut out = Output::default();
        assert_eq!(b.update(&input(&fp, [0.0; 3]), &mut out), Status::Ok);
        assert_eq!(b.n_rows(), fp.len());
        for k in 0..b.n_rows() {
            let (n, d) = b.joystick_facet(k).unwrap();
            let (a, bk) = fp.row(k).unwrap();
            assert!((norm(&n) - 1.0).abs() < 1e-12);
            // A point on the joystick facet, moved along the facet plane.
            let t = [
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ];
            let tn = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
            let p = [
                d * n[0] + 0.01 * (t[0] - tn * n[0]),
                d * n[1] + 0.01 * (t[1] - tn * n[1]),
                d * n[2] + 0.01 * (t[2] - tn * n[2]),
            ];
            let f = force_of(&settings, &p);
            let af = a[0] * f[0] + a[1] * f[1] + a[2] * f[2];
            assert!(
                (af - settings.shrink * bk).abs() <= 1e-9 * (1.0 + bk.abs()),
                "facet {k}: a.f = {af}, s b = {}",
                settings.shrink * bk
            );
        }
        // The commanded offset is always inside s * FFP.
        for _ in 0..50 {
            let p = [
                rng.range(-0.6, 0.6),
                rng.range(-0.6, 0.6),
                rng.range(-0.6, 0.6),
            ];
            let mut out = Output::default();
            assert_eq!(b.update(&input(&fp, p), &mut out), Status::Ok);
            let e = out.foot_offset;
            let f = [
                settings.stiffness[0] * e[0],
                settings.stiffness[1] * e[1],
                settings.stiffness[2] * e[2],
            ];
            for k in 0..fp.len() {
                let (a, bk) = fp.row(k).unwrap();
                let af = a[0] * f[0] + a[1] * f[1] + a[2] * f[2];
                assert!(
                    af <= settings.shrink * bk + 1e-9 * (1.0 + bk.abs()),
                    "offset leaves s FFP"
                );
            }
        }
    }
}

#[test]
fn wall_is_zero_inside_monotone_past_the_margin_and_saturated() {
    let fp = b01_polytope_grown(30.0);
    let settings = Settings::default();
    let mut b = Bound::new(settings);
    let mut out = Output::default();
    // The centre is inside, away from every facet: no force at all.
    assert_eq!(b.update(&input(&fp, [0.0; 3]), &mut out), Status::Ok);
    let joy: Vec<([f64; 3], f64)> = (0..b.n_rows())
        .map(|k| b.joystick_facet(k).unwrap())
        .collect();
    let inside_by = joy.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
    assert!(
        inside_by > settings.wall_margin,
        "the centre is {inside_by} m inside"
    );
    assert_eq!(out.device_force, [0.0; 3]);
    assert_eq!(out.active_count, 0);
    assert!(!out.near && !out.outside);
    // Walk out along the normal of the facet farthest from the centre's
    // neighbours: along each facet normal, through the margin and past it.
    for (k, &(n, d)) in joy.iter().enumerate() {
        let mut last = 0.0;
        let mut started = false;
        for i in 0..400 {
            let r = d - 2.0 * settings.wall_margin + i as f64 * 0.0001;
            let p = [r * n[0], r * n[1], r * n[2]];
            b.update(&input(&fp, p), &mut out);
            let m = norm(&out.device_force);
            assert!(
                m <= settings.force_limit + 1e-9,
                "facet {k}: {m} N over the limit"
            );
            assert!(
                m >= last - 1e-9,
                "facet {k}: force fell from {last} to {m} at {r}"
            );
            if r < d - settings.wall_margin - 1e-12 && !started {
                // Before this facet's margin only a nearer facet may act.
                assert!(m == 0.0 || out.active_facets & !(1u64 << k) != 0);
            }
            if r > d - settings.wall_margin {
                started = true;
                assert!(
                    out.active_facets & (1u64 << k) != 0,
                    "facet {k} not active at {r}"
                );
                assert!(out.near);
            }
            // The wall pushes back: never along the outward normal.
            let along = out.device_force[0] * n[0]
                + out.device_force[1] * n[1]
                + out.device_force[2] * n[2];
            assert!(along <= 1e-9);
            last = m;
        }
        assert!(out.outside);
        assert!(
            (last - settings.force_limit).abs() < 1e-6,
            "facet {k} saturates at {last}"
        );
    }
    // Damping acts only on velocity into the wall.
    let (n, d) = joy[0];
    let r = d - 0.5 * settings.wall_margin;
    let mut inp = input(&fp, [r * n[0], r * n[1], r * n[2]]);
    b.update(&inp, &mut out);
    let still = norm(&out.device_force);
    inp.velocity = [0.05 * n[0], 0.05 * n[1], 0.05 * n[2]];
    b.update(&inp, &mut out);
    assert!(norm(&out.device_force) > still);
    inp.velocity = [-0.05 * n[0], -0.05 * n[1], -0.05 * n[2]];
    b.update(&inp, &mut out);
    assert!((norm(&out.device_force) - still).abs() < 1e-9);
}

#[test]
fn dead_band_and_gripper_gating() {
    let fp = b01_polytope_grown(30.0);
    let settings = Settings::default();
    let mut b = Bound::new(settings);
    let mut out = Output::default();
    let k = settings.stiffness[0];
    let mut inp = input(&fp, [0.0; 3]);
    // Contact force K e = (4, -6, 10) N: x is inside the 5 N dead band.
    inp.foot_error = [4.0 / k, -6.0 / k, 10.0 / k];
    b.update(&inp, &mut out);
    let g = settings.feedback_gain;
    let want = [0.0, 6.0 * g, -10.0 * g];
    for i in 0..3 {
        assert!(
            (out.device_force[i] - want[i]).abs() < 1e-12,
            "{:?} vs {want:?}",
            out.device_force
        );
    }
    // Below the dead band on every axis: nothing.
    inp.foot_error = [4.0 / k, -4.9 / k, 1.0 / k];
    b.update(&inp, &mut out);
    assert_eq!(out.device_force, [0.0; 3]);
    // Gripper open: no feedback, the device is pulled to its centre.
    inp.foot_error = [40.0 / k, 0.0, 0.0];
    inp.gripper = false;
    inp.position = [0.01, -0.02, 0.0];
    inp.velocity = [0.1, 0.0, 0.0];
    b.update(&inp, &mut out);
    let want = [
        -settings.centering_stiffness * 0.01 - settings.centering_damping * 0.1,
        settings.centering_stiffness * 0.02,
        0.0,
    ];
    for i in 0..3 {
        assert!(
            (out.device_force[i] - want[i]).abs() < 1e-12,
            "{:?} vs {want:?}",
            out.device_force
        );
    }
}

#[test]
fn com_bound_stiffens_only_toward_the_edge() {
    // A big force polytope, so only the CoM bound acts.
    let mut fp = ForcePolytope::default();
    for (n, b) in [
        ([1.0, 0.0, 0.0], 1e4),
        ([-1.0, 0.0, 0.0], 1e4),
        ([0.0, 1.0, 0.0], 1e4),
        ([0.0, -1.0, 0.0], 1e4),
        ([0.0, 0.0, 1.0], 1e4),
        ([0.0, 0.0, -1.0], 1e4),
    ] {
        fp.push(n, b).unwrap();
    }
    let settings = Settings::default();
    let mut b = Bound::new(settings);
    let mut out = Output::default();
    let mut inp = input(&fp, [0.0; 3]);
    // Stance feet (any order): the edge x = 0.3 is 0.05 from the CoM, 0.02
    // beyond the 0.03 margin; with the map's 0.1 the joystick reaches the
    // shrunk edge after 0.2 m along +x.
    inp.n_feet = 3;
    inp.feet[0] = [0.3, 0.3];
    inp.feet[1] = [-0.3, 0.0];
    inp.feet[2] = [0.3, -0.3];
    inp.com = [0.25, 0.0];
    b.update(&inp, &mut out);
    assert_eq!(out.device_force, [0.0; 3]);
    assert_eq!(out.active_com_edges, 0);
    let mut last = 0.0;
    for i in 0..60 {
        let x = 0.19 + i as f64 * 0.001;
        inp.position = [x, 0.0, 0.0];
        b.update(&inp, &mut out);
        let f = out.device_force;
        assert!(
            f[0] <= 0.0 && f[1].abs() < 1e-12 && f[2].abs() < 1e-12,
            "{f:?}"
        );
        assert!(-f[0] >= last - 1e-12);
        if x > 0.2 - settings.wall_margin + 1e-9 {
            assert!(out.active_com_edges != 0, "x = {x}");
        }
        last = -f[0];
    }
    assert!(out.outside && last > 0.0);
    // The CoM wall is a force on the hand, not a limit on the command (the
    // README says so, issue #16): pushed well past the edge, the commanded
    // offset is alpha R p unclipped, the device force saturates at its limit.
    inp.position = [0.5, 0.0, 0.0];
    b.update(&inp, &mut out);
    assert!(out.active_com_edges != 0 && out.outside);
    assert_eq!(out.foot_offset, [0.5 * settings.scaling, 0.0, 0.0]);
    let fl = out.device_force.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((fl - settings.force_limit).abs() < 1e-9, "{fl}");
    // Moving along the edge or away from it: no CoM force.
    for p in [[0.0, 0.1, 0.0], [-0.1, 0.0, 0.0], [0.0, 0.0, 0.3]] {
        inp.position = p;
        b.update(&inp, &mut out);
        assert_eq!(out.device_force, [0.0; 3], "{p:?}");
    }
    // A caller's 2x3 map that ignores the joystick: no CoM walls at all.
    inp.com_map = [[0.0; 3]; 2];
    inp.position = [0.5, 0.0, 0.0];
    b.update(&inp, &mut out);
    assert_eq!(out.active_com_edges, 0);
}

#[test]
fn bad_inputs_and_table_sources_give_statuses() {
    let fp = b01_polytope();
    let mut b = Bound::default();
    let mut out = Output::default();
    for bad in 0..6 {
        let mut inp = input(&fp, [0.01, 0.0, 0.0]);
        match bad {
            0 => inp.position[1] = f64::NAN,
            1 => inp.velocity[2] = f64::INFINITY,
            2 => inp.foot_error[0] = f64::NAN,
            3 => inp.com[1] = f64::NAN,
            4 => {
                inp.n_feet = 3;
                inp.feet[2] = [f64::NAN, 0.0];
            }
            _ => b.settings.scaling = f64::NAN,
        }
        assert_eq!(b.update(&inp, &mut out), Status::BadInput, "case {bad}");
        assert_eq!(out, Output::default());
        b.settings = Settings::default();
    }
    // A table: ok, empty and unreachable cells on one axis.
    let (s, _) = util::solve(&util::case("b01_nominal_LF"), Method::Lifted);
    let cells = vec![
        CellData::from_solution(&s),
        CellData::without_polytope(CellStatus::Empty),
        CellData::without_polytope(CellStatus::Unreachable),
    ];
    let header = util::one_axis_header("foot_x", 2.0, 3);
    let bytes = encode(&header, &cells).unwrap();
    let t = Table::from_bytes(&bytes).unwrap();
    let with_key = |key: &'static [f64], interpolate: bool| Input {
        source: Source::Table {
            table: &t,
            key,
            interpolate,
        },
        ..input(&fp, [0.0; 3])
    };
    assert_eq!(b.update(&with_key(&[0.0], false), &mut out), Status::Ok);
    assert_eq!(b.n_rows(), fp.len());
    assert!(out.force_margin > 0.0);
    assert!(!out.extrapolated);
    assert_eq!(b.update(&with_key(&[-1.0], false), &mut out), Status::Ok);
    assert!(out.extrapolated);
    assert_eq!(
        b.update(&with_key(&[1.0], false), &mut out),
        Status::NoPolytope(CellStatus::Empty)
    );
    assert_eq!(out, Output::default());
    // Between the ok and the empty cell, interpolation refuses.
    assert_eq!(
        b.update(&with_key(&[0.5], true), &mut out),
        Status::NoPolytope(CellStatus::Empty)
    );
    assert_eq!(b.update(&with_key(&[0.2], false), &mut out), Status::Ok);
    assert_eq!(
        b.update(&with_key(&[f64::NAN], false), &mut out),
        Status::BadInput
    );
    assert_eq!(
        b.update(&with_key(&[0.0, 1.0], false), &mut out),
        Status::KeyLength
    );
}

/// Issue #16: settings out of their documented ranges and finite but
/// absurd inputs are refused (a 1e305 m joystick position once gave a NaN
/// force marked Ok); valid ones at their range ends still work.
#[test]
fn out_of_range_settings_and_inputs_are_refused() {
    let fp = b01_polytope();
    let mut out = Output::default();
    let bad: [fn(&mut Settings); 8] = [
        |s| s.shrink = 1.5,
        |s| s.shrink = 0.0,
        |s| s.wall_margin = -0.001,
        |s| s.force_limit = -1.0,
        |s| s.stiffness[1] = 0.0,
        |s| s.scaling = -8.0,
        |s| s.device_to_world = [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        // A reflection: orthonormal, determinant -1.
        |s| s.device_to_world = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
    ];
    for (k, edit) in bad.iter().enumerate() {
        let mut s = Settings::default();
        edit(&mut s);
        let mut b = Bound::new(s);
        let st = b.update(&input(&fp, [0.001, 0.0, 0.0]), &mut out);
        assert_eq!(st, Status::BadInput, "setting {k}");
        assert_eq!(out, Output::default());
    }
    let mut b = Bound::default();
    for pos in [[1e305, 0.0, 0.0], [0.0, -2e6, 0.0]] {
        assert_eq!(
            b.update(&input(&fp, pos), &mut out),
            Status::BadInput,
            "{pos:?}"
        );
        assert_eq!(out, Output::default());
    }
    // At the input bound: finite outputs, status Ok.
    let st = b.update(&input(&fp, [1e6, 0.0, 0.0]), &mut out);
    assert_eq!(st, Status::Ok);
    assert!(out.device_force.iter().all(|x| x.is_finite()));
    let mut b = Bound::new(Settings {
        device_to_world: [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        ..Settings::default()
    });
    assert_eq!(
        b.update(&input(&fp, [0.001, 0.0, 0.0]), &mut out),
        Status::Ok
    );
}

//! Floating-base dynamics (issue #18): the reference cases' `expected.dynamics`
//! (an independent rigid-body library) by coordinate name, and checks that
//! need no reference: M symmetric positive definite and equal to twice the
//! kinetic energy from finite differences of forward kinematics, Jacobians
//! and Jdot v against finite differences along v, energy conserved in a
//! free-floating motion, on ANYmal B, ANYmal C and the Unitree-style robot.

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::{self, Workspace};
use ffp::robot::Model;
use ffp::{Case, model_report, statics};
use nalgebra::{DMatrix, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;

use crate::util::{self, Rng};

fn evaluate(case: &Case) -> (Workspace, Dynamics) {
    let mut ws = Workspace::new(&case.model);
    statics::evaluate(&case.model, &mut ws, &case.config);
    let mut dy = Dynamics::new(&case.model);
    dynamics::evaluate(
        &case.model,
        &ws,
        &mut dy,
        &case.config.v,
        &case.config.gravity,
    );
    (ws, dy)
}

fn close(got: f64, want: f64, what: &str) {
    let err = (got - want).abs() / want.abs().max(1.0);
    assert!(err <= 1e-9, "{what}: {got} vs {want} ({err:e})");
}

/// Every entry of `expected.dynamics`, matched by coordinate name, within
/// 1e-9 of max(1, |value|).
#[test]
fn reference_dynamics_cases_match_by_name() {
    for stem in ["b01_nominal_LF_dyn", "c01_nominal_LF_dyn"] {
        let path = util::root()
            .join("tests/cases/dynamics")
            .join(format!("{stem}.json"));
        let want: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let want = &want["expected"]["dynamics"];
        let case = util::case(&format!("dynamics/{stem}"));
        let (ws, dy) = evaluate(&case);
        let got = model_report::dynamics_json(&case.model, &ws, &dy, &case.config);
        let names = |v: &Value| -> Vec<String> {
            v["coordinates"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap().to_string())
                .collect()
        };
        let (gn, wn) = (names(&got), names(want));
        assert_eq!(gn.len(), wn.len(), "{stem}");
        let at = |n: &str| {
            gn.iter()
                .position(|x| x == n)
                .unwrap_or_else(|| panic!("{n}"))
        };
        let f = |v: &Value| v.as_f64().unwrap();
        for (wi, a) in wn.iter().enumerate() {
            let gi = at(a);
            for key in ["h", "gravity_forces"] {
                close(
                    f(&got[key][gi]),
                    f(&want[key][wi]),
                    &format!("{stem} {key}[{a}]"),
                );
            }
            for (wj, b) in wn.iter().enumerate() {
                let gj = at(b);
                close(
                    f(&got["M"][gi][gj]),
                    f(&want["M"][wi][wj]),
                    &format!("{stem} M[{a},{b}]"),
                );
            }
            for r in 0..6 {
                let (g, w) = (
                    &got["manip_foot_frame_jacobian"][r][gi],
                    &want["manip_foot_frame_jacobian"][r][wi],
                );
                close(f(g), f(w), &format!("{stem} frame J[{r},{a}]"));
            }
            for (leg, c) in want["contacts"].as_object().unwrap() {
                for r in 0..3 {
                    let g = &got["contacts"][leg]["J"][r][gi];
                    close(f(g), f(&c["J"][r][wi]), &format!("{stem} J_{leg}[{r},{a}]"));
                }
            }
        }
        for (leg, c) in want["contacts"].as_object().unwrap() {
            for r in 0..3 {
                let g = &got["contacts"][leg]["Jdot_v"][r];
                close(
                    f(g),
                    f(&c["Jdot_v"][r]),
                    &format!("{stem} Jdot_v_{leg}[{r}]"),
                );
            }
        }
    }
}

/// The base pose after moving along the body twist `(v, w)` for unit time
/// (the SE(3) exponential: constant body twist).
fn step_base(pose: &Isometry3<f64>, v: &Vector3<f64>, w: &Vector3<f64>) -> Isometry3<f64> {
    let th = w.norm();
    let wx = Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0);
    let vmat = if th < 1e-12 {
        Matrix3::identity() + wx * 0.5
    } else {
        Matrix3::identity()
            + wx * ((1.0 - th.cos()) / (th * th))
            + wx * wx * ((th - th.sin()) / (th * th * th))
    };
    let local = Isometry3::from_parts(
        Translation3::from(vmat * v),
        UnitQuaternion::from_scaled_axis(*w),
    );
    pose * local
}

/// The configuration moved by `t v`.
fn moved(base: &Isometry3<f64>, q: &[f64], v: &[f64], t: f64) -> (Isometry3<f64>, Vec<f64>) {
    let lin = Vector3::new(v[0], v[1], v[2]) * t;
    let ang = Vector3::new(v[3], v[4], v[5]) * t;
    let q2 = q.iter().zip(&v[6..]).map(|(a, b)| a + b * t).collect();
    (step_base(base, &lin, &ang), q2)
}

/// Kinetic energy from finite differences of forward kinematics: each
/// body's CoM velocity and angular velocity by central differences.
fn kinetic_energy_fd(model: &Model, base: &Isometry3<f64>, q: &[f64], v: &[f64]) -> f64 {
    let eps = 1e-6;
    let mut wp = Workspace::new(model);
    let mut wm = Workspace::new(model);
    let (bp, qp) = moved(base, q, v, eps);
    let (bm, qm) = moved(base, q, v, -eps);
    kinematics::forward_kinematics(model, &mut wp, &bp, &qp);
    kinematics::forward_kinematics(model, &mut wm, &bm, &qm);
    let mut t = 0.0;
    for (b, body) in model.bodies().iter().enumerate() {
        let c = |w: &Workspace| (w.world_from_body[b] * nalgebra::Point3::from(body.com)).coords;
        let vc = (c(&wp) - c(&wm)) / (2.0 * eps);
        let (rp, rm) = (
            wp.world_from_body[b].rotation,
            wm.world_from_body[b].rotation,
        );
        let w = (rp * rm.inverse()).scaled_axis() / (2.0 * eps);
        let mid = wm.world_from_body[b].rotation.slerp(&rp, 0.5);
        let ic = mid.to_rotation_matrix().matrix()
            * body.inertia
            * mid.to_rotation_matrix().matrix().transpose();
        t += 0.5 * body.mass * vc.norm_squared() + 0.5 * w.dot(&(ic * w));
    }
    t
}

fn robots() -> Vec<Case> {
    vec![
        util::case("dynamics/b01_nominal_LF_dyn"),
        util::case("dynamics/c01_nominal_LF_dyn"),
        Case::load(&util::root().join("tests/robots/quad_nominal_RL.json")).unwrap(),
    ]
}

/// Random configurations and velocities of each robot: M symmetric positive
/// definite and `v^T M v / 2` the kinetic energy of finite differences;
/// contact Jacobians, Jdot v and the foot frame's Jacobian against
/// central differences of forward kinematics along `v`.
#[test]
fn mass_matrix_and_jacobians_agree_with_finite_differences() {
    let mut rng = Rng::new(18);
    for case in robots() {
        let model = &case.model;
        for trial in 0..20 {
            let mut cfg = case.config.clone();
            for x in cfg.q.iter_mut() {
                *x += rng.range(-0.3, 0.3);
            }
            let rot = UnitQuaternion::from_euler_angles(
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-3.0, 3.0),
            );
            cfg.world_from_base.rotation = rot;
            for x in cfg.v.iter_mut() {
                *x = rng.range(-2.0, 2.0);
            }
            let mut ws = Workspace::new(model);
            statics::evaluate(model, &mut ws, &cfg);
            let mut dy = Dynamics::new(model);
            dynamics::evaluate(model, &ws, &mut dy, &cfg.v, &cfg.gravity);
            let m = &dy.mass_matrix;
            assert!(
                (m - m.transpose()).abs().max() < 1e-12,
                "{} {trial}",
                case.name
            );
            assert!(
                m.clone().cholesky().is_some(),
                "{} {trial}: M not positive definite",
                case.name
            );
            let v = nalgebra::DVector::from_column_slice(&cfg.v);
            let t = 0.5 * v.dot(&(m * &v));
            let t_fd = kinetic_energy_fd(model, &cfg.world_from_base, &cfg.q, &cfg.v);
            assert!(
                (t - t_fd).abs() <= 1e-6 * t.max(1.0),
                "{} {trial}: T {t} vs {t_fd}",
                case.name
            );
            // Contact points and the foot frame along v.
            let eps = 1e-5;
            for (leg, l) in model.legs().iter().enumerate() {
                let body = model.frame(l.foot_frame).body;
                let n = cfg.contact_normals[leg];
                // The contact point as a material point of the foot body.
                let p0 = kinematics::contact_point(model, &ws, leg, &n, cfg.foot_radius);
                let local = ws.world_from_body[body].inverse() * nalgebra::Point3::from(p0);
                let point_at = |tt: f64| {
                    let (b, q) = moved(&cfg.world_from_base, &cfg.q, &cfg.v, tt);
                    let mut w = Workspace::new(model);
                    kinematics::forward_kinematics(model, &mut w, &b, &q);
                    let p = (w.world_from_body[body] * local).coords;
                    // The Jacobian there, for Jdot v.
                    let mut dw = Dynamics::new(model);
                    dynamics::evaluate(model, &w, &mut dw, &cfg.v, &cfg.gravity);
                    let mut j = DMatrix::zeros(3, dw.nv);
                    dynamics::point_jacobian(model, &dw, body, &p, &mut j);
                    (p, &j * &v)
                };
                let (pp, jvp) = point_at(eps);
                let (pm, jvm) = point_at(-eps);
                let p = p0;
                let mut j = DMatrix::zeros(3, dy.nv);
                dynamics::point_jacobian(model, &dy, body, &p, &mut j);
                let jv = &j * &v;
                let vel_fd = (pp - pm) / (2.0 * eps);
                for r in 0..3 {
                    assert!(
                        (jv[r] - vel_fd[r]).abs() < 1e-7,
                        "{} {trial} J {leg}",
                        case.name
                    );
                }
                let acc_fd = (jvp - jvm) / (2.0 * eps);
                let acc = dynamics::point_bias_acceleration(&dy, body, &p);
                for r in 0..3 {
                    assert!(
                        (acc[r] - acc_fd[r]).abs() < 1e-5 * acc_fd.norm().max(1.0),
                        "{} {trial} Jdot v {leg}: {acc:?} vs {acc_fd:?}",
                        case.name
                    );
                }
            }
            // The CoM Jacobian against the CoM's finite difference.
            let com_at = |tt: f64| {
                let (b, q) = moved(&cfg.world_from_base, &cfg.q, &cfg.v, tt);
                let mut w = Workspace::new(model);
                kinematics::forward_kinematics(model, &mut w, &b, &q);
                kinematics::mass_distribution(model, &mut w);
                w.com()
            };
            let mut jc = DMatrix::zeros(3, dy.nv);
            dynamics::com_jacobian(&ws, &dy, &mut jc);
            let vc = &jc * &v;
            let vc_fd = (com_at(eps) - com_at(-eps)) / (2.0 * eps);
            for r in 0..3 {
                assert!(
                    (vc[r] - vc_fd[r]).abs() < 1e-7,
                    "{} {trial} CoM J",
                    case.name
                );
            }
        }
    }
}

/// Free motion (no torques, no contacts) from a random state: the total
/// energy `T + V` stays constant along `M vdot = -h` (RK4, 2000 steps of
/// 0.5 ms), without gravity and with it, and without gravity the spatial
/// momentum too. A wrong h (Coriolis, gyroscopic or gravity terms) or M
/// shows as drift.
#[test]
fn energy_is_conserved_in_free_motion() {
    let mut rng = Rng::new(81);
    for case in robots() {
        let model = &case.model;
        for g in [Vector3::zeros(), case.config.gravity] {
            let mut base = case.config.world_from_base;
            let mut q = case.config.q.clone();
            let mut v: Vec<f64> = (0..6 + model.nq()).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut ws = Workspace::new(model);
            let mut dy = Dynamics::new(model);
            let mut accel = |base: &Isometry3<f64>, q: &[f64], v: &[f64]| -> Vec<f64> {
                kinematics::forward_kinematics(model, &mut ws, base, q);
                dynamics::evaluate(model, &ws, &mut dy, v, &g);
                let rhs = -&dy.nonlinear;
                dy.mass_matrix
                    .clone()
                    .cholesky()
                    .unwrap()
                    .solve(&rhs)
                    .iter()
                    .copied()
                    .collect()
            };
            let energy = |base: &Isometry3<f64>, q: &[f64], v: &[f64]| -> f64 {
                let mut w = Workspace::new(model);
                kinematics::forward_kinematics(model, &mut w, base, q);
                kinematics::mass_distribution(model, &mut w);
                let mut d = Dynamics::new(model);
                dynamics::evaluate(model, &w, &mut d, v, &g);
                let vv = nalgebra::DVector::from_column_slice(v);
                0.5 * vv.dot(&(&d.mass_matrix * &vv)) - w.mass() * g.dot(&w.com())
            };
            // The spatial momentum about the world origin, world frame:
            // the base rows of M v are S_base^T times it.
            let momentum =
                |base: &Isometry3<f64>, q: &[f64], v: &[f64]| -> nalgebra::Vector6<f64> {
                    let mut w = Workspace::new(model);
                    kinematics::forward_kinematics(model, &mut w, base, q);
                    let mut d = Dynamics::new(model);
                    dynamics::evaluate(model, &w, &mut d, v, &g);
                    let mv = &d.mass_matrix * nalgebra::DVector::from_column_slice(v);
                    let mut sb = nalgebra::Matrix6::zeros();
                    let p = base.translation.vector;
                    for j in 0..3 {
                        let e = base.rotation * Vector3::ith(j, 1.0);
                        sb.fixed_view_mut::<3, 1>(3, j).copy_from(&e);
                        sb.fixed_view_mut::<3, 1>(0, 3 + j).copy_from(&e);
                        sb.fixed_view_mut::<3, 1>(3, 3 + j).copy_from(&p.cross(&e));
                    }
                    let rows = nalgebra::Vector6::from_iterator(mv.iter().take(6).copied());
                    sb.transpose().lu().solve(&rows).unwrap()
                };
            let e0 = energy(&base, &q, &v);
            let m0 = momentum(&base, &q, &v);
            let h = 5e-4;
            for _ in 0..2000 {
                // RK4 on (pose, q, v): the pose moves along the body twist.
                let advance =
                    |b: &Isometry3<f64>, q: &[f64], vel: &[f64], dt: f64| moved(b, q, vel, dt);
                let k1 = accel(&base, &q, &v);
                let v1: Vec<f64> = v.clone();
                let (b2, q2) = advance(&base, &q, &v1, h / 2.0);
                let v2: Vec<f64> = v.iter().zip(&k1).map(|(a, b)| a + b * h / 2.0).collect();
                let k2 = accel(&b2, &q2, &v2);
                let (b3, q3) = advance(&base, &q, &v2, h / 2.0);
                let v3: Vec<f64> = v.iter().zip(&k2).map(|(a, b)| a + b * h / 2.0).collect();
                let k3 = accel(&b3, &q3, &v3);
                let (b4, q4) = advance(&base, &q, &v3, h);
                let v4: Vec<f64> = v.iter().zip(&k3).map(|(a, b)| a + b * h).collect();
                let k4 = accel(&b4, &q4, &v4);
                let vmean: Vec<f64> = (0..v.len())
                    .map(|i| (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]) / 6.0)
                    .collect();
                let (nb, nq) = advance(&base, &q, &vmean, h);
                for i in 0..v.len() {
                    v[i] += h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0;
                }
                base = nb;
                q = nq;
            }
            let e1 = energy(&base, &q, &v);
            if g == Vector3::zeros() {
                // No external force: momentum conserved too (the
                // gyroscopic terms, which do no work, show here).
                let m1 = momentum(&base, &q, &v);
                assert!(
                    (m1 - m0).norm() <= 1e-6 * m0.norm().max(1.0),
                    "{}: momentum {m0:?} -> {m1:?}",
                    case.name
                );
            }
            assert!(
                (e1 - e0).abs() <= 1e-6 * e0.abs().max(1.0),
                "{} gravity {:?}: energy {e0} -> {e1}",
                case.name,
                g.z
            );
        }
    }
}

/// The 6-row body Jacobians (the foot frame and the base) and their
/// `Jdot v` against finite differences along `v`: the world angular
/// velocity from the change of orientation, the angular acceleration from
/// the change of `J_w v` (the linear rows are the point Jacobian's, checked
/// above).
#[test]
fn body_jacobians_and_their_bias_agree_with_finite_differences() {
    let mut rng = Rng::new(66);
    for case in robots() {
        let model = &case.model;
        for trial in 0..10 {
            let mut cfg = case.config.clone();
            for x in cfg.q.iter_mut() {
                *x += rng.range(-0.3, 0.3);
            }
            for x in cfg.v.iter_mut() {
                *x = rng.range(-2.0, 2.0);
            }
            let v = nalgebra::DVector::from_column_slice(&cfg.v);
            let frame = model.legs()[cfg.manip_leg].foot_frame;
            let body = model.frame(frame).body;
            // (rotation of the body, J v, Jdot v) at time t along v.
            let at = |t: f64, which: usize| {
                let (b, q) = moved(&cfg.world_from_base, &cfg.q, &cfg.v, t);
                let mut w = Workspace::new(model);
                kinematics::forward_kinematics(model, &mut w, &b, &q);
                let mut d = Dynamics::new(model);
                dynamics::evaluate(model, &w, &mut d, &cfg.v, &cfg.gravity);
                let mut j = DMatrix::zeros(6, d.nv);
                let (rot, bias) = if which == 0 {
                    let p = kinematics::frame_origin(model, &w, frame);
                    dynamics::frame_jacobian(model, &w, &d, frame, &mut j);
                    (
                        w.world_from_body[body].rotation,
                        dynamics::body_bias_acceleration(&d, body, &p),
                    )
                } else {
                    let p = w.world_from_body[0].translation.vector;
                    dynamics::base_jacobian(model, &w, &d, &mut j);
                    (
                        w.world_from_body[0].rotation,
                        dynamics::body_bias_acceleration(&d, 0, &p),
                    )
                };
                (rot, &j * &v, bias)
            };
            let eps = 1e-5;
            for which in 0..2 {
                let (_, jv, bias) = at(0.0, which);
                let (rp, jvp, _) = at(eps, which);
                let (rm, jvm, _) = at(-eps, which);
                let w_fd = (rp * rm.inverse()).scaled_axis() / (2.0 * eps);
                let a_fd = (jvp - jvm) / (2.0 * eps);
                for r in 0..3 {
                    assert!(
                        (jv[3 + r] - w_fd[r]).abs() < 1e-7,
                        "{} {trial} {which}: omega {r}",
                        case.name
                    );
                    assert!(
                        (bias[3 + r] - a_fd[3 + r]).abs() < 1e-5 * a_fd.norm().max(1.0),
                        "{} {trial} {which}: angular Jdot v {r}: {} vs {}",
                        case.name,
                        bias[3 + r],
                        a_fd[3 + r]
                    );
                    assert!(
                        (bias[r] - a_fd[r]).abs() < 1e-5 * a_fd.norm().max(1.0),
                        "{} {trial} {which}: linear Jdot v {r}",
                        case.name
                    );
                }
            }
        }
    }
}

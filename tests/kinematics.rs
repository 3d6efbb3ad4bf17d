//! Kinematics and statics checked against independent computations: central
//! finite differences of forward kinematics and of the potential energy, and
//! invariance under a rigid motion of the world.

use std::path::Path;

use ffp::kinematics::{self, Workspace};
use ffp::{Case, LegSpec, Model, statics};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::util::{self, Rng};

/// Randomise joint angles (within +-1.2 rad of nominal), base attitude, foot
/// radius and contact normals of a case, reproducibly.
fn randomise(case: &mut Case, rng: &mut Rng) {
    let c = &mut case.config;
    for q in c.q.iter_mut() {
        *q += rng.range(-1.2, 1.2);
    }
    let rot = UnitQuaternion::from_euler_angles(
        rng.range(-0.4, 0.4),
        rng.range(-0.4, 0.4),
        rng.range(-3.0, 3.0),
    );
    c.world_from_base = Isometry3::from_parts(
        Translation3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(0.3, 0.6),
        ),
        rot,
    );
    c.foot_radius = rng.range(0.0, 0.04);
    for n in c.contact_normals.iter_mut() {
        *n = Vector3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), 1.0).normalize();
    }
}

fn potential_energy(model: &Model, ws: &mut Workspace, case: &Case, q: &[f64]) -> f64 {
    kinematics::forward_kinematics(model, ws, &case.config.world_from_base, q);
    kinematics::mass_distribution(model, ws);
    -ws.mass() * case.config.gravity.dot(&ws.com())
}

#[test]
fn jacobians_equal_finite_differences() {
    let mut rng = Rng::new(2);
    let mut worst = 0.0f64;
    for stem in ["b01_nominal_LF", "c01_nominal_LF", "b29_near_singular_LF"] {
        for _ in 0..40 {
            let mut case = util::case(stem);
            randomise(&mut case, &mut rng);
            let model = &case.model;
            let mut ws = Workspace::new(model);
            statics::evaluate(model, &mut ws, &case.config);
            for (l, leg) in model.legs().iter().enumerate() {
                // The contact point as a point fixed on the foot body.
                let foot = model.frame(leg.foot_frame).body;
                let local =
                    ws.world_from_body[foot].inverse_transform_point(&ws.contacts[l].into());
                let h = 1e-6;
                for (c, &k) in leg.joints.iter().enumerate() {
                    let mut fd = Vector3::zeros();
                    for s in [1.0, -1.0] {
                        let mut q = case.config.q.clone();
                        q[k] += s * h;
                        let mut w2 = Workspace::new(model);
                        kinematics::forward_kinematics(
                            model,
                            &mut w2,
                            &case.config.world_from_base,
                            &q,
                        );
                        fd += (w2.world_from_body[foot] * local).coords * s;
                    }
                    fd /= 2.0 * h;
                    let err = (fd - ws.jacobians[l].column(c)).amax();
                    worst = worst.max(err);
                }
            }
        }
    }
    assert!(worst <= 1e-7, "worst Jacobian error {worst:e}");
}

#[test]
fn gravity_torques_equal_gradient_of_potential_energy() {
    let mut rng = Rng::new(3);
    let mut worst = 0.0f64;
    for stem in ["b01_nominal_LF", "c01_nominal_LF", "b17_roll_p02_LF"] {
        for _ in 0..40 {
            let mut case = util::case(stem);
            randomise(&mut case, &mut rng);
            let g = Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), -9.81);
            case.config.gravity = g;
            let model = case.model.clone();
            let mut ws = Workspace::new(&model);
            statics::evaluate(&model, &mut ws, &case.config);
            let tau = ws.gravity_torques.clone();
            let h = 1e-5;
            for (k, &t) in tau.iter().enumerate() {
                let mut qp = case.config.q.clone();
                qp[k] += h;
                let mut qm = case.config.q.clone();
                qm[k] -= h;
                let fd = (potential_energy(&model, &mut ws, &case, &qp)
                    - potential_energy(&model, &mut ws, &case, &qm))
                    / (2.0 * h);
                worst = worst.max((fd - t).abs());
            }
        }
    }
    assert!(worst <= 1e-6, "worst gravity torque error {worst:e} Nm");
}

#[test]
fn rotating_base_and_gravity_together_leaves_gravity_torques_unchanged() {
    let mut rng = Rng::new(4);
    for stem in ["b01_nominal_LF", "c01_nominal_LF"] {
        for _ in 0..20 {
            let mut case = util::case(stem);
            randomise(&mut case, &mut rng);
            let model = case.model.clone();
            let mut ws = Workspace::new(&model);
            statics::evaluate(&model, &mut ws, &case.config);
            let before = ws.gravity_torques.clone();
            let contacts = ws.contacts.clone();
            let jacs = ws.jacobians.clone();
            let com = ws.com();

            let motion = Isometry3::from_parts(
                Translation3::new(
                    rng.range(-5.0, 5.0),
                    rng.range(-5.0, 5.0),
                    rng.range(-5.0, 5.0),
                ),
                UnitQuaternion::from_euler_angles(
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                    rng.range(-3.0, 3.0),
                ),
            );
            let mut moved = case.config.clone();
            moved.world_from_base = motion * moved.world_from_base;
            moved.gravity = motion.rotation * moved.gravity;
            for n in moved.contact_normals.iter_mut() {
                *n = motion.rotation * *n;
            }
            statics::evaluate(&model, &mut ws, &moved);
            for (a, b) in before.iter().zip(&ws.gravity_torques) {
                assert!((a - b).abs() < 1e-10, "gravity torque changed: {a} vs {b}");
            }
            // Points move with the world; Jacobians rotate with it.
            assert!(
                (motion * nalgebra::Point3::from(com) - nalgebra::Point3::from(ws.com())).norm()
                    < 1e-12
            );
            for l in 0..contacts.len() {
                let p = motion * nalgebra::Point3::from(contacts[l]);
                assert!((p.coords - ws.contacts[l]).norm() < 1e-12);
                assert!(
                    (motion.rotation.to_rotation_matrix() * jacs[l] - ws.jacobians[l]).amax()
                        < 1e-12
                );
            }
        }
    }
}

#[test]
fn straight_leg_singularity_is_where_the_urdf_readme_says() {
    // With HFE = 0 the ANYmal B leg is singular at KFE = +0.301777 rad.
    let mut case = util::case("b01_nominal_LF");
    let m = &case.model;
    let (hfe, kfe) = (
        m.joint_index("LF_HFE").unwrap(),
        m.joint_index("LF_KFE").unwrap(),
    );
    case.config.q[hfe] = 0.0;
    let mut ws = Workspace::new(m);
    let det_at = |kfe_angle: f64, ws: &mut Workspace, case: &mut Case| {
        case.config.q[kfe] = kfe_angle;
        statics::evaluate(&case.model, ws, &case.config);
        ws.jacobians[0].determinant()
    };
    let m = case.model.clone();
    let mut ws2 = Workspace::new(&m);
    let a = det_at(0.3017, &mut ws, &mut case);
    let b = det_at(0.3019, &mut ws2, &mut case);
    assert!(
        a * b < 0.0,
        "det J does not change sign across 0.301777: {a} {b}"
    );
}

const TOY_URDF: &str = r#"<robot name="toy">
  <link name="trunk"/>
  <link name="trunk_mass">
    <inertial><origin xyz="0.1 0 0"/><mass value="2"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="trunk_fix" type="fixed"><parent link="trunk"/><child link="trunk_mass"/></joint>
  <link name="a"><inertial><origin xyz="0 0 -0.1"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0 -0.1"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="c"><inertial><origin xyz="0 0 -0.1"/><mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="toe"/>
  <joint name="j1" type="revolute"><parent link="trunk"/><child link="a"/>
    <origin xyz="0.2 0.1 0"/><axis xyz="1 0 0"/><limit effort="10" lower="-1" upper="1" velocity="1"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 -0.2"/><axis xyz="0 2 0"/><limit effort="10" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 0 -0.2" rpy="0 0.3 0"/><axis xyz="0 1 0"/><limit effort="10" lower="-1" upper="1" velocity="1"/></joint>
  <joint name="toe_fix" type="fixed"><parent link="c"/><child link="toe"/><origin xyz="0 0 -0.2"/></joint>
</robot>"#;

#[test]
fn toy_robot_with_explicit_legs_fixed_joints_and_massless_root() {
    let spec = LegSpec::Named(vec![("front".into(), "toe".into())]);
    let m = Model::from_urdf_str(TOY_URDF, Path::new("toy.urdf"), &spec).unwrap();
    assert_eq!(m.nq(), 3);
    assert_eq!(m.legs()[0].joints, [0, 1, 2]);
    assert!((m.total_mass() - 4.5).abs() < 1e-15);
    // Fixed link folded into the root body, with its CoM offset.
    assert!((m.bodies()[0].mass - 2.0).abs() < 1e-15);
    assert!((m.bodies()[0].com - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
    // Parents before children.
    for (i, b) in m.bodies().iter().enumerate().skip(1) {
        assert!(b.parent.unwrap() < i);
    }
    // Axis normalised; continuous joint unlimited.
    assert!((m.joints()[1].axis.norm() - 1.0).abs() < 1e-15);
    assert_eq!(m.joints()[1].position_limits[1], f64::INFINITY);
    // The toe at zero angles: (0.2, 0.1, -0.6) with the base at the origin.
    let mut ws = Workspace::new(&m);
    kinematics::forward_kinematics(&m, &mut ws, &Isometry3::identity(), &[0.0; 3]);
    let toe = kinematics::frame_origin(&m, &ws, m.legs()[0].foot_frame);
    // Rotating (0, 0, -0.2) about +y by 0.3 rad gives (-0.2 sin 0.3, 0, -0.2 cos 0.3).
    let want = Vector3::new(0.2 - 0.2 * 0.3f64.sin(), 0.1, -0.4 - 0.2 * 0.3f64.cos());
    assert!((toe - want).norm() < 1e-12, "{toe} vs {want}");
}

#[test]
fn bad_legs_are_named() {
    let two_joints = LegSpec::Named(vec![("front".into(), "b".into())]);
    let e = Model::from_urdf_str(TOY_URDF, Path::new("toy.urdf"), &two_joints).unwrap_err();
    assert!(
        e.to_string().contains("front") && e.to_string().contains("exactly 3"),
        "{e}"
    );
    let missing = LegSpec::Named(vec![("front".into(), "nope".into())]);
    let e = Model::from_urdf_str(TOY_URDF, Path::new("toy.urdf"), &missing).unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
    let e = Model::from_urdf_str(TOY_URDF, Path::new("toy.urdf"), &LegSpec::Anymal).unwrap_err();
    assert!(e.to_string().contains("LF_FOOT"), "{e}");
}

#[test]
fn one_leg_update_equals_the_full_pass() {
    // The sweep's inverse kinematics updates one leg's bodies only; the
    // poses must be the full pass's to the bit, or tables would change.
    let mut rng = Rng::new(5);
    for stem in ["b01_nominal_LF", "c01_nominal_LF"] {
        let mut case = util::case(stem);
        let model = case.model.clone();
        let mut ws = Workspace::new(&model);
        let mut full = Workspace::new(&model);
        for _ in 0..20 {
            randomise(&mut case, &mut rng);
            let c = &case.config;
            kinematics::forward_kinematics(&model, &mut ws, &c.world_from_base, &c.q);
            let leg = (rng.range(0.0, 4.0) as usize).min(model.legs().len() - 1);
            let joints = model.legs()[leg].joints;
            let mut q = c.q.clone();
            for &j in &joints {
                q[j] += rng.range(-0.5, 0.5);
            }
            kinematics::forward_kinematics_below(&model, &mut ws, &q, joints[0]);
            kinematics::forward_kinematics(&model, &mut full, &c.world_from_base, &q);
            assert_eq!(ws.world_from_body, full.world_from_body, "{stem} leg {leg}");
            assert_eq!(ws.joint_axis_world, full.joint_axis_world);
            assert_eq!(ws.joint_origin_world, full.joint_origin_world);
        }
    }
}

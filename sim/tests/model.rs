//! The generated MuJoCo model is ffp's robot: on every reference case and
//! random states, MuJoCo's total mass and CoM, its mass matrix `M`, its
//! bias forces (gravity at rest, `C v + g` moving) and its contact-point
//! Jacobians equal ffp's within 1e-9 (relative to max(1, |value|)), after
//! the change of coordinates between the two conventions (`world.rs`).

use std::path::{Path, PathBuf};

use ffp::Case;
use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::{self, Workspace};
use ffp_sim::{Physics, World};
use nalgebra::{DMatrix, UnitQuaternion};

fn cases() -> Vec<Case> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("tests/cases"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files.push(root.join("tests/robots/quad_nominal_RL.json"));
    files.iter().map(|f| Case::load(f).unwrap()).collect()
}

fn close(a: f64, b: f64, what: &str) {
    let err = (a - b).abs() / a.abs().max(b.abs()).max(1.0);
    assert!(err <= 1e-9, "{what}: MuJoCo {a} vs ffp {b} ({err:e})");
}

/// SplitMix64, for repeatable random states.
struct Rng(u64);
impl Rng {
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

#[test]
fn mujoco_agrees_with_ffp_on_mass_inertia_gravity_and_jacobians() {
    let mut rng = Rng(19);
    let mut checked = 0;
    for case in cases() {
        let (model, cfg) = (&case.model, &case.config);
        let mut world = match World::new(&case, &Physics::default()) {
            Ok(w) => w,
            Err(e) => panic!("{}: {e}", case.name),
        };
        let nv = world.nv();
        for trial in 0..6 {
            // The case itself at rest, then random states.
            let (pose, q, v) = if trial == 0 {
                (cfg.world_from_base, cfg.q.clone(), vec![0.0; nv])
            } else {
                let mut pose = cfg.world_from_base;
                pose.rotation = UnitQuaternion::from_euler_angles(
                    rng.range(-0.4, 0.4),
                    rng.range(-0.4, 0.4),
                    rng.range(-3.0, 3.0),
                );
                let q: Vec<f64> = cfg.q.iter().map(|x| x + rng.range(-0.3, 0.3)).collect();
                let v: Vec<f64> = (0..nv).map(|_| rng.range(-1.5, 1.5)).collect();
                (pose, q, v)
            };
            world.set_state(&pose, &q, &v);
            let what = format!("{} {trial}", case.name);
            let mut ws = Workspace::new(model);
            kinematics::forward_kinematics(model, &mut ws, &pose, &q);
            kinematics::mass_distribution(model, &mut ws);
            let mut dy = Dynamics::new(model);
            dynamics::evaluate(model, &ws, &mut dy, &v, &cfg.gravity);
            let (mass, com) = world.mass_and_com();
            close(mass, ws.mass(), &format!("{what}: mass"));
            for r in 0..3 {
                close(com[r], ws.com()[r], &format!("{what}: CoM {r}"));
            }
            let bias = world.nonlinear();
            for i in 0..nv {
                close(bias[i], dy.nonlinear[i], &format!("{what}: h[{i}]"));
            }
            let full = world.mass_matrix();
            for i in 0..nv {
                for j in 0..nv {
                    close(
                        full[(i, j)],
                        dy.mass_matrix[(i, j)],
                        &format!("{what}: M[{i},{j}]"),
                    );
                }
            }
            let mut jf = DMatrix::zeros(3, nv);
            for (leg, l) in model.legs().iter().enumerate() {
                let body = model.frame(l.foot_frame).body;
                let p = kinematics::contact_point(
                    model,
                    &ws,
                    leg,
                    &cfg.contact_normals[leg],
                    cfg.foot_radius,
                );
                dynamics::point_jacobian(model, &dy, body, &p, &mut jf);
                let jm = world.point_jacobian(body, &p);
                for r in 0..3 {
                    for c in 0..nv {
                        close(
                            jm[(r, c)],
                            jf[(r, c)],
                            &format!("{what}: J {} [{r},{c}]", l.name),
                        );
                    }
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 50, "{checked}");
}

/// The foot spheres touch the ground at ffp's contact points: in the case's
/// pose each stance foot's sphere has its lowest point there.
#[test]
fn foot_spheres_sit_on_ffp_contact_points() {
    for case in cases() {
        let world = World::new(&case, &Physics::default()).unwrap();
        let (model, cfg) = (&case.model, &case.config);
        let mut ws = Workspace::new(model);
        kinematics::forward_kinematics(model, &mut ws, &cfg.world_from_base, &cfg.q);
        for f in &world.feet {
            let n = cfg.contact_normals[f.leg];
            let centre = ws.world_from_body[f.body] * nalgebra::Point3::from(f.centre);
            let lowest = centre.coords - n * f.radius;
            let p = kinematics::contact_point(model, &ws, f.leg, &n, cfg.foot_radius);
            assert!((lowest - p).norm() < 1e-12, "{} leg {}", case.name, f.leg);
        }
    }
}

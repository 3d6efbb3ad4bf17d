//! `ffp model`: the model quantities of each case, as text or JSON.

use std::io::Write;

use anyhow::Result;
use ffp::config::LegRole;
use ffp::{Case, Workspace, model_report, statics};

use crate::args::ModelArgs;
use crate::cases;

pub fn run(args: &ModelArgs) -> Result<()> {
    // Load every case first so that a bad file stops the run before any output.
    let cases = cases::load_all(&args.cases)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for (i, case) in cases.iter().enumerate() {
        cases::warn(case);
        let mut ws = Workspace::new(&case.model);
        statics::evaluate(&case.model, &mut ws, &case.config);
        if args.json {
            let v = model_report::model_json(&case.model, &ws, &case.config);
            writeln!(out, "{}", serde_json::to_string(&v)?)?;
        } else {
            if i > 0 {
                writeln!(out)?;
            }
            write_text(&mut out, case, &ws)?;
        }
    }
    Ok(())
}

fn write_text(out: &mut impl Write, case: &Case, ws: &Workspace) -> Result<()> {
    let model = &case.model;
    let config = &case.config;
    let com = ws.com();
    writeln!(out, "case      {} ({})", case.name, case.path.display())?;
    if !case.description.is_empty() {
        writeln!(out, "          {}", case.description)?;
    }
    writeln!(
        out,
        "robot     {} from {}: {} bodies, {} moving joints, {} legs",
        model.name(),
        case.urdf_path.display(),
        model.bodies().len(),
        model.nq(),
        model.legs().len()
    )?;
    writeln!(
        out,
        "mass      {:.4} kg, CoM ({:.5}, {:.5}, {:.5}) m (world)",
        ws.mass(),
        com.x,
        com.y,
        com.z
    )?;
    let g = config.gravity;
    writeln!(out, "gravity   ({}, {}, {}) m/s^2", g.x, g.y, g.z)?;
    writeln!(
        out,
        "friction  {}-face pyramid, foot radius {} m",
        config.pyramid_faces, config.foot_radius
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "leg  role    mu     contact point (m, world)        det J      joint        q (rad)   g (Nm)    limits (Nm)"
    )?;
    for (l, leg) in model.legs().iter().enumerate() {
        let role = match config.role(l) {
            LegRole::Manipulating => "manip",
            LegRole::Stance => "stance",
            LegRole::Free => "free",
        };
        let mu = if config.role(l) == LegRole::Stance {
            format!("{:<5}", config.mu[l])
        } else {
            "-    ".to_string()
        };
        let p = ws.contacts[l];
        let det = ws.jacobians[l].determinant();
        for (r, &k) in leg.joints.iter().enumerate() {
            let head = if r == 0 {
                format!(
                    "{:<4} {:<7} {mu}  ({:>8.5}, {:>8.5}, {:>8.5})  {:>9.2e}",
                    leg.name, role, p.x, p.y, p.z, det
                )
            } else {
                " ".repeat(69)
            };
            let [lo, hi] = config.torque_limits[k];
            writeln!(
                out,
                "{head}  {:<12} {:>8.4}  {:>8.4}  [{lo}, {hi}]",
                model.joints()[k].name,
                config.q[k],
                ws.gravity_torques[k]
            )?;
        }
    }
    writeln!(out)?;
    writeln!(
        out,
        "contact Jacobians J = d p_contact / d q_leg (m/rad, world rows x y z):"
    )?;
    for (l, leg) in model.legs().iter().enumerate() {
        let j = &ws.jacobians[l];
        for r in 0..3 {
            let label = if r == 0 { leg.name.as_str() } else { "" };
            writeln!(
                out,
                "  {label:<4} [{:>9.5} {:>9.5} {:>9.5}]",
                j[(r, 0)],
                j[(r, 1)],
                j[(r, 2)]
            )?;
        }
    }
    Ok(())
}

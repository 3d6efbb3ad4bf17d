//! `ffp control --hold`: the whole-body controller's torques and stance
//! forces that hold each case's configuration at rest.

use std::io::Write;

use anyhow::{Result, bail};
use ffp::Case;
use ffp_control::{Controller, Output, Settings, State, Status};
use serde_json::{Map, Value, json};

use crate::args::ControlArgs;
use crate::cases;

/// The hold of one case: the controller's status and output at rest.
pub struct Hold {
    /// `Ok` or `Infeasible` (the other statuses are errors).
    pub status: Status,
    /// The update's output.
    pub output: Output,
}

/// Run the controller once on `case` at rest (zero velocities) with the
/// command that holds the foot and the base where they are.
pub fn hold(case: &Case) -> Result<Hold> {
    let (model, config) = (&case.model, &case.config);
    let mut controller = Controller::new(model, config, Settings::default())
        .map_err(|e| anyhow::anyhow!("{}: {e}", case.path.display()))?;
    let v = vec![0.0; 6 + model.nq()];
    let state = State {
        world_from_base: config.world_from_base,
        q: &config.q,
        v: &v,
    };
    let Some(command) = controller.hold_command(&state) else {
        bail!(
            "{}: the configuration is not a valid controller state",
            case.path.display()
        );
    };
    let mut output = Output::new(&controller);
    let status = controller.update(&state, &command, &mut output);
    match status {
        Status::Ok | Status::Infeasible => Ok(Hold { status, output }),
        Status::Singular(s) => bail!(
            "{}: the controller cannot hold this configuration: {s:?} matrix singular",
            case.path.display()
        ),
        Status::IterationLimit => bail!(
            "{}: the constraint QP did not finish within its iteration bound",
            case.path.display()
        ),
        Status::BadInput => bail!("{}: the controller refused the input", case.path.display()),
    }
}

/// The JSON of a hold: `{"status", "tau": {joint: Nm}, "contact_forces":
/// {leg: [fx, fy, fz]}}` (stance legs, force of the ground on the foot).
pub fn hold_json(case: &Case, hold: &Hold) -> Value {
    let mut tau = Map::new();
    for (j, joint) in case.model.joints().iter().enumerate() {
        tau.insert(joint.name.clone(), json!(hold.output.tau[j]));
    }
    let mut forces = Map::new();
    for &leg in &case.config.stance_legs {
        let f = hold.output.contact_forces[leg];
        forces.insert(case.model.legs()[leg].name.clone(), json!([f.x, f.y, f.z]));
    }
    json!({
        "status": if hold.status == Status::Ok { "ok" } else { "infeasible" },
        "tau": tau,
        "contact_forces": forces,
    })
}

pub fn run(args: &ControlArgs) -> Result<()> {
    let cases = cases::load_all(&args.cases)?;
    // Every hold first, so that a case the controller cannot handle stops
    // the run before any output.
    let holds = cases.iter().map(hold).collect::<Result<Vec<_>>>()?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for (i, (case, h)) in cases.iter().zip(&holds).enumerate() {
        cases::warn(case);
        if case.config.v.iter().any(|&x| x != 0.0) {
            eprintln!(
                "warning: {}: --hold holds the robot at rest; the case's velocities are not used",
                case.path.display()
            );
        }
        if args.json {
            writeln!(out, "{}", serde_json::to_string(&hold_json(case, h))?)?;
            continue;
        }
        if i > 0 {
            writeln!(out)?;
        }
        let o = &h.output;
        writeln!(out, "case        {} ({})", case.name, case.path.display())?;
        match h.status {
            Status::Ok => writeln!(
                out,
                "status      ok (torques within limits, forces within the pyramids)"
            )?,
            _ if o.unbalanced > 0.0 => writeln!(
                out,
                "status      infeasible: f = 0 lies outside the FFP; the stance feet leave the base \
                 a direction free and gravity pushes along it ({:.6} N, N m the joints cannot make)",
                o.unbalanced
            )?,
            _ => writeln!(
                out,
                "status      infeasible: f = 0 lies outside the FFP; least-violating torques \
                 (largest violation {:.6} Nm or N)",
                o.violation
            )?,
        }
        writeln!(
            out,
            "{:<14} {:>12} {:>12} {:>12}   {:>10} {:>10}",
            "joint", "tau", "tau_m", "tau_c", "min", "max"
        )?;
        for (j, joint) in case.model.joints().iter().enumerate() {
            let [lo, hi] = case.config.torque_limits[j];
            writeln!(
                out,
                "{:<14} {:>12.6} {:>12.6} {:>12.6}   {:>10.3} {:>10.3}",
                joint.name, o.tau[j], o.motion_torque[j], o.constraint_torque[j], lo, hi
            )?;
        }
        writeln!(
            out,
            "{:<14} {:>12} {:>12} {:>12}  (N, ground on foot, world)",
            "stance foot", "fx", "fy", "fz"
        )?;
        for &leg in &case.config.stance_legs {
            let f = o.contact_forces[leg];
            writeln!(
                out,
                "{:<14} {:>12.6} {:>12.6} {:>12.6}",
                case.model.legs()[leg].name,
                f.x,
                f.y,
                f.z
            )?;
        }
        if let Some(m) = o.com_map {
            writeln!(
                out,
                "CoM response  [{:+.4} {:+.4} {:+.4}; {:+.4} {:+.4} {:+.4}] (CoM x, y per foot offset x, y, z)",
                m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2]
            )?;
        }
    }
    Ok(())
}

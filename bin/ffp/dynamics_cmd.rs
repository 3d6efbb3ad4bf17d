//! `ffp dynamics`: the rigid-body dynamics of each case, as text or JSON.

use std::io::Write;

use anyhow::Result;
use ffp::dynamics::{self, Dynamics};
use ffp::{Workspace, model_report, statics};

use crate::args::DynamicsArgs;
use crate::cases;

pub fn run(args: &DynamicsArgs) -> Result<()> {
    // Load every case first so that a bad file stops the run before any output.
    let cases = cases::load_all(&args.cases)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for (i, case) in cases.iter().enumerate() {
        cases::warn(case);
        let (model, config) = (&case.model, &case.config);
        let mut ws = Workspace::new(model);
        statics::evaluate(model, &mut ws, config);
        let mut dy = Dynamics::new(model);
        dynamics::evaluate(model, &ws, &mut dy, &config.v, &config.gravity);
        let v = model_report::dynamics_json(model, &ws, &dy, config);
        if args.json {
            writeln!(out, "{}", serde_json::to_string(&v)?)?;
            continue;
        }
        if i > 0 {
            writeln!(out)?;
        }
        writeln!(out, "case        {} ({})", case.name, case.path.display())?;
        let names: Vec<String> = v["coordinates"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|x| x.as_str().map(str::to_string))
            .collect();
        writeln!(
            out,
            "nv          {} (base twist in the base frame, then joints)",
            dy.nv
        )?;
        writeln!(
            out,
            "{:<10} {:>12} {:>12} {:>12}",
            "coordinate", "M_jj", "h", "g"
        )?;
        for (j, name) in names.iter().enumerate() {
            writeln!(
                out,
                "{:<10} {:>12.6} {:>12.6} {:>12.6}",
                name,
                dy.mass_matrix[(j, j)],
                dy.nonlinear[j],
                dy.gravity[j]
            )?;
        }
    }
    Ok(())
}

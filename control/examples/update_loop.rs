//! A fixed number of controller updates on a reference case, for
//! instruction counts (`valgrind --tool=callgrind`), which repeat exactly
//! where timings do not: `cargo run --release -p ffp-control --example
//! update_loop -- CASE.json [N]`.

use std::path::PathBuf;

use ffp::Case;
use ffp_control::{Controller, Output, Settings, State};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().ok_or("usage: update_loop CASE.json [N]")?);
    let n: usize = args.next().map_or(Ok(1000), |s| s.parse())?;
    let case = Case::load(&path)?;
    let mut ctl = Controller::new(&case.model, &case.config, Settings::default())?;
    let mut out = Output::new(&ctl);
    let nv = 6 + case.model.nq();
    let mut v = vec![0.0; nv];
    let state = State {
        world_from_base: case.config.world_from_base,
        q: &case.config.q,
        v: &v,
    };
    let mut cmd = ctl
        .hold_command(&state)
        .ok_or("the case is not a valid state")?;
    cmd.foot_position.z += 0.01;
    let mut iterations = 0;
    for i in 0..n {
        for (j, x) in v.iter_mut().enumerate() {
            *x = 0.01 * (((i * 7 + j * 13) % 17) as f64 - 8.0);
        }
        let state = State {
            world_from_base: case.config.world_from_base,
            q: &case.config.q,
            v: &v,
        };
        std::hint::black_box(ctl.update(&state, &cmd, &mut out));
        iterations += out.qp_iterations;
    }
    println!("{n} updates, {iterations} QP iterations");
    Ok(())
}

//! Integration tests of ffp: one binary, one module per concern.

mod alloc;
mod cases;
mod cli;
mod kinematics;
mod polytope_basic;
mod util;

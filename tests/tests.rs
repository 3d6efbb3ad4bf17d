//! Integration tests of ffp: one binary, one module per concern.

mod alloc;
mod bound;
mod cases;
mod cli;
mod controller;
mod dump;
mod dynamics;
mod ffp_cases;
mod ffp_degenerate;
mod ffp_nominal;
mod ffp_random;
mod kinematics;
mod layout;
mod lp;
mod polytope_basic;
mod polytope_props;
mod realtime;
mod rigid;
mod shard;
mod sweep;
mod table_roundtrip;
mod teleop;
mod util;

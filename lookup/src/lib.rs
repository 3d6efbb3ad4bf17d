//! `ffp-lookup`: the runtime side of ffp's look-up tables.
//!
//! This crate reads a table that `ffp sweep` wrote and answers queries inside
//! a 400 Hz controller and a haptic bound: no heap allocation and no panic on
//! the query path, bounded time. It does not depend on the solver; the wire
//! format is defined once here, in [`mod@format`], and the writer in the `ffp`
//! crate uses the same constants.
//!
//! [`Table::from_bytes`] checks a table once (every length, the checksum,
//! every cell and row); then [`Table::nearest`], [`Table::margin`], the
//! conservative in-between queries [`Table::margin_simplex`] (`axes + 1`
//! cells) and [`Table::margin_interpolated`] (`2^axes` cells), and the
//! [`Cell`] queries (`margin`, `contains`, `max_force_along`,
//! `nearest_face`) run without allocation or panic, in time linear in the
//! cell's facet count.
//!
//! [`bound::Bound`] is the haptic side: each cycle, [`Bound::update`] maps the
//! FFP (from a table query or a polytope the caller solved) to the joystick,
//! renders a varying-impedance wall near its facets and the CoM bound's edges,
//! feeds back the contact force while the gripper is pressed, and commands a
//! foot offset kept inside the shrunk FFP.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

pub mod bound;
pub mod com;
pub mod curvature;
pub mod force_norm;
pub mod format;
pub mod grid;
pub mod table;
mod vec3;
pub mod wall;

pub use bound::{Bound, ForcePolytope, Input, Output, Settings, Source, Status};
pub use format::{CellStatus, LoadError, Preamble};
#[cfg(feature = "std")]
pub use table::read_file;
pub use table::{Answer, Axis, Cell, QueryError, Row, SimplexCells, Table};

//! `ffp-lookup`: the runtime side of ffp's look-up tables.
//!
//! This crate reads a table that `ffp sweep` wrote and answers queries inside
//! a 400 Hz controller and a haptic bound: no heap allocation and no panic on
//! the query path, bounded time. It does not depend on the solver; the wire
//! format is defined once here, in [`mod@format`], and the writer in the `ffp`
//! crate uses the same constants.
//!
//! At this stage the crate holds the format's preamble (magic, version,
//! endianness tag) and its checked reader; the sections follow with the sweep.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

pub mod format;

pub use format::{LoadError, Preamble};

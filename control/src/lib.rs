//! The whole-body controller of the paper (Sec. II) that the ffp tables
//! serve. So far: its constraint-space QP solver ([`qp`]), a dense
//! dual active-set method that allocates nothing and stops after a bounded
//! number of iterations (a 400 Hz loop needs both; the QP crates that fit
//! no allocation and no C toolchain do not exist, see issue #18).

#![forbid(unsafe_code)]

pub mod qp;

//! The numerical tolerances of the polytope engine and the FFP report, in one
//! documented struct that is passed explicitly (no globals).
//!
//! Every tolerance is relative: the engine scales its input so that the
//! polytope's size is about 1 (`scale` below is that size in the caller's
//! units, e.g. newtons), and compares against these numbers after scaling.

/// Tolerances, with the defaults of [`Tolerances::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Sign threshold of the double-description method in floating point: a
    /// ray whose (unit-normalised) inner product with a (unit-normalised)
    /// constraint row is within this of zero lies on it. Default `1e-9`,
    /// about `2^22` machine epsilons: far above rounding in 13 dimensions,
    /// far below any real gap of the polytopes ffp builds.
    pub zero: f64,
    /// Feasibility slack of the result checks: a vertex may violate a
    /// constraint by at most this times the polytope's scale. Default `1e-7`.
    pub feasibility: f64,
    /// Rank threshold (relative to the largest singular value / pivot) when
    /// finding affine hulls and initial cones. Default `1e-9`.
    pub rank: f64,
    /// Facets whose unit normals differ by at most this (component-wise max)
    /// are one facet in a report. Default `1e-7` (case-format.md).
    pub facet_normal: f64,
    /// ... and whose offsets differ by at most this times the scale. Default `1e-7`.
    pub facet_offset: f64,
    /// When a floating-point result fails its checks, recompute it in exact
    /// rational arithmetic (slow, never wrong). Default `true`; tests turn it
    /// off to see the floating-point path fail.
    pub exact_fallback: bool,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            zero: 1e-9,
            feasibility: 1e-7,
            rank: 1e-9,
            facet_normal: 1e-7,
            facet_offset: 1e-7,
            exact_fallback: true,
        }
    }
}

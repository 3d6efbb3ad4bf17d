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

impl Tolerances {
    /// The slack of the LP-based routes (the simplex's phase 1 and its start
    /// vertex, the projection's confirmation of a facet, the warm start,
    /// the per-leg support queries), per unit of their scale: the sign
    /// threshold `zero`, but at most a hundredth of `feasibility`. Those
    /// routes' answers are checked as 3-D polytopes, not against the lift's
    /// rows, so a slack above the checks' own let a sign threshold of 1e-2
    /// call full FFPs flat and drop a tenth of their facets (BENCHMARKS.md,
    /// session 25). Equal to `zero` for the defaults.
    pub fn lp_slack(&self) -> f64 {
        self.zero.min(0.01 * self.feasibility)
    }

    /// Smallest `feasibility` the checks can vouch for: below it, rounding
    /// in the 12-D lift (~1e-14 of the scale) decides their verdicts, and a
    /// floating-point "empty" is no longer evidence (with 0, the vertex
    /// enumeration called the ANYmal FFPs empty: BENCHMARKS.md, session 25).
    pub const MIN_FEASIBILITY: f64 = 1e-12;
    /// Smallest `zero`, `rank`, `facet_normal` and `facet_offset`: a few
    /// machine epsilons.
    pub const MIN_THRESHOLD: f64 = 1e-15;
    /// Largest value of any tolerance: past it a "checked" result means
    /// little.
    pub const MAX: f64 = 0.1;

    /// `Err` naming the first tolerance outside its range
    /// ([`Tolerances::MIN_FEASIBILITY`] or [`Tolerances::MIN_THRESHOLD`] to
    /// [`Tolerances::MAX`]; NaN is outside), or a sign threshold `zero`
    /// above `feasibility`: the floating-point decisions would then differ
    /// from the exact ones by more than the checks allow, and an "empty"
    /// verdict, which no check can see, with them (`zero = 1e-2` made the
    /// per-leg route call the ANYmal B FFP empty).
    pub fn check(&self) -> Result<(), String> {
        let ranges = [
            ("feasibility", self.feasibility, Self::MIN_FEASIBILITY),
            ("zero", self.zero, Self::MIN_THRESHOLD),
            ("rank", self.rank, Self::MIN_THRESHOLD),
            ("facet_normal", self.facet_normal, Self::MIN_THRESHOLD),
            ("facet_offset", self.facet_offset, Self::MIN_THRESHOLD),
        ];
        for (name, value, min) in ranges {
            if !(min..=Self::MAX).contains(&value) {
                return Err(format!(
                    "{name} = {value:e}: must lie in [{min:e}, {:e}]",
                    Self::MAX
                ));
            }
        }
        if self.zero > self.feasibility {
            return Err(format!(
                "zero = {:e} exceeds feasibility = {:e}",
                self.zero, self.feasibility
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::Tolerances;

    #[test]
    fn defaults_pass_and_degenerate_values_are_named() {
        assert_eq!(Tolerances::default().check(), Ok(()));
        for (t, name) in [
            (
                Tolerances {
                    feasibility: 0.0,
                    ..Default::default()
                },
                "feasibility",
            ),
            (
                Tolerances {
                    zero: f64::NAN,
                    ..Default::default()
                },
                "zero",
            ),
            (
                Tolerances {
                    rank: -1e-9,
                    ..Default::default()
                },
                "rank",
            ),
            (
                Tolerances {
                    facet_offset: 0.5,
                    ..Default::default()
                },
                "facet_offset",
            ),
        ] {
            let why = t.check().expect_err(name);
            assert!(why.starts_with(name), "{why}");
        }
        // A sign threshold above the feasibility slack is refused; at it,
        // allowed.
        let sloppy = Tolerances {
            zero: 1e-6,
            ..Default::default()
        };
        assert!(
            sloppy
                .check()
                .unwrap_err()
                .starts_with("zero = 1e-6 exceeds")
        );
        let at = Tolerances {
            zero: 1e-7,
            ..Default::default()
        };
        assert_eq!(at.check(), Ok(()));
    }
}

//! The table wire format: the single source of truth for reader and writer.
//!
//! Every integer and float is little-endian, whatever the host. A table
//! starts with a fixed 16-byte preamble:
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 8 | [`MAGIC`] |
//! | 8 | 4 | format version, `u32` ([`FORMAT_VERSION`]) |
//! | 12 | 4 | endianness tag, `u32` [`ENDIAN_TAG`] written little-endian |
//!
//! A reader checks the magic first (is this a table at all?), then the
//! endianness tag (was it written by a writer that honours the byte order?),
//! then the version (can this reader understand the rest?).
//!
//! After the preamble (version 6):
//!
//! | field | encoding |
//! |---|---|
//! | robot name | `u32` length, UTF-8 |
//! | URDF sha256 | 32 bytes |
//! | conventions | `u32` length, UTF-8 ([`CONVENTIONS`]) |
//! | sweep spec | `u32` length, UTF-8 (the spec file's text) |
//! | axes | `u32` count (1..=[`MAX_AXES`]); each: `u32` length + UTF-8 name, `f64` lo, `f64` hi, `u32` count (>= 1), `f64` error-shape weight (`crate::grid::error_shape`; 0 on an axis of one point, the others' >= 0 and summing to 1 within [`SHAPE_TOLERANCE`]) |
//! | cells | `u64` count (the product of the axis counts, first axis slowest) |
//! | rows | `u64` count |
//! | cell table | per cell [`CELL_LEN`] bytes: `u8` status ([`CellStatus`], bits 0-3) and equalities (bits 4-7); the absolute and the relative bound code of the grid box whose lower corner the cell is (`u8` each: [`bound_of_code`], [`relative_of_code`]); `u32` first row (a cell's rows run to the next cell's first row, the last cell's to the row count) |
//! | rows | per row [`ROW_LEN`] bytes: unit normal as three `i16` (times [`NORMAL_SCALE`]), `f32` offset (N) |
//! | failures | `u32` count; each: `u64` cell index (ascending, a [`CellStatus::Failed`] cell), `u32` length + UTF-8 reason (at most [`MAX_REASON`] bytes) |
//! | checksum | `u32` CRC-32 (IEEE) of every byte before it |
//!
//! A cell's rows are its equalities first (`normal . f = offset`), then its
//! facets (`normal . f <= offset`), in the FFP conventions of `ffp-model.md`.
//! Cells own consecutive row ranges in index order. Every failed cell has
//! exactly one reason, and every reason names a failed cell.
//!
//! Version 2 added the `Failed` status and the failures section. Version 3
//! packed status and equalities into one byte, dropped the row count (the
//! next cell's first row says it) and gave the two bytes to the box
//! bounds of `Table::margin_bounded`: by how much the barycentric blend of
//! a grid box's corner margins may overstate the exact margin, as the
//! sweep's calibration solves inside the box measured it (an absolute
//! part in newtons and a part per newton of the force). Version 4 gave each
//! axis the weight of its term in the bounds' error shape, so that the
//! bounds follow the axes along which the FFP bends most (the calibration
//! measures them; a table without calibration weighs the axes alike).
//! Version 5 kept the layout and changed what the box bounds mean: they
//! cover the blend after the curvature correction (`crate::curvature`),
//! which the bounded query subtracts first. A version-4 reader would
//! apply them without it, overstating the margin, so it must refuse them.
//! Version 6 kept the layout again: the relative bound is now per newton
//! of the force norm of `crate::force_norm` (the 1-norm before, up to
//! 1.73 times larger), and the correction gives back part of a negative
//! excess; a version-5 reader would pull by the wrong amounts.

/// First eight bytes of every table.
pub const MAGIC: [u8; 8] = *b"FFPTABLE";

/// Version of the layout after the preamble. A reader accepts exactly this.
pub const FORMAT_VERSION: u32 = 6;

/// Longest stored failure reason (bytes of UTF-8).
pub const MAX_REASON: usize = 1024;

/// Written as a little-endian `u32`; read back as anything else, the file's
/// byte order is wrong.
pub const ENDIAN_TAG: u32 = 0x0102_0304;

/// Size of the preamble in bytes.
pub const PREAMBLE_LEN: usize = 16;

/// Version of the physical conventions (`docs/ffp-model.md`) a table's
/// numbers follow; stored in the header so that a table is never read under
/// other conventions.
pub const CONVENTIONS: &str = "ffp-model/1";

/// How far from 1 the error-shape weights of a table's axes may sum.
pub const SHAPE_TOLERANCE: f64 = 1e-9;

/// Whether the axes' error-shape weights are ones a table may hold, given
/// as (weight, point count) per axis: finite, at least 0, 0 on an axis of
/// one point, and summing to 1 within [`SHAPE_TOLERANCE`] when some axis
/// has two or more points. The reader's check and the writer's.
pub fn check_shape_weights(axes: impl Iterator<Item = (f64, u32)>) -> Result<(), &'static str> {
    let (mut sum, mut moving) = (0.0, false);
    for (w, count) in axes {
        // A NaN fails `is_finite`.
        if !w.is_finite() || w < 0.0 || (count < 2 && w != 0.0) {
            return Err(
                "axis error-shape weight (negative, not finite, or on an axis of one point)",
            );
        }
        sum += w;
        moving |= count >= 2;
    }
    if moving && (sum - 1.0).abs() > SHAPE_TOLERANCE {
        return Err("axis error-shape weights (they do not sum to 1)");
    }
    Ok(())
}

/// Largest number of grid axes.
pub const MAX_AXES: usize = 8;

/// Bytes per cell entry.
pub const CELL_LEN: usize = 7;

/// Bytes per row (facet or equality).
pub const ROW_LEN: usize = 10;

/// A unit normal component `c` is stored as `round(c * NORMAL_SCALE)`.
pub const NORMAL_SCALE: f64 = 32767.0;

/// Stored normals must have length within this of 1 (after scaling back).
pub const NORMAL_TOLERANCE: f64 = 1e-3;

/// Newtons per step of a box bound code: code `c <= MAX_BOUND_CODE` is a
/// bound of `c * BOUND_STEP` N.
pub const BOUND_STEP: f64 = 0.05;

/// Largest code that is a bound (12.5 N).
pub const MAX_BOUND_CODE: u8 = 250;

/// The code of a box without a bound: a corner or a calibration solve
/// without a full-dimensional polytope, an error past the largest code, a
/// cell on the grid's upper faces (it is no box's lower corner), or a
/// table written without calibration.
pub const NO_BOUND: u8 = 255;

/// The bound (N) a box bound code stands for; `None` for [`NO_BOUND`] and
/// the other codes past [`MAX_BOUND_CODE`].
pub fn bound_of_code(c: u8) -> Option<f64> {
    (c <= MAX_BOUND_CODE).then(|| f64::from(c) * BOUND_STEP)
}

/// Newtons per newton of the force's 1-norm per step of a relative bound
/// code.
pub const RELATIVE_STEP: f64 = 0.0005;

/// The bound per newton of the force's 1-norm a relative bound code stands
/// for (at most 0.125); `None` past [`MAX_BOUND_CODE`].
pub fn relative_of_code(c: u8) -> Option<f64> {
    (c <= MAX_BOUND_CODE).then(|| f64::from(c) * RELATIVE_STEP)
}

/// The smallest relative code of at least `r`;
/// [`NO_BOUND`] past the largest code or for a NaN.
pub fn code_of_relative(r: f64) -> u8 {
    code_of_step(r, RELATIVE_STEP)
}

/// The smallest code whose bound is at least `e` N (`e` rounded up);
/// [`NO_BOUND`] for an `e` past the largest code or not a number.
pub fn code_of_bound(e: f64) -> u8 {
    code_of_step(e, BOUND_STEP)
}

fn code_of_step(e: f64, step: f64) -> u8 {
    if e.is_nan() || e > f64::from(MAX_BOUND_CODE) * step {
        return NO_BOUND;
    }
    // The smallest code at or above e (no `ceil` in core): truncate, then
    // step up while below (rounding may need one step either way).
    let mut c = (e.max(0.0) / step) as u8;
    while f64::from(c) * step < e && c < MAX_BOUND_CODE {
        c += 1;
    }
    if f64::from(c) * step < e { NO_BOUND } else { c }
}

/// What a cell holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellStatus {
    /// A full-dimensional FFP.
    Ok = 0,
    /// No feasible force.
    Empty = 1,
    /// A flat FFP (its equalities come first).
    Degenerate = 2,
    /// The configuration cannot be reached (inverse kinematics failed or
    /// joint limits exceeded).
    Unreachable = 3,
    /// The solver refused the configuration (its result failed its
    /// checks); the table stores why.
    Failed = 4,
}

impl CellStatus {
    /// The status of a stored code.
    pub fn from_code(c: u8) -> Option<CellStatus> {
        match c {
            0 => Some(CellStatus::Ok),
            1 => Some(CellStatus::Empty),
            2 => Some(CellStatus::Degenerate),
            3 => Some(CellStatus::Unreachable),
            4 => Some(CellStatus::Failed),
            _ => None,
        }
    }
}

/// Why a table was rejected at load time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadError {
    /// Fewer bytes than the section being read needs.
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes present.
        present: usize,
    },
    /// The file does not start with [`MAGIC`]: it is not an ffp table.
    BadMagic,
    /// The endianness tag is not [`ENDIAN_TAG`] read little-endian.
    BadEndianTag(u32),
    /// A format version this reader does not understand.
    UnsupportedVersion(u32),
    /// A text field is not UTF-8.
    BadText(&'static str),
    /// A field has an impossible value; names the field.
    BadField(&'static str),
    /// The file is longer or shorter than its header says.
    BadLength {
        /// Bytes the header implies.
        expected: u64,
        /// Bytes present.
        present: usize,
    },
    /// The checksum does not match: the file was changed or damaged.
    BadChecksum {
        /// Stored.
        stored: u32,
        /// Computed.
        computed: u32,
    },
    /// A cell entry is bad (status code, row range).
    BadCell(u64),
    /// A row is bad (normal not unit, offset not finite).
    BadRow(u64),
}

impl core::fmt::Display for LoadError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LoadError::Truncated { needed, present } => {
                write!(f, "table truncated: needs {needed} bytes, has {present}")
            }
            LoadError::BadMagic => write!(f, "not an ffp table (bad magic)"),
            LoadError::BadEndianTag(t) => {
                write!(
                    f,
                    "bad endianness tag {t:#010x} (expected {ENDIAN_TAG:#010x})"
                )
            }
            LoadError::UnsupportedVersion(v) => write!(
                f,
                "table format version {v} is not supported (this reader: {FORMAT_VERSION})"
            ),
            LoadError::BadText(what) => write!(f, "the {what} is not UTF-8"),
            LoadError::BadField(what) => write!(f, "bad {what}"),
            LoadError::BadLength { expected, present } => write!(
                f,
                "the header implies {expected} bytes but the table has {present}"
            ),
            LoadError::BadChecksum { stored, computed } => write!(
                f,
                "checksum mismatch (stored {stored:#010x}, computed {computed:#010x}): the table is damaged"
            ),
            LoadError::BadCell(i) => write!(f, "cell {i} is bad (status or row range)"),
            LoadError::BadRow(i) => {
                write!(f, "row {i} is bad (normal not unit or offset not finite)")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for LoadError {}

/// The checked preamble of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Preamble {
    /// The format version (equal to [`FORMAT_VERSION`] once checked).
    pub version: u32,
}

impl Preamble {
    /// The preamble bytes of a table of the current version.
    #[allow(
        clippy::indexing_slicing,
        reason = "constant bounds, evaluated at compile time"
    )]
    pub const fn bytes() -> [u8; PREAMBLE_LEN] {
        let mut out = [0u8; PREAMBLE_LEN];
        let v = FORMAT_VERSION.to_le_bytes();
        let t = ENDIAN_TAG.to_le_bytes();
        let mut i = 0;
        while i < 8 {
            out[i] = MAGIC[i];
            i += 1;
        }
        let mut i = 0;
        while i < 4 {
            out[8 + i] = v[i];
            out[12 + i] = t[i];
            i += 1;
        }
        out
    }

    /// Check the preamble at the start of `bytes`: magic, then endianness, then version.
    ///
    /// ```
    /// use ffp_lookup::format::{LoadError, Preamble, FORMAT_VERSION};
    /// let bytes = Preamble::bytes();
    /// assert_eq!(Preamble::parse(&bytes)?.version, FORMAT_VERSION);
    /// assert_eq!(Preamble::parse(b"not a table at all"), Err(LoadError::BadMagic));
    /// # Ok::<(), LoadError>(())
    /// ```
    pub fn parse(bytes: &[u8]) -> Result<Preamble, LoadError> {
        let head = bytes.get(..PREAMBLE_LEN).ok_or(LoadError::Truncated {
            needed: PREAMBLE_LEN,
            present: bytes.len(),
        })?;
        if head.get(..8) != Some(&MAGIC[..]) {
            return Err(LoadError::BadMagic);
        }
        let tag = le_u32(head, 12).unwrap_or(0);
        if tag != ENDIAN_TAG {
            return Err(LoadError::BadEndianTag(tag));
        }
        let version = le_u32(head, 8).unwrap_or(0);
        if version != FORMAT_VERSION {
            return Err(LoadError::UnsupportedVersion(version));
        }
        Ok(Preamble { version })
    }
}

/// The little-endian `u32` at `at`, if the bytes are there.
pub fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b: [u8; 4] = bytes.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, clippy::unwrap_used, reason = "tests")]
mod tests {
    use super::*;

    /// Weights on moving axes summing to 1 pass; a negative, a NaN, one on
    /// a single-point axis or a wrong sum fails, each with its field.
    #[test]
    fn shape_weights_are_checked() {
        assert!(check_shape_weights([(0.25, 3), (0.75, 2), (0.0, 1)].into_iter()).is_ok());
        // No moving axis: nothing to sum.
        assert!(check_shape_weights([(0.0, 1)].into_iter()).is_ok());
        for bad in [
            [(-0.25, 3), (1.25, 2), (0.0, 1)],
            [(f64::NAN, 3), (1.0, 2), (0.0, 1)],
            [(0.25, 3), (0.5, 2), (0.25, 1)],
        ] {
            let why = check_shape_weights(bad.into_iter()).unwrap_err();
            assert!(why.contains("error-shape weight"), "{bad:?}: {why}");
        }
        let why = check_shape_weights([(0.25, 3), (0.5, 2)].into_iter()).unwrap_err();
        assert!(why.contains("sum to 1"), "{why}");
    }

    #[test]
    fn preamble_round_trip() {
        let b = Preamble::bytes();
        assert_eq!(&b[..8], b"FFPTABLE");
        assert_eq!(
            Preamble::parse(&b),
            Ok(Preamble {
                version: FORMAT_VERSION
            })
        );
    }

    #[test]
    fn every_truncation_is_rejected() {
        let b = Preamble::bytes();
        for n in 0..PREAMBLE_LEN {
            assert_eq!(
                Preamble::parse(&b[..n]),
                Err(LoadError::Truncated {
                    needed: PREAMBLE_LEN,
                    present: n
                })
            );
        }
    }

    #[test]
    fn wrong_fields_are_named() {
        let good = Preamble::bytes();
        let mut b = good;
        b[0] = b'X';
        assert_eq!(Preamble::parse(&b), Err(LoadError::BadMagic));
        let mut b = good;
        b[12..16].copy_from_slice(&ENDIAN_TAG.to_be_bytes());
        assert_eq!(
            Preamble::parse(&b),
            Err(LoadError::BadEndianTag(0x0403_0201))
        );
        let mut b = good;
        b[8..12].copy_from_slice(&7u32.to_le_bytes());
        assert_eq!(Preamble::parse(&b), Err(LoadError::UnsupportedVersion(7)));
    }

    #[test]
    fn bound_codes_round_up() {
        assert_eq!(code_of_bound(0.0), 0);
        assert_eq!(code_of_bound(-1.0), 0);
        assert_eq!(code_of_bound(f64::NAN), NO_BOUND);
        assert_eq!(code_of_bound(12.5), MAX_BOUND_CODE);
        assert_eq!(code_of_bound(12.5001), NO_BOUND);
        assert_eq!(bound_of_code(NO_BOUND), None);
        assert_eq!(bound_of_code(251), None);
        // Up to 12.37 N and 0.124 N/N, below the largest codes.
        for i in 0..19_600 {
            let e = f64::from(i) * 0.000_631;
            let c = code_of_bound(e);
            let b = bound_of_code(c).unwrap_or(f64::NAN);
            assert!(b >= e && b < e + BOUND_STEP + 1e-12, "{e} -> {c} -> {b}");
            let r = e / 100.0;
            let c = code_of_relative(r);
            let b = relative_of_code(c).unwrap_or(f64::NAN);
            assert!(b >= r && b < r + RELATIVE_STEP + 1e-12, "{r} -> {c} -> {b}");
        }
    }

    #[test]
    fn every_single_byte_flip_is_rejected() {
        let good = Preamble::bytes();
        for i in 0..PREAMBLE_LEN {
            for bit in 0..8 {
                let mut b = good;
                b[i] ^= 1 << bit;
                assert!(
                    Preamble::parse(&b).is_err(),
                    "flip of byte {i} bit {bit} accepted"
                );
            }
        }
    }
}

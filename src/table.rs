//! The table writer: sweep results into the bytes of `ffp_lookup::format`
//! (the single definition of the layout), written to a temporary file and
//! renamed, so a crash never leaves a half table where a good one was.
//!
//! Normals are stored as `i16` (unit components times 32767) and offsets as
//! `f32`. Each stored facet keeps the quantised normal `a'` and takes the
//! offset `max_v a' . v` over the facet's vertices, rounded up to `f32`: the
//! stored plane still passes through the facet (to within 3e-5 of the force
//! scale, about 0.005 N for ANYmal), so the shrink factor of the runtime
//! (0.8 in the paper) dwarfs the storage error.

use std::io::Write;
use std::path::Path;

use ffp_lookup::format::{CONVENTIONS, CellStatus, MAX_AXES, MAX_REASON, NORMAL_SCALE, Preamble};

use crate::polytope::{Polytope, linalg};
use crate::solver::{Solution, SolveStatus};

/// One grid axis of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSpec {
    /// Name (e.g. `foot_x`).
    pub name: String,
    /// First grid point.
    pub lo: f64,
    /// Last grid point.
    pub hi: f64,
    /// Number of grid points.
    pub count: u32,
}

impl AxisSpec {
    /// The axis as the runtime crate's grid maths take it.
    pub fn as_axis(&self) -> ffp_lookup::Axis<'_> {
        ffp_lookup::Axis {
            name: &self.name,
            lo: self.lo,
            hi: self.hi,
            count: self.count,
        }
    }
}

/// What the header of a table says.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Robot name.
    pub robot: String,
    /// SHA-256 of the URDF.
    pub urdf_sha256: [u8; 32],
    /// The sweep spec's text.
    pub spec: String,
    /// The grid axes (first axis slowest).
    pub axes: Vec<AxisSpec>,
}

/// One cell's content.
#[derive(Debug, Clone, PartialEq)]
pub struct CellData {
    /// Status.
    pub status: CellStatus,
    /// Equalities (flat cells), `(unit normal, offset)`.
    pub equalities: Vec<([f64; 3], f64)>,
    /// Facets, `(unit normal, offset)`.
    pub facets: Vec<([f64; 3], f64)>,
    /// Why the solver refused the cell (status `Failed`), at most
    /// [`MAX_REASON`] bytes.
    pub reason: Option<String>,
}

impl CellData {
    /// A cell without polytope (empty or unreachable; see [`CellData::failed`]).
    pub fn without_polytope(status: CellStatus) -> CellData {
        CellData {
            status,
            equalities: Vec::new(),
            facets: Vec::new(),
            reason: None,
        }
    }

    /// The cell of a solution.
    pub fn from_solution(s: &Solution) -> CellData {
        CellData::from_polytope(s.status, &s.polytope)
    }

    /// [`CellData::from_solution`] from a status and its polytope (what the
    /// real-time solver's output holds).
    pub fn from_polytope(status: SolveStatus, p: &crate::polytope::Polytope) -> CellData {
        let status = match status {
            SolveStatus::Ok => CellStatus::Ok,
            SolveStatus::Empty => return CellData::without_polytope(CellStatus::Empty),
            SolveStatus::Degenerate => CellStatus::Degenerate,
        };
        // Each facet's vertices, from one pass over the incidence lists.
        let mut on: Vec<Vec<usize>> = vec![Vec::new(); p.n_facets()];
        for (v, fs) in p.incidence.iter().enumerate() {
            for &f in fs {
                on[f].push(v);
            }
        }
        let facets = (0..p.n_facets())
            .map(|f| quantised_row(p, p.h.normal(f), &on[f], p.h.offset(f)))
            .collect();
        let all: Vec<usize> = (0..p.n_vertices()).collect();
        let equalities =
            p.h.eq_rows()
                .map(|(a, b)| quantised_row(p, a, &all, b))
                .collect();
        CellData {
            status,
            equalities,
            facets,
            reason: None,
        }
    }

    /// A cell the solver refused, with its reason (cut to [`MAX_REASON`]
    /// bytes at a character boundary).
    pub fn failed(reason: &str) -> CellData {
        let mut end = reason.len().min(MAX_REASON);
        while !reason.is_char_boundary(end) {
            end -= 1;
        }
        CellData {
            reason: Some(reason[..end].to_string()),
            ..CellData::without_polytope(CellStatus::Failed)
        }
    }
}

fn quantise(c: f64) -> i16 {
    (c * NORMAL_SCALE)
        .round()
        .clamp(-NORMAL_SCALE, NORMAL_SCALE) as i16
}

/// A row with its normal quantised and its offset re-fitted through the
/// given vertices (see the module doc).
fn quantised_row(p: &Polytope, a: &[f64], verts: &[usize], b: f64) -> ([f64; 3], f64) {
    let q = [quantise(a[0]), quantise(a[1]), quantise(a[2])];
    let aq = [
        f64::from(q[0]) / NORMAL_SCALE,
        f64::from(q[1]) / NORMAL_SCALE,
        f64::from(q[2]) / NORMAL_SCALE,
    ];
    let off = if verts.is_empty() {
        b
    } else {
        verts
            .iter()
            .map(|&v| linalg::dot(&aq, p.v.point(v)))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    (aq, off)
}

fn put_text(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// f32 at or above `x` (so a stored offset never cuts into the facet).
fn f32_up(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) < x { y.next_up() } else { y }
}

/// The table's bytes. `cells` in index order (first axis slowest); every
/// grid box without a bound, the axes weighed alike in the error shape
/// ([`encode_with_bounds`]).
pub fn encode(header: &Header, cells: &[CellData]) -> Result<Vec<u8>, String> {
    encode_with_bounds(header, cells, &[], &[])
}

/// [`encode`] with the grid boxes' bound codes, one `(absolute,
/// relative)` pair per cell (the box whose lower corner it is; see
/// [`ffp_lookup::format::bound_of_code`]), and the axes' weights in the
/// bounds' error shape ([`ffp_lookup::grid::error_shape`]), both from the
/// sweep's calibration; an empty `bounds` writes none, an empty `shape`
/// weighs the axes alike.
pub fn encode_with_bounds(
    header: &Header,
    cells: &[CellData],
    bounds: &[(u8, u8)],
    shape: &[f64],
) -> Result<Vec<u8>, String> {
    if !bounds.is_empty() && bounds.len() != cells.len() {
        return Err(format!(
            "{} box bounds given for {} cells",
            bounds.len(),
            cells.len()
        ));
    }
    if header.axes.is_empty() || header.axes.len() > MAX_AXES {
        return Err(format!(
            "a table needs 1 to {MAX_AXES} axes, got {}",
            header.axes.len()
        ));
    }
    let axes: Vec<ffp_lookup::Axis<'_>> = header.axes.iter().map(AxisSpec::as_axis).collect();
    let even = ffp_lookup::grid::even_weights(&axes);
    let shape = if shape.is_empty() {
        &even[..axes.len()]
    } else {
        shape
    };
    if shape.len() != axes.len() {
        return Err(format!(
            "error-shape weights {shape:?}: {} for {} axes",
            shape.len(),
            axes.len()
        ));
    }
    ffp_lookup::format::check_shape_weights(shape.iter().zip(&axes).map(|(&w, a)| (w, a.count)))
        .map_err(|why| format!("error-shape weights {shape:?}: {why}"))?;
    let n_cells: u64 = ffp_lookup::grid::n_cells(&axes).unwrap_or(u64::MAX);
    if n_cells != cells.len() as u64 {
        return Err(format!(
            "{} cells given, the axes make {n_cells}",
            cells.len()
        ));
    }
    let mut out = Vec::new();
    out.extend_from_slice(&Preamble::bytes());
    put_text(&mut out, &header.robot);
    out.extend_from_slice(&header.urdf_sha256);
    put_text(&mut out, CONVENTIONS);
    put_text(&mut out, &header.spec);
    out.extend_from_slice(&(header.axes.len() as u32).to_le_bytes());
    for (a, w) in header.axes.iter().zip(shape) {
        put_text(&mut out, &a.name);
        out.extend_from_slice(&a.lo.to_le_bytes());
        out.extend_from_slice(&a.hi.to_le_bytes());
        out.extend_from_slice(&a.count.to_le_bytes());
        out.extend_from_slice(&w.to_le_bytes());
    }
    let n_rows: u64 = cells
        .iter()
        .map(|c| (c.equalities.len() + c.facets.len()) as u64)
        .sum();
    out.extend_from_slice(&n_cells.to_le_bytes());
    out.extend_from_slice(&n_rows.to_le_bytes());
    let mut first: u64 = 0;
    for (i, c) in cells.iter().enumerate() {
        let n = c.equalities.len() + c.facets.len();
        // The equalities share a byte with the status (3 at most in 3-D).
        if n > u16::MAX as usize || c.equalities.len() > 15 {
            return Err(format!("cell {i} has {n} rows, more than a table holds"));
        }
        let first32 =
            u32::try_from(first).map_err(|_| "more rows than a table holds".to_string())?;
        let none = ffp_lookup::format::NO_BOUND;
        let (abs, rel) = bounds.get(i).copied().unwrap_or((none, none));
        out.push(c.status as u8 | (c.equalities.len() as u8) << 4);
        out.push(abs);
        out.push(rel);
        out.extend_from_slice(&first32.to_le_bytes());
        first += n as u64;
    }
    for c in cells {
        for (a, b) in c.equalities.iter().chain(&c.facets) {
            for x in a {
                out.extend_from_slice(&quantise(*x).to_le_bytes());
            }
            out.extend_from_slice(&f32_up(*b).to_le_bytes());
        }
    }
    let failures: Vec<(usize, &str)> = cells
        .iter()
        .enumerate()
        .filter(|(_, c)| c.status == CellStatus::Failed)
        .map(|(i, c)| (i, c.reason.as_deref().unwrap_or("no reason given")))
        .collect();
    out.extend_from_slice(&(failures.len() as u32).to_le_bytes());
    for (i, why) in failures {
        if why.len() > MAX_REASON {
            return Err(format!(
                "cell {i}: a failure reason holds at most {MAX_REASON} bytes"
            ));
        }
        out.extend_from_slice(&(i as u64).to_le_bytes());
        put_text(&mut out, why);
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// Write `bytes` to `path` through a temporary file in the same folder,
/// then rename: readers see the old file or the new one, never half of one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// A stored cell as a [`Solution`]: its facets and equalities as an
/// H-representation, vertices enumerated by the polytope engine, close
/// items merged as a solve merges them. `mass` and `com` are not stored in
/// a table and come back NaN. `None` for cells without polytope.
pub fn cell_solution(
    cell: &ffp_lookup::Cell<'_>,
    tol: &crate::tolerance::Tolerances,
) -> Result<Option<Solution>, crate::polytope::PolytopeError> {
    use crate::polytope::{HRep, Status, clean, convert};
    let status = match cell.status {
        CellStatus::Ok => SolveStatus::Ok,
        CellStatus::Degenerate => SolveStatus::Degenerate,
        _ => return Ok(None),
    };
    let mut h = HRep::new(3);
    for r in cell.equalities() {
        h.push_eq(&r.normal, r.offset);
    }
    for r in cell.facets() {
        h.push(&r.normal, r.offset);
    }
    let p = clean::merge_close(convert::h_to_v(&h, tol)?, tol);
    // Quantisation may flatten or thicken a cell by a rounding error; the
    // status follows the polytope now at hand.
    let status = match p.status() {
        Status::Full => SolveStatus::Ok,
        Status::Flat(_) => SolveStatus::Degenerate,
        Status::Empty => {
            if status == SolveStatus::Ok {
                return Err(crate::polytope::PolytopeError::Numerical(
                    "a stored full-dimensional cell enumerates to nothing".into(),
                ));
            }
            SolveStatus::Empty
        }
    };
    Ok(Some(Solution {
        status,
        polytope: p,
        reason: None,
        certificate: None,
        mass: f64::NAN,
        com: nalgebra::Vector3::from_element(f64::NAN),
        tol: *tol,
        fallback: None,
    }))
}

//! The table format end to end (issue #5, first part): written by `ffp`,
//! read by `ffp-lookup`; every cell equal to a direct solve within the
//! storage error; every truncation and byte flip rejected; bad keys are
//! statuses; queries allocate nothing.

use ffp::polytope::linalg;
use ffp::solver::{Method, Solution, report};
use ffp::table::{AxisSpec, CellData, Header, encode, write_atomic};
use ffp_lookup::{CellStatus, LoadError, QueryError, Table};
use proptest::prelude::*;

use crate::util;

/// The 8 reference cases as an 8-cell table on one axis, with their solutions.
fn reference_table() -> (Vec<u8>, Vec<Solution>) {
    let mut sols = Vec::new();
    let mut cells = Vec::new();
    for p in util::case_paths() {
        let case = ffp::Case::load(&p).unwrap();
        let (s, _) = util::solve(&case, Method::Lifted);
        cells.push(CellData::from_solution(&s));
        sols.push(s);
    }
    let header = Header {
        robot: "anymal".into(),
        urdf_sha256: [7; 32],
        spec: "# reference cases\n".into(),
        axes: vec![AxisSpec {
            name: "case".into(),
            lo: 0.0,
            hi: 7.0,
            count: 8,
        }],
    };
    (encode(&header, &cells).unwrap(), sols)
}

#[test]
fn written_table_reopens_and_every_cell_matches_a_direct_solve() {
    let (bytes, sols) = reference_table();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.ffpt");
    write_atomic(&path, &bytes).unwrap();
    let back = std::fs::read(&path).unwrap();
    assert_eq!(back, bytes);
    let t = Table::from_bytes(&back).unwrap();
    assert_eq!(t.robot(), "anymal");
    assert_eq!(t.n_cells(), 8);
    assert_eq!(t.axes()[0].name, "case");
    for (i, s) in sols.iter().enumerate() {
        let cell = t.cell(i as u64).unwrap();
        let p = &s.polytope;
        match cell.status {
            CellStatus::Empty => {
                assert!(p.is_empty());
                continue;
            }
            CellStatus::Ok => assert_eq!(p.aff_dim, 3),
            CellStatus::Degenerate => assert_eq!(p.aff_dim, 2),
            CellStatus::Unreachable | CellStatus::Failed => unreachable!(),
        }
        assert_eq!(cell.facets().count(), p.n_facets());
        let scale = p.scale();
        for (r, (a, b)) in cell.facets().zip(p.h.rows()) {
            for k in 0..3 {
                assert!(
                    (r.normal[k] - a[k]).abs() <= 2e-5,
                    "normal {:?} vs {a:?}",
                    r.normal
                );
            }
            assert!(
                (r.offset - b).abs() <= 1e-4 * scale,
                "offset {} vs {b}",
                r.offset
            );
        }
        // Queries against direct computations on the solved polytope.
        for u in report::fibonacci_directions().iter().step_by(7) {
            let f = [u[0] * 20.0, u[1] * 20.0, u[2] * 20.0 - 60.0];
            let direct =
                p.h.rows()
                    .map(|(a, b)| b - linalg::dot(a, &f))
                    .fold(f64::INFINITY, f64::min);
            let m = cell.margin(&f).unwrap();
            if cell.status == CellStatus::Ok {
                assert!((m - direct).abs() <= 1e-4 * scale, "margin {m} vs {direct}");
                let ray = cell.max_force_along(u).unwrap();
                let want = report::ray_max(p, u, s.slack());
                match (ray, want) {
                    (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-3 * y.max(1.0), "{x} vs {y}"),
                    (x, y) => assert_eq!(x.is_some(), y.is_some()),
                }
                // Away from the boundary (by more than the storage error),
                // membership is that of the solved polytope.
                let inside = cell.contains(&f, 1.0).unwrap();
                if direct > 1e-3 * scale {
                    assert!(inside);
                } else if direct < -1e-3 * scale {
                    assert!(!inside);
                }
            }
        }
    }
}

#[test]
fn keys_nan_outside_and_empty_cells_are_statuses() {
    let (bytes, _) = reference_table();
    let t = Table::from_bytes(&bytes).unwrap();
    assert_eq!(t.nearest(&[f64::NAN]), Err(QueryError::NanKey));
    assert_eq!(t.nearest(&[1.0, 2.0]), Err(QueryError::KeyLength));
    assert_eq!(t.nearest(&[3.4]), Ok((3, false)));
    assert_eq!(t.nearest(&[-5.0]), Ok((0, true)));
    assert_eq!(t.nearest(&[f64::INFINITY]), Ok((7, true)));
    assert_eq!(t.nearest(&[f64::NEG_INFINITY]), Ok((0, true)));
    // Cell 4 is b26, the empty case.
    assert_eq!(
        t.margin(&[4.0], &[0.0; 3]),
        Err(QueryError::NoPolytope(CellStatus::Empty))
    );
    let a = t.margin(&[0.2], &[0.0; 3]).unwrap();
    assert!(
        a.value > 0.8 && a.value < 0.83,
        "b01: the margin of f = 0 is +z's 0.824 N, got {}",
        a.value
    );
}

#[test]
fn every_truncation_is_rejected() {
    let (bytes, _) = reference_table();
    for n in 0..bytes.len() {
        assert!(
            Table::from_bytes(&bytes[..n]).is_err(),
            "truncation to {n} bytes accepted"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(Table::from_bytes(&longer).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn every_byte_flip_is_rejected(pos in any::<prop::sample::Index>(), bit in 0u8..8) {
        let (bytes, _) = REFERENCE.with(|r| r.clone());
        let mut b = bytes.clone();
        let i = pos.index(b.len());
        b[i] ^= 1 << bit;
        let e = Table::from_bytes(&b);
        prop_assert!(e.is_err(), "flip of byte {} bit {} accepted", i, bit);
        // Past the preamble, damage is reported as a bad checksum.
        if i >= 16 {
            prop_assert!(matches!(e, Err(LoadError::BadChecksum { .. })), "{:?}", e);
        }
    }
}

thread_local! {
    static REFERENCE: (Vec<u8>, Vec<u8>) = {
        let (b, _) = reference_table();
        (b, Vec::new())
    };
}

#[test]
fn queries_do_not_allocate() {
    let (bytes, _) = reference_table();
    let t = Table::from_bytes(&bytes).unwrap();
    let before = crate::alloc::allocations();
    let mut acc = 0.0;
    for k in 0..1000 {
        let key = [(k % 9) as f64 - 0.5];
        let f = [k as f64 * 0.01, -3.0, -50.0];
        if let Ok(a) = t.margin(&key, &f) {
            acc += a.value;
        }
        let (i, _) = t.nearest(&key).unwrap();
        let cell = t.cell(i).unwrap();
        if let Ok(Some(x)) = cell.max_force_along(&[0.0, 0.0, -1.0]) {
            acc += x;
        }
        if let Ok(Some((_, _, m))) = cell.nearest_face(&f) {
            acc += m;
        }
        acc += f64::from(u8::from(cell.contains(&f, 0.8).unwrap_or(false)));
    }
    assert_eq!(crate::alloc::allocations() - before, 0);
    assert!(acc.is_finite());
}

#[test]
fn dump_summarises_and_rejects_a_damaged_table() {
    let (bytes, _) = reference_table();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.ffpt");
    write_atomic(&path, &bytes).unwrap();
    let o = util::ffp(dir.path(), &["dump", "--json", "t.ffpt"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["cells"], 8);
    assert_eq!(v["bytes"], bytes.len());
    assert_eq!(v["ok"], 6);
    assert_eq!(v["empty"], 1);
    assert_eq!(v["degenerate"], 1);
    let text = util::ffp(dir.path(), &["dump", "t.ffpt"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("6 ok, 1 empty, 1 degenerate"));
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x10;
    std::fs::write(dir.path().join("bad.ffpt"), &bad).unwrap();
    let o = util::ffp(dir.path(), &["dump", "bad.ffpt"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.ffpt") && err.contains("checksum"),
        "{err}"
    );
}

/// A valid three-cell table (b01's FFP, an empty cell, b28's flat FFP) and
/// the offsets of its sections: (bytes, cells_at, rows_at).
fn small_table() -> (Vec<u8>, usize, usize) {
    let (a, _) = util::solve(&util::case("b01_nominal_LF"), Method::Lifted);
    let (b, _) = util::solve(&util::case("b28_two_stance_flat"), Method::Lifted);
    let cells = vec![
        CellData::from_solution(&a),
        CellData::without_polytope(CellStatus::Empty),
        CellData::from_solution(&b),
    ];
    let n_rows: usize = cells
        .iter()
        .map(|c| c.equalities.len() + c.facets.len())
        .sum();
    let header = util::one_axis_header("x", 1.0, 3);
    let bytes = encode(&header, &cells).unwrap();
    // Rows, then an empty failures section (its u32 count) and the checksum.
    let rows_at = bytes.len() - 4 - 4 - n_rows * 10;
    (bytes, rows_at - 3 * ffp_lookup::format::CELL_LEN, rows_at)
}

/// `bytes` with `edit` applied and a correct checksum again.
fn crafted(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut b = bytes[..bytes.len() - 4].to_vec();
    edit(&mut b);
    let crc = crc32fast::hash(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

/// Issue #16: a file with a valid checksum that lies elsewhere is refused
/// by the check made for it, one crafted file per error variant.
#[test]
fn crafted_tables_with_valid_checksums_are_refused() {
    let (good, cells_at, rows_at) = small_table();
    assert!(Table::from_bytes(&good).is_ok());
    // The axis count sits before its one axis (4 + 1 + 8 + 8 + 4 + 8 bytes,
    // its error-shape weight last) and the two u64 counts.
    let axis_count_at = cells_at - 16 - 33 - 4;
    // Entries of 7 bytes: status and equalities, two bound codes, first row.
    let cell = |i: usize| cells_at + 7 * i;
    let first_rows_of_cell2 =
        u32::from_le_bytes(good[cell(2) + 3..cell(2) + 7].try_into().unwrap());
    type Edit = fn(&mut Vec<u8>, usize, usize, usize, u32);
    type Want = fn(&LoadError) -> bool;
    let cases: [(&str, Edit, Want); 12] = [
        (
            "bad status code",
            |b, _, c, _, _| b[c] = 9,
            |e| matches!(e, LoadError::BadCell(0)),
        ),
        (
            "more equalities than rows",
            |b, _, c, _, _| b[c + 7] |= 0xf0,
            |e| matches!(e, LoadError::BadCell(1)),
        ),
        (
            "an empty cell with rows",
            |b, _, c, _, f| b[c + 14 + 3..c + 14 + 7].copy_from_slice(&(f + 1).to_le_bytes()),
            |e| matches!(e, LoadError::BadCell(1)),
        ),
        (
            "overlapping row ranges",
            |b, _, c, _, _| b[c + 14 + 3..c + 14 + 7].copy_from_slice(&0u32.to_le_bytes()),
            |e| matches!(e, LoadError::BadCell(1)),
        ),
        (
            "a row range past the rows",
            |b, _, c, _, f| b[c + 14 + 3..c + 14 + 7].copy_from_slice(&(f + 1000).to_le_bytes()),
            |e| matches!(e, LoadError::BadCell(1)),
        ),
        (
            "a non-unit normal",
            |b, r, _, _, _| b[r..r + 6].copy_from_slice(&[0; 6]),
            |e| matches!(e, LoadError::BadRow(0)),
        ),
        (
            "a NaN offset",
            |b, r, _, _, _| b[r + 6..r + 10].copy_from_slice(&f32::NAN.to_le_bytes()),
            |e| matches!(e, LoadError::BadRow(0)),
        ),
        (
            "zero axes",
            |b, _, _, a, _| b[a..a + 4].copy_from_slice(&0u32.to_le_bytes()),
            |e| matches!(e, LoadError::BadField(_)),
        ),
        (
            "a negative error-shape weight",
            |b, _, c, _, _| b[c - 24..c - 16].copy_from_slice(&(-1.0f64).to_le_bytes()),
            |e| matches!(e, LoadError::BadField(f) if f.contains("error-shape weight")),
        ),
        (
            "error-shape weights not summing to 1",
            |b, _, c, _, _| b[c - 24..c - 16].copy_from_slice(&0.5f64.to_le_bytes()),
            |e| matches!(e, LoadError::BadField(f) if f.contains("sum to 1")),
        ),
        (
            "a NaN error-shape weight",
            |b, _, c, _, _| b[c - 24..c - 16].copy_from_slice(&f64::NAN.to_le_bytes()),
            |e| matches!(e, LoadError::BadField(f) if f.contains("error-shape weight")),
        ),
        (
            "a robot name that is not UTF-8",
            |b, _, _, _, _| b[20] = 0xff,
            |e| matches!(e, LoadError::BadText(_)),
        ),
    ];
    for (what, edit, want) in cases {
        let bad = crafted(&good, |b| {
            edit(b, rows_at, cells_at, axis_count_at, first_rows_of_cell2)
        });
        match Table::from_bytes(&bad) {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => assert!(want(&e), "{what}: {e:?}"),
        }
    }
    // A byte more than the header says.
    let longer = crafted(&good, |b| b.push(0));
    assert!(
        matches!(Table::from_bytes(&longer), Err(LoadError::BadLength { .. })),
        "longer"
    );
    // A row count one larger (and a length to match): the last cell's rows
    // run to the row count, so it owns the extra row (a cell's row count is
    // where the next cell's rows start).
    let orphan = crafted(&good, |b| {
        let at = cells_at - 8;
        let n = u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
        b[at..at + 8].copy_from_slice(&(n + 1).to_le_bytes());
        let failures_at = b.len() - 4;
        b.splice(
            failures_at..failures_at,
            good[rows_at..rows_at + 10].iter().copied(),
        );
    });
    let rows = |t: &Table<'_>| t.cell(2).unwrap().facets().count();
    let t = Table::from_bytes(&good).unwrap();
    assert_eq!(rows(&Table::from_bytes(&orphan).unwrap()), rows(&t) + 1);
    // A reason for a cell that did not fail, and a failed cell without one.
    let mut reason = Vec::new();
    reason.extend_from_slice(&1u32.to_le_bytes());
    reason.extend_from_slice(&0u64.to_le_bytes());
    reason.extend_from_slice(&2u32.to_le_bytes());
    reason.extend_from_slice(b"no");
    let stray = crafted(&good, |b| {
        let at = b.len() - 4;
        b.splice(at.., reason.iter().copied());
    });
    assert!(
        matches!(Table::from_bytes(&stray), Err(LoadError::BadField(_))),
        "stray reason"
    );
    let silent = crafted(&good, |b| b[cells_at + 7] = 4);
    assert!(
        matches!(Table::from_bytes(&silent), Err(LoadError::BadField(_))),
        "failed without reason"
    );
}

/// The error-shape weights: written as given and read back, alike when not
/// given, and the writer refuses weights the reader would.
#[test]
fn error_shape_weights_round_trip_and_bad_ones_are_refused() {
    let (a, _) = util::solve(&util::case("b01_nominal_LF"), Method::Lifted);
    let cells = vec![CellData::from_solution(&a); 6];
    // Two axes of 3 and 2 points and one of a single point.
    let mut header = util::one_axis_header("x", 1.0, 3);
    let mut y = header.axes[0].clone();
    y.name = "y".into();
    y.count = 2;
    let mut z = header.axes[0].clone();
    z.name = "z".into();
    z.count = 1;
    z.hi = z.lo;
    header.axes.extend([y, z]);
    let even = encode(&header, &cells).unwrap();
    assert_eq!(
        Table::from_bytes(&even).unwrap().shape_weights(),
        &[0.5, 0.5, 0.0]
    );
    let bytes = ffp::table::encode_with_bounds(&header, &cells, &[], &[0.25, 0.75, 0.0]).unwrap();
    let t = Table::from_bytes(&bytes).unwrap();
    assert_eq!(t.shape_weights(), &[0.25, 0.75, 0.0]);
    for bad in [
        &[0.25, 0.75][..],
        &[0.25, 0.5, 0.25],
        &[0.5, 0.6, 0.0],
        &[-0.5, 1.5, 0.0],
        &[f64::NAN, 1.0, 0.0],
    ] {
        let err = ffp::table::encode_with_bounds(&header, &cells, &[], bad).unwrap_err();
        assert!(err.contains("error-shape weights"), "{bad:?}: {err}");
    }
}

/// A table whose cells are boxes with the `+z` facet at offset `q(i, j)`
/// (grid indices; the other facets far away), on axes of 3 and 4 points
/// one unit apart.
fn quadratic_table(q: impl Fn(f64, f64) -> f64, missing: Option<usize>) -> Vec<u8> {
    let mut header = util::one_axis_header("x", 2.0, 3);
    let mut y = header.axes[0].clone();
    y.name = "y".into();
    (y.hi, y.count) = (3.0, 4);
    header.axes.push(y);
    let mut cells = Vec::new();
    for i in 0..3 {
        for j in 0..4 {
            let far = 50.0;
            let mut facets = vec![([0.0, 0.0, 1.0], q(f64::from(i), f64::from(j)))];
            for n in [
                [1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
            ] {
                facets.push((n, far));
            }
            facets.push(([0.0, 0.0, -1.0], far));
            cells.push(CellData {
                status: CellStatus::Ok,
                equalities: Vec::new(),
                facets,
                reason: None,
            });
        }
    }
    if let Some(k) = missing {
        cells[k] = CellData::without_polytope(CellStatus::Unreachable);
    }
    encode(&header, &cells).unwrap()
}

/// The curvature correction is the blend's exact overstatement of a
/// quadratic zero-force margin (so the corrected blend is exact there),
/// `CONCAVE_SHARE` of the (negative) excess where the margin is concave,
/// 0 on grid points, and finite and non-negative next to a cell without
/// polytope (of a convex margin).
#[test]
fn curvature_correction_removes_a_quadratic_bend() {
    let q = |i: f64, j: f64| 1.0 + 0.3 * i * i + 0.2 * j * j + 0.1 * i * j - 0.05 * j;
    let bytes = quadratic_table(q, None);
    let t = Table::from_bytes(&bytes).unwrap();
    let concave = quadratic_table(|i, j| 20.0 - 0.3 * i * i - 0.2 * j * j, None);
    let tc = Table::from_bytes(&concave).unwrap();
    let holed = quadratic_table(q, Some(2 * 4 + 3));
    let th = Table::from_bytes(&holed).unwrap();
    let mut checked = 0;
    for u in 0..=20 {
        for v in 0..=30 {
            let key = [f64::from(u) * 0.1, f64::from(v) * 0.1];
            let c = t.curvature_correction(&key).unwrap();
            let blend = t.margin_blend(&key, &[0.0; 3]).unwrap().value;
            // Offsets are stored as f32.
            assert!((blend - c - q(key[0], key[1])).abs() < 1e-5, "{key:?}");
            let (x, y) = (key[0].fract(), key[1].fract());
            if x == 0.0 && y == 0.0 {
                assert!(c.abs() < 1e-12, "{key:?}: {c}");
            } else if x > 0.0 && y > 0.0 {
                assert!(c > 0.0, "{key:?}: {c}");
                checked += 1;
            }
            // The concave margin's excess is the convex one's, negated.
            let pc = |i: f64, j: f64| 20.0 - 0.3 * i * i - 0.2 * j * j;
            let bc = tc.margin_blend(&key, &[0.0; 3]).unwrap().value;
            let cc = tc.curvature_correction(&key).unwrap();
            let want = ffp_lookup::curvature::CONCAVE_SHARE * (bc - pc(key[0], key[1]));
            assert!(
                cc <= 0.0 && (cc - want).abs() < 1e-5,
                "{key:?}: {cc} {want}"
            );
            if x > 0.0 && y > 0.0 {
                assert!(cc < 0.0, "{key:?}: {cc}");
            }
            let ch = th.curvature_correction(&key).unwrap();
            assert!(ch.is_finite() && ch >= 0.0);
        }
    }
    assert!(checked > 300, "{checked}");
    // The zero force's margin from the offsets alone: the margin of f = 0.
    for i in 0..th.n_cells() {
        let c = th.cell(i).unwrap();
        match c.zero_margin() {
            Some(m) => assert_eq!(m, c.margin(&[0.0; 3]).unwrap()),
            None => assert_eq!(i, 2 * 4 + 3),
        }
    }
    assert_eq!(t.curvature_correction(&[0.5]), Err(QueryError::KeyLength));
}

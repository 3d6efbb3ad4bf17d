//! cddlib's `.ine` (H) and `.ext` (V) text formats, so that any polytope ffp
//! prints can be checked with cddlib (`scdd`, `lcdd`, pycddlib).
//!
//! An `.ine` row `b -a_1 ... -a_d` means `b - a . x >= 0`; rows listed on the
//! `linearity` line are equalities. An `.ext` row `1 x_1 ... x_d` is a point
//! (a leading 0 would be a ray: unbounded, rejected).

use std::fmt::Write as _;

use super::{HRep, VRep};

/// Why a cdd file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct CddError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

fn num(x: f64) -> String {
    // Shortest representation that reads back to the same f64.
    format!("{x:?}")
}

/// `.ine` text of an H-representation.
pub fn write_ine(h: &HRep) -> String {
    let mut s = String::from("H-representation\n");
    let m = h.len() + h.n_eq();
    if h.n_eq() > 0 {
        let idx: Vec<String> = (h.len() + 1..=m).map(|i| i.to_string()).collect();
        let _ = writeln!(s, "linearity {} {}", h.n_eq(), idx.join(" "));
    }
    let _ = writeln!(s, "begin\n {} {} real", m, h.dim() + 1);
    for (a, b) in h.rows().chain(h.eq_rows()) {
        let _ = write!(s, " {}", num(b));
        for x in a {
            let _ = write!(s, " {}", num(-x));
        }
        s.push('\n');
    }
    s.push_str("end\n");
    s
}

/// `.ext` text of a V-representation.
pub fn write_ext(v: &VRep) -> String {
    let mut s = String::from("V-representation\n");
    let _ = writeln!(s, "begin\n {} {} real", v.len(), v.dim() + 1);
    for p in v.points() {
        s.push_str(" 1");
        for x in p {
            let _ = write!(s, " {}", num(*x));
        }
        s.push('\n');
    }
    s.push_str("end\n");
    s
}

/// One number: a decimal, or a rational `p/q`. An integer (or a rational's
/// part) beyond 2^53 in magnitude cannot be read exactly into a double and
/// is refused, not rounded.
fn parse_number(t: &str, line: usize) -> Result<f64, CddError> {
    let bad = || CddError {
        line,
        message: format!("not a number: {t:?}"),
    };
    let exact_int = |s: &str| -> Result<(), CddError> {
        let digits = s.strip_prefix(['-', '+']).unwrap_or(s);
        if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
            let big = digits.trim_start_matches('0').len() > 16
                || digits.parse::<u64>().map_or(true, |v| v > 1 << 53);
            if big {
                return Err(CddError {
                    line,
                    message: format!(
                        "{t:?}: an integer beyond 2^53 cannot be read exactly (ffp reads doubles)"
                    ),
                });
            }
        }
        Ok(())
    };
    if let Some((p, q)) = t.split_once('/') {
        exact_int(p)?;
        exact_int(q)?;
        let p: f64 = p.parse().map_err(|_| bad())?;
        let q: f64 = q.parse().map_err(|_| bad())?;
        if q == 0.0 {
            return Err(bad());
        }
        Ok(p / q)
    } else {
        exact_int(t)?;
        t.parse().map_err(|_| bad())
    }
}

/// The numeric block of a cdd file: rows and the linearity set (0-based).
/// Dimension, rows and linearity rows of a parsed block.
type Block = (usize, Vec<Vec<f64>>, Vec<usize>);

fn parse_block(text: &str, kind: &str) -> Result<Block, CddError> {
    let mut lin = Vec::new();
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    let mut saw_kind = false;
    let (header_line, header) = loop {
        let Some((no, l)) = lines.next() else {
            return Err(CddError {
                line: 0,
                message: "no `begin` line".into(),
            });
        };
        if l.is_empty() || l.starts_with('*') {
            continue;
        }
        if l.eq_ignore_ascii_case(kind) {
            saw_kind = true;
        } else if let Some(rest) = l.strip_prefix("linearity") {
            let v: Vec<usize> = rest
                .split_whitespace()
                .map(|t| t.parse::<usize>())
                .collect::<Result<_, _>>()
                .map_err(|_| CddError {
                    line: no,
                    message: "bad linearity line".into(),
                })?;
            if v.is_empty() || v.len() != v[0] + 1 || v[1..].contains(&0) {
                return Err(CddError {
                    line: no,
                    message: "linearity count does not match".into(),
                });
            }
            lin = v[1..].iter().map(|i| i - 1).collect();
        } else if l == "begin" {
            let Some((no, h)) = lines.next() else {
                return Err(CddError {
                    line: no,
                    message: "no size line after begin".into(),
                });
            };
            break (no, h);
        } else if l.contains("representation") {
            return Err(CddError {
                line: no,
                message: format!("expected {kind}, found {l}"),
            });
        }
    };
    let _ = saw_kind;
    let parts: Vec<&str> = header.split_whitespace().collect();
    if parts.len() < 2 {
        return Err(CddError {
            line: header_line,
            message: "size line must be `m n type`".into(),
        });
    }
    let m: usize = parts[0].parse().map_err(|_| CddError {
        line: header_line,
        message: "bad row count".into(),
    })?;
    let n: usize = parts[1].parse().map_err(|_| CddError {
        line: header_line,
        message: "bad column count".into(),
    })?;
    if n == 0 {
        return Err(CddError {
            line: header_line,
            message: "zero columns".into(),
        });
    }
    // The numbers are free format, as cddlib reads them: a row may wrap
    // over lines (the kkd examples do), so they are read as one stream and
    // cut into rows of n.
    let mut numbers: Vec<(usize, f64)> = Vec::new();
    let mut ended = false;
    for (no, l) in lines.by_ref() {
        if l == "end" {
            ended = true;
            break;
        }
        if l.is_empty() || l.starts_with('*') {
            continue;
        }
        for t in l.split_whitespace() {
            numbers.push((no, parse_number(t, no)?));
        }
    }
    if !ended {
        return Err(CddError {
            line: header_line,
            message: "no `end` line after the numbers".into(),
        });
    }
    if m.checked_mul(n) != Some(numbers.len()) {
        let at = numbers.last().map_or(header_line, |&(no, _)| no);
        return Err(CddError {
            line: at,
            message: format!(
                "{} numbers, the size line says {m} rows of {n}",
                numbers.len()
            ),
        });
    }
    let rows: Vec<Vec<f64>> = numbers
        .chunks_exact(n)
        .map(|r| r.iter().map(|&(_, x)| x).collect())
        .collect();
    if let Some(&i) = lin.iter().find(|&&i| i >= m) {
        return Err(CddError {
            line: 0,
            message: format!("linearity row {} does not exist", i + 1),
        });
    }
    Ok((n - 1, rows, lin))
}

/// Read an `.ine` file.
pub fn read_ine(text: &str) -> Result<HRep, CddError> {
    let (d, rows, lin) = parse_block(text, "H-representation")?;
    let mut h = HRep::new(d);
    for (i, r) in rows.iter().enumerate() {
        let a: Vec<f64> = r[1..].iter().map(|x| -x).collect();
        if lin.contains(&i) {
            h.push_eq(&a, r[0]);
        } else {
            h.push(&a, r[0]);
        }
    }
    Ok(h)
}

/// Read an `.ext` file (points only).
pub fn read_ext(text: &str) -> Result<VRep, CddError> {
    let (d, rows, _) = parse_block(text, "V-representation")?;
    let mut v = VRep::new(d);
    for (i, r) in rows.iter().enumerate() {
        if r[0] == 0.0 {
            return Err(CddError {
                line: 0,
                message: format!(
                    "row {} is a ray: only bounded polytopes are supported",
                    i + 1
                ),
            });
        }
        let p: Vec<f64> = r[1..].iter().map(|x| x / r[0]).collect();
        v.push(&p);
    }
    Ok(v)
}

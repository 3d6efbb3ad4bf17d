//! `ffp convert`: cddlib files through the polytope engine (H -> V for
//! `.ine`, V -> H for `.ext`), for cross-checks against cddlib itself.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use ffp::polytope::{Polytope, Status, cdd, convert};
use ffp::table;
use ffp::tolerance::Tolerances;

use crate::args::ConvertArgs;

pub fn run(args: &ConvertArgs) -> Result<()> {
    if args.out.is_some() && args.files.len() != 1 {
        bail!(
            "--out takes one input file, {} were given",
            args.files.len()
        );
    }
    let tol = Tolerances::default();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for path in &args.files {
        let (p, h_input, secs) = convert(path, &tol)?;
        writeln!(
            out,
            "{}: {} -> {}: {}, dimension {}, {} vertices, {} facets, {} equalities{}, {:.3} s",
            path.display(),
            if h_input { "H" } else { "V" },
            if h_input { "V" } else { "H" },
            match p.status() {
                Status::Empty => "empty",
                Status::Full => "full",
                Status::Flat(_) => "flat",
            },
            p.aff_dim,
            p.n_vertices(),
            p.n_facets(),
            p.h.n_eq(),
            if p.exact { ", exact" } else { "" },
            secs
        )?;
        if let Some(dest) = &args.out {
            let text = if h_input {
                cdd::write_ext(&p.v)
            } else {
                cdd::write_ine(&p.h)
            };
            table::write_atomic(dest, text.as_bytes())
                .with_context(|| format!("{}: cannot write", dest.display()))?;
        }
    }
    Ok(())
}

/// Read `path` and convert it; whether it was an H-representation, and the
/// conversion's time (reading excluded).
fn convert(path: &Path, tol: &Tolerances) -> Result<(Polytope, bool, f64)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let h_input = text
        .lines()
        .map(str::trim)
        .find(|l| *l == "H-representation" || *l == "V-representation")
        .map(|l| l == "H-representation")
        .or_else(|| match path.extension().and_then(|e| e.to_str()) {
            Some("ine") => Some(true),
            Some("ext") => Some(false),
            _ => None,
        })
        .with_context(|| {
            format!(
                "{}: neither `H-representation` nor `V-representation` in the file, \
                 and its name ends in neither .ine nor .ext",
                path.display()
            )
        })?;
    let fail = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", path.display());
    let start = Instant::now();
    let p = if h_input {
        let h = cdd::read_ine(&text).map_err(|e| fail(&e))?;
        convert::h_to_v(&h, tol).map_err(|e| fail(&e))?
    } else {
        let v = cdd::read_ext(&text).map_err(|e| fail(&e))?;
        convert::v_to_h(&v, tol).map_err(|e| fail(&e))?
    };
    Ok((p, h_input, start.elapsed().as_secs_f64()))
}

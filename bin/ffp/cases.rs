//! Case-file arguments: files, or folders whose `*.json` files are cases.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use ffp::Case;

/// Expand folders (sorted, `*.json` only) and load every case; the first bad
/// file stops everything.
pub fn load_all(paths: &[PathBuf]) -> Result<Vec<Case>> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut inside: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("{}: cannot read folder", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|e| e == "json"))
                .collect();
            inside.sort();
            if inside.is_empty() {
                anyhow::bail!("{}: folder holds no *.json case files", p.display());
            }
            files.extend(inside);
        } else {
            files.push(p.clone());
        }
    }
    files.iter().map(|f| load(f)).collect()
}

fn load(f: &Path) -> Result<Case> {
    Ok(Case::load(f)?)
}

/// Print a case's warnings (mass-less links, joints beyond their limits) on stderr.
pub fn warn(case: &Case) {
    for w in &case.warnings {
        eprintln!("warning: {}: {w}", case.path.display());
    }
}

//! Sweep parts: a sweep split into `N` disjoint, contiguous cell ranges
//! (shard `K` of `N` holds cells `K * n / N .. (K + 1) * n / N`, first axis
//! slowest), each computed on its own (a cluster array task, or a
//! checkpoint of a local sweep), then merged into the table that the
//! unsplit sweep would have written, byte for byte.
//!
//! A part file carries the whole table header (robot, URDF sha256, spec
//! text, axes), its place (`K`, `N`, cell range) and its cells at full
//! precision, so the merged table quantises exactly what a single run
//! quantises. Layout (little-endian): magic `FFPPART\0`, `u32` version,
//! header (texts as `u32` length + UTF-8), `u32 K`, `u32 N`, `u64` first
//! cell, `u64` cell count, then per cell `u8` status, `u8` equalities,
//! `u16` facets and the rows as four `f64` (normal, offset) (a failed cell
//! then its reason as `u32` length + UTF-8), and a CRC32 of
//! everything before it. Parts are an exchange between ffp runs of one
//! version, not an archive format: the table is.

use std::ops::Range;
use std::path::{Path, PathBuf};

use ffp_lookup::CellStatus;

use crate::table::{AxisSpec, CellData, Header};

/// First bytes of a part file.
pub const MAGIC: &[u8; 8] = b"FFPPART\0";
/// Part format version.
pub const VERSION: u32 = 2;
/// File extension of part files.
pub const EXTENSION: &str = "ffpp";

/// The cells of shard `k` of `n` in a grid of `cells` cells.
pub fn cell_range(cells: u64, k: u32, n: u32) -> Range<u64> {
    let at = |j: u32| {
        u64::try_from(u128::from(cells) * u128::from(j) / u128::from(n.max(1))).unwrap_or(cells)
    };
    at(k)..at(k + 1)
}

/// One computed part of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The header of the table the part belongs to.
    pub header: Header,
    /// Which shard (`0..count`).
    pub index: u32,
    /// How many shards the sweep is split into.
    pub count: u32,
    /// Its cells, in index order, from `cell_range(.., index, count).start`.
    pub cells: Vec<CellData>,
}

impl Part {
    /// Cells of the whole grid.
    pub fn grid_cells(&self) -> u64 {
        self.header
            .axes
            .iter()
            .try_fold(1u64, |n, a| n.checked_mul(u64::from(a.count)))
            .unwrap_or(u64::MAX)
    }

    /// The cell range this part must hold.
    pub fn range(&self) -> Range<u64> {
        cell_range(self.grid_cells(), self.index, self.count)
    }

    /// The file name a checkpoint uses for shard `index` of `count`.
    pub fn file_name(index: u32, count: u32) -> String {
        format!("part-{index:05}-of-{count:05}.{EXTENSION}")
    }
}

fn put_text(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// The bytes of a part file; `Err` for a cell with more equalities (255)
/// or facets (65535) than the format's counts hold.
pub fn encode(p: &Part) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    put_text(&mut out, &p.header.robot);
    out.extend_from_slice(&p.header.urdf_sha256);
    put_text(&mut out, &p.header.spec);
    out.extend_from_slice(&(p.header.axes.len() as u32).to_le_bytes());
    for a in &p.header.axes {
        put_text(&mut out, &a.name);
        out.extend_from_slice(&a.lo.to_le_bytes());
        out.extend_from_slice(&a.hi.to_le_bytes());
        out.extend_from_slice(&a.count.to_le_bytes());
    }
    out.extend_from_slice(&p.index.to_le_bytes());
    out.extend_from_slice(&p.count.to_le_bytes());
    out.extend_from_slice(&p.range().start.to_le_bytes());
    out.extend_from_slice(&(p.cells.len() as u64).to_le_bytes());
    for (i, c) in p.cells.iter().enumerate() {
        if c.equalities.len() > u8::MAX as usize || c.facets.len() > u16::MAX as usize {
            return Err(format!(
                "cell {} has {} equalities and {} facets; a part file holds at most 255 and 65535",
                p.range().start + i as u64,
                c.equalities.len(),
                c.facets.len()
            ));
        }
        out.push(c.status as u8);
        out.push(c.equalities.len() as u8);
        out.extend_from_slice(&(c.facets.len() as u16).to_le_bytes());
        for (a, b) in c.equalities.iter().chain(&c.facets) {
            for x in a.iter().chain([b]) {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        if c.status == CellStatus::Failed {
            put_text(&mut out, c.reason.as_deref().unwrap_or("no reason given"));
        }
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// A cursor that fails instead of panicking.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| format!("truncated at byte {}", self.at))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn arr<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.arr()?))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.arr()?))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.arr()?))
    }
    fn text(&mut self) -> Result<String, String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| "a text is not UTF-8".to_string())
    }
}

/// Read a part file's bytes; the error says what is wrong.
pub fn decode(bytes: &[u8]) -> Result<Part, String> {
    if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an ffp part file (bad magic)".into());
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if crc32fast::hash(body) != crc {
        return Err("checksum mismatch (damaged or truncated)".into());
    }
    let mut r = Reader {
        b: body,
        at: MAGIC.len(),
    };
    let version = r.u32()?;
    if version != VERSION {
        return Err(format!(
            "part format version {version}, this ffp reads {VERSION}"
        ));
    }
    let robot = r.text()?;
    let urdf_sha256 = r.arr::<32>()?;
    let spec = r.text()?;
    let n_axes = r.u32()?;
    if n_axes == 0 || n_axes as usize > ffp_lookup::format::MAX_AXES {
        return Err(format!("{n_axes} axes"));
    }
    let mut axes = Vec::new();
    for _ in 0..n_axes {
        axes.push(AxisSpec {
            name: r.text()?,
            lo: r.f64()?,
            hi: r.f64()?,
            count: r.u32()?,
        });
    }
    let index = r.u32()?;
    let count = r.u32()?;
    let first = r.u64()?;
    let n = r.u64()?;
    let header = Header {
        robot,
        urdf_sha256,
        spec,
        axes,
    };
    let mut part = Part {
        header,
        index,
        count,
        cells: Vec::new(),
    };
    if count == 0 || index >= count {
        return Err(format!("shard {index}/{count} is not a shard"));
    }
    let range = part.range();
    if first != range.start || n != range.end - range.start {
        return Err(format!(
            "shard {index}/{count} holds cells {first}..{}, it should hold {}..{}",
            first.saturating_add(n),
            range.start,
            range.end
        ));
    }
    for _ in 0..n {
        let [status, n_eq] = r.arr::<2>()?;
        let n_f = u16::from_le_bytes(r.arr()?);
        let status = CellStatus::from_code(status).ok_or(format!("cell status code {status}"))?;
        let row = |r: &mut Reader| -> Result<([f64; 3], f64), String> {
            Ok(([r.f64()?, r.f64()?, r.f64()?], r.f64()?))
        };
        let equalities = (0..n_eq).map(|_| row(&mut r)).collect::<Result<_, _>>()?;
        let facets = (0..n_f).map(|_| row(&mut r)).collect::<Result<_, _>>()?;
        let reason = if status == CellStatus::Failed {
            Some(r.text()?)
        } else {
            None
        };
        part.cells.push(CellData {
            status,
            equalities,
            facets,
            reason,
        });
    }
    if r.at != body.len() {
        return Err(format!("{} bytes after the last cell", body.len() - r.at));
    }
    Ok(part)
}

/// Read a part file.
pub fn read(path: &Path) -> Result<Part, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    decode(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// The part files named: files as given, folders by their `*.ffpp` files
/// (sorted by name).
pub fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut inside: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| format!("{}: cannot read folder: {e}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == EXTENSION))
                .collect();
            inside.sort();
            if inside.is_empty() {
                return Err(format!(
                    "{}: no .{EXTENSION} part files inside",
                    p.display()
                ));
            }
            out.extend(inside);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// Check that `parts` (with the files they came from) belong to one sweep
/// and cover it exactly once; return its header and every cell in order.
/// Errors name the offending file.
pub fn merge(parts: Vec<(PathBuf, Part)>) -> Result<(Header, Vec<CellData>), String> {
    let Some((first_path, first)) = parts.first() else {
        return Err("no parts to merge".into());
    };
    let (header, count) = (first.header.clone(), first.count);
    let first_path = first_path.clone();
    let mut slots: std::collections::BTreeMap<u32, (PathBuf, Vec<CellData>)> =
        std::collections::BTreeMap::new();
    for (path, p) in parts {
        if p.header != header {
            let what = if p.header.spec != header.spec {
                "another spec"
            } else if p.header.urdf_sha256 != header.urdf_sha256 {
                "another URDF"
            } else {
                "another robot or grid"
            };
            return Err(format!(
                "{}: belongs to {what} than {}",
                path.display(),
                first_path.display()
            ));
        }
        if p.count != count {
            return Err(format!(
                "{}: shard {}/{} of a split into {}, {} is of a split into {count}",
                path.display(),
                p.index,
                p.count,
                p.count,
                first_path.display()
            ));
        }
        if let Some((other, _)) = slots.get(&p.index) {
            return Err(format!(
                "{}: shard {}/{count} given twice (also {})",
                path.display(),
                p.index,
                other.display()
            ));
        }
        slots.insert(p.index, (path, p.cells));
    }
    if slots.len() != count as usize {
        let missing: Vec<String> = (0..count)
            .filter(|k| !slots.contains_key(k))
            .take(10)
            .map(|k| format!("{k}/{count}"))
            .collect();
        let more = count as usize - slots.len() - missing.len();
        let tail = if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        };
        return Err(format!("missing shard(s) {}{tail}", missing.join(", ")));
    }
    let cells = slots.into_values().flat_map(|(_, c)| c).collect();
    Ok((header, cells))
}

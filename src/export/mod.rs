//! Force maps where they are used: a grid map written as C for a flight controller ([`c`]: the
//! table and its multilinear lookup with the Jacobian), as a smooth polynomial surrogate with an
//! analytic Jacobian ([`surrogate`], C and JSON), or as a MATLAB file ([`mat`], MAT v5).
//!
//! Every format exports a [`Selection`] of a map: some of its quantities over some of its
//! axes, the other axes fixed (`--at`). The selection's node values are the map's lookup
//! ([`ForceMap::interpolate`], the `table query` of the command line) at the kept axes' nodes
//! with the fixed values; multilinear interpolation is a tensor product, so interpolating the
//! selection at a point gives the map's lookup at that point with the fixed values (to
//! rounding). The command is `flapsweep table export` (`app::cli::table`).

pub mod c;
mod error;
pub mod mat;
pub mod surrogate;

pub use error::Error;

use crate::backend::{Backend, Reference};
use crate::io::Sidecar;
use crate::sampling::Sampling;
use crate::spec::Spec;
use crate::table::{ForceMap, MapAxis};
use std::path::{Path, PathBuf};

/// At most this many axes are kept in a C table: its lookup visits 2^D corners and holds
/// D·2^(D−1) partial derivatives per quantity on the stack.
pub const MAX_AXES: usize = 6;

/// A map read for export, with its sidecar (the spec, the backend, the units).
pub struct Source {
    pub map: ForceMap,
    pub sidecar: Sidecar,
    pub path: PathBuf,
}

impl Source {
    /// Loads `MAP.npy` with `MAP.json`, or a Zarr store, as [`ForceMap::load`] does; a
    /// random or Sobol' sample is refused first, naming its sampling.
    pub fn load(path: &Path) -> Result<Source, Error> {
        let store = crate::io::zarr::is_store(path);
        let side = crate::io::sidecar_path(path);
        let sidecar = if store {
            Some(crate::io::zarr::verify(path)?.side)
        } else if side.is_file() {
            Some(Sidecar::read(&side)?)
        } else {
            None
        };
        if let Some(s) = &sidecar {
            let (mode, count) = match s.sampling {
                Sampling::Grid => ("grid", 0),
                Sampling::Random { count, .. } => ("random", count),
                Sampling::Sobol { count, .. } => ("sobol", count),
            };
            if mode != "grid" {
                return Err(Error::Invalid(format!(
                    "{}: a {mode} sample of {count} points (sampling.mode = \"{mode}\"), not a grid; an exported table or fit needs the nodes of a grid sweep (sampling.mode = \"grid\", the default)",
                    path.display()
                )));
            }
        }
        // Without a sidecar, the map's own error says so.
        let map = ForceMap::load(path)?;
        Ok(Source {
            map,
            sidecar: sidecar.expect("a map that loads has its sidecar"),
            path: path.to_path_buf(),
        })
    }
}

/// The part of a map that is exported.
#[derive(Clone, Debug)]
pub struct Selection {
    /// The kept axes (continuous, at least two nodes each), in the map's order.
    pub axes: Vec<MapAxis>,
    /// The exported quantities (name, unit), in the order asked for.
    pub quantities: Vec<(String, String)>,
    /// Node values: one row per node, in C order over `axes` (last axis fastest), one column
    /// per quantity.
    pub values: Vec<f64>,
    /// The map's other axes and the value each is fixed at (single-node axes: their node).
    pub fixed: Vec<(String, f64)>,
    /// For each kept axis, its index among the map's axes.
    map_axes: Vec<usize>,
    /// A map point with the fixed values in place (the kept axes' places are overwritten).
    template: Vec<f64>,
    /// The map column of each quantity.
    columns: Vec<usize>,
}

impl Selection {
    /// The quantities `quantities` of `map` over the axes `keep` (default: every continuous
    /// axis with more than one node), every other axis fixed at its value in `at`.
    pub fn new(
        map: &ForceMap,
        quantities: &[String],
        keep: Option<&[String]>,
        at: &[(String, f64)],
    ) -> Result<Selection, Error> {
        let columns = quantity_columns(map, quantities)?;
        let keep: Vec<usize> = match keep {
            Some(names) => {
                let mut v = vec![];
                for n in names {
                    let k = map.axis_index(n).map_err(|e| invalid("--axes", e))?;
                    if v.contains(&k) {
                        return Err(Error::Invalid(format!("--axes: {n} is given twice")));
                    }
                    v.push(k);
                }
                v.sort_unstable();
                v
            }
            None => (0..map.axes.len())
                .filter(|&k| {
                    let a = &map.axes[k];
                    !a.categorical && a.values.len() > 1 && !at.iter().any(|(n, _)| *n == a.name)
                })
                .collect(),
        };
        for &k in &keep {
            let a = &map.axes[k];
            if a.categorical {
                return Err(Error::Invalid(format!(
                    "--axes: {} is categorical and cannot be interpolated; fix it with --at {}=VALUE",
                    a.describe(),
                    a.name
                )));
            }
            if a.values.len() < 2 {
                return Err(Error::Invalid(format!(
                    "--axes: {} has a single node; an exported axis needs at least 2",
                    a.describe()
                )));
            }
            if let Some((n, _)) = at.iter().find(|(n, _)| *n == a.name) {
                return Err(Error::Invalid(format!(
                    "--at {n}: {n} is kept (--axes); give --at only for the axes that are fixed"
                )));
            }
        }
        if keep.is_empty() {
            return Err(Error::Invalid(format!(
                "nothing to export over: the map has no continuous axis with 2 or more nodes left (its axes: {})",
                describe_axes(map)
            )));
        }
        let mut template = vec![f64::NAN; map.axes.len()];
        let mut fixed = vec![];
        for (k, a) in map.axes.iter().enumerate() {
            if keep.contains(&k) {
                continue;
            }
            let value = match at.iter().find(|(n, _)| *n == a.name) {
                Some((_, v)) => {
                    check_fixed(a, *v)?;
                    *v
                }
                None if a.values.len() == 1 => a.values[0],
                None => {
                    return Err(Error::Invalid(format!(
                        "--at: the axis {} is neither kept (--axes) nor fixed; give --at {}=VALUE",
                        a.describe(),
                        a.name
                    )))
                }
            };
            template[k] = value;
            fixed.push((a.name.clone(), value));
        }
        for (n, _) in at {
            map.axis_index(n).map_err(|e| invalid("--at", e))?;
        }
        let axes: Vec<MapAxis> = keep.iter().map(|&k| map.axes[k].clone()).collect();
        let quantity_info = columns.iter().map(|&c| map.columns[c].clone()).collect();
        let mut sel = Selection {
            axes,
            quantities: quantity_info,
            values: vec![],
            fixed,
            map_axes: keep,
            template,
            columns,
        };
        let mut values = Vec::with_capacity(sel.nodes() * sel.quantities.len());
        for r in 0..sel.nodes() {
            values.extend(sel.lookup(map, &sel.node_point(r), false)?);
        }
        sel.values = values;
        sel.check_finite()?;
        Ok(sel)
    }

    /// The C table's lookup holds its 2^D corners on the stack: at most [`MAX_AXES`] axes.
    pub fn check_table_axes(&self) -> Result<(), Error> {
        if self.axes.len() > MAX_AXES {
            return Err(Error::Invalid(format!(
                "--axes: {} axes kept, at most {MAX_AXES} are allowed for --format c (the lookup visits 2^D corners); keep fewer with --axes and fix the others with --at",
                self.axes.len()
            )));
        }
        Ok(())
    }

    /// Nodes per kept axis.
    pub fn dims(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.values.len()).collect()
    }

    /// The number of nodes.
    pub fn nodes(&self) -> usize {
        self.dims().iter().product()
    }

    /// The row stride of each kept axis (C order).
    pub fn strides(&self) -> Vec<usize> {
        let dims = self.dims();
        let mut s = vec![1; dims.len()];
        for k in (0..dims.len().saturating_sub(1)).rev() {
            s[k] = s[k + 1] * dims[k + 1];
        }
        s
    }

    /// The kept axes' values at node `r` (C order).
    pub fn node_point(&self, r: usize) -> Vec<f64> {
        self.axes
            .iter()
            .zip(self.strides())
            .map(|(a, s)| a.values[(r / s) % a.values.len()])
            .collect()
    }

    /// A map point: the kept axes at `x`, the others at their fixed values.
    pub fn map_point(&self, x: &[f64]) -> Vec<f64> {
        let mut p = self.template.clone();
        for (&k, v) in self.map_axes.iter().zip(x) {
            p[k] = *v;
        }
        p
    }

    /// The map's lookup (`table query`, with `--clamp` if `clamp`) of the quantities at the
    /// kept axes' `x`.
    pub fn lookup(&self, map: &ForceMap, x: &[f64], clamp: bool) -> Result<Vec<f64>, Error> {
        let row = map.interpolate(&self.map_point(x), clamp)?;
        Ok(self.columns.iter().map(|&c| row[c]).collect())
    }

    /// Cell centres (the midpoint of every cell, in ln x on log axes), at most `max` of them
    /// (every n-th cell when there are more), in C order over the cells.
    pub fn cell_centres(&self, max: usize) -> Vec<Vec<f64>> {
        let cells: Vec<usize> = self.dims().iter().map(|n| n - 1).collect();
        let total: usize = cells.iter().product();
        let step = total.div_ceil(max.max(1)).max(1);
        (0..total)
            .step_by(step)
            .map(|mut r| {
                let mut idx = vec![0; cells.len()];
                for k in (0..cells.len()).rev() {
                    idx[k] = r % cells[k];
                    r /= cells[k];
                }
                self.axes
                    .iter()
                    .zip(&idx)
                    .map(|(a, &i)| {
                        let (lo, hi) = (a.values[i], a.values[i + 1]);
                        if a.log {
                            (lo * hi).sqrt()
                        } else {
                            0.5 * (lo + hi)
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The fixed axes as `name=value, …` (or `none`).
    pub fn describe_fixed(&self) -> String {
        if self.fixed.is_empty() {
            return "none".into();
        }
        self.fixed
            .iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn check_finite(&self) -> Result<(), Error> {
        let q = self.quantities.len();
        for (j, (name, _)) in self.quantities.iter().enumerate() {
            let bad: Vec<usize> = (0..self.nodes())
                .filter(|r| !self.values[r * q + j].is_finite())
                .collect();
            if let Some(&first) = bad.first() {
                let at: Vec<String> = self
                    .axes
                    .iter()
                    .zip(self.node_point(first))
                    .map(|(a, v)| format!("{}={v}", a.name))
                    .collect();
                return Err(Error::Invalid(format!(
                    "--quantities {name}: not finite at {} of {} nodes (first at {}); an exported table needs a finite value at every node (were those combinations invalid? see the map's `valid` column)",
                    bad.len(),
                    self.nodes(),
                    at.join(", ")
                )));
            }
        }
        Ok(())
    }
}

fn invalid(flag: &str, e: crate::table::Error) -> Error {
    Error::Invalid(format!("{flag}: {e}"))
}

fn describe_axes(map: &ForceMap) -> String {
    map.axes
        .iter()
        .map(|a| a.describe())
        .collect::<Vec<_>>()
        .join("; ")
}

/// The map columns of the named quantities (not axes, not `valid`), each once.
fn quantity_columns(map: &ForceMap, names: &[String]) -> Result<Vec<usize>, Error> {
    let allowed: Vec<String> = map
        .quantity_names()
        .into_iter()
        .filter(|n| n != crate::io::zarr::VALID)
        .collect();
    if names.is_empty() {
        return Err(Error::Invalid(format!(
            "--quantities: name at least one quantity; this map has {}",
            allowed.join(", ")
        )));
    }
    let mut cols = vec![];
    for n in names {
        if !allowed.contains(n) {
            return Err(Error::Invalid(format!(
                "--quantities {n}: not a quantity of this map; allowed are {}",
                allowed.join(", ")
            )));
        }
        let c = map.column_index(n)?;
        if cols.contains(&c) {
            return Err(Error::Invalid(format!("--quantities: {n} is given twice")));
        }
        cols.push(c);
    }
    Ok(cols)
}

/// A fixed axis's value: a node of a categorical or single-node axis, inside the range of a
/// continuous one.
fn check_fixed(a: &MapAxis, v: f64) -> Result<(), Error> {
    let ok = if a.categorical || a.values.len() == 1 {
        a.values.contains(&v)
    } else {
        v >= a.lo() && v <= a.hi()
    };
    if ok {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "--at {}={v}: outside the map; allowed: {}",
            a.name,
            a.describe()
        )))
    }
}

/// Where the held-out values came from.
#[derive(Clone, Debug, PartialEq)]
pub enum HeldOut {
    /// The model itself, evaluated by the f64 reference from the spec the sidecar records.
    Model,
    /// The map's interpolation (the spec could not be evaluated again: the reason).
    Interpolated(String),
}

impl HeldOut {
    pub fn describe(&self) -> String {
        match self {
            HeldOut::Model => {
                "the model at the cell centres (the f64 reference on the map's spec)".into()
            }
            HeldOut::Interpolated(why) => {
                format!("the map's interpolation at the cell centres ({why})")
            }
        }
    }
}

/// The quantities at kept-axis points `points` as the model gives them: the f64 reference run
/// on the spec the sidecar records, at the map points (fixed axes at their values). Falls back
/// to the map's interpolation when the spec cannot be evaluated again (a wing file that is not
/// there any more), saying why.
pub fn model_values(
    source: &Source,
    sel: &Selection,
    points: &[Vec<f64>],
) -> Result<(Vec<f64>, HeldOut), Error> {
    match evaluate_spec(source, sel, points) {
        Ok(v) => Ok((v, HeldOut::Model)),
        Err(why) => {
            let mut v = Vec::with_capacity(points.len() * sel.quantities.len());
            for p in points {
                v.extend(sel.lookup(&source.map, p, false)?);
            }
            Ok((v, HeldOut::Interpolated(why)))
        }
    }
}

fn evaluate_spec(
    source: &Source,
    sel: &Selection,
    points: &[Vec<f64>],
) -> Result<Vec<f64>, String> {
    let side = &source.sidecar;
    let dir = Path::new(&side.spec_source)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let spec = Spec::parse(&side.spec, &side.spec_source, &dir)
        .map_err(|e| format!("its spec does not parse here: {e}"))?;
    let names: Vec<&str> = spec.axes.iter().map(|a| a.name()).collect();
    let map_names: Vec<&str> = source.map.axes.iter().map(|a| a.name.as_str()).collect();
    if names != map_names || spec.layout().width() != source.map.width() {
        return Err("its spec's axes are not the map's".into());
    }
    let flat: Vec<f64> = points.iter().flat_map(|p| sel.map_point(p)).collect();
    let reference = Reference;
    let mut job = reference.prepare(&spec).map_err(|e| e.to_string())?;
    let rows = job.points(&flat).map_err(|e| e.to_string())?;
    let rows = rows.as_f64();
    let w = source.map.width();
    Ok(rows
        .chunks_exact(w)
        .flat_map(|r| sel.columns.iter().map(move |&c| r[c]))
        .collect())
}

/// Where the files go: `--out DIR/NAME` (an extension of the format's files is dropped).
#[derive(Clone, Debug)]
pub struct OutputName {
    pub dir: PathBuf,
    /// The file stem, also the C identifiers' prefix.
    pub name: String,
}

impl OutputName {
    /// Parses `--out`; `identifier` requires the name to be a C identifier (C formats).
    pub fn parse(out: &Path, identifier: bool) -> Result<OutputName, Error> {
        let file = out
            .file_name()
            .and_then(|f| f.to_str())
            .ok_or_else(|| Error::Invalid(format!("--out {}: give a file name", out.display())))?;
        let name = match file.rsplit_once('.') {
            Some((stem, "c" | "h" | "json" | "mat")) => stem,
            _ => file,
        };
        if identifier && !is_c_identifier(name) {
            return Err(Error::Invalid(format!(
                "--out {}: `{name}` is not a C identifier; the name prefixes the generated C's functions and constants, so it must be a letter followed by letters, digits or _ (e.g. --out lift_map)",
                out.display()
            )));
        }
        if name.is_empty() {
            return Err(Error::Invalid(format!(
                "--out {}: give a file name",
                out.display()
            )));
        }
        let dir = out.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(OutputName {
            dir,
            name: name.to_string(),
        })
    }

    pub fn file(&self, ext: &str) -> PathBuf {
        self.dir.join(format!("{}.{ext}", self.name))
    }
}

/// A letter, then letters, digits or underscores (no leading underscore: reserved in C).
pub fn is_c_identifier(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphabetic())
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// Checks every target first (its folder exists; it does not exist unless `force`), then
/// writes each file through a rename; if one fails, those already written are removed, so a
/// failed export leaves nothing behind.
pub fn write_files(files: &[(PathBuf, Vec<u8>)], force: bool) -> Result<(), Error> {
    for (p, _) in files {
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            return Err(Error::Invalid(format!(
                "--out {}: the folder {} does not exist",
                p.display(),
                dir.display()
            )));
        }
        if p.exists() && !force {
            return Err(Error::Invalid(format!(
                "--out: {} exists; pass --force to replace it",
                p.display()
            )));
        }
    }
    for (i, (p, bytes)) in files.iter().enumerate() {
        if let Err(e) = crate::io::write_atomic(p, bytes) {
            for (q, _) in &files[..i] {
                let _ = std::fs::remove_file(q);
            }
            return Err(crate::io::Error::Os {
                path: p.clone(),
                context: Some(format!("--out {}: cannot write it", p.display())),
                source: e,
            }
            .into());
        }
    }
    Ok(())
}

/// What every generated file records about where it came from.
#[derive(Clone, Debug)]
pub struct Provenance {
    /// The command line that made it.
    pub command: String,
    /// The map file.
    pub map: String,
    /// The spec's TOML text.
    pub spec: String,
    /// The backend that computed the map, as its sidecar records it.
    pub backend: String,
}

impl Provenance {
    pub fn of(source: &Source, command: &str) -> Provenance {
        Provenance {
            command: command.to_string(),
            map: source.path.display().to_string(),
            spec: source.sidecar.spec.clone(),
            backend: source.sidecar.backend.short_name(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_identifiers() {
        for ok in ["lift", "lift_map", "m2", "A_b_3"] {
            assert!(is_c_identifier(ok), "{ok}");
        }
        for bad in ["", "2map", "_map", "lift-map", "lift map", "köln"] {
            assert!(!is_c_identifier(bad), "{bad}");
        }
    }

    #[test]
    fn output_names_drop_the_formats_extensions() {
        let o = OutputName::parse(Path::new("out/lift.h"), true).unwrap();
        assert_eq!(
            (o.dir.as_path(), o.name.as_str()),
            (Path::new("out"), "lift")
        );
        assert_eq!(o.file("c"), Path::new("out/lift.c"));
        assert!(OutputName::parse(Path::new("lift-map"), true).is_err());
        assert_eq!(
            OutputName::parse(Path::new("x.mat"), false).unwrap().name,
            "x"
        );
    }
}

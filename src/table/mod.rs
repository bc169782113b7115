//! Grid force maps: lookup by multilinear interpolation, and inverse lookup.
//!
//! A [`ForceMap`] is the NPY + JSON sidecar that `flapsweep sweep` writes for a grid spec: one
//! row per combination in C order over the sidecar's `axes` (last axis fastest), the columns
//! named in the sidecar's `columns` (the axis values first, then the quantities, then `valid`).
//!
//! * **Lookup** ([`ForceMap::query`]): every axis with more than one value is either given a
//!   value or is an error; continuous axes are interpolated multilinearly (in ln x for axes the
//!   sweep spaced logarithmically), categorical axes (coefficient sets, families, booleans) take
//!   exact node values only. A query exactly at a node returns the stored row bit for bit (only
//!   corners with a non-zero weight are summed). Outside the grid is an error naming the axis and
//!   its range, unless `clamp` is set.
//! * **Inverse lookup** ([`ForceMap::invert`]): the free axes (continuous, not fixed) span cells;
//!   every cell whose corner values bracket each target quantity is refined by a damped
//!   Gauss–Newton (Levenberg–Marquardt) iteration on the cell's multilinear interpolant, kept
//!   inside the cell; solutions are ranked by their weighted residual. When no cell reaches the
//!   target, the nearest reachable point (least weighted residual) is reported instead.
//!
//! Residuals are measured in units of each quantity's range over the map (max − min), times its
//! weight, so quantities of different size count alike.

use crate::core::params::{Kind, Slot};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// One axis of a map.
#[derive(Clone, Debug, PartialEq)]
pub struct MapAxis {
    pub name: String,
    pub unit: String,
    /// Grid values, strictly increasing (for categorical axes: option indices).
    pub values: Vec<f64>,
    /// Interpolate in ln x.
    pub log: bool,
    /// Option names of a categorical axis (index = value); `None` for continuous axes.
    pub choices: Option<Vec<String>>,
    /// Exact values only (choices, booleans).
    pub categorical: bool,
}

impl MapAxis {
    pub fn lo(&self) -> f64 {
        self.values[0]
    }
    pub fn hi(&self) -> f64 {
        *self.values.last().unwrap()
    }
    fn coord(&self, x: f64) -> f64 {
        if self.log {
            x.ln()
        } else {
            x
        }
    }
    /// A value as written by a user: a number, or (categorical axes) an option name or
    /// true/false.
    pub fn parse_value(&self, text: &str) -> Result<f64, String> {
        let t = text.trim();
        if let Some(c) = &self.choices {
            if let Some(i) = c.iter().position(|n| n == t) {
                return Ok(i as f64);
            }
        }
        if self.categorical {
            match t {
                "true" => return Ok(1.0),
                "false" => return Ok(0.0),
                _ => {}
            }
        }
        t.parse::<f64>().map_err(|_| {
            format!(
                "{}={t}: not a number{}",
                self.name,
                match &self.choices {
                    Some(c) => format!(" nor one of {}", c.join(", ")),
                    None => String::new(),
                }
            )
        })
    }
    /// The range as text for messages.
    pub fn describe(&self) -> String {
        if self.categorical {
            let vals: Vec<String> = self
                .values
                .iter()
                .map(|v| match &self.choices {
                    Some(c) => c.get(*v as usize).cloned().unwrap_or_else(|| v.to_string()),
                    None => v.to_string(),
                })
                .collect();
            format!("{} (categorical: one of {})", self.name, vals.join(", "))
        } else {
            format!(
                "{} ({} … {}{}{}, {} nodes)",
                self.name,
                self.lo(),
                self.hi(),
                if self.unit.is_empty() { "" } else { " " },
                self.unit,
                self.values.len()
            )
        }
    }
}

/// A grid force map in memory (all values as f64).
#[derive(Clone, Debug)]
pub struct ForceMap {
    pub axes: Vec<MapAxis>,
    /// Column (name, unit), as in the file: the axis columns, the quantities, `valid`.
    pub columns: Vec<(String, String)>,
    /// Rows × columns, C order.
    pub data: Vec<f64>,
    /// Row stride of each axis.
    strides: Vec<usize>,
    /// The column holding each axis's value, if any.
    axis_cols: Vec<Option<usize>>,
    /// Where it was loaded from.
    pub source: Option<PathBuf>,
}

/// Where one axis of a query falls: the lower node index, and the fraction to the next node
/// (0 exactly at a node, in which case only the lower node is used).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Place {
    index: usize,
    t: f64,
}

/// A solution of an inverse lookup.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Values of every axis (fixed ones included), in map order.
    pub point: Vec<f64>,
    /// The map's interpolated values of every column at `point`.
    pub values: Vec<f64>,
    /// Weighted residual, in units of each target quantity's range over the map.
    pub residual: f64,
}

/// The answer of an inverse lookup.
#[derive(Clone, Debug)]
pub struct Inversion {
    /// Solutions reaching the target (residual ≤ the tolerance), best first, at most `max`.
    pub solutions: Vec<Solution>,
    /// How many distinct solutions were found before truncation to `max`.
    pub found: usize,
    /// How many cells bracketed the target.
    pub bracketing_cells: usize,
    /// When no solution was found: the nearest reachable point.
    pub nearest: Option<Solution>,
}

/// Options of [`ForceMap::invert`].
#[derive(Clone, Debug)]
pub struct InvertOptions {
    /// (quantity column, target value).
    pub targets: Vec<(String, f64)>,
    /// (axis, value) held fixed (interpolated if between nodes, exact for categorical axes).
    pub fix: Vec<(String, f64)>,
    /// (quantity column, weight); default 1.
    pub weights: Vec<(String, f64)>,
    /// At most this many solutions.
    pub max: usize,
    /// A solution's weighted residual must be at most this (default 1e-9).
    pub tolerance: f64,
}

impl Default for InvertOptions {
    fn default() -> Self {
        InvertOptions {
            targets: vec![],
            fix: vec![],
            weights: vec![],
            max: 10,
            tolerance: 1e-9,
        }
    }
}

fn strides_of(axes: &[MapAxis]) -> Vec<usize> {
    let mut s = vec![1usize; axes.len()];
    for i in (0..axes.len().saturating_sub(1)).rev() {
        s[i] = s[i + 1] * axes[i + 1].values.len();
    }
    s
}

/// Reads a 2-D little-endian f4/f8 C-order NPY file: (rows, cols, data as f64).
pub fn read_npy(path: &Path) -> Result<(usize, usize, Vec<f64>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let bad = |why: &str| format!("{}: not a flapsweep NPY file ({why})", path.display());
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("no NPY magic"));
    }
    let (hlen, hstart) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Err(bad("unknown NPY version")),
    };
    if bytes.len() < hstart + hlen {
        return Err(bad("truncated header"));
    }
    let header = std::str::from_utf8(&bytes[hstart..hstart + hlen]).map_err(|_| bad("header"))?;
    let size = if header.contains("'<f4'") {
        4
    } else if header.contains("'<f8'") {
        8
    } else {
        return Err(bad("dtype is not <f4 or <f8"));
    };
    if !header.contains("'fortran_order': False") {
        return Err(bad("Fortran order"));
    }
    let shape = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| bad("no shape"))?;
    let dims: Vec<usize> = shape
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad("shape"))?;
    if dims.len() != 2 {
        return Err(bad("not a 2-D array"));
    }
    let (rows, cols) = (dims[0], dims[1]);
    let body = &bytes[hstart + hlen..];
    if body.len() != rows * cols * size {
        return Err(format!(
            "{}: {} data bytes, expected {rows} × {cols} × {size}: the file is truncated or damaged",
            path.display(),
            body.len()
        ));
    }
    let data = if size == 4 {
        body.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
            .collect()
    } else {
        body.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    Ok((rows, cols, data))
}

impl ForceMap {
    /// A map from its parts; checks that the axes are increasing and the sizes agree.
    pub fn new(
        axes: Vec<MapAxis>,
        columns: Vec<(String, String)>,
        data: Vec<f64>,
    ) -> Result<ForceMap, String> {
        for a in &axes {
            if a.values.is_empty() {
                return Err(format!("axis {} has no values", a.name));
            }
            if a.values.windows(2).any(|w| w[1] <= w[0] || w[1].is_nan()) {
                return Err(format!(
                    "axis {}: values must be strictly increasing for a lookup table",
                    a.name
                ));
            }
            if a.log && a.values[0] <= 0.0 {
                return Err(format!("axis {}: a log axis needs positive values", a.name));
            }
        }
        let rows: usize = axes.iter().map(|a| a.values.len()).product();
        if columns.is_empty() || data.len() != rows * columns.len() {
            return Err(format!(
                "the map has {} numbers; its axes need {rows} rows × {} columns",
                data.len(),
                columns.len()
            ));
        }
        let strides = strides_of(&axes);
        let axis_cols = axes
            .iter()
            .map(|a| columns.iter().position(|c| c.0 == a.name))
            .collect();
        Ok(ForceMap {
            axis_cols,
            axes,
            columns,
            data,
            strides,
            source: None,
        })
    }

    /// Loads `MAP.npy` and its sidecar `MAP.json` (as written by `flapsweep sweep`).
    pub fn load(path: &Path) -> Result<ForceMap, String> {
        let side = crate::io::sidecar_path(path);
        let text = std::fs::read_to_string(&side).map_err(|e| {
            format!(
                "{}: cannot read the sidecar {} ({e}); a force map is the .npy + .json pair that `flapsweep sweep` writes",
                path.display(),
                side.display()
            )
        })?;
        let meta: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", side.display()))?;
        if let Some(s) = meta["sampling"].as_str() {
            if s != "Grid" {
                return Err(format!(
                    "{}: sampling is {s}; a lookup table needs a grid sweep",
                    path.display()
                ));
            }
        }
        let columns: Vec<(String, String)> = meta["columns"]
            .as_array()
            .ok_or_else(|| format!("{}: no \"columns\"", side.display()))?
            .iter()
            .map(|c| {
                (
                    c["name"].as_str().unwrap_or("").to_string(),
                    c["unit"].as_str().unwrap_or("").to_string(),
                )
            })
            .collect();
        let mut axes = vec![];
        for a in meta["axes"]
            .as_array()
            .ok_or_else(|| format!("{}: no \"axes\"", side.display()))?
        {
            let name = a["name"].as_str().unwrap_or("").to_string();
            let values: Vec<f64> = a["values"]
                .as_array()
                .map(|v| v.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default();
            let choices: Option<Vec<String>> = a["choices"].as_array().map(|c| {
                c.iter()
                    .map(|x| x.as_str().unwrap_or("").to_string())
                    .collect()
            });
            let is_bool = Slot::by_name(&name).is_some_and(|s| s.info().kind == Kind::Bool);
            axes.push(MapAxis {
                unit: a["unit"].as_str().unwrap_or("").to_string(),
                values,
                log: a["log"].as_bool().unwrap_or(false),
                categorical: choices.is_some() || is_bool,
                choices,
                name,
            });
        }
        let (rows, cols, data) = read_npy(path)?;
        if cols != columns.len() {
            return Err(format!(
                "{}: {cols} columns but the sidecar names {}",
                path.display(),
                columns.len()
            ));
        }
        let expect: usize = axes.iter().map(|a| a.values.len()).product();
        if rows != expect {
            return Err(format!(
                "{}: {rows} rows but the sidecar's axes make {expect}",
                path.display()
            ));
        }
        let mut m = ForceMap::new(axes, columns, data)?;
        m.source = Some(path.to_path_buf());
        Ok(m)
    }

    pub fn rows(&self) -> usize {
        self.data.len() / self.columns.len()
    }
    pub fn width(&self) -> usize {
        self.columns.len()
    }
    pub fn axis_index(&self, name: &str) -> Result<usize, String> {
        self.axes
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| {
                format!(
                    "`{name}` is not an axis of this map; its axes: {}",
                    self.axes
                        .iter()
                        .map(|a| a.describe())
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            })
    }
    pub fn column_index(&self, name: &str) -> Result<usize, String> {
        self.columns
            .iter()
            .position(|c| c.0 == name)
            .ok_or_else(|| {
                format!(
                    "`{name}` is not a column of this map; its quantities: {}",
                    self.quantity_names().join(", ")
                )
            })
    }
    /// The columns that are not axes (the quantities and `valid`).
    pub fn quantity_names(&self) -> Vec<String> {
        self.columns
            .iter()
            .filter(|c| !self.axes.iter().any(|a| a.name == c.0))
            .map(|c| c.0.clone())
            .collect()
    }
    /// The stored row of a node (one index per axis).
    pub fn node(&self, idx: &[usize]) -> &[f64] {
        let r: usize = idx.iter().zip(&self.strides).map(|(i, s)| i * s).sum();
        &self.data[r * self.width()..(r + 1) * self.width()]
    }

    /// Where `x` falls on axis `k`.
    fn place(&self, k: usize, x: f64, clamp: bool) -> Result<Place, String> {
        let a = &self.axes[k];
        let v = &a.values;
        if !x.is_finite() {
            return Err(format!("{}={x}: not a finite number", a.name));
        }
        if a.categorical || v.len() == 1 {
            return match v.iter().position(|n| *n == x) {
                Some(i) => Ok(Place { index: i, t: 0.0 }),
                None if clamp && !a.categorical => Ok(Place { index: 0, t: 0.0 }),
                None => Err(format!(
                    "{}={x}: not a node of {}; this axis takes exact values only",
                    a.name,
                    a.describe()
                )),
            };
        }
        if x < a.lo() || x > a.hi() {
            if !clamp {
                return Err(format!(
                    "{}={x} is outside the map: {}; pass --clamp to use the nearest edge",
                    a.name,
                    a.describe()
                ));
            }
            return Ok(if x < a.lo() {
                Place { index: 0, t: 0.0 }
            } else {
                Place {
                    index: v.len() - 1,
                    t: 0.0,
                }
            });
        }
        // The last node ≤ x.
        let i = v.partition_point(|n| *n <= x) - 1;
        if v[i] == x || i == v.len() - 1 {
            return Ok(Place { index: i, t: 0.0 });
        }
        let (c0, c1) = (a.coord(v[i]), a.coord(v[i + 1]));
        let t = ((a.coord(x) - c0) / (c1 - c0)).clamp(0.0, 1.0);
        Ok(Place { index: i, t })
    }

    /// Interpolates every column at `places`, into `out` (width of the map).
    fn blend(&self, places: &[Place], out: &mut [f64]) {
        let w = self.width();
        out.iter_mut().for_each(|v| *v = 0.0);
        // Axes that contribute two corners.
        let mut split = [0usize; 64];
        let mut ns = 0;
        let mut base = 0usize;
        for (k, p) in places.iter().enumerate() {
            base += p.index * self.strides[k];
            if p.t != 0.0 {
                split[ns] = k;
                ns += 1;
            }
        }
        for corner in 0..(1usize << ns) {
            let mut weight = 1.0;
            let mut row = base;
            for (b, &k) in split[..ns].iter().enumerate() {
                let t = places[k].t;
                if corner >> b & 1 == 1 {
                    weight *= t;
                    row += self.strides[k];
                } else {
                    weight *= 1.0 - t;
                }
            }
            if weight == 0.0 {
                continue;
            }
            let r = &self.data[row * w..(row + 1) * w];
            if ns == 0 {
                out.copy_from_slice(r);
                return;
            }
            for (o, v) in out.iter_mut().zip(r) {
                *o += weight * v;
            }
        }
    }

    /// The interpolated row at `point` (one value per axis, in map order).
    pub fn interpolate(&self, point: &[f64], clamp: bool) -> Result<Vec<f64>, String> {
        let mut out = vec![0.0; self.width()];
        self.interpolate_into(point, clamp, &mut out)?;
        Ok(out)
    }

    /// [`interpolate`](Self::interpolate) without allocating.
    pub fn interpolate_into(
        &self,
        point: &[f64],
        clamp: bool,
        out: &mut [f64],
    ) -> Result<(), String> {
        if point.len() != self.axes.len() || self.axes.len() > 64 {
            return Err(format!(
                "a point needs {} values, one per axis",
                self.axes.len()
            ));
        }
        let mut places = [Place { index: 0, t: 0.0 }; 64];
        for (k, x) in point.iter().enumerate() {
            places[k] = self.place(k, *x, clamp)?;
        }
        self.blend(&places[..point.len()], out);
        // Axis columns: the queried (clamped) coordinates themselves.
        for (k, c) in self.axis_cols.iter().enumerate() {
            if let Some(c) = c {
                let p = places[k];
                out[*c] = if p.t == 0.0 {
                    self.axes[k].values[p.index]
                } else {
                    point[k]
                };
            }
        }
        Ok(())
    }

    /// A full point from named values: every axis with more than one node must be named;
    /// single-node axes default to their node.
    pub fn point_from(&self, at: &[(String, f64)]) -> Result<Vec<f64>, String> {
        let mut point: Vec<Option<f64>> = self
            .axes
            .iter()
            .map(|a| (a.values.len() == 1).then(|| a.values[0]))
            .collect();
        for (name, v) in at {
            point[self.axis_index(name)?] = Some(*v);
        }
        let missing: Vec<String> = self
            .axes
            .iter()
            .zip(&point)
            .filter(|(_, p)| p.is_none())
            .map(|(a, _)| a.describe())
            .collect();
        if !missing.is_empty() {
            return Err(format!(
                "give a value for every axis of the map (--at name=value,…); missing: {}",
                missing.join("; ")
            ));
        }
        Ok(point.into_iter().map(Option::unwrap).collect())
    }

    /// Looks up named values: the interpolated row.
    pub fn query(&self, at: &[(String, f64)], clamp: bool) -> Result<Vec<f64>, String> {
        self.interpolate(&self.point_from(at)?, clamp)
    }

    /// Many points at once (rows of `axes.len()` values), all cores; row-major output of
    /// `width()` values each.
    pub fn interpolate_batch(&self, points: &[f64], clamp: bool) -> Result<Vec<f64>, String> {
        let d = self.axes.len();
        let w = self.width();
        let n = points.len() / d.max(1);
        let mut out = vec![0.0; n * w];
        out.par_chunks_mut(w * 1024)
            .zip(points.par_chunks(d * 1024))
            .enumerate()
            .try_for_each(|(c, (o, p))| {
                for (i, (oo, pp)) in o.chunks_exact_mut(w).zip(p.chunks_exact(d)).enumerate() {
                    self.interpolate_into(pp, clamp, oo)
                        .map_err(|e| format!("point {}: {e}", c * 1024 + i + 1))?;
                }
                Ok::<(), String>(())
            })?;
        Ok(out)
    }

    /// The range (max − min) of column `c` over the map, or 1 where it is constant.
    fn column_range(&self, c: usize) -> f64 {
        let w = self.width();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in self.data.chunks_exact(w) {
            lo = lo.min(r[c]);
            hi = hi.max(r[c]);
        }
        if hi > lo {
            hi - lo
        } else {
            1.0
        }
    }

    /// Inverse lookup: the points of the map whose interpolated quantities equal the targets.
    pub fn invert(&self, o: &InvertOptions) -> Result<Inversion, String> {
        if o.targets.is_empty() {
            return Err("--target: give at least one quantity=value".into());
        }
        if o.max == 0 {
            return Err("--max must be ≥ 1".into());
        }
        let mut tcols = vec![];
        let mut tvals = vec![];
        let mut tw = vec![];
        for (name, v) in &o.targets {
            let c = self.column_index(name)?;
            if self.axes.iter().any(|a| &a.name == name) {
                return Err(format!(
                    "--target {name}: is an axis; fix it with --fix instead"
                ));
            }
            if !v.is_finite() {
                return Err(format!("--target {name}={v}: not a finite number"));
            }
            let weight = o
                .weights
                .iter()
                .find(|(n, _)| n == name)
                .map(|x| x.1)
                .unwrap_or(1.0);
            if !(weight > 0.0 && weight.is_finite()) {
                return Err(format!("--weights {name}={weight}: must be > 0"));
            }
            tcols.push(c);
            tvals.push(*v);
            tw.push(weight / self.column_range(c));
        }
        for (name, _) in &o.weights {
            if !o.targets.iter().any(|(n, _)| n == name) {
                return Err(format!(
                    "--weights {name}: not one of the --target quantities"
                ));
            }
        }
        // Fixed axes and free axes; categorical or single-node free axes are enumerated.
        let mut fixed: Vec<Option<Place>> = vec![None; self.axes.len()];
        for (name, v) in &o.fix {
            let k = self.axis_index(name)?;
            fixed[k] = Some(self.place(k, *v, false).map_err(|e| format!("--fix {e}"))?);
        }
        let free: Vec<usize> = (0..self.axes.len())
            .filter(|k| {
                fixed[*k].is_none() && !self.axes[*k].categorical && self.axes[*k].values.len() > 1
            })
            .collect();
        let enumerated: Vec<usize> = (0..self.axes.len())
            .filter(|k| fixed[*k].is_none() && !free.contains(k))
            .collect();
        // Cells: mixed radix over (free axes: n − 1 cells) and (enumerated axes: n nodes).
        let dims: Vec<usize> = free
            .iter()
            .map(|k| self.axes[*k].values.len() - 1)
            .chain(enumerated.iter().map(|k| self.axes[*k].values.len()))
            .collect();
        let cells: usize = dims.iter().product();
        let ctx = Ctx {
            map: self,
            fixed: &fixed,
            free: &free,
            enumerated: &enumerated,
            dims: &dims,
            tcols: &tcols,
            tvals: &tvals,
            tw: &tw,
        };
        let results: Vec<(bool, Option<Solution>)> = (0..cells)
            .into_par_iter()
            .map(|cell| {
                if !ctx.brackets(cell) {
                    return (false, None);
                }
                (true, Some(ctx.refine(cell)))
            })
            .collect();
        let bracketing_cells = results.iter().filter(|r| r.0).count();
        let mut sols: Vec<Solution> = results
            .into_iter()
            .filter_map(|r| r.1)
            .filter(|s| s.residual <= o.tolerance)
            .collect();
        sols.sort_by(|a, b| a.residual.total_cmp(&b.residual));
        // Merge duplicates (a solution on a shared cell face is found from both cells).
        let spans: Vec<f64> = self
            .axes
            .iter()
            .map(|a| (a.coord(a.hi()) - a.coord(a.lo())).max(1e-300))
            .collect();
        let mut distinct: Vec<Solution> = vec![];
        for s in sols {
            let dup = distinct.iter().any(|d| {
                d.point
                    .iter()
                    .zip(&s.point)
                    .zip(self.axes.iter().zip(&spans))
                    .all(|((a, b), (ax, sp))| ((ax.coord(*a) - ax.coord(*b)) / sp).abs() < 1e-6)
            });
            if !dup {
                distinct.push(s);
            }
        }
        let found = distinct.len();
        distinct.truncate(o.max);
        let nearest = if found == 0 {
            Some(ctx.nearest())
        } else {
            None
        };
        Ok(Inversion {
            solutions: distinct,
            found,
            bracketing_cells,
            nearest,
        })
    }
}

/// The fixed state of one inversion.
struct Ctx<'a> {
    map: &'a ForceMap,
    fixed: &'a [Option<Place>],
    free: &'a [usize],
    enumerated: &'a [usize],
    dims: &'a [usize],
    tcols: &'a [usize],
    tvals: &'a [f64],
    tw: &'a [f64],
}

impl Ctx<'_> {
    /// The places of cell `cell` at local coordinates `u` (one per free axis, in [0, 1]).
    fn cell_places(&self, cell: usize, u: &[f64]) -> Vec<Place> {
        let mut places: Vec<Place> = self
            .fixed
            .iter()
            .map(|p| p.unwrap_or(Place { index: 0, t: 0.0 }))
            .collect();
        let mut rest = cell;
        let all: Vec<usize> = self.free.iter().chain(self.enumerated).copied().collect();
        for (j, &k) in all.iter().enumerate().rev() {
            let i = rest % self.dims[j];
            rest /= self.dims[j];
            places[k] = if j < self.free.len() {
                Place { index: i, t: u[j] }
            } else {
                Place { index: i, t: 0.0 }
            };
        }
        places
    }

    fn eval(&self, places: &[Place], out: &mut [f64]) {
        // blend needs t = 0 exactly or a real fraction; t = 1 uses the next node with weight 1.
        self.map.blend(places, out);
    }

    /// Whether the cell's corner values bracket every target (fixed axes interpolated).
    fn brackets(&self, cell: usize) -> bool {
        let nf = self.free.len();
        let mut lo = vec![f64::INFINITY; self.tcols.len()];
        let mut hi = vec![f64::NEG_INFINITY; self.tcols.len()];
        let mut out = vec![0.0; self.map.width()];
        let mut u = vec![0.0; nf];
        for corner in 0..(1usize << nf) {
            for (j, uu) in u.iter_mut().enumerate() {
                *uu = (corner >> j & 1) as f64;
            }
            self.eval(&self.cell_places(cell, &u), &mut out);
            for (q, &c) in self.tcols.iter().enumerate() {
                lo[q] = lo[q].min(out[c]);
                hi[q] = hi[q].max(out[c]);
            }
        }
        self.tvals
            .iter()
            .zip(lo.iter().zip(&hi))
            .all(|(t, (l, h))| l <= t && t <= h)
    }

    /// Weighted residual vector at local coordinates `u` of `cell`, and the full row.
    fn residual(&self, cell: usize, u: &[f64], out: &mut [f64]) -> Vec<f64> {
        self.eval(&self.cell_places(cell, u), out);
        self.tcols
            .iter()
            .zip(self.tvals.iter().zip(self.tw))
            .map(|(&c, (t, w))| w * (out[c] - t))
            .collect()
    }

    /// The Jacobian of the residual in `u`: exact for the multilinear interpolant (the
    /// interpolant is linear in each u_j, so a difference across the cell is its derivative).
    fn jacobian(&self, cell: usize, u: &[f64], out: &mut [f64]) -> Vec<Vec<f64>> {
        let mut jac = vec![vec![0.0; u.len()]; self.tcols.len()];
        for j in 0..u.len() {
            let mut a = u.to_vec();
            let mut b = u.to_vec();
            a[j] = 0.0;
            b[j] = 1.0;
            let ra = self.residual(cell, &a, out);
            let rb = self.residual(cell, &b, out);
            for q in 0..self.tcols.len() {
                jac[q][j] = rb[q] - ra[q];
            }
        }
        jac
    }

    /// Levenberg–Marquardt from a few starts inside the cell, kept in [0, 1]^k.
    fn refine(&self, cell: usize) -> Solution {
        let nf = self.free.len();
        let mut out = vec![0.0; self.map.width()];
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut starts = vec![vec![0.5; nf]];
        for j in 0..nf {
            for s in [0.15, 0.85] {
                let mut u = vec![0.5; nf];
                u[j] = s;
                starts.push(u);
            }
        }
        for start in starts {
            let mut u = start;
            let mut r = self.residual(cell, &u, &mut out);
            let mut cost: f64 = r.iter().map(|x| x * x).sum();
            let mut lambda = 1e-6;
            for _ in 0..100 {
                if cost < 1e-30 || nf == 0 {
                    break;
                }
                let jac = self.jacobian(cell, &u, &mut out);
                // Normal equations (JᵀJ + λ diag) δ = −Jᵀr.
                let mut a = vec![vec![0.0; nf]; nf];
                let mut g = vec![0.0; nf];
                for q in 0..r.len() {
                    for i in 0..nf {
                        g[i] -= jac[q][i] * r[q];
                        for j in 0..nf {
                            a[i][j] += jac[q][i] * jac[q][j];
                        }
                    }
                }
                let mut improved = false;
                for _ in 0..30 {
                    let mut m = a.clone();
                    for (i, row) in m.iter_mut().enumerate() {
                        row[i] += lambda * (a[i][i].max(1e-12));
                    }
                    let Some(d) = solve(m, g.clone()) else {
                        lambda *= 10.0;
                        continue;
                    };
                    let trial: Vec<f64> = u
                        .iter()
                        .zip(&d)
                        .map(|(x, dx)| (x + dx).clamp(0.0, 1.0))
                        .collect();
                    let rt = self.residual(cell, &trial, &mut out);
                    let ct: f64 = rt.iter().map(|x| x * x).sum();
                    if ct < cost {
                        u = trial;
                        r = rt;
                        cost = ct;
                        lambda = (lambda * 0.1).max(1e-12);
                        improved = true;
                        break;
                    }
                    lambda *= 10.0;
                }
                if !improved {
                    break;
                }
            }
            if best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((cost, u));
            }
            if best.as_ref().unwrap().0 < 1e-30 {
                break;
            }
        }
        let (cost, u) = best.unwrap();
        self.solution(cell, &u, cost.sqrt())
    }

    fn solution(&self, cell: usize, u: &[f64], residual: f64) -> Solution {
        let places = self.cell_places(cell, u);
        let mut values = vec![0.0; self.map.width()];
        self.eval(&places, &mut values);
        let point: Vec<f64> = places
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let a = &self.map.axes[k];
                if p.t == 0.0 {
                    a.values[p.index]
                } else if p.t == 1.0 {
                    a.values[p.index + 1]
                } else {
                    let (c0, c1) = (a.coord(a.values[p.index]), a.coord(a.values[p.index + 1]));
                    let c = c0 + p.t * (c1 - c0);
                    if a.log {
                        c.exp()
                    } else {
                        c
                    }
                }
            })
            .collect();
        // The axis columns of the row are the interpolated coordinates themselves.
        for (k, a) in self.map.axes.iter().enumerate() {
            if let Some(c) = self.map.columns.iter().position(|c| c.0 == a.name) {
                values[c] = point[k];
            }
        }
        Solution {
            point,
            values,
            residual,
        }
    }

    /// The least-residual point of the map: the best node, refined in the cells around it.
    fn nearest(&self) -> Solution {
        let nf = self.free.len();
        let cells: usize = self.dims.iter().product();
        let mut out = vec![0.0; self.map.width()];
        // Best corner over all cells (corner u ∈ {0, 1}^k).
        let mut best = (f64::INFINITY, 0usize);
        for cell in 0..cells {
            for corner in 0..(1usize << nf) {
                let u: Vec<f64> = (0..nf).map(|j| (corner >> j & 1) as f64).collect();
                let r = self.residual(cell, &u, &mut out);
                let c: f64 = r.iter().map(|x| x * x).sum();
                if c < best.0 {
                    best = (c, cell);
                }
            }
        }
        // Refine in every cell sharing that node's neighbourhood: cells within ±1 index.
        let mut idx = vec![0usize; self.dims.len()];
        let mut rest = best.1;
        for j in (0..self.dims.len()).rev() {
            idx[j] = rest % self.dims[j];
            rest /= self.dims[j];
        }
        let mut candidates = vec![];
        for off in 0..3usize.pow(nf as u32) {
            let mut cell = 0;
            let mut ok = true;
            let mut o = off;
            for (j, (&ij, &dj)) in idx.iter().zip(self.dims).enumerate() {
                let mut i = ij as i64;
                if j < nf {
                    i += (o % 3) as i64 - 1;
                    o /= 3;
                }
                if i < 0 || i >= dj as i64 {
                    ok = false;
                    break;
                }
                cell = cell * dj + i as usize;
            }
            if ok {
                candidates.push(self.refine(cell));
            }
        }
        candidates
            .into_iter()
            .min_by(|a, b| a.residual.total_cmp(&b.residual))
            .unwrap()
    }
}

/// Solves a small dense system by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|i, j| a[*i][c].abs().total_cmp(&a[*j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            let pivot = a[c].clone();
            for (x, p) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Parses `name=value,name=value` lists (repeated flags are joined), each value by its axis
/// (numbers, option names) when `map` knows the name, else as a number.
pub fn parse_assignments(
    flag: &str,
    items: &[String],
    map: Option<&ForceMap>,
) -> Result<Vec<(String, f64)>, String> {
    let mut out = vec![];
    for item in items {
        for part in item.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| format!("{flag} {part}: write name=value"))?;
            let (k, v) = (k.trim(), v.trim());
            let value = match map.and_then(|m| m.axes.iter().find(|a| a.name == k)) {
                Some(a) => a.parse_value(v).map_err(|e| format!("{flag} {e}"))?,
                None => v
                    .parse::<f64>()
                    .map_err(|_| format!("{flag} {k}={v}: not a number"))?,
            };
            if out.iter().any(|(n, _): &(String, f64)| n == k) {
                return Err(format!("{flag}: {k} is given twice"));
            }
            out.push((k.to_string(), value));
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// The `flapsweep table` command.

#[derive(clap::Args)]
pub struct TableArgs {
    #[command(subcommand)]
    pub command: TableCommand,
}

#[derive(clap::Subcommand)]
pub enum TableCommand {
    /// Interpolate the map at a point (or at every point of a CSV) and print the quantities.
    Query(QueryArgs),
    /// Find the parameters at which the map reaches target quantities.
    Invert(InvertArgs),
}

#[derive(clap::Args)]
pub struct QueryArgs {
    /// The force map (.npy with its .json sidecar, from `flapsweep sweep`).
    pub map: PathBuf,
    /// Axis values, `name=value,…` (categorical axes: an option name); with --batch, the values
    /// of the axes the CSV does not have.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub at: Vec<String>,
    /// Use the nearest edge for values outside the grid instead of an error.
    #[arg(long)]
    pub clamp: bool,
    /// A CSV of points: a header naming axes, one point per line.
    #[arg(long)]
    pub batch: Option<PathBuf>,
    /// With --batch: write the answers here (CSV) instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct InvertArgs {
    /// The force map (.npy with its .json sidecar).
    pub map: PathBuf,
    /// Target quantities, `lift_mean=1e-3,thrust_mean=0`.
    #[arg(long, required = true, value_name = "QUANTITY=VALUE,...")]
    pub target: Vec<String>,
    /// Axes held fixed, `name=value,…`.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub fix: Vec<String>,
    /// Weights of the target quantities in the residual (default 1 each).
    #[arg(long, value_name = "QUANTITY=W,...")]
    pub weights: Vec<String>,
    /// At most this many solutions.
    #[arg(long, default_value_t = 10)]
    pub max: usize,
    /// Largest weighted residual (in units of each quantity's range over the map) that counts as
    /// reaching the target.
    #[arg(long, default_value_t = 1e-9)]
    pub tolerance: f64,
}

pub fn run(a: TableArgs) -> Result<(), String> {
    match a.command {
        TableCommand::Query(q) => query_cmd(q),
        TableCommand::Invert(i) => invert_cmd(i),
    }
}

fn unit_suffix(u: &str) -> String {
    if u.is_empty() {
        String::new()
    } else {
        format!(" {u}")
    }
}

fn query_cmd(a: QueryArgs) -> Result<(), String> {
    let map = ForceMap::load(&a.map)?;
    let at = parse_assignments("--at", &a.at, Some(&map))?;
    let Some(batch) = &a.batch else {
        let row = map.query(&at, a.clamp)?;
        if a.json {
            let obj: serde_json::Map<String, serde_json::Value> = map
                .columns
                .iter()
                .zip(&row)
                .map(|((n, _), v)| (n.clone(), serde_json::json!(v)))
                .collect();
            println!("{}", serde_json::to_string_pretty(&obj).unwrap());
        } else {
            for ((n, u), v) in map.columns.iter().zip(&row) {
                println!("  {n:<26} {v:>16.9e}{}", unit_suffix(u));
            }
        }
        return Ok(());
    };
    let t0 = std::time::Instant::now();
    let mut rdr = csv::ReaderBuilder::new()
        .from_path(batch)
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?;
    let header = rdr
        .headers()
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?
        .clone();
    // Header names may carry a unit, `name [unit]`.
    let mut col_axis = vec![];
    for h in header.iter() {
        let name = h.split(" [").next().unwrap_or(h).trim();
        col_axis.push(
            map.axis_index(name)
                .map_err(|e| format!("--batch header: {e}"))?,
        );
    }
    let mut template = vec![None; map.axes.len()];
    for (k, a) in map.axes.iter().enumerate() {
        if a.values.len() == 1 {
            template[k] = Some(a.values[0]);
        }
    }
    for (n, v) in &at {
        template[map.axis_index(n)?] = Some(*v);
    }
    for &k in &col_axis {
        template[k] = Some(f64::NAN);
    }
    let missing: Vec<String> = map
        .axes
        .iter()
        .zip(&template)
        .filter(|(_, t)| t.is_none())
        .map(|(a, _)| a.describe())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "--batch: the CSV and --at must give every axis; missing: {}",
            missing.join("; ")
        ));
    }
    let template: Vec<f64> = template.into_iter().map(Option::unwrap).collect();
    let mut points = vec![];
    let mut rec = csv::StringRecord::new();
    let mut line = 1usize;
    while rdr
        .read_record(&mut rec)
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?
    {
        line += 1;
        let start = points.len();
        points.extend_from_slice(&template);
        for (field, &k) in rec.iter().zip(&col_axis) {
            points[start + k] = map.axes[k]
                .parse_value(field)
                .map_err(|e| format!("--batch {} line {line}: {e}", batch.display()))?;
        }
    }
    let t_read = t0.elapsed();
    let t1 = std::time::Instant::now();
    let n = points.len() / map.axes.len().max(1);
    let out = map
        .interpolate_batch(&points, a.clamp)
        .map_err(|e| format!("--batch {}: {e}", batch.display()))?;
    let t_interp = t1.elapsed();
    let t2 = std::time::Instant::now();
    let names: Vec<String> = map.columns.iter().map(|c| c.0.clone()).collect();
    let units: Vec<String> = map.columns.iter().map(|c| c.1.clone()).collect();
    match &a.out {
        Some(p) => {
            crate::io::check_target(p, a.force)?;
            let mut w =
                crate::io::TableWriter::create(p, &names, &units, n as u64, crate::io::Dtype::F64)
                    .map_err(|e| format!("--out {}: {e}", p.display()))?;
            w.write_f64(&out)
                .map_err(|e| format!("--out {}: {e}", p.display()))?;
            w.finish(&serde_json::json!({
                "format": "flapsweep table query",
                "map": a.map,
                "points": batch,
                "clamp": a.clamp,
            }))
            .map_err(|e| format!("--out {}: {e}", p.display()))?;
        }
        None => {
            use std::io::Write;
            let stdout = std::io::stdout();
            let mut s = std::io::BufWriter::new(stdout.lock());
            let head: Vec<String> = names
                .iter()
                .zip(&units)
                .map(|(n, u)| {
                    if u.is_empty() {
                        n.clone()
                    } else {
                        format!("{n} [{u}]")
                    }
                })
                .collect();
            let _ = writeln!(s, "{}", head.join(","));
            for r in out.chunks_exact(map.width()) {
                let line: Vec<String> = r.iter().map(|v| v.to_string()).collect();
                let _ = writeln!(s, "{}", line.join(","));
            }
        }
    }
    eprintln!(
        "{n} points: read {:.3} s, interpolated {:.3} s ({:.2e} points/s), written {:.3} s",
        t_read.as_secs_f64(),
        t_interp.as_secs_f64(),
        n as f64 / t_interp.as_secs_f64().max(1e-9),
        t2.elapsed().as_secs_f64()
    );
    Ok(())
}

fn invert_cmd(a: InvertArgs) -> Result<(), String> {
    let map = ForceMap::load(&a.map)?;
    let targets = parse_assignments("--target", &a.target, None)?;
    let fix = parse_assignments("--fix", &a.fix, Some(&map))?;
    let weights = parse_assignments("--weights", &a.weights, None)?;
    if a.tolerance.is_nan() || a.tolerance < 0.0 {
        return Err("--tolerance must be ≥ 0".into());
    }
    let r = map.invert(&InvertOptions {
        targets: targets.clone(),
        fix,
        weights,
        max: a.max,
        tolerance: a.tolerance,
    })?;
    let axis_line = |s: &Solution| {
        map.axes
            .iter()
            .zip(&s.point)
            .map(|(ax, v)| match &ax.choices {
                Some(c) => format!(
                    "{}={}",
                    ax.name,
                    c.get(*v as usize).cloned().unwrap_or_default()
                ),
                None => format!("{}={v:.6}", ax.name),
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let target_line = |s: &Solution| {
        targets
            .iter()
            .map(|(n, _)| {
                let c = map.column_index(n).unwrap();
                format!("{n}={:.6e}", s.values[c])
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    if r.solutions.is_empty() {
        let n = r.nearest.as_ref().unwrap();
        println!(
            "the target is unreachable within the map ({} cells bracket it per quantity, none reaches it within tolerance {:e})",
            r.bracketing_cells, a.tolerance
        );
        println!(
            "nearest reachable point (weighted residual {:.3e}):",
            n.residual
        );
        println!("  {}", axis_line(n));
        println!("  gives {}", target_line(n));
        return Err("target unreachable".into());
    }
    println!(
        "{} solution(s){} from {} bracketing cell(s), best first:",
        r.found,
        if r.found > r.solutions.len() {
            format!(", the best {} shown (--max)", r.solutions.len())
        } else {
            String::new()
        },
        r.bracketing_cells
    );
    for (i, s) in r.solutions.iter().enumerate() {
        println!("{:>3}. {}", i + 1, axis_line(s));
        println!(
            "     gives {}  (residual {:.2e})",
            target_line(s),
            s.residual
        );
    }
    Ok(())
}

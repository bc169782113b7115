//! A grid force map in memory and its lookup: every axis with more than one value is given a
//! value; continuous axes are interpolated multilinearly (in ln x for log axes), categorical
//! axes take exact node values only, and a query exactly at a node returns the stored row.

use super::Error;
use crate::core::params::{Kind, Slot};
use crate::io::{self, read_npy, Sidecar};
use crate::sampling::Sampling;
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
    pub(super) fn coord(&self, x: f64) -> f64 {
        if self.log {
            x.ln()
        } else {
            x
        }
    }
    /// A value as written by a user: a number, or (categorical axes) an option name or
    /// true/false.
    pub fn parse_value(&self, text: &str) -> Result<f64, Error> {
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
            Error::Invalid(format!(
                "{}={t}: not a number{}",
                self.name,
                match &self.choices {
                    Some(c) => format!(" nor one of {}", c.join(", ")),
                    None => String::new(),
                }
            ))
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
    pub(super) strides: Vec<usize>,
    /// The column holding each axis's value, if any.
    axis_cols: Vec<Option<usize>>,
    /// Where it was loaded from.
    pub source: Option<PathBuf>,
}

/// Where one axis of a query falls: the lower node index, and the fraction to the next node
/// (0 exactly at a node, in which case only the lower node is used).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Place {
    pub(super) index: usize,
    pub(super) t: f64,
}

fn strides_of(axes: &[MapAxis]) -> Vec<usize> {
    let mut s = vec![1usize; axes.len()];
    for i in (0..axes.len().saturating_sub(1)).rev() {
        s[i] = s[i + 1] * axes[i + 1].values.len();
    }
    s
}

impl ForceMap {
    /// A map from its parts; checks that the axes are increasing and the sizes agree.
    pub fn new(
        axes: Vec<MapAxis>,
        columns: Vec<(String, String)>,
        data: Vec<f64>,
    ) -> Result<ForceMap, Error> {
        for a in &axes {
            if a.values.is_empty() {
                return Err(Error::Invalid(format!("axis {} has no values", a.name)));
            }
            if a.values.windows(2).any(|w| w[1] <= w[0] || w[1].is_nan()) {
                return Err(Error::Invalid(format!(
                    "axis {}: values must be strictly increasing for a lookup table",
                    a.name
                )));
            }
            if a.log && a.values[0] <= 0.0 {
                return Err(Error::Invalid(format!(
                    "axis {}: a log axis needs positive values",
                    a.name
                )));
            }
        }
        let rows: usize = axes.iter().map(|a| a.values.len()).product();
        if columns.is_empty() || data.len() != rows * columns.len() {
            return Err(Error::Invalid(format!(
                "the map has {} numbers; its axes need {rows} rows × {} columns",
                data.len(),
                columns.len()
            )));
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

    /// Loads `MAP.npy` and its sidecar `MAP.json`, or a complete Zarr store `MAP.zarr` (as
    /// written by `flapsweep sweep`).
    pub fn load(path: &Path) -> Result<ForceMap, Error> {
        if io::zarr::is_store(path) {
            let (meta, cols) = io::zarr::read_columns(path)?;
            let rows = meta.rows as usize;
            let mut data = Vec::with_capacity(rows * cols.len());
            for i in 0..rows {
                data.extend(cols.iter().map(|c| c[i]));
            }
            return ForceMap::from_sidecar(meta, data, path);
        }
        let side = io::sidecar_path(path);
        let text = std::fs::read_to_string(&side).map_err(|source| Error::NoSidecar {
            map: path.to_path_buf(),
            sidecar: side.clone(),
            source,
        })?;
        let meta = Sidecar::parse(&text, &side)?;
        // The rows are those the sidecar describes (header, size, checksum), or nothing is read.
        io::check_table(path, &meta)?;
        let (rows, cols, data) = read_npy(path)?;
        if cols != meta.columns.len() {
            return Err(io::Error::format(
                path,
                format!(
                    "{cols} columns but the sidecar names {}",
                    meta.columns.len()
                ),
            )
            .into());
        }
        let expect: usize = meta.axes.iter().map(|a| a.values.len()).product();
        if rows != expect {
            return Err(io::Error::format(
                path,
                format!("{rows} rows but the sidecar's axes make {expect}"),
            )
            .into());
        }
        ForceMap::from_sidecar(meta, data, path)
    }

    /// A map of rows `data` (C order, the sidecar's columns) that `meta` describes, read from
    /// `path`.
    fn from_sidecar(meta: Sidecar, data: Vec<f64>, path: &Path) -> Result<ForceMap, Error> {
        if meta.sampling != Sampling::Grid {
            return Err(io::Error::format(
                path,
                format!(
                    "sampling is {:?}; a lookup table needs a grid sweep",
                    meta.sampling
                ),
            )
            .into());
        }
        let columns: Vec<(String, String)> =
            meta.columns.into_iter().map(|c| (c.name, c.unit)).collect();
        let axes: Vec<MapAxis> = meta
            .axes
            .into_iter()
            .map(|a| {
                let is_bool = Slot::by_name(&a.name).is_some_and(|s| s.info().kind == Kind::Bool);
                MapAxis {
                    categorical: a.choices.is_some() || is_bool,
                    choices: a.choices,
                    log: a.log,
                    name: a.name,
                    unit: a.unit,
                    values: a.values,
                }
            })
            .collect();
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
    pub fn axis_index(&self, name: &str) -> Result<usize, Error> {
        self.axes
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "`{name}` is not an axis of this map; its axes: {}",
                    self.axes
                        .iter()
                        .map(|a| a.describe())
                        .collect::<Vec<_>>()
                        .join("; ")
                ))
            })
    }
    pub fn column_index(&self, name: &str) -> Result<usize, Error> {
        self.columns
            .iter()
            .position(|c| c.0 == name)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "`{name}` is not a column of this map; its quantities: {}",
                    self.quantity_names().join(", ")
                ))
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
    pub(super) fn place(&self, k: usize, x: f64, clamp: bool) -> Result<Place, Error> {
        let a = &self.axes[k];
        let v = &a.values;
        if !x.is_finite() {
            return Err(Error::Invalid(format!(
                "{}={x}: not a finite number",
                a.name
            )));
        }
        if a.categorical || v.len() == 1 {
            return match v.iter().position(|n| *n == x) {
                Some(i) => Ok(Place { index: i, t: 0.0 }),
                None if clamp && !a.categorical => Ok(Place { index: 0, t: 0.0 }),
                None => Err(Error::Invalid(format!(
                    "{}={x}: not a node of {}; this axis takes exact values only",
                    a.name,
                    a.describe()
                ))),
            };
        }
        if x < a.lo() || x > a.hi() {
            if !clamp {
                return Err(Error::OutOfRange {
                    axis: a.name.clone(),
                    value: x,
                    lo: a.lo(),
                    hi: a.hi(),
                    range: a.describe(),
                });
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
    pub(super) fn blend(&self, places: &[Place], out: &mut [f64]) {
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
    pub fn interpolate(&self, point: &[f64], clamp: bool) -> Result<Vec<f64>, Error> {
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
    ) -> Result<(), Error> {
        if point.len() != self.axes.len() || self.axes.len() > 64 {
            return Err(Error::Invalid(format!(
                "a point needs {} values, one per axis",
                self.axes.len()
            )));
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
    pub fn point_from(&self, at: &[(String, f64)]) -> Result<Vec<f64>, Error> {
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
            return Err(Error::Invalid(format!(
                "give a value for every axis of the map (--at name=value,…); missing: {}",
                missing.join("; ")
            )));
        }
        Ok(point.into_iter().map(Option::unwrap).collect())
    }

    /// Looks up named values: the interpolated row.
    pub fn query(&self, at: &[(String, f64)], clamp: bool) -> Result<Vec<f64>, Error> {
        self.interpolate(&self.point_from(at)?, clamp)
    }

    /// Many points at once (rows of `axes.len()` values), all cores; row-major output of
    /// `width()` values each.
    pub fn interpolate_batch(&self, points: &[f64], clamp: bool) -> Result<Vec<f64>, Error> {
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
                        .map_err(|e| Error::Point {
                            index: c * 1024 + i + 1,
                            source: Box::new(e),
                        })?;
                }
                Ok::<(), Error>(())
            })?;
        Ok(out)
    }
}

/// Parses `name=value,name=value` lists (repeated flags are joined), each value by its axis
/// (numbers, option names) when `map` knows the name, else as a number.
pub fn parse_assignments(
    flag: &str,
    items: &[String],
    map: Option<&ForceMap>,
) -> Result<Vec<(String, f64)>, Error> {
    let mut out = vec![];
    for item in items {
        for part in item.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| Error::Invalid(format!("{flag} {part}: write name=value")))?;
            let (k, v) = (k.trim(), v.trim());
            let value = match map.and_then(|m| m.axes.iter().find(|a| a.name == k)) {
                Some(a) => a
                    .parse_value(v)
                    .map_err(|e| Error::Invalid(format!("{flag} {e}")))?,
                None => v
                    .parse::<f64>()
                    .map_err(|_| Error::Invalid(format!("{flag} {k}={v}: not a number")))?,
            };
            if out.iter().any(|(n, _): &(String, f64)| n == k) {
                return Err(Error::Invalid(format!("{flag}: {k} is given twice")));
            }
            out.push((k.to_string(), value));
        }
    }
    Ok(out)
}

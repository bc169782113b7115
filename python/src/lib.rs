//! `flapsweep._flapsweep`: the engine called from Python. Each function is a thin call into the
//! library (`flapsweep::Plan`, `fit`, `table`, `backend::validate`, `core::trace`); the
//! conveniences (xarray, pandas, keyword arguments) are the pure-Python layer's
//! (`python/flapsweep/`). Engine calls run with the GIL released, in a thread of their own,
//! while the calling thread checks for Ctrl-C ([`interruptible`]). Errors become the
//! exceptions of [`errors`], with the command line's messages.

mod errors;

#[allow(dead_code)] // the binary's `main`; the package calls `main_with`
#[path = "../../src/main.rs"]
mod cli;

use errors::{fit_error, plan_error, run_error, spec_error, table_error};
use flapsweep::app::adapter_cache;
use flapsweep::backend::{validate, Kind};
use flapsweep::core::model::{self, QUANTITIES};
use flapsweep::core::params::Slot;
use flapsweep::core::trace::TRACE_COLUMNS;
use flapsweep::fit;
use flapsweep::io::sidecar::{Sidecar, VALID_MEANING};
use flapsweep::plan::SobolRun;
use flapsweep::reduce::sensitivity::Estimates;
use flapsweep::sampling::Shard;
use flapsweep::table::{InvertOptions, Solution};
use flapsweep::{Cancel, ForceMap, Observer, Output, Plan, Rows, SensitivityRequest, SweepRequest};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// How often the calling thread wakes to check for Ctrl-C and report progress while the
/// engine runs (well inside the ~0.1 s between the CPU paths' stop checks).
const POLL: Duration = Duration::from_millis(20);
/// The stop reason a Ctrl-C gives the run's token (SIGINT's number, as the command line's).
const SIGINT: usize = 2;

/// A parsed spec and the folder its relative paths resolve against.
#[pyclass(module = "flapsweep._flapsweep", frozen)]
#[derive(Clone)]
struct Spec {
    spec: flapsweep::Spec,
    dir: PathBuf,
}

#[pymethods]
impl Spec {
    /// Reads a spec file; relative paths in it resolve against its folder.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Spec> {
        let spec = flapsweep::Spec::load(&path).map_err(spec_error)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(Spec { spec, dir })
    }

    /// Parses TOML text named `source` in errors; relative paths resolve against `dir`.
    #[staticmethod]
    fn parse(text: &str, source: &str, dir: PathBuf) -> PyResult<Spec> {
        let spec = flapsweep::Spec::parse(text, source, &dir).map_err(spec_error)?;
        Ok(Spec { spec, dir })
    }

    /// The built-in hover map (`examples/hover-map.toml`).
    #[staticmethod]
    fn hover_map() -> Spec {
        Spec {
            spec: flapsweep::Spec::hover_map(),
            dir: PathBuf::from("."),
        }
    }

    /// The spec's TOML text.
    #[getter]
    fn text(&self) -> &str {
        &self.spec.text
    }

    /// Where it came from (a path, or a name).
    #[getter]
    fn source(&self) -> &str {
        &self.spec.source
    }

    /// The folder relative paths resolve against.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// The number of combinations (grid points or samples).
    #[getter]
    fn combinations(&self) -> u64 {
        self.spec.combinations()
    }

    /// `"grid"`, `"random"` or `"sobol"`.
    #[getter]
    fn sampling(&self) -> &'static str {
        use flapsweep::sampling::Sampling;
        match self.spec.sampling {
            Sampling::Grid => "grid",
            Sampling::Random { .. } => "random",
            Sampling::Sobol { .. } => "sobol",
        }
    }

    /// The swept axes: `(name, unit, long_name, values, choices)` each.
    #[getter]
    #[allow(clippy::type_complexity)]
    fn axes(&self) -> Vec<(String, String, String, Vec<f64>, Option<Vec<String>>)> {
        let record = Sidecar::new(
            &self.spec,
            flapsweep::BackendInfo::Reference {
                precision: "f64".into(),
            },
            flapsweep::io::Dtype::F64,
            None,
            None,
        );
        self.spec
            .axes
            .iter()
            .zip(record.axes)
            .map(|(a, r)| {
                let info = a.slot.info();
                (r.name, r.unit, info.doc.to_string(), r.values, r.choices)
            })
            .collect()
    }

    /// A copy with `changes` (`(section, key, TOML value)` each) written into the TOML and
    /// parsed again; errors name the spec's source.
    fn with_changes(&self, changes: Vec<(String, String, String)>) -> PyResult<Spec> {
        let mut doc: toml_edit::DocumentMut = self.spec.text.parse().map_err(|e| {
            errors::invalid(format!(
                "{}: the spec text does not parse: {e}",
                self.spec.source
            ))
        })?;
        for (section, key, value) in changes {
            let value: toml_edit::Value = value.parse().map_err(|e| {
                errors::invalid(format!("{section}.{key} = {value}: not a TOML value: {e}"))
            })?;
            // A key already written in another table that accepts it (a body slot under
            // `[kinematics]`) is changed where it is.
            let here = doc
                .iter()
                .find(|(_, t)| t.as_table_like().is_some_and(|t| t.contains_key(&key)))
                .map(|(name, _)| name.to_string());
            let section = here.unwrap_or(section);
            let table = doc
                .entry(&section)
                .or_insert(toml_edit::table())
                .as_table_like_mut()
                .ok_or_else(|| errors::invalid(format!("[{section}] is not a table")))?;
            table.insert(&key, toml_edit::Item::Value(value));
        }
        let spec = flapsweep::Spec::parse(&doc.to_string(), &self.spec.source, &self.dir)
            .map_err(spec_error)?;
        Ok(Spec {
            spec,
            dir: self.dir.clone(),
        })
    }

    fn __str__(&self) -> &str {
        &self.spec.text
    }

    fn __repr__(&self) -> String {
        format!(
            "<flapsweep.Spec {} ({} combinations)>",
            self.spec.source,
            self.spec.combinations()
        )
    }
}

/// The table a spec key lives in: a slot's section, a vector key's, or the one table of a
/// non-slot key (`None` when the name is unknown or in several tables).
#[pyfunction]
fn section_of(key: &str) -> Option<String> {
    let base = key.split('[').next().unwrap_or(key);
    if let Some(s) = Slot::by_name(base) {
        return Some(s.info().section.to_string());
    }
    if let Some((_, parts)) = flapsweep::core::params::VECTOR_KEYS
        .iter()
        .find(|(name, _)| *name == base)
    {
        return Some(parts[0].info().section.to_string());
    }
    let mut tables = flapsweep::spec::keys::KEYS
        .iter()
        .filter(|k| k.name == base && !k.table.contains('.'))
        .map(|k| k.table);
    match (tables.next(), tables.next()) {
        (Some(t), None) => Some(t.to_string()),
        _ => None,
    }
}

/// Progress as the engine reports it, read by the calling thread.
#[derive(Clone, Default)]
struct Progress {
    done: Arc<AtomicU64>,
    total: Arc<AtomicU64>,
}

impl Observer for Progress {
    fn start(&mut self, total: u64, done: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
    }

    fn advance(&mut self, done: u64) {
        self.done.store(done, Ordering::Relaxed);
    }
}

/// Runs `work` on a thread of its own with the GIL released. The calling thread wakes every
/// [`POLL`] to call `progress(done, total)` (when given and changed) and to check for signals;
/// on Ctrl-C (or an exception from the callback) it sets `cancel`, waits for the run to stop at
/// its next safe point (its sink keeps what is durable) and raises the exception.
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &Cancel,
    watch: &Progress,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let slot: (Mutex<Option<std::thread::Result<T>>>, Condvar) = (Mutex::new(None), Condvar::new());
    std::thread::scope(|s| {
        s.spawn(|| {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            *slot.0.lock().unwrap() = Some(r);
            slot.1.notify_all();
        });
        let mut raised: Option<PyErr> = None;
        let mut said = (u64::MAX, u64::MAX);
        loop {
            let finished = py.detach(|| {
                let guard = slot.0.lock().unwrap();
                let (mut guard, _) = slot
                    .1
                    .wait_timeout_while(guard, POLL, |r| r.is_none())
                    .unwrap();
                guard.take()
            });
            let now = (
                watch.done.load(Ordering::Relaxed),
                watch.total.load(Ordering::Relaxed),
            );
            if let (Some(cb), None) = (progress, &raised) {
                if now != said && now.1 > 0 {
                    said = now;
                    if let Err(e) = cb.call1(now) {
                        cancel.cancel(SIGINT);
                        raised = Some(e);
                    }
                }
            }
            if let Some(r) = finished {
                return match (r, raised) {
                    (Err(panic), _) => std::panic::resume_unwind(panic),
                    (Ok(_), Some(e)) => Err(e),
                    (Ok(v), None) => Ok(v),
                };
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.cancel(SIGINT);
                    raised = Some(e);
                }
            }
        }
    })
}

/// `--backend NAME` as the command line takes it (`auto` remembers its adapters the same way).
fn backend(name: &str, adapter: Option<&str>) -> PyResult<flapsweep::BackendChoice> {
    let kind = Kind::ALL.iter().find(|k| k.name() == name).ok_or_else(|| {
        let names: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
        errors::invalid(format!(
            "backend = {name:?}: allowed are {}",
            names.join(", ")
        ))
    })?;
    Ok(adapter_cache::backend_choice(*kind, adapter))
}

/// The columns of a sweep's rows: `(name, unit, long_name)` each (axes, quantities, `valid`),
/// with the meanings a Zarr store gives its arrays.
#[pyfunction]
fn columns(spec: &Spec) -> Vec<(String, String, String)> {
    let mut out: Vec<(String, String, String)> = spec
        .spec
        .axes
        .iter()
        .map(|a| {
            let i = a.slot.info();
            (i.name.into(), i.unit.into(), i.doc.into())
        })
        .collect();
    out.extend(
        QUANTITIES
            .iter()
            .map(|q| (q.name.into(), q.unit.into(), q.doc.into())),
    );
    out.push(("valid".into(), String::new(), VALID_MEANING.into()));
    out
}

/// A wing's morphology as the JSON of `flapsweep wing --json`.
#[pyfunction]
#[pyo3(signature = (preset=None, csv=None))]
fn wing(preset: Option<&str>, csv: Option<PathBuf>) -> PyResult<String> {
    use flapsweep::core::wing::Wing;
    let w = match (preset, &csv) {
        (_, Some(p)) => Wing::from_csv(p),
        (Some(name), None) => Wing::preset(name),
        (None, None) => {
            return Err(errors::invalid(
                "give preset=NAME (robofly, mfi, drosophila) or csv=FILE".into(),
            ))
        }
    }
    .map_err(|e| errors::invalid(e.to_string()))?;
    let mut v = serde_json::to_value(w.morphology()).map_err(|e| errors::invalid(e.to_string()))?;
    v["name"] = serde_json::json!(w.name);
    Ok(v.to_string())
}

/// One wingbeat of combination `index` (or the spec's only one): the f64 reference's rows
/// (samples × columns), the columns' names and units, and the stroke averages.
#[pyfunction]
#[pyo3(signature = (spec, index=None))]
#[allow(clippy::type_complexity)]
fn trace<'py>(
    py: Python<'py>,
    spec: &Spec,
    index: Option<u64>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<(String, String)>, Vec<f64>)> {
    let s = &spec.spec;
    let index = flapsweep::app::cli::trace::pick(s, &s.source, index).map_err(errors::invalid)?;
    let (rows, averages) = py.detach(|| {
        let rows = flapsweep::backend::reference::trace(s, index);
        let p = s.params(index);
        let (avg, _) = model::evaluate(&p, &s.fourier, &s.elements(), s.time_samples);
        (rows, avg.to_array().to_vec())
    });
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    let array = flat.into_pyarray(py).reshape([n, TRACE_COLUMNS.len()])?;
    let names = TRACE_COLUMNS
        .iter()
        .map(|(n, u)| (n.to_string(), u.to_string()))
        .collect();
    Ok((array, names, averages))
}

/// What a sweep returns: the report, the rows (in memory), the outcome's files and the
/// reductions' answers.
#[pyclass(module = "flapsweep._flapsweep", get_all)]
struct SweepResult {
    /// Rows × columns, in the backend's precision (`None` unless in memory).
    rows: Option<Py<PyAny>>,
    /// Where the output went (empty in memory).
    out: PathBuf,
    /// The sidecar the output has (or, in memory, would have), as JSON.
    sidecar: String,
    /// Rows done, of them kept, resumed at, and whether the output was complete already.
    rows_done: u64,
    kept: u64,
    resumed_at: u64,
    already_complete: bool,
    elapsed_s: f64,
    /// The reductions' files (a reduced sweep).
    files: Vec<PathBuf>,
    /// The command line's first lines: the backend, the size of the work, the shard.
    described: Vec<String>,
}

/// Runs a sweep: in memory (`out` None), into an NPY/CSV file or a Zarr store, or reduced
/// (`reductions`: the `[output]` keys as JSON) into a folder. `shard`: `(I, N)`.
#[pyfunction]
#[pyo3(signature = (spec, out=None, backend_name="auto", adapter=None, reductions=None,
    shard=None, force=false, resume=false, chunk_rows=None, zarr_chunk_kib=None,
    on_device_error="fail", progress=None))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    spec: &Spec,
    out: Option<PathBuf>,
    backend_name: &str,
    adapter: Option<&str>,
    reductions: Option<&str>,
    shard: Option<(u64, u64)>,
    force: bool,
    resume: bool,
    chunk_rows: Option<u64>,
    zarr_chunk_kib: Option<u64>,
    on_device_error: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<SweepResult> {
    let reductions = match reductions {
        Some(json) => {
            serde_json::from_str(json).map_err(|e| errors::invalid(format!("reductions: {e}")))?
        }
        None => flapsweep::reduce::Request::default(),
    };
    let on_device_error = flapsweep::OnDeviceError::ALL
        .iter()
        .copied()
        .find(|o| o.name() == on_device_error)
        .ok_or_else(|| {
            errors::invalid(format!(
                "on_device_error = {on_device_error:?}: allowed are fail, cpu"
            ))
        })?;
    let in_memory = out.is_none() && !reductions.any();
    let default_out = out.clone().unwrap_or_else(|| "map.npy".into());
    let request = SweepRequest {
        out,
        in_memory,
        shard: shard
            .map(|(index, count)| Shard::new(index, count))
            .transpose()
            .map_err(errors::invalid)?,
        reductions,
        force,
        resume,
        chunk_rows,
        zarr_chunk_kib,
        on_device_error,
        tolerance: Some(validate::Tolerance::default().describe()),
        ..SweepRequest::new(
            spec.spec.clone(),
            default_out,
            backend(backend_name, adapter)?,
        )
    };
    let plan = Plan::sweep(request).map_err(plan_error)?;
    let opened = py.detach(|| plan.open()).map_err(errors::backend_error)?;
    adapter_cache::keep(&opened);
    let described = plan.describe(&opened);
    let cancel = Cancel::new();
    let watch = Progress::default();
    let mut observer = watch.clone();
    let outcome = interruptible(py, &cancel, &watch, progress, || {
        plan.run(&*opened.backend, &cancel, &mut observer)
    })?
    .map_err(run_error)?;
    let sidecar = Sidecar::new(
        &plan.spec,
        opened.backend.info(),
        opened.backend.dtype(),
        outcome.report.fallback.clone(),
        plan.tolerance.clone(),
    );
    let rows = match outcome.rows {
        Some(rows) => {
            let width = plan.spec.layout().width();
            let array = match rows {
                Rows::F32(v) => {
                    let n = v.len() / width;
                    v.into_pyarray(py).reshape([n, width])?.into_any().unbind()
                }
                Rows::F64(v) => {
                    let n = v.len() / width;
                    v.into_pyarray(py).reshape([n, width])?.into_any().unbind()
                }
            };
            Some(array)
        }
        None => None,
    };
    let r = &outcome.report;
    Ok(SweepResult {
        rows,
        out: plan.out_path(),
        sidecar: serde_json::to_string(&sidecar).map_err(|e| errors::invalid(e.to_string()))?,
        rows_done: r.rows,
        kept: r.kept,
        resumed_at: r.resumed_at,
        already_complete: r.already_complete,
        elapsed_s: r.elapsed.as_secs_f64(),
        files: outcome.files,
        described,
    })
}

/// Checks that every shard of a Zarr store finished, as `flapsweep merge --out STORE` does;
/// returns the line it prints.
#[pyfunction]
fn verify_store(py: Python<'_>, store: PathBuf) -> PyResult<String> {
    let v = py
        .detach(|| flapsweep::io::zarr::verify(&store))
        .map_err(errors::io_error)?;
    let how = match v.shards {
        0 => "written in one run".to_string(),
        n => format!("all {n} shards finished"),
    };
    Ok(format!(
        "{} is complete: {} combinations, {how}, spec hash {}",
        store.display(),
        v.rows,
        flapsweep::sampling::spec_hash(&v.side.spec)
    ))
}

/// Joins reduced shard folders into `out`, as `flapsweep merge --out DIR SHARD…` does; returns
/// the files written.
#[pyfunction]
fn merge_reduced(
    py: Python<'_>,
    out: PathBuf,
    parts: Vec<PathBuf>,
    force: bool,
) -> PyResult<Vec<PathBuf>> {
    let m = py
        .detach(|| flapsweep::run::sinks::reduce::merge_shards(&out, &parts, force))
        .map_err(run_error)?;
    Ok(m.files)
}

/// Sobol' indices: `{output: {"first": [...], "total": [...], "second": ...}}` as the
/// command line's `--json` writes them, with the parameters, as JSON.
#[pyfunction]
#[pyo3(signature = (spec, outputs, n, second_order=false, batches=16, backend_name="auto",
    adapter=None, evaluations=None, force=false, progress=None))]
#[allow(clippy::too_many_arguments)]
fn sensitivity(
    py: Python<'_>,
    spec: &Spec,
    outputs: Vec<String>,
    n: u64,
    second_order: bool,
    batches: usize,
    backend_name: &str,
    adapter: Option<&str>,
    evaluations: Option<PathBuf>,
    force: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let n = flapsweep::app::cli::sensitivity::parse_n(&n.to_string()).map_err(errors::invalid)?;
    let plan = Plan::sensitivity(SensitivityRequest {
        spec: spec.spec.clone(),
        outputs,
        n,
        second_order,
        batches,
        evaluations,
        force,
        backend: backend(backend_name, adapter)?,
    })
    .map_err(plan_error)?;
    let Output::Sobol(SobolRun { outputs, .. }) = &plan.output else {
        unreachable!("a sensitivity plan sums Sobol' indices")
    };
    let opened = py.detach(|| plan.open()).map_err(errors::backend_error)?;
    adapter_cache::keep(&opened);
    let cancel = Cancel::new();
    let watch = Progress::default();
    let mut observer = watch.clone();
    let outcome = interruptible(py, &cancel, &watch, progress, || {
        plan.run(&*opened.backend, &cancel, &mut observer)
    })?
    .map_err(run_error)?;
    let acc = outcome.sobol.expect("a sensitivity run's sums");
    let mut indices = serde_json::Map::new();
    for (k, &o) in outputs.iter().enumerate() {
        let e: Estimates = acc.estimates(k);
        indices.insert(QUANTITIES[o].name.into(), serde_json::json!(e));
    }
    let names: Vec<&str> = plan.spec.axes.iter().map(|x| x.name()).collect();
    Ok(serde_json::json!({
        "parameters": names,
        "n": n,
        "evaluations": plan.rows(),
        "batches": batches,
        "skipped_base_points": acc.skipped,
        "backend": opened.backend.info(),
        "indices": indices,
    })
    .to_string())
}

/// Reads a forces CSV (`t_s,fx_N,fy_N,fz_N`) as `flapsweep fit --forces` does: `(t, f)`.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn read_forces<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(Bound<'py, numpy::PyArray1<f64>>, Bound<'py, PyArray2<f64>>)> {
    let s = fit::read_forces(&path).map_err(fit_error)?;
    let n = s.t.len();
    let f: Vec<f64> = s.f.into_iter().flatten().collect();
    Ok((s.t.into_pyarray(py), f.into_pyarray(py).reshape([n, 3])?))
}

/// A fit's outcome: the report (the command line's `--json`, as JSON), the traces CSV's
/// columns (samples × 19) and the fitted spec's TOML snippet.
#[pyfunction]
#[pyo3(signature = (spec, t, f, free, window=None, ridge=None, file="<forces>"))]
#[allow(clippy::too_many_arguments)]
fn fit_forces<'py>(
    py: Python<'py>,
    spec: &Spec,
    t: PyReadonlyArray1<'py, f64>,
    f: PyReadonlyArray2<'py, f64>,
    free: &str,
    window: Option<(f64, f64)>,
    ridge: Option<f64>,
    file: &str,
) -> PyResult<(String, Bound<'py, PyArray2<f64>>, Vec<String>)> {
    let (t, f) = (t.as_array(), f.as_array());
    if f.ncols() != 3 || f.nrows() != t.len() {
        return Err(errors::fit_invalid(format!(
            "forces: {} times but {} × {} force values; give one (fx, fy, fz) per time",
            t.len(),
            f.nrows(),
            f.ncols()
        )));
    }
    // The samples as the CSV `flapsweep fit --forces` reads (each value written so that it
    // reads back exactly), parsed by the same code: the same checks and messages, line numbers
    // counted from the header (line 1).
    let mut text = fit::HEADER.join(",");
    for (ti, fi) in t.iter().zip(f.rows()) {
        text.push_str(&format!("\n{ti:?},{:?},{:?},{:?}", fi[0], fi[1], fi[2]));
    }
    let mut data = fit::parse_forces(&text, file).map_err(fit_error)?;
    let free = if free.is_empty() {
        Vec::new()
    } else {
        fit::parse_free(free).map_err(fit_error)?
    };
    if let Some((t0, t1)) = window {
        data = data.window(t0, t1).map_err(fit_error)?;
        if data.t.is_empty() {
            return Err(errors::fit_invalid(format!(
                "window ({t0}, {t1}): holds no sample of {}",
                data.file
            )));
        }
    }
    let s = &spec.spec;
    let (found, csv) = py
        .detach(|| {
            let found = fit::fit(s, &data, &free, ridge)?;
            let csv = fit::traces_csv(s, &data, &found);
            Ok::<_, fit::Error>((found, csv))
        })
        .map_err(fit_error)?;
    let mut lines = csv.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(String::from)
        .collect();
    let values: Vec<f64> = lines
        .flat_map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap_or(f64::NAN)))
        .collect();
    let n = values.len() / header.len().max(1);
    let traces = values.into_pyarray(py).reshape([n, header.len()])?;
    Ok((found.report().to_string(), traces, header))
}

/// A grid force map (`flapsweep table`): multilinear lookup and inversion.
#[pyclass(module = "flapsweep._flapsweep", name = "ForceMap", frozen)]
struct PyForceMap {
    map: ForceMap,
}

#[pymethods]
impl PyForceMap {
    /// Opens a grid sweep's NPY file or Zarr store.
    #[staticmethod]
    fn open(py: Python<'_>, path: PathBuf) -> PyResult<PyForceMap> {
        let map = py.detach(|| ForceMap::load(&path)).map_err(table_error)?;
        Ok(PyForceMap { map })
    }

    /// The axes: `(name, unit, values, choices)` each.
    #[getter]
    #[allow(clippy::type_complexity)]
    fn axes(&self) -> Vec<(String, String, Vec<f64>, Option<Vec<String>>)> {
        self.map
            .axes
            .iter()
            .map(|a| {
                (
                    a.name.clone(),
                    a.unit.clone(),
                    a.values.clone(),
                    a.choices.clone(),
                )
            })
            .collect()
    }

    /// Every column: `(name, unit)`.
    #[getter]
    fn columns(&self) -> Vec<(String, String)> {
        self.map.columns.clone()
    }

    /// The map at `values` (points × len(names)), every column, as `table query` gives it.
    fn query<'py>(
        &self,
        py: Python<'py>,
        names: Vec<String>,
        values: PyReadonlyArray2<'py, f64>,
        clamp: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let values = values.as_array();
        let width = self.map.width();
        let points: Vec<Vec<(String, f64)>> = values
            .rows()
            .into_iter()
            .map(|r| names.iter().cloned().zip(r.iter().copied()).collect())
            .collect();
        let out = py
            .detach(|| {
                let mut out = Vec::with_capacity(points.len() * width);
                for at in &points {
                    out.extend(self.map.query(at, clamp)?);
                }
                Ok::<_, flapsweep::table::Error>(out)
            })
            .map_err(table_error)?;
        out.into_pyarray(py).reshape([points.len(), width])
    }

    /// Every point of the map that reaches `targets`, as `table invert` finds them; JSON.
    #[pyo3(signature = (targets, fix=vec![], weights=vec![], max=10, tolerance=1e-9))]
    fn invert(
        &self,
        py: Python<'_>,
        targets: Vec<(String, f64)>,
        fix: Vec<(String, f64)>,
        weights: Vec<(String, f64)>,
        max: usize,
        tolerance: f64,
    ) -> PyResult<String> {
        let o = InvertOptions {
            targets,
            fix,
            weights,
            max,
            tolerance,
        };
        let inv = py.detach(|| self.map.invert(&o)).map_err(table_error)?;
        let named = |names: Vec<String>, values: &[f64]| {
            names
                .into_iter()
                .zip(values.iter().map(|v| serde_json::json!(v)))
                .collect::<serde_json::Map<_, _>>()
        };
        let solution = |s: &Solution| {
            serde_json::json!({
                "point": named(self.map.axes.iter().map(|a| a.name.clone()).collect(), &s.point),
                "values": named(self.map.columns.iter().map(|c| c.0.clone()).collect(), &s.values),
                "residual": s.residual,
            })
        };
        Ok(serde_json::json!({
            "solutions": inv.solutions.iter().map(solution).collect::<Vec<_>>(),
            "found": inv.found,
            "bracketing_cells": inv.bracketing_cells,
            "nearest": inv.nearest.as_ref().map(solution),
        })
        .to_string())
    }
}

/// `flapsweep validate`: the chosen path against the f64 reference. Returns the backend's
/// line, the rendered report, the values checked and those that failed.
#[pyfunction]
#[pyo3(signature = (spec, sample=None, seed=1, backend_name="auto", adapter=None, worst=8))]
fn validate_spec(
    py: Python<'_>,
    spec: &Spec,
    sample: Option<u64>,
    seed: u64,
    backend_name: &str,
    adapter: Option<&str>,
    worst: usize,
) -> PyResult<(String, String, u64, u64)> {
    let choice = backend(backend_name, adapter)?;
    let opened = py.detach(|| choice.open()).map_err(errors::backend_error)?;
    adapter_cache::keep(&opened);
    let report = py
        .detach(|| validate::run(&spec.spec, &*opened.backend, sample, seed))
        .map_err(errors::backend_error)?;
    Ok((
        opened.line.clone(),
        report.render(worst),
        report.checked,
        report.failures,
    ))
}

/// The command line on `argv` (program name first); returns its exit status.
#[pyfunction]
fn main(py: Python<'_>, argv: Vec<String>) -> i32 {
    let code = py.detach(|| cli::main_with(argv.into_iter().map(Into::into)));
    // ExitCode has no accessor: its two values are the only ones main_with returns.
    if code == std::process::ExitCode::SUCCESS {
        0
    } else {
        1
    }
}

#[pymodule]
fn _flapsweep(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Spec>()?;
    m.add_class::<SweepResult>()?;
    m.add_class::<PyForceMap>()?;
    m.add_function(wrap_pyfunction!(section_of, m)?)?;
    m.add_function(wrap_pyfunction!(columns, m)?)?;
    m.add_function(wrap_pyfunction!(wing, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(verify_store, m)?)?;
    m.add_function(wrap_pyfunction!(merge_reduced, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(read_forces, m)?)?;
    m.add_function(wrap_pyfunction!(fit_forces, m)?)?;
    m.add_function(wrap_pyfunction!(validate_spec, m)?)?;
    m.add_function(wrap_pyfunction!(main, m)?)?;
    errors::register(m)?;
    Ok(())
}

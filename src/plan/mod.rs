//! The resolved plan of a run: what was asked (the command line's flags, or a call from an
//! embedding program: a [`SweepRequest`] or a [`SensitivityRequest`]) checked once and turned
//! into what will run — the spec, the combinations (a shard's or all), the backend choice, and
//! the sink with its options. A [`Plan`] says what it will do ([`Plan::describe`]: the command
//! line's first lines) and does it ([`Plan::run`]); nothing downstream checks again.

mod error;
mod sensitivity;
mod sweep;

pub use error::Error;
pub use sensitivity::SensitivityRequest;
pub use sweep::SweepRequest;

use crate::backend::choice::{Choice, Opened};
use crate::backend::{Backend, Rows};
use crate::core::model;
use crate::core::params::Slot;
use crate::io::sidecar::ToleranceRecord;
use crate::io::zarr::{Grid, Variable};
use crate::reduce::sensitivity::{Accumulator, Design};
use crate::reduce::Reducer;
use crate::run::sinks::{
    Evaluations, MemorySink, ReduceSink, Saltelli, SobolSink, TableSink, ZarrSink,
};
use crate::run::{self, Cancel, Control, FaultPlan, Observer, OnDeviceError, Report, Sink, Work};
use crate::sampling::Shard;
use crate::spec::Spec;
use std::ops::Range;
use std::path::PathBuf;

/// Where a plan's rows go.
#[derive(Clone, Debug)]
pub enum Output {
    /// An NPY or CSV file (or a device or pipe written straight to).
    Table(PathBuf),
    /// A Zarr v3 store, laid out as `grid` with the arrays `vars`.
    Zarr {
        path: PathBuf,
        grid: Grid,
        vars: Vec<Variable>,
    },
    /// The reductions of the rows, into a folder.
    Reduced { dir: PathBuf, reducer: Box<Reducer> },
    /// Sobol' indices of some outputs over Saltelli's design.
    Sobol(SobolRun),
    /// The rows themselves, held in memory.
    Memory,
}

/// The Sobol' run of a plan: the design, its size and which outputs it sums.
#[derive(Clone, Debug)]
pub struct SobolRun {
    pub design: Design,
    /// Base points.
    pub n: u64,
    pub batches: usize,
    /// Indices into `QUANTITIES`.
    pub outputs: Vec<usize>,
    pub evaluations: Option<(PathBuf, serde_json::Value)>,
}

/// A run, resolved.
#[derive(Clone, Debug)]
pub struct Plan {
    pub spec: Spec,
    /// The shard this run is (`None`: the whole sweep).
    pub shard: Option<Shard>,
    /// The combinations it evaluates (a shard's slice, or all).
    pub range: Range<u64>,
    pub output: Output,
    pub backend: Choice,
    /// Replace an existing output; continue a partial one.
    pub force: bool,
    pub resume: bool,
    /// Rows per chunk (default: about 2 s of work).
    pub chunk_rows: Option<u64>,
    pub on_device_error: OnDeviceError,
    pub faults: FaultPlan,
    /// The f32 paths' error bound, as the outputs record it; `None`: the outputs record neither
    /// it nor (in `reductions.json`) the backend: `reproduce`'s results are the same bytes on
    /// any machine.
    pub tolerance: Option<ToleranceRecord>,
}

/// What a run produced, beside its files.
#[derive(Debug)]
pub struct Outcome {
    pub report: Report,
    /// The reductions, finished ([`Output::Reduced`]).
    pub reducer: Option<Reducer>,
    /// The Sobol' sums ([`Output::Sobol`]).
    pub sobol: Option<Accumulator>,
    /// The files written (reductions).
    pub files: Vec<PathBuf>,
    /// The rows ([`Output::Memory`]).
    pub rows: Option<Rows>,
}

impl Plan {
    /// Opens the plan's backend, with the GPU settings the faults ask for.
    pub fn open(&self) -> Result<Opened, crate::backend::Error> {
        let mut choice = self.backend.clone();
        if let Some(t) = self.faults.poll_timeout {
            choice.gpu.timeout = Some(t);
        }
        choice.open()
    }

    /// Rows this run writes.
    pub fn rows(&self) -> u64 {
        match &self.output {
            Output::Sobol(s) => s.n * s.design.per_base() as u64,
            _ => self.range.end - self.range.start,
        }
    }

    /// What the run will do, as the command line says it before it starts: the backend, the
    /// size of the work, and the shard.
    pub fn describe(&self, opened: &Opened) -> Vec<String> {
        let mut backend = opened.line.clone();
        match (opened.pose_pre_pass, self.backend.gpu.share_poses) {
            (Some(on), _) => {
                backend += &format!(
                    "; pose pre-pass {} where a grid's fastest axes are not kinematic",
                    if on { "on" } else { "off" }
                )
            }
            (None, Some(_)) => backend += "; --pose-pre-pass has no effect here (it is the GPU's)",
            (None, None) => {}
        }
        let spec = &self.spec;
        let n = spec.combinations();
        let size = format!(
            "{n} combinations × {} time samples × {} blade elements",
            spec.time_samples, spec.blade_elements
        );
        let mut lines = vec![backend];
        match &self.output {
            Output::Reduced { .. } => lines.push(format!("{size}, reduced as they stream")),
            Output::Sobol(_) => return lines,
            _ => lines.push(format!("{size} × {}", wings(spec))),
        }
        if let Some(s) = self.shard {
            let r = &self.range;
            lines.push(format!(
                "shard {} of {}: combinations {}..{} ({} rows) → {}",
                s.index,
                s.count,
                r.start,
                r.end,
                r.end - r.start,
                self.out_path().display()
            ));
        }
        lines
    }

    /// Where the output goes (empty for memory and Sobol' runs without evaluations).
    pub fn out_path(&self) -> PathBuf {
        match &self.output {
            Output::Table(p) | Output::Zarr { path: p, .. } | Output::Reduced { dir: p, .. } => {
                p.clone()
            }
            Output::Sobol(s) => s
                .evaluations
                .as_ref()
                .map_or_else(PathBuf::new, |e| e.0.clone()),
            Output::Memory => PathBuf::new(),
        }
    }

    /// Opens the backend and runs, silently and to the end: what `reproduce`, `bench` and
    /// embedding programs that need no progress run.
    pub fn open_and_run(&self) -> Result<Outcome, crate::Error> {
        let opened = self.open()?;
        Ok(self.run(&*opened.backend, &Cancel::new(), &mut run::Silent)?)
    }

    /// Runs the plan on `backend` (opened by [`Plan::open`]), stopping when `cancel` is set.
    pub fn run(
        &self,
        backend: &dyn Backend,
        cancel: &Cancel,
        observer: &mut dyn Observer,
    ) -> Result<Outcome, run::Error> {
        let spec = &self.spec;
        let control = Control {
            cancel,
            observer,
            chunk_rows: self.chunk_rows,
            on_device_error: self.on_device_error,
            faults: &self.faults,
        };
        let range = Work::Range(&self.range);
        let mut outcome = Outcome {
            report: Report::default(),
            reducer: None,
            sobol: None,
            files: Vec::new(),
            rows: None,
        };
        let total = self.range.end - self.range.start;
        let shard = self
            .shard
            .map(|s| s.record_of(&spec.text, spec.combinations(), self.range.clone()));
        let drive = |sink: &mut dyn Sink, work: Work, control: Control| {
            run::drive(spec, backend, work, sink, control)
        };
        match &self.output {
            Output::Table(path) => {
                let mut sink = TableSink::new(
                    spec,
                    backend,
                    path,
                    total,
                    shard,
                    self.force,
                    self.resume,
                    self.tolerance.clone(),
                )
                .with_commit_fault(self.faults.commit);
                outcome.report = drive(&mut sink, range, control)?;
            }
            Output::Zarr { path, grid, vars } => {
                let mut sink = ZarrSink::new(
                    spec,
                    backend,
                    path,
                    (grid.clone(), vars.clone()),
                    self.range.clone(),
                    self.shard,
                    self.force,
                    self.resume,
                    self.tolerance.clone(),
                );
                outcome.report = drive(&mut sink, range, control)?;
            }
            Output::Reduced { dir, reducer } => {
                let record = match &self.tolerance {
                    Some(t) => serde_json::json!({ "backend": backend.info(), "tolerance": t }),
                    None => serde_json::Value::Null,
                };
                let single = backend.dtype() == crate::io::Dtype::F32;
                let mut sink =
                    ReduceSink::new(spec, dir, (**reducer).clone(), single, record, shard);
                outcome.report = drive(&mut sink, range, control)?;
                outcome.files = std::mem::take(&mut sink.files);
                outcome.reducer = Some(sink.reducer);
            }
            Output::Sobol(s) => {
                let evaluations = s.evaluations.as_ref().map(|(path, sidecar)| Evaluations {
                    path: path.clone(),
                    sidecar: sidecar.clone(),
                });
                let mut sink =
                    SobolSink::new(spec, s.design, s.n, s.batches, &s.outputs, evaluations);
                let design = Saltelli {
                    spec,
                    design: s.design,
                    n: s.n,
                };
                outcome.report = drive(&mut sink, Work::Points(&design), control)?;
                outcome.sobol = Some(sink.acc);
            }
            Output::Memory => {
                let mut sink = MemorySink::reserved(spec.layout(), backend.dtype(), total);
                outcome.report = drive(&mut sink, range, control)?;
                outcome.rows = sink.rows;
            }
        }
        Ok(outcome)
    }
}

/// "1 wing", "2 wings", or "1 or 2 wings" when the wing count is swept.
fn wings(spec: &Spec) -> String {
    if spec.axes.iter().any(|a| a.slot == Slot::Wings) {
        return "1 or 2 wings".to_string();
    }
    match model::Consts::new(&spec.base).wings {
        1 => "1 wing".to_string(),
        w => format!("{w} wings"),
    }
}

//! The one chunk loop. [`drive`] evaluates a range of combinations (or a design of explicit
//! points) on a backend, chunk after chunk, into a [`Sink`]: it sizes the chunks by time
//! ([`Sizer`]), sees a stop between chunks and between a CPU chunk's slices ([`Cancel`]),
//! moves the rest of the run to the CPU fast path after a device error when asked
//! ([`OnDeviceError::Cpu`]), injects the tests' faults ([`FaultPlan`]), checkpoints the sink
//! after every chunk and tells an [`Observer`] how far it is.

use super::chunks::Sizer;
use super::sink::{Chunk, Finished, Progress, Resume, Sink};
use super::{Cancel, Error, FaultPlan, Observer};
use crate::backend::{self, Backend, DeviceError, FastPath, Fault, Job, Rows};
use crate::io::sidecar::Fallback;
use crate::spec::Spec;
use std::ops::Range;
use std::time::{Duration, Instant};

/// The most rows of one chunk (host memory, progress granularity).
pub const MAX_CHUNK_ROWS: u64 = 1 << 20;

/// What to do when the device fails mid-run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnDeviceError {
    /// Stop with an error naming the chunk; the rows done so far stay for `--resume`.
    #[default]
    Fail,
    /// Finish the remaining chunks on the CPU path and record it in the sidecar.
    Cpu,
}

impl OnDeviceError {
    pub const ALL: [OnDeviceError; 2] = [OnDeviceError::Fail, OnDeviceError::Cpu];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            OnDeviceError::Fail => "fail",
            OnDeviceError::Cpu => "cpu",
        }
    }

    /// What it means, for `--help`.
    pub fn help(self) -> &'static str {
        match self {
            OnDeviceError::Fail => {
                "Stop with an error naming the chunk; the rows done so far stay for `--resume`"
            }
            OnDeviceError::Cpu => {
                "Finish the remaining chunks on the CPU path and record it in the sidecar"
            }
        }
    }
}

/// Explicit points to evaluate (a Saltelli design): `rows()` of them, made `granule` at a time
/// (a chunk holds whole granules: a base point's rows go together).
pub trait Points {
    fn rows(&self) -> u64;
    fn granule(&self) -> u64;
    /// Appends the values (the spec's axes, `spec.axes.len()` a row) of rows
    /// `first .. first + count` (whole granules) to `out`.
    fn fill(&self, first: u64, count: u64, out: &mut Vec<f64>);
}

/// What a run evaluates.
#[derive(Clone, Copy)]
pub enum Work<'a> {
    /// Combinations of the spec.
    Range(&'a Range<u64>),
    /// Explicit points.
    Points(&'a dyn Points),
}

impl Work<'_> {
    fn span(&self) -> Range<u64> {
        match self {
            Work::Range(r) => (*r).clone(),
            Work::Points(p) => 0..p.rows(),
        }
    }

    fn granule(&self) -> u64 {
        match self {
            Work::Range(_) => 1,
            Work::Points(p) => p.granule().max(1),
        }
    }
}

/// How a run is steered: its stop token, its observer, and the knobs of the loop.
pub struct Control<'a> {
    pub cancel: &'a Cancel,
    pub observer: &'a mut dyn Observer,
    /// Rows per chunk (default: about 2 s of work, within what the device's memory allows).
    pub chunk_rows: Option<u64>,
    pub on_device_error: OnDeviceError,
    pub faults: &'a FaultPlan,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Rows of the range done (resumed rows included): all of them unless stopped.
    pub rows: u64,
    /// Of them, the rows the sink keeps ([`Sink::stopped`]; all of them when complete).
    pub kept: u64,
    pub chunks: u64,
    pub resumed_at: u64,
    pub elapsed: Duration,
    /// Time spent producing rows (kernel and readback, or CPU evaluation).
    pub compute: Duration,
    /// Time spent handing them to the sink (writing, syncing, reducing).
    pub write: Duration,
    /// The device error after which the run finished on the CPU, and the chunks it ran there.
    pub fallback: Option<Fallback>,
    /// The sink found its output complete: nothing was run.
    pub already_complete: bool,
    /// The reason the run was stopped early ([`Cancel::cancel`]).
    pub stopped: Option<usize>,
    /// Of the rows this run computed (not the resumed ones), those with `valid` = 1.
    pub valid: u64,
}

/// The line said when a device error moves the rest of a run to the CPU path.
pub fn fallback_notice(e: &backend::Error) -> String {
    format!("{e}; finishing the remaining chunks on the CPU path (--on-device-error cpu)")
}

/// The rows of `rows` with `valid` = 1.
fn count_valid(layout: crate::core::row::RowLayout, rows: &backend::Rows) -> u64 {
    let w = layout.width();
    let n = match rows {
        backend::Rows::F32(v) => v.chunks_exact(w).filter(|r| layout.is_valid(r)).count(),
        backend::Rows::F64(v) => v.chunks_exact(w).filter(|r| layout.is_valid(r)).count(),
    };
    n as u64
}

/// Runs `work` of `spec` on `backend` into `sink`.
pub fn drive(
    spec: &Spec,
    backend: &dyn Backend,
    work: Work,
    sink: &mut dyn Sink,
    control: Control,
) -> Result<Report, Error> {
    let Control {
        cancel,
        observer,
        chunk_rows,
        on_device_error,
        faults,
    } = control;
    let span = work.span();
    let total = span.end - span.start;
    let mut report = Report::default();
    match sink.begin()? {
        Resume::Complete => {
            return Ok(Report {
                rows: total,
                kept: total,
                resumed_at: total,
                already_complete: true,
                ..report
            })
        }
        Resume::Fresh => {}
        Resume::At { rows, fallback } => {
            report.resumed_at = rows;
            report.fallback = fallback;
        }
    }
    // A run that has failed over stays on the CPU. The backend is prepared before the output
    // is made, so that a failed pipeline leaves nothing.
    let fast = FastPath;
    let mut on_cpu = report.fallback.is_some();
    let runs_on = |on_cpu: bool| -> &dyn Backend {
        if on_cpu {
            &fast
        } else {
            backend
        }
    };
    let mut job = runs_on(on_cpu).prepare(spec)?;
    sink.create()?;
    let layout = spec.layout();
    let cap = runs_on(on_cpu)
        .chunk_rows(layout, MAX_CHUNK_ROWS)
        .min(sink.chunk_cap());
    let mut sizer = Sizer::new(cap, chunk_rows);
    let granule = work.granule();
    observer.start(total, report.resumed_at);
    let t0 = Instant::now();
    let mut start = span.start + report.resumed_at;
    // Injected faults count chunks from row 0, whatever the run resumed at.
    let mut ordinal = report.resumed_at / sizer.next();
    let mut points = Vec::new();
    while start < span.end {
        if let Some(reason) = cancel.requested() {
            report.stopped = Some(reason);
            break;
        }
        let tc = Instant::now();
        let n = whole(sizer.next(), granule).min(span.end - start);
        let device = runs_on(on_cpu).device();
        let injected = faults.fail_chunk == Some(ordinal) && !on_cpu;
        let produced = match device {
            backend::Device::Cpu => slices(&mut *job, work, start, n, &sizer, cancel, &mut points),
            backend::Device::Gpu { .. } if injected => Err(DeviceError::at(
                start,
                Fault::Injected,
                "injected fault (--test-faults fail-chunk)",
            )
            .into()),
            backend::Device::Gpu { .. } => chunk(&mut *job, work, start, n, &mut points),
        };
        let (rows, done) = match produced {
            Ok(r) => r,
            Err(e @ backend::Error::Device(_)) if on_device_error == OnDeviceError::Cpu => {
                observer.notice(&fallback_notice(&e));
                report.fallback = Some(Fallback {
                    chunks_on_cpu: 0,
                    reason: e.to_string(),
                });
                on_cpu = true;
                drop(job);
                job = fast.prepare(spec)?;
                continue;
            }
            Err(e) => {
                observer.end(false);
                return Err(sink.failed(e));
            }
        };
        if done == 0 {
            continue; // stopped before the first slice
        }
        if on_cpu {
            if let Some(f) = &mut report.fallback {
                f.chunks_on_cpu += 1;
            }
        }
        report.compute += tc.elapsed();
        report.valid += count_valid(layout, &rows);
        let tw = Instant::now();
        let handed = sink
            .write(Chunk {
                first: start,
                rows: &rows,
                points: matches!(work, Work::Points(_)).then_some(&points[..]),
            })
            .and_then(|()| {
                sink.checkpoint(&Progress {
                    rows_done: start + done - span.start,
                    fallback: report.fallback.clone(),
                })
            });
        if let Err(e) = handed {
            observer.end(false);
            return Err(e);
        }
        report.write += tw.elapsed();
        sizer.observe(done, tc.elapsed());
        if let Some(d) = faults.chunk_delay {
            std::thread::sleep(d);
        }
        start += done;
        ordinal += 1;
        report.chunks += 1;
        observer.advance(start - span.start);
    }
    report.elapsed = t0.elapsed();
    report.rows = start - span.start;
    if report.stopped.is_some() && start < span.end {
        observer.end(false);
        report.kept = sink.stopped();
        return Ok(report);
    }
    observer.end(true);
    report.kept = total;
    let ran_on = runs_on(false);
    sink.finish(&Finished {
        backend: ran_on.info(),
        dtype: ran_on.dtype(),
        fallback: report.fallback.clone(),
    })?;
    Ok(report)
}

/// `n` rounded down to whole granules (at least one).
fn whole(n: u64, granule: u64) -> u64 {
    (n / granule).max(1) * granule
}

/// A chunk in one call (a device's).
fn chunk(
    job: &mut dyn Job,
    work: Work,
    start: u64,
    n: u64,
    points: &mut Vec<f64>,
) -> Result<(Rows, u64), backend::Error> {
    let rows = match work {
        Work::Range(_) => job.range(start, n)?,
        Work::Points(p) => {
            points.clear();
            p.fill(start, n, points);
            job.points(points)?
        }
    };
    Ok((rows, n))
}

/// A chunk on a CPU path, slice by slice until done or a stop is requested: the rows of the
/// finished slices and their count.
fn slices(
    job: &mut dyn Job,
    work: Work,
    start: u64,
    n: u64,
    sizer: &Sizer,
    cancel: &Cancel,
    points: &mut Vec<f64>,
) -> Result<(Rows, u64), backend::Error> {
    let granule = work.granule();
    let mut rows: Option<Rows> = None;
    let mut done = 0;
    points.clear();
    let mut slice_points = Vec::new();
    while done < n && cancel.requested().is_none() {
        let k = whole(sizer.slice(), granule).min(n - done);
        let part = match work {
            Work::Range(_) => job.range(start + done, k)?,
            Work::Points(p) => {
                slice_points.clear();
                p.fill(start + done, k, &mut slice_points);
                points.extend_from_slice(&slice_points);
                job.points(&slice_points)?
            }
        };
        match &mut rows {
            Some(r) => r.extend(part),
            None => rows = Some(part),
        }
        done += k;
    }
    Ok((rows.unwrap_or(Rows::F32(Vec::new())), done))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::{BackendInfo, Device, Error as BackendError};
    use crate::core::params::Params;
    use crate::core::row::RowLayout;
    use crate::io::Dtype;
    use crate::run::sinks::MemorySink;
    use std::path::Path;

    /// 4 × 6 = 24 combinations, small enough for every path.
    fn spec() -> Spec {
        let text =
            "[kinematics]\nfamily = \"berman-wang\"\nstroke_amplitude_deg = [90, 100, 110, 120]\n\
                    alpha_mid_deg = { from = 20, to = 70, steps = 6 }\n\
                    [resolution]\ntime_samples = 8\nblade_elements = 4\n";
        Spec::parse(text, "t.toml", Path::new(".")).unwrap()
    }

    /// A device that evaluates on the fast path and fails the chunk holding `fail_at`.
    struct Flaky {
        fail_at: Option<u64>,
    }

    struct FlakyJob<'a> {
        inner: Box<dyn Job + 'a>,
        fail_at: Option<u64>,
    }

    impl Backend for Flaky {
        fn info(&self) -> BackendInfo {
            FastPath.info()
        }
        fn dtype(&self) -> Dtype {
            Dtype::F32
        }
        fn device(&self) -> Device {
            Device::Gpu { software: true }
        }
        fn chunk_rows(&self, _: RowLayout, _: u64) -> u64 {
            5
        }
        fn prepare<'a>(&'a self, spec: &'a Spec) -> Result<Box<dyn Job + 'a>, BackendError> {
            Ok(Box::new(FlakyJob {
                inner: FastPath.prepare(spec)?,
                fail_at: self.fail_at,
            }))
        }
    }

    impl Job for FlakyJob<'_> {
        fn range(&mut self, start: u64, count: u64) -> Result<Rows, BackendError> {
            match self.fail_at {
                Some(f) if (start..start + count).contains(&f) => {
                    Err(DeviceError::at(start, Fault::Lost, "lost").into())
                }
                _ => self.inner.range(start, count),
            }
        }
        fn points(&mut self, points: &[f64]) -> Result<Rows, BackendError> {
            self.inner.points(points)
        }
        fn params(&mut self, params: &[Params<f64>]) -> Result<Rows, BackendError> {
            self.inner.params(params)
        }
    }

    /// Runs `spec`'s 24 rows on `backend` into memory.
    fn run(
        backend: &dyn Backend,
        on_device_error: OnDeviceError,
        cancel: &Cancel,
        observer: &mut dyn Observer,
    ) -> (Result<Report, Error>, MemorySink) {
        let spec = spec();
        let mut sink = MemorySink::new(spec.layout());
        let range = 0..spec.combinations();
        let r = drive(
            &spec,
            backend,
            Work::Range(&range),
            &mut sink,
            Control {
                cancel,
                observer,
                chunk_rows: None,
                on_device_error,
                faults: &FaultPlan::default(),
            },
        );
        (r, sink)
    }

    fn rows(sink: &MemorySink) -> Vec<f32> {
        match &sink.rows {
            Some(Rows::F32(v)) => v.clone(),
            other => panic!("{other:?}"),
        }
    }

    /// A reserved memory sink's chunk cap bounds every chunk, and its table, allocated once at
    /// its final size, is never reallocated (the run never holds the map twice).
    #[test]
    fn a_sinks_chunk_cap_bounds_the_chunks_and_the_table_is_filled_in_place() {
        let spec = spec();
        let whole = FastPath.prepare(&spec).unwrap().range(0, 24).unwrap();
        let mut sink = MemorySink {
            chunk_cap: 5,
            ..MemorySink::reserved(spec.layout(), Dtype::F32, 24)
        };
        let capacity = |s: &MemorySink| match &s.rows {
            Some(Rows::F32(v)) => (v.capacity(), v.as_ptr()),
            other => panic!("{other:?}"),
        };
        let before = capacity(&sink);
        assert_eq!(before.0, 24 * spec.layout().width());
        let range = 0..24;
        let r = drive(
            &spec,
            &FastPath,
            Work::Range(&range),
            &mut sink,
            Control {
                cancel: &Cancel::new(),
                observer: &mut crate::run::Silent,
                chunk_rows: None,
                on_device_error: OnDeviceError::Fail,
                faults: &FaultPlan::default(),
            },
        )
        .unwrap();
        assert_eq!(r.chunks, 5, "24 rows in chunks of at most 5");
        assert_eq!(capacity(&sink), before);
        assert_eq!(sink.rows, Some(whole));
    }

    #[test]
    fn every_row_arrives_once_in_order_whatever_the_chunks() {
        let whole = FastPath.prepare(&spec()).unwrap().range(0, 24).unwrap();
        let (r, sink) = run(
            &Flaky { fail_at: None },
            OnDeviceError::Fail,
            &Cancel::new(),
            &mut crate::run::Silent,
        );
        let r = r.unwrap();
        assert_eq!((r.rows, r.kept, r.chunks), (24, 24, 5), "chunks of 5 rows");
        assert_eq!(Rows::F32(rows(&sink)), whole);
        assert!(sink.finished.is_some());
    }

    #[test]
    fn a_device_error_fails_the_run_or_moves_the_rest_to_the_cpu() {
        let flaky = Flaky { fail_at: Some(12) };
        let (r, sink) = run(
            &flaky,
            OnDeviceError::Fail,
            &Cancel::new(),
            &mut crate::run::Silent,
        );
        let e = r.unwrap_err().to_string();
        assert!(
            e.contains("in the chunk starting at combination 10: lost"),
            "{e}"
        );
        assert!(sink.finished.is_none());

        struct Notices(Vec<String>);
        impl Observer for Notices {
            fn notice(&mut self, m: &str) {
                self.0.push(m.to_string());
            }
        }
        let mut notices = Notices(Vec::new());
        let (r, sink) = run(&flaky, OnDeviceError::Cpu, &Cancel::new(), &mut notices);
        let r = r.unwrap();
        let fallback = r.fallback.expect("recorded");
        assert!(fallback.reason.contains("lost"), "{fallback:?}");
        assert_eq!(
            fallback.chunks_on_cpu,
            r.chunks - 2,
            "chunks 0..10 ran on the device"
        );
        assert_eq!(notices.0.len(), 1);
        assert!(notices.0[0]
            .ends_with("finishing the remaining chunks on the CPU path (--on-device-error cpu)"));
        let whole = FastPath.prepare(&spec()).unwrap().range(0, 24).unwrap();
        assert_eq!(
            Rows::F32(rows(&sink)),
            whole,
            "the same rows: the fallback is the same f32 model"
        );
    }

    #[test]
    fn a_stop_ends_the_run_at_the_next_chunk_with_its_rows_kept() {
        /// Cancels once 10 rows are done.
        struct StopAt<'a>(&'a Cancel);
        impl Observer for StopAt<'_> {
            fn advance(&mut self, done: u64) {
                if done >= 10 {
                    self.0.cancel(7);
                }
            }
        }
        let cancel = Cancel::new();
        let (r, sink) = run(
            &Flaky { fail_at: None },
            OnDeviceError::Fail,
            &cancel,
            &mut StopAt(&cancel),
        );
        let r = r.unwrap();
        assert_eq!((r.stopped, r.rows, r.kept), (Some(7), 10, 10));
        assert_eq!(rows(&sink).len(), 10 * spec().layout().width());
        assert!(sink.finished.is_none(), "not finished");
    }

    #[test]
    fn explicit_points_go_in_whole_granules() {
        /// 7 points of 3 rows each: every chunk must hold whole granules.
        struct Triples;
        impl Points for Triples {
            fn rows(&self) -> u64 {
                21
            }
            fn granule(&self) -> u64 {
                3
            }
            fn fill(&self, first: u64, count: u64, out: &mut Vec<f64>) {
                assert_eq!((first % 3, count % 3), (0, 0), "{first}+{count}");
                for i in first..first + count {
                    out.extend([90.0 + i as f64, 30.0]);
                }
            }
        }
        let spec = spec();
        let mut sink = MemorySink::new(spec.layout());
        let r = drive(
            &spec,
            &Flaky { fail_at: None },
            Work::Points(&Triples),
            &mut sink,
            Control {
                cancel: &Cancel::new(),
                observer: &mut crate::run::Silent,
                chunk_rows: Some(4),
                on_device_error: OnDeviceError::Fail,
                faults: &FaultPlan::default(),
            },
        )
        .unwrap();
        assert_eq!(r.rows, 21);
        let v = rows(&sink);
        let w = spec.layout().width();
        assert_eq!(v[20 * w], 110.0, "the last point's first axis value");
    }
}

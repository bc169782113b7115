//! Sobol' sensitivity indices in-stream (`flapsweep sensitivity`): Saltelli's design as explicit
//! points ([`Saltelli`]) and the sums of its evaluations ([`SobolSink`], the estimators of
//! [`crate::reduce::sensitivity`]); optionally every evaluation also written, in design order,
//! for an independent implementation to read (`--evaluations`).

use crate::io::{Dtype, TableWriter};
use crate::reduce::sensitivity::{Accumulator, Design};
use crate::run::driver::Points;
use crate::run::sink::{Chunk, Finished, Resume, Sink};
use crate::run::Error;
use crate::spec::Spec;
use std::path::PathBuf;

/// The design of `n` base points over `spec`'s swept parameters (each over its range, uniform,
/// in the log for log axes; list axes pick a listed value), `design.per_base()` rows each in
/// SALib's order.
pub struct Saltelli<'a> {
    pub spec: &'a Spec,
    pub design: Design,
    pub n: u64,
}

impl Points for Saltelli<'_> {
    fn rows(&self) -> u64 {
        self.n * self.granule()
    }

    fn granule(&self) -> u64 {
        self.design.per_base() as u64
    }

    fn fill(&self, first: u64, count: u64, out: &mut Vec<f64>) {
        let per = self.granule();
        let d = self.design.d;
        let mut unit = Vec::with_capacity(count as usize * d);
        for j in first / per..(first + count) / per {
            self.design.points(j, &mut unit);
        }
        out.extend(
            unit.chunks_exact(d)
                .flat_map(|u| self.spec.axes.iter().zip(u).map(|(a, x)| a.sample(*x))),
        );
    }
}

/// Where the evaluations go: the file, and its sidecar.
pub struct Evaluations {
    pub path: PathBuf,
    pub sidecar: serde_json::Value,
}

/// The Sobol' sums of some outputs over a [`Saltelli`] design.
pub struct SobolSink<'a> {
    spec: &'a Spec,
    /// The outputs, as indices into `QUANTITIES`.
    outputs: Vec<usize>,
    pub acc: Accumulator,
    evaluations: Option<Evaluations>,
    writer: Option<TableWriter>,
    written: Vec<f64>,
}

impl<'a> SobolSink<'a> {
    /// Sums of `outputs` over `n` base points of `design`, in `batches` batches.
    pub fn new(
        spec: &'a Spec,
        design: Design,
        n: u64,
        batches: usize,
        outputs: &[usize],
        evaluations: Option<Evaluations>,
    ) -> SobolSink<'a> {
        SobolSink {
            spec,
            outputs: outputs.to_vec(),
            acc: Accumulator::new(design, n, batches, outputs.len()),
            evaluations,
            writer: None,
            written: Vec::new(),
        }
    }

    fn abandon(&mut self) {
        if let Some(w) = self.writer.take() {
            w.abandon();
        }
    }
}

impl Sink for SobolSink<'_> {
    fn begin(&mut self) -> Result<Resume, Error> {
        Ok(Resume::Fresh)
    }

    fn create(&mut self) -> Result<(), Error> {
        let Some(e) = &self.evaluations else {
            return Ok(());
        };
        let q = crate::core::model::QUANTITIES;
        let axes = &self.spec.axes;
        let columns: Vec<String> = axes
            .iter()
            .map(|a| a.name().to_string())
            .chain(self.outputs.iter().map(|&o| q[o].name.to_string()))
            .collect();
        let units: Vec<String> = axes
            .iter()
            .map(|a| a.slot.info().unit.to_string())
            .chain(self.outputs.iter().map(|&o| q[o].unit.to_string()))
            .collect();
        let rows = self.acc.n * self.acc.design.per_base() as u64;
        let w = TableWriter::create(&e.path, &columns, &units, rows, Dtype::F64)
            .map_err(|err| Error::Output(format!("--evaluations {}: {err}", e.path.display())))?;
        self.writer = Some(w);
        Ok(())
    }

    fn write(&mut self, chunk: Chunk) -> Result<(), Error> {
        let layout = self.spec.layout();
        let (d, width) = (layout.n_axes, layout.width());
        let per = self.acc.design.per_base();
        let rows = chunk.rows.as_f64();
        let first_base = chunk.first / per as u64;
        for (i, base) in rows.chunks_exact(width * per).enumerate() {
            let valid = base.chunks_exact(width).all(|r| layout.is_valid(r));
            let f: Vec<Vec<f64>> = self
                .outputs
                .iter()
                .map(|&o| {
                    base.chunks_exact(width)
                        .map(|r| r[layout.quantity(o)])
                        .collect()
                })
                .collect();
            self.acc
                .push(first_base + i as u64, valid.then_some(&f[..]));
        }
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        let points = chunk.points.expect("a design's chunks carry their points");
        self.written.clear();
        for (r, x) in rows.chunks_exact(width).zip(points.chunks_exact(d)) {
            let ok = layout.is_valid(r);
            self.written.extend(x);
            self.written.extend(self.outputs.iter().map(|&o| {
                if ok {
                    r[layout.quantity(o)]
                } else {
                    f64::NAN
                }
            }));
        }
        if let Err(e) = w.write_f64(&self.written) {
            self.abandon();
            return Err(Error::Output(format!("writing the evaluations: {e}")));
        }
        Ok(())
    }

    fn finish(&mut self, finished: &Finished) -> Result<(), Error> {
        let (Some(w), Some(e)) = (self.writer.take(), &mut self.evaluations) else {
            return Ok(());
        };
        e.sidecar["backend"] = serde_json::to_value(&finished.backend).expect("plain data");
        w.finish(&e.sidecar)
            .map_err(|err| Error::Output(format!("--evaluations {}: {err}", e.path.display())))
    }

    fn stopped(&mut self) -> u64 {
        self.abandon();
        0
    }

    fn failed(&mut self, cause: crate::backend::Error) -> Error {
        self.abandon();
        Error::Backend(cause)
    }
}

//! The f64 reference path (and its f32 mirror, the kernel's twin on the CPU): one combination at
//! a time through [`crate::core::model::evaluate`], rows in parallel on all cores.

use super::{Backend, BackendInfo, Device, Error, Job, Rows};
use crate::core::model;
use crate::core::params::Params;
use crate::core::real::Real;
use crate::core::trace::{self, TRACE_COLUMNS};
use crate::core::wing::Element;
use crate::io::Dtype;
use crate::spec::Spec;
use rayon::prelude::*;

/// One combination's output row in precision `T`: the axis values, the quantities, `valid`.
/// Invalid (non-finite) results are written as zeros with `valid` = 0, as the kernel does.
pub fn row<T: Real>(spec: &Spec, p: &Params<f64>, elements: &[Element], out: &mut [T]) {
    let pt: Params<T> = p.cast();
    let fourier = spec.fourier.cast::<T>();
    let (summary, _) = model::evaluate(&pt, &fourier, elements, spec.time_samples);
    let axes = spec.axes.iter().map(|a| pt[a.slot]);
    spec.layout().write(out, axes, &summary.to_array());
}

/// Rows `start .. start + count` on the CPU (f32 mirror or f64 reference), all cores.
pub fn cpu_rows<T: Real>(spec: &Spec, elements: &[Element], start: u64, count: u64) -> Vec<T> {
    let width = spec.layout().width();
    let mut out = vec![T::zero(); count as usize * width];
    out.par_chunks_mut(width).enumerate().for_each(|(i, r)| {
        let p = spec.params(start + i as u64);
        row(spec, &p, elements, r);
    });
    out
}

/// Rows of explicit points (`spec.axes.len()` values each, [`Spec::params_of_point`]) on the
/// CPU (f32 mirror or f64 reference), all cores.
pub fn point_rows<T: Real>(spec: &Spec, elements: &[Element], points: &[f64]) -> Vec<T> {
    let d = spec.axes.len();
    let width = spec.layout().width();
    let mut out = vec![T::zero(); points.len() / d.max(1) * width];
    out.par_chunks_mut(width)
        .zip(points.par_chunks(d.max(1)))
        .for_each(|(r, u)| row(spec, &spec.params_of_point(u), elements, r));
    out
}

/// The f64 reference as a backend (`--backend reference`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Reference;

impl Backend for Reference {
    fn info(&self) -> BackendInfo {
        BackendInfo::Reference {
            precision: "f64".into(),
        }
    }

    fn dtype(&self) -> Dtype {
        Dtype::F64
    }

    fn device(&self) -> Device {
        Device::Cpu
    }

    fn chunk_rows(&self, _: crate::core::row::RowLayout, cap: u64) -> u64 {
        cap
    }

    fn prepare<'a>(&'a self, spec: &'a Spec) -> Result<Box<dyn Job + 'a>, Error> {
        Ok(Box::new(ReferenceJob {
            spec,
            elements: spec.elements(),
        }))
    }
}

/// [`Reference`] prepared for one spec.
struct ReferenceJob<'a> {
    spec: &'a Spec,
    elements: Vec<Element>,
}

impl Job for ReferenceJob<'_> {
    fn range(&mut self, start: u64, count: u64) -> Result<Rows, Error> {
        Ok(Rows::F64(cpu_rows(self.spec, &self.elements, start, count)))
    }

    fn points(&mut self, points: &[f64]) -> Result<Rows, Error> {
        Ok(Rows::F64(point_rows(self.spec, &self.elements, points)))
    }

    fn params(&mut self, params: &[Params<f64>]) -> Result<Rows, Error> {
        Ok(Rows::F64(param_rows(self.spec, &self.elements, params)))
    }
}

/// Rows of whole parameter vectors on the CPU (f32 mirror or f64 reference), all cores.
pub fn param_rows<T: Real>(spec: &Spec, elements: &[Element], params: &[Params<f64>]) -> Vec<T> {
    let width = spec.layout().width();
    let mut out = vec![T::zero(); params.len() * width];
    out.par_chunks_mut(width)
        .zip(params.par_iter())
        .for_each(|(r, p)| row(spec, p, elements, r));
    out
}

/// The time series of combination `index` of a spec ([`trace::rows`]).
pub fn trace(spec: &Spec, index: u64) -> Vec<[f64; TRACE_COLUMNS.len()]> {
    let p = spec.params(index);
    trace::rows(
        &p,
        &spec.fourier,
        &spec.elements(),
        spec.wing.morphology().r2_hat,
        spec.time_samples,
    )
}

//! The GPU as a [`Backend`]: a spec's buffers uploaded once ([`Gpu::prepare`]), then its
//! chunks, points and parameter vectors dispatched to the kernel.

use super::{Gpu, Prepared};
use crate::backend::{Backend, BackendInfo, Device, Error, Job, Rows};
use crate::core::params::Params;
use crate::core::row::RowLayout;
use crate::io::Dtype;
use crate::spec::Spec;

impl Backend for Gpu {
    fn info(&self) -> BackendInfo {
        BackendInfo::Gpu {
            adapter: self.adapter.clone(),
        }
    }

    fn dtype(&self) -> Dtype {
        Dtype::F32
    }

    fn device(&self) -> Device {
        Device::Gpu {
            software: self.adapter.is_software(),
        }
    }

    fn chunk_rows(&self, layout: RowLayout, cap: u64) -> u64 {
        Gpu::chunk_rows(self, layout, cap)
    }

    fn prepare<'a>(&'a self, spec: &'a Spec) -> Result<Box<dyn Job + 'a>, Error> {
        Ok(Box::new(GpuJob {
            gpu: self,
            spec,
            prep: Gpu::prepare(self, spec)?,
        }))
    }
}

/// A [`Gpu`] prepared for one spec.
struct GpuJob<'a> {
    gpu: &'a Gpu,
    spec: &'a Spec,
    prep: Prepared,
}

impl Job for GpuJob<'_> {
    fn range(&mut self, start: u64, count: u64) -> Result<Rows, Error> {
        let rows = self.gpu.run_chunk(self.spec, &self.prep, start, count)?;
        Ok(Rows::F32(rows))
    }

    fn points(&mut self, points: &[f64]) -> Result<Rows, Error> {
        let values: Vec<f32> = points.iter().map(|x| *x as f32).collect();
        let rows = self.gpu.run_points(self.spec, &self.prep, &values)?;
        Ok(Rows::F32(rows))
    }

    fn params(&mut self, params: &[Params<f64>]) -> Result<Rows, Error> {
        let params: Vec<Params<f32>> = params.iter().map(|p| p.cast()).collect();
        let rows = self.gpu.run_params(self.spec, &self.prep, &params)?;
        Ok(Rows::F32(rows))
    }
}

//! Running a prepared sweep on the device: a chunk of combinations, explicit points or parameter
//! vectors, split into dispatches of bounded work and double-buffered (dispatch k + 1 is
//! submitted before dispatch k is read back). The dispatches reuse the buffers of their
//! [`Prepared`] sweep ([`Buffers`]); every wait has the device's timeout, and a failure is a
//! [`DeviceError`] naming the dispatch's first combination.

use super::buffers::{Buffers, Sizes, Timestamps};
use super::layout::{SamplingMode, SweepUniforms};
use super::pipeline::{Options, POSE_MAIN};
use super::{pose_run_len, Gpu, Prepared, Runs, POSE_FLOATS, WORKGROUP_SIZE};
use crate::backend::error::{DeviceError, Fault};
use crate::core::params::Params;
use crate::spec::Spec;
use std::borrow::Cow;
use std::sync::mpsc::Receiver;

/// A map request's outcome.
type Mapped = Receiver<Result<(), wgpu::BufferAsyncError>>;

/// Requests the first `bytes` of `buffer` mapped for reading.
fn map_read(buffer: &wgpu::Buffer, bytes: u64) -> Mapped {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer
        .slice(..bytes)
        .map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
    rx
}

/// One dispatch: `rows` combinations from `start` (a global index, or the first row of the
/// uploaded `values`) by `pipeline`, sharing the poses of `runs`.
struct Dispatch<'a> {
    pipeline: wgpu::ComputePipeline,
    start: u64,
    rows: u64,
    /// Uploaded rows (how the kernel decodes them, and their floats); `None`: decoded from
    /// their indices as the spec samples.
    values: Option<(SamplingMode, Cow<'a, [f32]>)>,
    runs: Runs,
}

impl Dispatch<'_> {
    /// How the kernel decodes its rows.
    fn mode(&self, spec: &Spec) -> SamplingMode {
        self.values
            .as_ref()
            .map_or(SamplingMode::of(&spec.sampling), |(m, _)| *m)
    }
}

/// A submitted dispatch ([`Gpu::submit`]) not yet read back ([`Gpu::finish`]): the
/// submission, its rows' staging buffer and map request, and its timestamps' readback and
/// map request.
struct InFlight {
    start: u64,
    bytes: u64,
    index: wgpu::SubmissionIndex,
    staging: wgpu::Buffer,
    mapped: Mapped,
    timestamps: Option<(wgpu::Buffer, Mapped)>,
}

/// Blocks of at most `step` rows covering `0 .. rows`: (first row, rows).
fn blocks(rows: u64, step: u64) -> impl Iterator<Item = (u64, u64)> {
    (0..rows)
        .step_by(step as usize)
        .map(move |s| (s, step.min(rows - s)))
}

impl Gpu {
    /// Evaluates combinations `start .. start + rows` and returns their rows (f32,
    /// a [`RowLayout`](crate::core::row::RowLayout) each).
    pub fn run_chunk(
        &self,
        spec: &Spec,
        prep: &Prepared,
        start: u64,
        rows: u64,
    ) -> Result<Vec<f32>, DeviceError> {
        let mut step = self.rows_per_dispatch(spec);
        let mut run_len = if self.share_poses {
            pose_run_len(spec)
        } else {
            1
        };
        if run_len > 1 {
            match self.shared_rows(run_len, spec.time_samples) {
                Some(cap) => step = step.min(cap),
                None => run_len = 1,
            }
        }
        // The kernel that loads the poses where they are shared (compiled on first use).
        let pipeline = if run_len > 1 {
            let options = Options {
                share_poses: true,
                ..prep.options
            };
            self.pipeline_for(options)
                .map_err(|m| DeviceError::at(start, Fault::Rejected, m))?
        } else {
            prep.pipeline.clone()
        };
        *self.pre_pass_runs.lock().unwrap() = 0;
        let dispatches = blocks(rows, step).map(|(s, k)| {
            Ok(Dispatch {
                pipeline: pipeline.clone(),
                start: start + s,
                rows: k,
                values: None,
                runs: if run_len > 1 {
                    Runs::of_chunk(run_len, start + s, k)
                } else {
                    Runs::NONE
                },
            })
        });
        self.run(spec, prep, rows, dispatches)
    }

    /// Evaluates explicit parameter vectors (one row each), e.g. a validation sample with edge
    /// cases that are not on the spec's grid.
    pub fn run_params(
        &self,
        spec: &Spec,
        prep: &Prepared,
        params: &[Params<f32>],
    ) -> Result<Vec<f32>, DeviceError> {
        let step = self.rows_per_dispatch(spec) as usize;
        let dispatches = params.chunks(step).enumerate().map(|(i, block)| {
            let start = (i * step) as u64;
            // The options the block shares are compiled in, as a sweep's are (so validation
            // checks the kernel that sweeps run).
            let pipeline = self
                .pipeline_for(Options::of_params(block))
                .map_err(|m| DeviceError::at(start, Fault::Rejected, m))?;
            let flat: Vec<f32> = block.iter().flat_map(|p| p.0).collect();
            Ok(Dispatch {
                pipeline,
                start,
                rows: block.len() as u64,
                values: Some((SamplingMode::Params, Cow::Owned(flat))),
                runs: Runs::NONE,
            })
        });
        self.run(spec, prep, params.len() as u64, dispatches)
    }

    /// Evaluates explicit points: the values of the spec's axes, one f32 per axis a row in axis
    /// order (the kernel sets only those slots over the spec's base, as
    /// `Spec::params_of_point`); rows of the spec's layout each. Split into dispatches within the
    /// binding size, the workgroup count and `max_work_per_dispatch`, double-buffered as
    /// [`Gpu::run_chunk`]; a failed dispatch names its first row.
    pub fn run_points(
        &self,
        spec: &Spec,
        prep: &Prepared,
        values: &[f32],
    ) -> Result<Vec<f32>, DeviceError> {
        let d = spec.axes.len();
        if d == 0 || values.len() % d != 0 {
            return Err(DeviceError {
                chunk_start: None,
                fault: Fault::Rejected,
                message: format!(
                    "points need {d} values a row (the spec's axes), and {} were given",
                    values.len()
                ),
            });
        }
        let rows = (values.len() / d) as u64;
        let step = self
            .rows_per_dispatch(spec)
            .min(self.chunk_rows(spec.layout(), u64::MAX));
        let dispatches = blocks(rows, step).map(|(s, k)| {
            let block = &values[(s as usize * d)..((s + k) as usize * d)];
            Ok(Dispatch {
                pipeline: prep.pipeline.clone(),
                start: s,
                rows: k,
                values: Some((SamplingMode::Points, Cow::Borrowed(block))),
                runs: Runs::NONE,
            })
        });
        self.run(spec, prep, rows, dispatches)
    }

    /// Runs `dispatches` (of `rows` rows in all) and returns their rows.
    fn run<'a>(
        &self,
        spec: &Spec,
        prep: &Prepared,
        rows: u64,
        dispatches: impl Iterator<Item = Result<Dispatch<'a>, DeviceError>>,
    ) -> Result<Vec<f32>, DeviceError> {
        *self.last_kernel_s.lock().unwrap() = None;
        let mut buffers = prep.buffers.lock().unwrap();
        let mut out = Vec::with_capacity(rows as usize * spec.layout().width());
        let result = self.pipelined(spec, prep, &mut buffers, dispatches, &mut out);
        if result.is_err() {
            // A failed dispatch may leave its buffers mapped or in use: the next run makes
            // new ones.
            *buffers = Buffers::default();
        }
        result.map(|()| out)
    }

    /// Runs `dispatches` double-buffered, appending their rows to `out`: dispatch k + 1 is
    /// submitted before dispatch k is read back, so the device computes while the host copies
    /// the previous rows out of their staging buffer.
    fn pipelined<'a>(
        &self,
        spec: &Spec,
        prep: &Prepared,
        buffers: &mut Buffers,
        dispatches: impl Iterator<Item = Result<Dispatch<'a>, DeviceError>>,
        out: &mut Vec<f32>,
    ) -> Result<(), DeviceError> {
        let mut in_flight: Option<InFlight> = None;
        for d in dispatches {
            let next = self.submit(spec, prep, buffers, &d?)?;
            if let Some(done) = in_flight.replace(next) {
                self.finish(done, out)?;
            }
        }
        if let Some(done) = in_flight {
            self.finish(done, out)?;
        }
        Ok(())
    }

    /// Submits dispatch `d` (its uploads, the compute pass, the copy to its staging buffer, and
    /// the request to map it) without waiting; [`Gpu::finish`] waits and reads its rows. Where
    /// its runs share their kinematics (`runs.len > 1`), the pose pre-pass runs first in the
    /// same pass.
    fn submit(
        &self,
        spec: &Spec,
        prep: &Prepared,
        buffers: &mut Buffers,
        d: &Dispatch,
    ) -> Result<InFlight, DeviceError> {
        let fail = |fault: Fault, message: String| DeviceError::at(d.start, fault, message);
        if let Some(msg) = self.lost.lock().unwrap().clone() {
            return Err(fail(Fault::Lost, msg));
        }
        debug_assert!(d.rows > 0, "wgpu cannot map an empty buffer");
        let bytes = d.rows * spec.layout().width() as u64 * 4;
        let shared = d.runs.len > 1 && d.runs.count > 0;
        let pose_pipeline = if shared {
            // The pre-pass reads no fixed option.
            Some(
                self.entry_pipeline(POSE_MAIN, Options::NONE_FIXED)
                    .map_err(|m| fail(Fault::Rejected, m))?,
            )
        } else {
            None
        };
        let pose_entries = d.runs.count * spec.time_samples as u64;
        let values = d
            .values
            .as_ref()
            .map(|(_, v)| bytemuck::cast_slice::<f32, u8>(v));
        let sizes = Sizes {
            rows: bytes,
            poses: if shared {
                pose_entries * POSE_FLOATS as u64 * 4
            } else {
                0
            },
            values: values.map_or(0, |v| v.len() as u64),
        };
        // Validation errors (e.g. a binding over the adapter's limits) would otherwise go to
        // wgpu's uncaptured-error handler, which panics: catch them as this chunk's error.
        let invalid_scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let b = buffers.next(self, prep, sizes);
        let u = SweepUniforms::new(spec, prep, d.start, d.rows, d.mode(spec), d.runs);
        self.queue
            .write_buffer(b.uniforms, 0, bytemuck::bytes_of(&u));
        if let (Some(v), Some(buffer)) = (values, b.values) {
            self.queue.write_buffer(buffer, 0, v);
        }
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sweep"),
            });
        {
            // Timestamps around the compute pass, where the adapter has them.
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sweep"),
                timestamp_writes: b.timestamps.map(|t| t.pass_writes()),
            });
            pass.set_bind_group(0, b.bind, &[]);
            if let Some(pose_pipeline) = &pose_pipeline {
                // One invocation per (run, instant); wgpu orders its writes before the reads
                // of the next dispatch.
                pass.set_pipeline(pose_pipeline);
                pass.dispatch_workgroups(pose_entries.div_ceil(WORKGROUP_SIZE as u64) as u32, 1, 1);
                *self.pre_pass_runs.lock().unwrap() += d.runs.count;
            }
            pass.set_pipeline(&d.pipeline);
            pass.dispatch_workgroups(d.rows.div_ceil(WORKGROUP_SIZE as u64) as u32, 1, 1);
        }
        enc.copy_buffer_to_buffer(b.rows, 0, b.staging, 0, bytes);
        if let Some(t) = b.timestamps {
            t.copy_out(&mut enc);
        }
        let index = self.queue.submit([enc.finish()]);
        let oom = pollster::block_on(scope.pop());
        let invalid = pollster::block_on(invalid_scope.pop());
        if let Some(e) = oom {
            return Err(fail(
                Fault::OutOfMemory,
                format!("out of device memory: {e}"),
            ));
        }
        if let Some(e) = invalid {
            return Err(fail(
                Fault::Rejected,
                format!("the device rejected the dispatch: {e}"),
            ));
        }
        Ok(InFlight {
            start: d.start,
            bytes,
            index,
            staging: b.staging.clone(),
            mapped: map_read(b.staging, bytes),
            timestamps: b
                .timestamps
                .map(|t| (t.read.clone(), map_read(&t.read, Timestamps::BYTES))),
        })
    }

    /// Waits for a submitted dispatch and appends its rows to `out` (and adds its kernel time,
    /// where the adapter has timestamps).
    fn finish(&self, pending: InFlight, out: &mut Vec<f32>) -> Result<(), DeviceError> {
        let fail = |fault: Fault, message: String| DeviceError::at(pending.start, fault, message);
        match self.device.poll(wgpu::PollType::Wait {
            submission_index: Some(pending.index),
            timeout: Some(self.timeout),
        }) {
            Ok(_) => {}
            Err(wgpu::PollError::Timeout) => {
                return Err(fail(
                    Fault::Timeout,
                    format!("the device did not finish within {:?}", self.timeout),
                ))
            }
            Err(e) => return Err(fail(Fault::Lost, format!("poll failed: {e}"))),
        }
        match pending.mapped.recv_timeout(self.timeout) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                return Err(fail(
                    Fault::Readback,
                    format!("reading the results back failed: {e}"),
                ))
            }
            Err(_) => {
                return Err(fail(
                    Fault::Timeout,
                    "reading the results back timed out".into(),
                ))
            }
        }
        if let Some(msg) = self.lost.lock().unwrap().clone() {
            return Err(fail(Fault::Lost, msg));
        }
        let staging = &pending.staging;
        let view = staging
            .get_mapped_range(..pending.bytes)
            .map_err(|e| fail(Fault::Readback, format!("mapping the results failed: {e}")))?;
        out.extend_from_slice(bytemuck::cast_slice(&view));
        drop(view);
        staging.unmap();
        let mut kernel_s = None;
        if let Some((read, mapped)) = &pending.timestamps {
            if let Ok(Ok(())) = mapped.try_recv() {
                if let Ok(v) = read.get_mapped_range(..) {
                    let t: &[u64] = bytemuck::cast_slice(&v);
                    let ticks = t[1].saturating_sub(t[0]) as f64;
                    kernel_s = Some(ticks * self.queue.get_timestamp_period() as f64 * 1e-9);
                }
                read.unmap();
            }
        }
        // A chunk may take several dispatches: their compute passes add up.
        let mut total = self.last_kernel_s.lock().unwrap();
        *total = match (*total, kernel_s) {
            (Some(a), Some(b)) => Some(a + b),
            (a, b) => a.or(b),
        };
        Ok(())
    }
}

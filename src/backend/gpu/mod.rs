//! The GPU path: the kernel of `shaders/` ([`wgsl`]) run by wgpu on any backend (Vulkan, Metal, DX12, GL, and
//! Mesa's lavapipe / llvmpipe where there is no GPU).
//!
//! One invocation evaluates one combination: it decodes its parameter vector from the
//! combination index (mixed radix, or the random / Sobol' sampler) or takes it from uploaded
//! values (whole vectors, or the axes' values of explicit points: [`SamplingMode`]), runs the model over the time
//! samples and blade elements, and writes one output row. Sweeps are dispatched in chunks that
//! fit the adapter's binding size and workgroup-count limits; every wait on the device has a
//! timeout, and a lost device, a failed pipeline or a timeout is an error naming the chunk.
//!
//! Here: the open device ([`Gpu`]), a sweep's inputs uploaded once ([`Gpu::prepare`]) and the
//! pose pre-pass's runs ([`pose_run_len`], [`Runs`]). Finding and opening a device is in
//! `adapter`, the structs and bindings shared with the kernel in `layout`, its pipelines in
//! `pipeline`, the buffers a sweep's dispatches reuse in `buffers`, running them in `dispatch`,
//! the kernel's source in [`shaders`] and [`wgsl`].

use super::error::Error;
use crate::core::params::{Slot, N_SLOTS};
use crate::core::row::RowLayout;
pub use crate::io::sidecar::AdapterSummary;
use crate::spec::{Sampling, Spec};
use std::sync::{Arc, LazyLock, Mutex};
use std::time::Duration;

mod adapter;
mod buffers;
mod dispatch;
mod engine;
mod layout;
mod pipeline;
pub mod shaders;
pub mod wgsl;

pub use adapter::{adapters, install_hint, Api};
pub use layout::{fourier_flat, AxisGpu, ElementGpu, SamplingMode, SweepUniforms};
pub use pipeline::Options;

/// The kernel source: the constants generated from Rust, then all of `shaders/`
/// ([`wgsl::assemble`]).
pub static SHADER: LazyLock<String> = LazyLock::new(wgsl::assemble);

/// Most element evaluations (rows × time samples × blade elements × 2 wings) behind one wait on
/// the device (the default of `Gpu::max_work_per_dispatch`): each wait has a timeout, so a
/// chunk is split into dispatches of bounded work — about 10 s on lavapipe on 2 busy cores,
/// milliseconds on a GPU — and a large chunk of a fine resolution is not mistaken for a hang.
pub const WORK_PER_DISPATCH: u64 = 1 << 28;

/// Invocations per workgroup (the kernel's `@workgroup_size`).
pub const WORKGROUP_SIZE: u32 = 64;
/// Most axes a sweep may have on the GPU (the size of `Sweep.start_digits`, a whole number of
/// `vec4<u32>`): every slot may be an axis. Sobol' sampling is further limited to
/// `sobol::MAX_DIMS` axes (its direction numbers).
pub const MAX_AXES: usize = N_SLOTS.div_ceil(4) * 4;

/// Floats of one [`Pose`](crate::core::model::Pose) in the pose pre-pass's buffer (span,
/// chord, normal, ω, ω̇). WGSL twin: the generated `POSE_FLOATS`.
pub const POSE_FLOATS: usize =
    std::mem::size_of::<crate::core::model::Pose<f32>>() / std::mem::size_of::<f32>();

/// True when `slot` feeds the kinematics: the family, the frequency, or a slot that some family
/// reads (`kinematics::family_slots`, the key of the fast path's pose cache).
pub fn is_kinematic(slot: Slot) -> bool {
    use crate::core::kinematics::family_slots;
    use crate::core::params::{Choice, Family};
    slot == Slot::Family
        || slot == Slot::Frequency
        || Family::ALL
            .iter()
            .any(|f| family_slots(f.index()).contains(&slot))
}

/// How many consecutive combinations of `spec` share their kinematics, in aligned runs
/// (combinations `k·L .. (k + 1)·L` share them): for grid sampling, the product of the sizes of
/// the trailing (fastest) axes that are not kinematic ([`is_kinematic`]), up to the first
/// kinematic one from the end (and within `u32`: the product of fewer trailing axes, which
/// also divides the runs). Random and Sobol' sampling draw every axis afresh: 1.
pub fn pose_run_len(spec: &Spec) -> u64 {
    if !matches!(spec.sampling, Sampling::Grid) {
        return 1;
    }
    let mut len = 1u64;
    for a in spec.axes.iter().rev() {
        if is_kinematic(a.slot) {
            break;
        }
        match len.checked_mul(a.values.len() as u64) {
            Some(l) if l <= u32::MAX as u64 => len = l,
            _ => break,
        }
    }
    len
}

/// The runs of sharing combinations ([`pose_run_len`]) that one dispatch touches: its
/// combination `gid` (global index `first + gid`) is in run `(offset + gid) / len`.
/// WGSL twin: `Sweep.run_len`, `run_offset`, `n_runs`, and `run_of`, `run_first`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Runs {
    /// The run length L; 1: nothing is shared (no pre-pass).
    pub len: u64,
    /// `first mod L`: where the dispatch's first combination is in its run.
    pub offset: u64,
    /// Runs the dispatch's combinations touch.
    pub count: u64,
}

impl Runs {
    /// No sharing: the kernel computes every pose itself.
    pub const NONE: Runs = Runs {
        len: 1,
        offset: 0,
        count: 0,
    };

    /// The runs of `count` combinations from global index `first`, runs of `len`.
    pub fn of_chunk(len: u64, first: u64, count: u64) -> Runs {
        let len = len.max(1);
        let offset = first % len;
        Runs {
            len,
            offset,
            count: if count == 0 {
                0
            } else {
                (offset + count - 1) / len + 1
            },
        }
    }

    /// The run of the dispatch's combination `gid`. WGSL twin: `run_of`.
    pub fn run_of(&self, gid: u64) -> u64 {
        let head = self.len - self.offset;
        if gid < head {
            0
        } else {
            (gid - head) / self.len + 1
        }
    }

    /// The dispatch's first combination in run `r`: max(r·L − offset, 0). WGSL twin:
    /// `run_first`.
    pub fn first_gid(&self, r: u64) -> u64 {
        (r * self.len).saturating_sub(self.offset)
    }
}

/// An open device with the compiled kernel.
pub struct Gpu {
    pub adapter: AdapterSummary,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The kernel's entry points compiled for each set of fixed options used so far
    /// ([`Options`]).
    pipelines: pipeline::Pipelines,
    /// The layout of the kernel's bind group ([`layout::bind_group_layout`]).
    layout: wgpu::BindGroupLayout,
    /// Largest chunk (combinations) for one dispatch.
    max_chunk_rows: u64,
    max_binding: u64,
    lost: Arc<Mutex<Option<String>>>,
    /// How long one chunk may take before it is declared hung.
    pub timeout: Duration,
    /// Element evaluations per dispatch (see [`WORK_PER_DISPATCH`]).
    pub max_work_per_dispatch: u64,
    /// True when the adapter has timestamp queries (wgpu `Features::TIMESTAMP_QUERY`): every
    /// dispatch then records the kernel's own duration ([`Gpu::last_kernel_seconds`]).
    pub timestamps: bool,
    last_kernel_s: Mutex<Option<f64>>,
    /// Share the kinematics of a grid's runs ([`pose_run_len`] ≥ 2) through the pose pre-pass
    /// (`pose_main`); false: every combination computes its own poses. The rows are the same
    /// bit for bit either way. On by default on hardware adapters only (see `benches/gpu_poses.rs`).
    pub share_poses: bool,
    /// Bound as `poses` where nothing is shared (never read there).
    no_poses: wgpu::Buffer,
    /// Runs whose poses the pre-pass computed in the last [`Gpu::run_chunk`].
    pre_pass_runs: Mutex<u64>,
}

impl Gpu {
    /// The compute-pass time of the last chunk (summed over its dispatches) from the device's
    /// timestamps (kernel time alone, without upload and readback); `None` without timestamp
    /// queries.
    pub fn last_kernel_seconds(&self) -> Option<f64> {
        *self.last_kernel_s.lock().unwrap()
    }

    /// Runs whose poses the pose pre-pass computed in the last [`Gpu::run_chunk`] (0: no
    /// pre-pass was dispatched).
    pub fn last_pre_pass_runs(&self) -> u64 {
        *self.pre_pass_runs.lock().unwrap()
    }

    /// Most combinations of one dispatch that shares runs of `run_len` over `time_samples`
    /// instants: its poses (runs × time_samples × [`POSE_FLOATS`] f32) within the binding
    /// size, and one pre-pass invocation per (run, instant) within the workgroup limit. `None`
    /// when not even two runs fit.
    pub fn shared_rows(&self, run_len: u64, time_samples: usize) -> Option<u64> {
        let nt = time_samples.max(1) as u64;
        let by_binding = self.max_binding / (nt * POSE_FLOATS as u64 * 4);
        let by_groups = self.max_chunk_rows / nt;
        let runs = by_binding.min(by_groups);
        // A dispatch of (runs − 1)·L combinations touches at most `runs` runs.
        (runs >= 2).then(|| (runs - 1) * run_len)
    }

    /// Rows per chunk of `layout`: within the binding size, the workgroup limit and `cap`
    /// (which bounds host memory and progress granularity).
    pub fn chunk_rows(&self, layout: RowLayout, cap: u64) -> u64 {
        let by_binding = self.max_binding / (layout.width() as u64 * 4);
        by_binding.min(self.max_chunk_rows).min(cap).max(1)
    }

    /// Rows per dispatch within `max_work_per_dispatch` (a whole number of workgroups).
    fn rows_per_dispatch(&self, spec: &Spec) -> u64 {
        let per_row = (spec.time_samples as u64 * spec.blade_elements as u64 * 2).max(1);
        let wg = WORKGROUP_SIZE as u64;
        (self.max_work_per_dispatch / per_row / wg * wg).clamp(wg, self.max_chunk_rows)
    }

    /// Device-side inputs of a sweep, uploaded once.
    pub fn prepare(&self, spec: &Spec) -> Result<Prepared, Error> {
        use wgpu::util::DeviceExt;
        if spec.axes.len() > MAX_AXES {
            return Err(Error::Unsupported(format!(
                "the GPU path takes at most {MAX_AXES} axes; this spec has {}",
                spec.axes.len()
            )));
        }
        if matches!(spec.sampling, Sampling::Sobol { .. })
            && spec.axes.len() > crate::sampling::sobol::MAX_DIMS
        {
            return Err(Error::Unsupported(format!(
                "sampling.mode = \"sobol\" takes at most {} axes (its direction numbers); this spec has {}: use mode = \"random\"",
                crate::sampling::sobol::MAX_DIMS,
                spec.axes.len()
            )));
        }
        let base: Vec<f32> = spec.base.0.iter().map(|v| *v as f32).collect();
        debug_assert_eq!(base.len(), N_SLOTS);
        let (axes, values) = layout::axes_of(spec);
        let spec_elements = spec.elements();
        let elements = layout::elements_of(&spec_elements);
        let storage = |label: &str, bytes: &[u8]| {
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage: wgpu::BufferUsages::STORAGE,
                })
        };
        let options = Options::of_spec(spec);
        Ok(Prepared {
            pipeline: self.pipeline_for(options).map_err(Error::Open)?,
            options,
            base: storage("base", bytemuck::cast_slice(&base)),
            axes: storage("axes", bytemuck::cast_slice(&axes)),
            values: storage("axis_values", bytemuck::cast_slice(&values)),
            elements: storage("elements", bytemuck::cast_slice(&elements)),
            tables: storage("tables", bytemuck::cast_slice(&layout::tables_of(spec))),
            n_elements: spec_elements.len(),
            axis_varies: spec_elements.iter().any(|e| !e.x0_hat.is_nan()),
            buffers: Mutex::default(),
        })
    }
}

/// A sweep on the device: its inputs, uploaded once, and the buffers its dispatches reuse.
pub struct Prepared {
    /// The kernel for this sweep's fixed options ([`Options::of_spec`]).
    pipeline: wgpu::ComputePipeline,
    options: Options,
    base: wgpu::Buffer,
    axes: wgpu::Buffer,
    values: wgpu::Buffer,
    elements: wgpu::Buffer,
    tables: wgpu::Buffer,
    pub n_elements: usize,
    /// The elements carry their own x̂0 (an axis line or a measured leading edge).
    pub axis_varies: bool,
    /// The dispatches' buffers, made as the first dispatches need them
    /// ([`buffers::Buffers`]).
    buffers: Mutex<buffers::Buffers>,
}

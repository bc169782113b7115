//! The GPU path: the kernel of `shaders/` ([`wgsl`]) run by wgpu on any backend (Vulkan, Metal, DX12, GL, and
//! Mesa's lavapipe / llvmpipe where there is no GPU).
//!
//! One invocation evaluates one combination: it decodes its parameter vector from the
//! combination index (mixed radix, or the random / Sobol' sampler) or takes it from uploaded
//! values (whole vectors, or the axes' values of explicit points: [`SamplingMode`]), runs the model over the time
//! samples and blade elements, and writes one output row. Sweeps are dispatched in chunks that
//! fit the adapter's binding size and workgroup-count limits; every wait on the device has a
//! timeout, and a lost device, a failed pipeline or a timeout is an error naming the chunk.

use super::error::{DeviceError, Error, Fault};
use super::row_width;
use crate::core::params::{Params, Slot, N_SLOTS};
pub use crate::io::sidecar::AdapterSummary;
use crate::spec::{Sampling, Spec};
use bytemuck::{Pod, Zeroable};
use std::sync::{Arc, LazyLock, Mutex};
use std::time::Duration;

pub mod shaders;
pub mod wgsl;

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

/// Uniforms of one dispatch. WGSL twin: `struct Sweep` in `shaders/common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct SweepUniforms {
    pub n_axes: u32,
    pub time_samples: u32,
    pub n_elements: u32,
    pub row_width: u32,
    /// Combinations in this chunk.
    pub count: u32,
    /// How rows are decoded: a [`SamplingMode`] id.
    pub sampling: u32,
    pub seed_lo: u32,
    pub seed_hi: u32,
    /// Index of the chunk's first combination (64-bit, split).
    pub index_lo: u32,
    pub index_hi: u32,
    /// 1 when the elements carry their own axis position x̂0(r) (an axis line or `x_le_m`).
    pub axis_line: u32,
    pub fourier_terms: u32,
    /// The pose pre-pass's runs ([`Runs`]): their length L (0 or 1: nothing is shared), where
    /// the chunk's first combination is in its run, and how many runs the chunk touches.
    pub run_len: u32,
    pub run_offset: u32,
    pub n_runs: u32,
    pub _pad: u32,
    /// Mixed-radix digits of the chunk's first index, per axis (grid sampling).
    pub start_digits: [u32; MAX_AXES],
}

impl Default for SweepUniforms {
    fn default() -> Self {
        Zeroable::zeroed()
    }
}

/// How the kernel decodes a row's parameters (`SweepUniforms.sampling`). WGSL twins: the
/// generated constants `SAMPLING_GRID`, … (`wgsl::constants`), read by `decode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum SamplingMode {
    /// Mixed radix from the combination index (`Sampling::Grid`).
    Grid,
    /// Counter-based hash of the index (`Sampling::Random`).
    Random,
    /// Shifted Sobol' point of the index (`Sampling::Sobol`).
    Sobol,
    /// Whole parameter vectors uploaded in `axis_values`, `N_SLOTS` floats a row
    /// ([`Gpu::run_params`]).
    Params,
    /// The values of the spec's axes uploaded in `axis_values`, `n_axes` floats a row
    /// ([`Gpu::run_points`]; CPU twin: `Spec::params_of_point`).
    Points,
}

impl SamplingMode {
    pub const ALL: &'static [SamplingMode] = &[
        SamplingMode::Grid,
        SamplingMode::Random,
        SamplingMode::Sobol,
        SamplingMode::Params,
        SamplingMode::Points,
    ];

    /// The mode that decodes a spec's combination indices.
    pub fn of(sampling: &Sampling) -> SamplingMode {
        match sampling {
            Sampling::Grid => SamplingMode::Grid,
            Sampling::Random { .. } => SamplingMode::Random,
            Sampling::Sobol { .. } => SamplingMode::Sobol,
        }
    }
}

/// One sweep axis. WGSL twin: `struct Axis`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct AxisGpu {
    pub slot: u32,
    pub n: u32,
    /// Where its values start in the `axis_values` buffer.
    pub offset: u32,
    /// bit 0: log spacing; bit 1: continuous range (sampled over [lo, hi]).
    pub flags: u32,
    pub lo: f32,
    pub hi: f32,
    pub _pad: [u32; 2],
}

/// One blade element. WGSL twin: `struct Element`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct ElementGpu {
    pub r_hat: f32,
    pub w_hat: f32,
    pub c_hat: f32,
    pub x0_hat: f32,
}

/// Which wgpu backend to ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Api {
    Any,
    Vulkan,
    Metal,
    Dx12,
    Gl,
}

impl Api {
    pub fn backends(self) -> wgpu::Backends {
        match self {
            Api::Any => wgpu::Backends::all(),
            Api::Vulkan => wgpu::Backends::VULKAN,
            Api::Metal => wgpu::Backends::METAL,
            Api::Dx12 => wgpu::Backends::DX12,
            Api::Gl => wgpu::Backends::GL,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Api::Any => "any",
            Api::Vulkan => "vulkan",
            Api::Metal => "metal",
            Api::Dx12 => "dx12",
            Api::Gl => "gl",
        }
    }
}

/// What the user is told to install when an API has no adapter.
pub fn install_hint(api: Api) -> &'static str {
    match api {
        Api::Vulkan | Api::Any => "install a Vulkan driver; without a GPU, Mesa's lavapipe: `apt-get install mesa-vulkan-drivers libvulkan1`",
        Api::Gl => "install an OpenGL ES / EGL driver; without a GPU, Mesa's llvmpipe: `apt-get install libegl1 libgles2 libgl1-mesa-dri`",
        Api::Metal => "Metal is only available on macOS",
        Api::Dx12 => "DX12 is only available on Windows",
    }
}

/// The sidecar's record of an adapter.
pub(crate) fn summary_of(info: &wgpu::AdapterInfo) -> AdapterSummary {
    AdapterSummary {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend).to_lowercase(),
        device_type: format!("{:?}", info.device_type),
        driver: info.driver.clone(),
        driver_info: info.driver_info.clone(),
    }
}

fn instance(api: Api) -> wgpu::Instance {
    super::ensure_runtime_dir();
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if api != Api::Any {
        desc.backends = api.backends();
    }
    wgpu::Instance::new(desc)
}

/// All adapters of an API, hardware first.
pub fn adapters(api: Api) -> Vec<AdapterSummary> {
    let inst = instance(api);
    let mut list: Vec<_> = pollster::block_on(inst.enumerate_adapters(api.backends()))
        .iter()
        .map(|a| summary_of(&a.get_info()))
        .filter(|a| a.backend != "noop")
        .collect();
    list.sort_by_key(|a| a.is_software());
    list
}

/// The element loop's options a pipeline may compile in (WGSL twins: the `override`
/// constants `TRANSLATIONAL`, `ROTATIONAL`, `ROTATION_RATE` of shaders/model.wgsl), each a
/// choice index or [`Options::DYNAMIC`] (read per combination): like the fast path's const
/// generics, a fixed option's branches fold away in the kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    pub translational: u32,
    pub rotational: u32,
    pub rotation_rate: u32,
    /// The kernel loads the pose pre-pass's poses (WGSL twin: `override SHARE_POSES`); false,
    /// the pipeline of every sweep that does not share: the load path folds away.
    pub share_poses: bool,
}

impl Options {
    /// Read per combination. WGSL twin: `DYNAMIC`.
    pub const DYNAMIC: u32 = 255;
    /// Nothing fixed: the kernel as written.
    pub const NONE_FIXED: Options = Options {
        translational: Self::DYNAMIC,
        rotational: Self::DYNAMIC,
        rotation_rate: Self::DYNAMIC,
        share_poses: false,
    };
    const SLOTS: [Slot; 3] = [Slot::Translational, Slot::Rotational, Slot::RotationRate];

    fn from_fn(f: impl Fn(Slot) -> u32) -> Options {
        let [translational, rotational, rotation_rate] = Self::SLOTS.map(f);
        Options {
            translational,
            rotational,
            rotation_rate,
            share_poses: false,
        }
    }

    /// What a sweep of `spec` fixes: every option that is not an axis, at its value.
    pub fn of_spec(spec: &Spec) -> Options {
        Options::from_fn(|slot| {
            if spec.axes.iter().any(|a| a.slot == slot) {
                Self::DYNAMIC
            } else {
                (spec.base.choice(slot) as u32).min(Self::DYNAMIC - 1)
            }
        })
    }

    /// What explicit parameter vectors fix: every option they all share.
    pub fn of_params(params: &[Params<f32>]) -> Options {
        Options::from_fn(|slot| {
            let first = params.first().map(|p| p.choice(slot));
            match first {
                Some(c) if params.iter().all(|p| p.choice(slot) == c) => {
                    (c as u32).min(Self::DYNAMIC - 1)
                }
                _ => Self::DYNAMIC,
            }
        })
    }
}

/// The kernel's entry points: the sweep, and the pose pre-pass.
const SWEEP_MAIN: &str = "sweep_main";
const POSE_MAIN: &str = "pose_main";

/// The pipeline of the kernel's `entry` point with `options` compiled in.
fn compile(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    entry: &str,
    options: Options,
) -> wgpu::ComputePipeline {
    let constants = [
        ("TRANSLATIONAL", options.translational as f64),
        ("ROTATIONAL", options.rotational as f64),
        ("ROTATION_RATE", options.rotation_rate as f64),
        ("SHARE_POSES", options.share_poses as u32 as f64),
    ];
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        },
        cache: None,
    })
}

/// An open device with the compiled kernel.
pub struct Gpu {
    pub adapter: AdapterSummary,
    device: wgpu::Device,
    queue: wgpu::Queue,
    module: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    /// The kernel's entry points compiled for each set of fixed options used so far
    /// ([`Options`]).
    pipelines: Mutex<Vec<((&'static str, Options), wgpu::ComputePipeline)>>,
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
    /// Opens the first adapter of `api` whose name contains `name` (case-insensitive), hardware
    /// before software; `None` takes the first.
    pub fn open(api: Api, name: Option<&str>) -> Result<Gpu, Error> {
        let inst = instance(api);
        let mut found = pollster::block_on(inst.enumerate_adapters(api.backends()));
        found.retain(|a| a.get_info().backend != wgpu::Backend::Noop);
        found.sort_by_key(|a| a.get_info().device_type == wgpu::DeviceType::Cpu);
        if found.is_empty() {
            return Err(Error::NoAdapter(format!(
                "no {} adapter found: {}",
                api.name(),
                install_hint(api)
            )));
        }
        let adapter = match name {
            None => found.into_iter().next().unwrap(),
            Some(n) => {
                let names: Vec<String> = found.iter().map(|a| a.get_info().name).collect();
                found
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&n.to_lowercase()))
                    .ok_or_else(|| {
                        Error::NoAdapter(format!(
                            "no {} adapter matches --adapter {n:?}; found: {}",
                            api.name(),
                            names.join(", ")
                        ))
                    })?
            }
        };
        Gpu::from_adapter(adapter).map_err(Error::Open)
    }

    fn from_adapter(adapter: wgpu::Adapter) -> Result<Gpu, String> {
        let info = summary_of(&adapter.get_info());
        let limits = adapter.limits();
        let mut required = wgpu::Limits::downlevel_defaults();
        required.max_storage_buffer_binding_size = limits.max_storage_buffer_binding_size;
        required.max_buffer_size = limits.max_buffer_size;
        required.max_storage_buffers_per_shader_stage =
            limits.max_storage_buffers_per_shader_stage.min(8);
        required.max_compute_workgroups_per_dimension = limits.max_compute_workgroups_per_dimension;
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let desc = wgpu::DeviceDescriptor {
            label: Some("flapsweep"),
            required_features: if timestamps {
                wgpu::Features::TIMESTAMP_QUERY
            } else {
                wgpu::Features::empty()
            },
            required_limits: required,
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| format!("cannot open {} ({}): {e}", info.name, info.backend))?;
        let lost = Arc::new(Mutex::new(None));
        {
            let lost = lost.clone();
            device.set_device_lost_callback(move |reason, msg| {
                *lost.lock().unwrap() = Some(format!("device lost ({reason:?}): {msg}"));
            });
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("model.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.as_str().into()),
        });
        let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sweep"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1, true),
                storage(2, true),
                storage(3, true),
                storage(4, true),
                storage(5, true),
                storage(6, false),
                storage(7, false),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sweep"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = compile(
            &device,
            &module,
            &pipeline_layout,
            SWEEP_MAIN,
            Options::NONE_FIXED,
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!(
                "the kernel failed to compile on {}: {e}",
                info.name
            ));
        }
        let max_binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let max_groups = limits.max_compute_workgroups_per_dimension as u64;
        let no_poses = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("no poses"),
            size: (POSE_FLOATS * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        Ok(Gpu {
            adapter: info.clone(),
            device,
            queue,
            module,
            pipeline_layout,
            pipelines: Mutex::new(vec![((SWEEP_MAIN, Options::NONE_FIXED), pipeline)]),
            layout,
            max_chunk_rows: max_groups * WORKGROUP_SIZE as u64,
            max_binding,
            lost,
            timeout: Duration::from_secs(600),
            max_work_per_dispatch: WORK_PER_DISPATCH,
            timestamps,
            last_kernel_s: Mutex::new(None),
            // On lavapipe (2 cores) the pre-pass made the hover map 1.9–2.6× slower and the
            // forward workload 1.1× slower (benches/gpu_poses.rs): loading a pose costs more
            // there than computing it.
            share_poses: !info.is_software(),
            no_poses,
            pre_pass_runs: Mutex::new(0),
        })
    }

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

    /// The kernel compiled for `options` (compiled on first use, then cached).
    fn pipeline_for(&self, options: Options) -> Result<wgpu::ComputePipeline, String> {
        self.entry_pipeline(SWEEP_MAIN, options)
    }

    /// The pipeline of `entry` for `options` (compiled on first use, then cached).
    fn entry_pipeline(
        &self,
        entry: &'static str,
        options: Options,
    ) -> Result<wgpu::ComputePipeline, String> {
        let mut cache = self.pipelines.lock().unwrap();
        if let Some((_, p)) = cache.iter().find(|(k, _)| *k == (entry, options)) {
            return Ok(p.clone());
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let p = compile(
            &self.device,
            &self.module,
            &self.pipeline_layout,
            entry,
            options,
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!(
                "the kernel's {entry} failed to compile for {options:?} on {}: {e}",
                self.adapter.name
            ));
        }
        cache.push(((entry, options), p.clone()));
        Ok(p)
    }

    /// Rows per chunk for a row width: within the binding size, the workgroup limit and
    /// `cap` (which bounds host memory and progress granularity).
    pub fn chunk_rows(&self, row_width: usize, cap: u64) -> u64 {
        let by_binding = self.max_binding / (row_width as u64 * 4);
        by_binding.min(self.max_chunk_rows).min(cap).max(1)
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
        let mut values = Vec::new();
        let mut axes = Vec::new();
        for a in &spec.axes {
            axes.push(AxisGpu {
                slot: a.slot as u32,
                n: a.values.len() as u32,
                offset: values.len() as u32,
                flags: (a.log as u32) | ((a.continuous as u32) << 1),
                lo: a.values[0] as f32,
                hi: *a.values.last().unwrap() as f32,
                _pad: [0; 2],
            });
            values.extend(a.values.iter().map(|v| *v as f32));
        }
        if axes.is_empty() {
            axes.push(AxisGpu::default());
        }
        if values.is_empty() {
            values.push(0.0);
        }
        let spec_elements = spec.elements();
        let mut elements: Vec<ElementGpu> = spec_elements
            .iter()
            .map(|e| ElementGpu {
                r_hat: e.r_hat as f32,
                w_hat: e.w_hat as f32,
                c_hat: e.c_hat as f32,
                x0_hat: if e.x0_hat.is_nan() {
                    0.0
                } else {
                    e.x0_hat as f32
                },
            })
            .collect();
        let n_elements = elements.len();
        let axis_varies = spec_elements.iter().any(|e| !e.x0_hat.is_nan());
        // The span moments of the exact collapse (model::span_moments, f64 → f32), read by the
        // kernel's `span_moments()` from the two entries after the elements.
        let m = crate::core::model::span_moments(&spec_elements).unwrap_or_default();
        elements.push(ElementGpu {
            r_hat: m.c_r2 as f32,
            w_hat: m.c_r3 as f32,
            c_hat: m.c2 as f32,
            x0_hat: m.c2_r as f32,
        });
        elements.push(ElementGpu {
            r_hat: m.c2_r2 as f32,
            ..Default::default()
        });
        let fourier = fourier_flat(&spec.fourier);
        let sobol: Vec<u32> = crate::sampling::sobol::direction_numbers()
            .iter()
            .flatten()
            .copied()
            .collect();
        let mk = |label: &str, bytes: &[u8]| {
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
            base: mk("base", bytemuck::cast_slice(&base)),
            axes: mk("axes", bytemuck::cast_slice(&axes)),
            values: mk("axis_values", bytemuck::cast_slice(&values)),
            elements: mk("elements", bytemuck::cast_slice(&elements)),
            tables: mk(
                "tables",
                bytemuck::cast_slice(
                    &[
                        fourier.iter().map(|v| v.to_bits()).collect::<Vec<u32>>(),
                        sobol,
                    ]
                    .concat(),
                ),
            ),
            n_axes: spec.axes.len(),
            n_elements,
            axis_varies,
        })
    }

    /// Evaluates combinations `start .. start + rows` and returns their rows (f32,
    /// `row_width` each).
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
        let shared_pipeline = if run_len > 1 {
            let options = Options {
                share_poses: true,
                ..prep.options
            };
            Some(
                self.pipeline_for(options)
                    .map_err(|m| DeviceError::at(start, Fault::Rejected, m))?,
            )
        } else {
            None
        };
        let pipeline = shared_pipeline.as_ref().unwrap_or(&prep.pipeline);
        let mut out = Vec::with_capacity(rows as usize * row_width(prep.n_axes));
        *self.last_kernel_s.lock().unwrap() = None;
        *self.pre_pass_runs.lock().unwrap() = 0;
        // Double-buffered: dispatch k + 1 is submitted before dispatch k is read back, so the
        // device computes while the host copies the previous rows out of their staging buffer.
        let mut in_flight: Option<InFlight> = None;
        let mut s = start;
        while s < start + rows {
            let k = step.min(start + rows - s);
            let runs = if run_len > 1 {
                Runs::of_chunk(run_len, s, k)
            } else {
                Runs::NONE
            };
            let next = self.submit(spec, prep, pipeline, s, k, None, runs)?;
            if let Some(done) = in_flight.replace(next) {
                out.extend(self.finish(done)?);
            }
            s += k;
        }
        if let Some(done) = in_flight {
            out.extend(self.finish(done)?);
        }
        Ok(out)
    }

    /// Rows per dispatch within `max_work_per_dispatch` (a whole number of workgroups).
    fn rows_per_dispatch(&self, spec: &Spec) -> u64 {
        let per_row = (spec.time_samples as u64 * spec.blade_elements as u64 * 2).max(1);
        let wg = WORKGROUP_SIZE as u64;
        (self.max_work_per_dispatch / per_row / wg * wg).clamp(wg, self.max_chunk_rows)
    }

    /// Evaluates explicit parameter vectors (one row each), e.g. a validation sample with edge
    /// cases that are not on the spec's grid.
    pub fn run_params(
        &self,
        spec: &Spec,
        prep: &Prepared,
        params: &[Params<f32>],
    ) -> Result<Vec<f32>, DeviceError> {
        use wgpu::util::DeviceExt;
        let step = self.rows_per_dispatch(spec) as usize;
        let mut out = Vec::with_capacity(params.len() * row_width(prep.n_axes));
        for (i, block) in params.chunks(step).enumerate() {
            let flat: Vec<f32> = block.iter().flat_map(|p| p.0).collect();
            let values = self
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("explicit parameters"),
                    contents: bytemuck::cast_slice(&flat),
                    usage: wgpu::BufferUsages::STORAGE,
                });
            let start = (i * step) as u64;
            // The options the block shares are compiled in, as a sweep's are (so validation
            // checks the kernel that sweeps run).
            let pipeline = self
                .pipeline_for(Options::of_params(block))
                .map_err(|m| DeviceError::at(start, Fault::Rejected, m))?;
            let rows = block.len() as u64;
            out.extend(self.dispatch(
                spec,
                prep,
                &pipeline,
                start,
                rows,
                Some((SamplingMode::Params, &values)),
            )?);
        }
        Ok(out)
    }

    /// Evaluates explicit points: the values of the spec's axes, `n_axes` f32 per row in axis
    /// order (the kernel sets only those slots over the spec's base, as
    /// `Spec::params_of_point`); rows `row_width` each. Split into dispatches within the
    /// binding size, the workgroup count and `max_work_per_dispatch`, double-buffered as
    /// [`Gpu::run_chunk`]; a failed dispatch names its first row.
    pub fn run_points(
        &self,
        spec: &Spec,
        prep: &Prepared,
        values: &[f32],
    ) -> Result<Vec<f32>, DeviceError> {
        use wgpu::util::DeviceExt;
        let d = prep.n_axes;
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
        let width = row_width(d);
        let step = self
            .rows_per_dispatch(spec)
            .min(self.chunk_rows(width, u64::MAX));
        let mut out = Vec::with_capacity(rows as usize * width);
        *self.last_kernel_s.lock().unwrap() = None;
        let mut in_flight: Option<InFlight> = None;
        let mut s = 0;
        while s < rows {
            let k = step.min(rows - s);
            let block = &values[(s as usize * d)..((s + k) as usize * d)];
            let buf = self
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("points"),
                    contents: bytemuck::cast_slice(block),
                    usage: wgpu::BufferUsages::STORAGE,
                });
            // The buffer may be dropped once submitted: wgpu keeps it until the pass is done.
            let next = self.submit(
                spec,
                prep,
                &prep.pipeline,
                s,
                k,
                Some((SamplingMode::Points, &buf)),
                Runs::NONE,
            )?;
            if let Some(done) = in_flight.replace(next) {
                out.extend(self.finish(done)?);
            }
            s += k;
        }
        if let Some(done) = in_flight {
            out.extend(self.finish(done)?);
        }
        Ok(out)
    }

    /// One dispatch, waited for.
    fn dispatch(
        &self,
        spec: &Spec,
        prep: &Prepared,
        pipeline: &wgpu::ComputePipeline,
        start: u64,
        rows: u64,
        explicit: Option<(SamplingMode, &wgpu::Buffer)>,
    ) -> Result<Vec<f32>, DeviceError> {
        let pending = self.submit(spec, prep, pipeline, start, rows, explicit, Runs::NONE)?;
        self.finish(pending)
    }

    /// Submits rows `start .. start + rows` (compute pass, copy to a staging buffer, and the
    /// request to map it) without waiting; [`Gpu::finish`] waits and reads them. Where `runs`
    /// share their kinematics (`runs.len > 1`), the pose pre-pass runs first in the same pass.
    #[allow(clippy::too_many_arguments)]
    fn submit(
        &self,
        spec: &Spec,
        prep: &Prepared,
        pipeline: &wgpu::ComputePipeline,
        start: u64,
        rows: u64,
        explicit: Option<(SamplingMode, &wgpu::Buffer)>,
        runs: Runs,
    ) -> Result<InFlight, DeviceError> {
        let fail = |fault: Fault, message: String| DeviceError::at(start, fault, message);
        if let Some(msg) = self.lost.lock().unwrap().clone() {
            return Err(fail(Fault::Lost, msg));
        }
        if rows == 0 {
            // Nothing to run (and wgpu cannot map an empty buffer).
            return Ok(InFlight::empty(start));
        }
        let width = row_width(prep.n_axes);
        let bytes = rows * width as u64 * 4;
        let mut u = SweepUniforms {
            n_axes: prep.n_axes as u32,
            time_samples: spec.time_samples as u32,
            n_elements: prep.n_elements as u32,
            row_width: width as u32,
            count: rows as u32,
            index_lo: start as u32,
            index_hi: (start >> 32) as u32,
            axis_line: prep.axis_varies as u32,
            fourier_terms: spec.fourier.terms as u32,
            run_len: runs.len as u32,
            run_offset: runs.offset as u32,
            n_runs: runs.count as u32,
            ..Default::default()
        };
        let mode = explicit.map_or(SamplingMode::of(&spec.sampling), |(m, _)| m);
        u.sampling = mode as u32;
        match (mode, spec.sampling) {
            (SamplingMode::Grid, _) => {
                let mut rest = start;
                for (j, a) in spec.axes.iter().enumerate().rev() {
                    let n = a.values.len() as u64;
                    u.start_digits[j] = (rest % n) as u32;
                    rest /= n;
                }
            }
            (SamplingMode::Random, Sampling::Random { seed, .. }) => {
                u.seed_lo = seed as u32;
                u.seed_hi = (seed >> 32) as u32;
            }
            (SamplingMode::Sobol, Sampling::Sobol { seed, .. }) => {
                u.seed_lo = seed as u32;
                u.seed_hi = (seed >> 32) as u32;
                for j in 0..prep.n_axes {
                    u.start_digits[j] = crate::sampling::sobol::shift(seed, j);
                }
            }
            _ => {}
        }
        let shared = runs.len > 1 && runs.count > 0;
        let pose_pipeline = if shared {
            // The pre-pass reads no fixed option.
            Some(
                self.entry_pipeline(POSE_MAIN, Options::NONE_FIXED)
                    .map_err(|m| fail(Fault::Rejected, m))?,
            )
        } else {
            None
        };
        use wgpu::util::DeviceExt;
        // Validation errors (e.g. a binding over the adapter's limits) would otherwise go to
        // wgpu's uncaptured-error handler, which panics: catch them as this chunk's error.
        let invalid_scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let uniforms = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("sweep uniforms"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let out = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rows"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let pose_entries = runs.count * spec.time_samples as u64;
        let poses = shared.then(|| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("poses"),
                size: pose_entries * POSE_FLOATS as u64 * 4,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        });
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rows staging"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sweep"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: prep.base.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: prep.axes.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: explicit
                        .map_or(&prep.values, |(_, b)| b)
                        .as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: prep.elements.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: prep.tables.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: out.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: poses.as_ref().unwrap_or(&self.no_poses).as_entire_binding(),
                },
            ],
        });
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("sweep"),
            });
        // Timestamps around the compute pass, where the adapter has them.
        let queries = self.timestamps.then(|| {
            let set = self.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("kernel time"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            });
            let buf = |usage| {
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("kernel time"),
                    size: 16,
                    usage,
                    mapped_at_creation: false,
                })
            };
            let resolve = buf(wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC);
            let read = buf(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
            (set, resolve, read)
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sweep"),
                timestamp_writes: queries.as_ref().map(|(set, _, _)| {
                    wgpu::ComputePassTimestampWrites {
                        query_set: set,
                        beginning_of_pass_write_index: Some(0),
                        end_of_pass_write_index: Some(1),
                    }
                }),
            });
            pass.set_bind_group(0, &bind, &[]);
            if let Some(pose_pipeline) = &pose_pipeline {
                // One invocation per (run, instant); wgpu orders its writes before the reads
                // of the next dispatch.
                pass.set_pipeline(pose_pipeline);
                pass.dispatch_workgroups(pose_entries.div_ceil(WORKGROUP_SIZE as u64) as u32, 1, 1);
                *self.pre_pass_runs.lock().unwrap() += runs.count;
            }
            pass.set_pipeline(pipeline);
            pass.dispatch_workgroups(rows.div_ceil(WORKGROUP_SIZE as u64) as u32, 1, 1);
        }
        enc.copy_buffer_to_buffer(&out, 0, &staging, 0, bytes);
        if let Some((set, resolve, read)) = &queries {
            enc.resolve_query_set(set, 0..2, resolve, 0);
            enc.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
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
        let (tx, rx) = std::sync::mpsc::channel();
        staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        let (ts_tx, ts_rx) = std::sync::mpsc::channel();
        if let Some((_, _, read)) = &queries {
            read.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = ts_tx.send(r);
            });
        }
        Ok(InFlight {
            start,
            work: Some(Work {
                index,
                staging,
                mapped: rx,
                timestamps: queries.map(|(_, _, read)| (read, ts_rx)),
            }),
        })
    }

    /// Waits for a submitted dispatch and reads its rows back (and its kernel time, where the
    /// adapter has timestamps).
    fn finish(&self, pending: InFlight) -> Result<Vec<f32>, DeviceError> {
        let start = pending.start;
        let fail = |fault: Fault, message: String| DeviceError::at(start, fault, message);
        let Some(Work {
            index,
            staging,
            mapped: rx,
            timestamps,
        }) = pending.work
        else {
            return Ok(Vec::new());
        };
        match self.device.poll(wgpu::PollType::Wait {
            submission_index: Some(index),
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
        match rx.recv_timeout(self.timeout) {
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
        let view = staging
            .get_mapped_range(..)
            .map_err(|e| fail(Fault::Readback, format!("mapping the results failed: {e}")))?;
        let data: Vec<f32> = bytemuck::cast_slice(&view).to_vec();
        drop(view);
        staging.unmap();
        let mut kernel_s = None;
        if let Some((read, ts_rx)) = &timestamps {
            if let Ok(Ok(())) = ts_rx.try_recv() {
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
        Ok(data)
    }
}

/// A submitted dispatch ([`Gpu::submit`]) not yet read back ([`Gpu::finish`]).
struct InFlight {
    start: u64,
    /// `None` for an empty dispatch (nothing submitted).
    work: Option<Work>,
}

/// What [`Gpu::finish`] waits on: the submission, its staging buffer and map request, and the
/// timestamp readback and its map request.
struct Work {
    index: wgpu::SubmissionIndex,
    staging: wgpu::Buffer,
    mapped: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    timestamps: Option<(
        wgpu::Buffer,
        std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    )>,
}

impl InFlight {
    fn empty(start: u64) -> InFlight {
        InFlight { start, work: None }
    }
}

/// The Fourier coefficients as the kernel reads them: per angle (φ, θ, ψ) a0,
/// a[MAX_FOURIER_TERMS], b[MAX_FOURIER_TERMS] (`wgsl::FOURIER_STRIDE` each).
pub fn fourier_flat(f: &crate::core::kinematics::Fourier<f64>) -> Vec<f32> {
    let mut out = Vec::with_capacity(3 * wgsl::FOURIER_STRIDE);
    for s in [&f.phi, &f.theta, &f.psi] {
        out.push(s.a0 as f32);
        out.extend(s.a.iter().map(|v| *v as f32));
        out.extend(s.b.iter().map(|v| *v as f32));
    }
    out
}

/// Buffers uploaded once per sweep.
pub struct Prepared {
    /// The kernel for this sweep's fixed options ([`Options::of_spec`]).
    pipeline: wgpu::ComputePipeline,
    options: Options,
    base: wgpu::Buffer,
    axes: wgpu::Buffer,
    values: wgpu::Buffer,
    elements: wgpu::Buffer,
    tables: wgpu::Buffer,
    pub n_axes: usize,
    pub n_elements: usize,
    /// The elements carry their own x̂0 (an axis line or a measured leading edge).
    pub axis_varies: bool,
}

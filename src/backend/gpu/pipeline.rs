//! The kernel's compute pipelines: which options a pipeline compiles in ([`Options`]), and the
//! cache of every (entry point, options) pair compiled so far on a device.

use super::Gpu;
use crate::core::params::{Params, Slot};
use crate::spec::Spec;
use std::sync::Mutex;

/// The kernel's entry points: the sweep, and the pose pre-pass.
pub(super) const SWEEP_MAIN: &str = "sweep_main";
pub(super) const POSE_MAIN: &str = "pose_main";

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

/// The kernel's module and pipeline layout, and the pipelines compiled from them so far.
pub(super) struct Pipelines {
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    compiled: Mutex<Vec<((&'static str, Options), wgpu::ComputePipeline)>>,
}

impl Pipelines {
    /// The kernel ([`super::SHADER`]) for group 0's `layout`, and its sweep compiled with
    /// nothing fixed (validation errors go to the caller's error scope).
    pub(super) fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> Pipelines {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("model.wgsl"),
            source: wgpu::ShaderSource::Wgsl(super::SHADER.as_str().into()),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sweep"),
            bind_group_layouts: &[Some(layout)],
            immediate_size: 0,
        });
        let key = (SWEEP_MAIN, Options::NONE_FIXED);
        let sweep = compile(device, &module, &layout, key.0, key.1);
        Pipelines {
            module,
            layout,
            compiled: Mutex::new(vec![(key, sweep)]),
        }
    }
}

impl Gpu {
    /// The sweep kernel compiled for `options` (compiled on first use, then cached).
    pub(super) fn pipeline_for(&self, options: Options) -> Result<wgpu::ComputePipeline, String> {
        self.entry_pipeline(SWEEP_MAIN, options)
    }

    /// The pipeline of `entry` for `options` (compiled on first use, then cached).
    pub(super) fn entry_pipeline(
        &self,
        entry: &'static str,
        options: Options,
    ) -> Result<wgpu::ComputePipeline, String> {
        let p = &self.pipelines;
        let mut cache = p.compiled.lock().unwrap();
        if let Some((_, found)) = cache.iter().find(|(k, _)| *k == (entry, options)) {
            return Ok(found.clone());
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let compiled = compile(&self.device, &p.module, &p.layout, entry, options);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!(
                "the kernel's {entry} failed to compile for {options:?} on {}: {e}",
                self.adapter.name
            ));
        }
        cache.push(((entry, options), compiled.clone()));
        Ok(compiled)
    }
}

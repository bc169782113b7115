//! Finding a device: the wgpu backends ([`Api`]), the adapters they offer (hardware first), what
//! to install where there is none, and opening one with the limits and features the kernel
//! needs ([`Gpu::open`]).

use super::layout::bind_group_layout;
use super::pipeline::Pipelines;
use super::{AdapterSummary, Gpu, POSE_FLOATS, WORKGROUP_SIZE, WORK_PER_DISPATCH};
use crate::backend::error::Error;
use std::sync::{Arc, Mutex};
use std::time::Duration;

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
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if api != Api::Any {
        desc.backends = api.backends();
    }
    wgpu::Instance::new(desc)
}

/// The adapters of an API (wgpu's no-op one aside), hardware first.
fn enumerate(api: Api) -> Vec<wgpu::Adapter> {
    let mut found = pollster::block_on(instance(api).enumerate_adapters(api.backends()));
    found.retain(|a| a.get_info().backend != wgpu::Backend::Noop);
    found.sort_by_key(|a| summary_of(&a.get_info()).is_software());
    found
}

/// All adapters of an API, hardware first.
pub fn adapters(api: Api) -> Vec<AdapterSummary> {
    enumerate(api)
        .iter()
        .map(|a| summary_of(&a.get_info()))
        .collect()
}

impl Gpu {
    /// Opens the first adapter of `api` whose name contains `name` (case-insensitive), hardware
    /// before software; `None` takes the first.
    pub fn open(api: Api, name: Option<&str>) -> Result<Gpu, Error> {
        let found = enumerate(api);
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

    /// Opens `adapter`'s device with the kernel compiled; `Err`: why it could not be opened.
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
        let layout = bind_group_layout(&device);
        let pipelines = Pipelines::new(&device, &layout);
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
            pipelines,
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
}

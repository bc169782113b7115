//! What the host and the kernel share: the `#[repr(C)]` twins of the kernel's structs, how a
//! row's parameters are decoded ([`SamplingMode`]), a spec's axes and blade elements in those
//! structs, and the bindings of group 0 as `shaders/common.wgsl` declares them.

use crate::core::wing::Element;
use crate::spec::{Sampling, Spec};
use bytemuck::{Pod, Zeroable};

use super::{Prepared, Runs, MAX_AXES};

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
    /// The pose pre-pass's runs ([`Runs`](super::Runs)): their length L (0 or 1: nothing is
    /// shared), where the chunk's first combination is in its run, and how many runs the chunk
    /// touches.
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

impl SweepUniforms {
    /// The uniforms of a dispatch of `rows` combinations of `spec` from `start` (a global
    /// index, or the first uploaded row), decoded by `mode`, sharing `runs`.
    pub(super) fn new(
        spec: &Spec,
        prep: &Prepared,
        start: u64,
        rows: u64,
        mode: SamplingMode,
        runs: Runs,
    ) -> SweepUniforms {
        let mut u = SweepUniforms {
            n_axes: spec.axes.len() as u32,
            time_samples: spec.time_samples as u32,
            n_elements: prep.n_elements as u32,
            row_width: spec.layout().width() as u32,
            count: rows as u32,
            sampling: mode as u32,
            index_lo: start as u32,
            index_hi: (start >> 32) as u32,
            axis_line: prep.axis_varies as u32,
            fourier_terms: spec.fourier.terms as u32,
            run_len: runs.len as u32,
            run_offset: runs.offset as u32,
            n_runs: runs.count as u32,
            ..Default::default()
        };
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
                for j in 0..spec.axes.len() {
                    u.start_digits[j] = crate::sampling::sobol::shift(seed, j);
                }
            }
            _ => {}
        }
        u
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
    /// ([`Gpu::run_params`](super::Gpu::run_params)).
    Params,
    /// The values of the spec's axes uploaded in `axis_values`, `n_axes` floats a row
    /// ([`Gpu::run_points`](super::Gpu::run_points); CPU twin: `Spec::params_of_point`).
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

/// The `axes` and `axis_values` bindings of `spec` (each at least one entry: wgpu binds no
/// empty buffer).
pub(super) fn axes_of(spec: &Spec) -> (Vec<AxisGpu>, Vec<f32>) {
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
    (axes, values)
}

/// The `elements` binding: the blade elements, then the span moments of the exact collapse
/// (`model::span_moments`, f64 → f32) in the two entries after them, where the kernel's
/// `span_moments()` reads them.
pub(super) fn elements_of(elements: &[Element]) -> Vec<ElementGpu> {
    let mut out: Vec<ElementGpu> = elements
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
    let m = crate::core::model::span_moments(elements).unwrap_or_default();
    out.push(ElementGpu {
        r_hat: m.c_r2 as f32,
        w_hat: m.c_r3 as f32,
        c_hat: m.c2 as f32,
        x0_hat: m.c2_r as f32,
    });
    out.push(ElementGpu {
        r_hat: m.c2_r2 as f32,
        ..Default::default()
    });
    out
}

/// The Fourier coefficients as the kernel reads them: per angle (φ, θ, ψ) a0,
/// a[MAX_FOURIER_TERMS], b[MAX_FOURIER_TERMS] (`wgsl::FOURIER_STRIDE` each).
pub fn fourier_flat(f: &crate::core::kinematics::Fourier<f64>) -> Vec<f32> {
    let mut out = Vec::with_capacity(3 * super::wgsl::FOURIER_STRIDE);
    for s in [&f.phi, &f.theta, &f.psi] {
        out.push(s.a0 as f32);
        out.extend(s.a.iter().map(|v| *v as f32));
        out.extend(s.b.iter().map(|v| *v as f32));
    }
    out
}

/// The `tables` binding: the Fourier series ([`fourier_flat`], as bits), then the Sobol'
/// direction numbers (from `wgsl::SOBOL_OFFSET`).
pub(super) fn tables_of(spec: &Spec) -> Vec<u32> {
    let fourier = fourier_flat(&spec.fourier).into_iter().map(f32::to_bits);
    let sobol = crate::sampling::sobol::direction_numbers()
        .into_iter()
        .flatten();
    fourier.chain(sobol).collect()
}

/// How the kernel reads a binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Access {
    Uniform,
    Read,
    ReadWrite,
}

/// The bindings of group 0, in binding order: (WGSL name, access). WGSL twin: the `@binding`
/// declarations of `shaders/common.wgsl`.
const BINDINGS: [(&str, Access); 8] = [
    ("sweep", Access::Uniform),
    ("base", Access::Read),
    ("axes", Access::Read),
    ("axis_values", Access::Read),
    ("elements", Access::Read),
    ("tables", Access::Read),
    ("rows", Access::ReadWrite),
    ("poses", Access::ReadWrite),
];

/// The layout of group 0 ([`BINDINGS`]).
pub(super) fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let entries: Vec<_> = (0u32..)
        .zip(BINDINGS)
        .map(|(binding, (_, access))| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match access {
                    Access::Uniform => wgpu::BufferBindingType::Uniform,
                    Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
                    Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("sweep"),
        entries: &entries,
    })
}

/// The buffers of one dispatch's bind group, field for entry of [`BINDINGS`].
pub(super) struct Bindings<'a> {
    pub sweep: &'a wgpu::Buffer,
    pub base: &'a wgpu::Buffer,
    pub axes: &'a wgpu::Buffer,
    pub axis_values: &'a wgpu::Buffer,
    pub elements: &'a wgpu::Buffer,
    pub tables: &'a wgpu::Buffer,
    pub rows: &'a wgpu::Buffer,
    pub poses: &'a wgpu::Buffer,
}

/// The bind group of `b` in `layout` ([`bind_group_layout`]).
pub(super) fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    b: &Bindings,
) -> wgpu::BindGroup {
    let in_order = [
        b.sweep,
        b.base,
        b.axes,
        b.axis_values,
        b.elements,
        b.tables,
        b.rows,
        b.poses,
    ];
    let entries: Vec<_> = (0u32..)
        .zip(in_order)
        .map(|(binding, buffer)| wgpu::BindGroupEntry {
            binding,
            resource: buffer.as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sweep"),
        layout,
        entries: &entries,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::naga;

    /// Every `@binding` of the assembled kernel is the entry of [`BINDINGS`] with its number,
    /// name and access, and every entry is declared.
    #[test]
    fn bindings_are_those_of_common_wgsl() {
        let m = naga::front::wgsl::parse_str(&super::super::SHADER).expect("the kernel parses");
        let mut declared = Vec::new();
        for (_, v) in m.global_variables.iter() {
            let Some(rb) = &v.binding else { continue };
            assert_eq!(rb.group, 0);
            let access = match v.space {
                naga::AddressSpace::Uniform => Access::Uniform,
                naga::AddressSpace::Storage { access }
                    if access.contains(naga::StorageAccess::STORE) =>
                {
                    Access::ReadWrite
                }
                naga::AddressSpace::Storage { .. } => Access::Read,
                other => panic!("binding {} in {other:?}", rb.binding),
            };
            declared.push((rb.binding, v.name.clone().unwrap(), access));
        }
        declared.sort_by_key(|d| d.0);
        let expected: Vec<_> = BINDINGS
            .iter()
            .enumerate()
            .map(|(i, (n, a))| (i as u32, n.to_string(), *a))
            .collect();
        assert_eq!(declared, expected);
    }
}

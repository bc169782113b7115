//! The buffers a sweep's dispatches reuse ([`Buffers`], owned by its
//! [`Prepared`](super::Prepared)): made on first use, made anew only when a dispatch needs more
//! room, and bound through bind groups kept until a buffer they bind is replaced.

use super::layout::{bind_group, Bindings, SweepUniforms};
use super::{Gpu, Prepared};
use wgpu::BufferUsages as U;

/// Dispatches in flight at once: one being computed while the one before is read back.
pub(super) const SLOTS: usize = 2;

/// The buffers a sweep's dispatches reuse, each made on first use and made anew, larger, only
/// when a dispatch needs more room (so a sweep makes them once its dispatches reach full size):
/// the rows and the poses, which only the device touches between dispatches (wgpu orders
/// their accesses), and one [`Slot`] per dispatch in flight.
#[derive(Default)]
pub(super) struct Buffers {
    rows: Option<wgpu::Buffer>,
    poses: Option<wgpu::Buffer>,
    slots: [Slot; SLOTS],
    /// The slot of the next dispatch.
    next: usize,
    /// Counts the dispatches that made a buffer: a bind group made before the last is stale.
    made: u64,
}

/// What a dispatch in flight holds alone while the next is submitted: its uniforms and
/// uploaded values (written before its submission), the staging buffer its rows are mapped
/// from, its timestamps, and its bind group.
#[derive(Default)]
struct Slot {
    uniforms: Option<wgpu::Buffer>,
    values: Option<wgpu::Buffer>,
    staging: Option<wgpu::Buffer>,
    timestamps: Option<Timestamps>,
    /// The bind group, and what it binds: ([`Buffers::made`], uploaded values, shared poses).
    bind: Option<((u64, bool, bool), wgpu::BindGroup)>,
}

/// The compute pass's start and end timestamps: written by the pass, resolved, and copied to
/// a buffer to read back.
pub(super) struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    pub read: wgpu::Buffer,
}

impl Timestamps {
    /// Bytes of the two resolved timestamps.
    pub const BYTES: u64 = 16;

    fn new(device: &wgpu::Device) -> Timestamps {
        let buffer = |usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("kernel time"),
                size: Self::BYTES,
                usage,
                mapped_at_creation: false,
            })
        };
        Timestamps {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("kernel time"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: buffer(U::QUERY_RESOLVE | U::COPY_SRC),
            read: buffer(U::MAP_READ | U::COPY_DST),
        }
    }

    /// Where the compute pass writes its start and end.
    pub fn pass_writes(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        }
    }

    /// Resolves the pass's timestamps into [`Timestamps::read`].
    pub fn copy_out(&self, enc: &mut wgpu::CommandEncoder) {
        enc.resolve_query_set(&self.set, 0..2, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, Self::BYTES);
    }
}

/// What one dispatch needs room for, in bytes (0: none of it).
pub(super) struct Sizes {
    pub rows: u64,
    /// The pose pre-pass's poses (0: nothing shared).
    pub poses: u64,
    /// Uploaded values (0: the rows are decoded from their indices).
    pub values: u64,
}

/// The buffers of one dispatch, made ready by [`Buffers::next`].
pub(super) struct Ready<'a> {
    pub bind: &'a wgpu::BindGroup,
    pub uniforms: &'a wgpu::Buffer,
    /// Where uploaded values go (`Some` where [`Sizes::values`] > 0).
    pub values: Option<&'a wgpu::Buffer>,
    pub rows: &'a wgpu::Buffer,
    pub staging: &'a wgpu::Buffer,
    pub timestamps: Option<&'a Timestamps>,
}

/// What a dispatch buffer is: its label and usage.
type Kind = (&'static str, wgpu::BufferUsages);

const ROWS: Kind = ("rows", U::STORAGE.union(U::COPY_SRC));
const POSES: Kind = ("poses", U::STORAGE);
const UNIFORMS: Kind = ("sweep uniforms", U::UNIFORM.union(U::COPY_DST));
const STAGING: Kind = ("rows staging", U::MAP_READ.union(U::COPY_DST));
const VALUES: Kind = ("uploaded values", U::STORAGE.union(U::COPY_DST));

/// `buffer`, made anew as `kind` where it is missing or under `size` bytes; true if made.
fn reserve(
    device: &wgpu::Device,
    buffer: &mut Option<wgpu::Buffer>,
    (label, usage): Kind,
    size: u64,
) -> bool {
    if buffer.as_ref().is_some_and(|b| b.size() >= size) {
        return false;
    }
    *buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    }));
    true
}

impl Buffers {
    /// The buffers of the next dispatch, each made (anew) where missing or under its `sizes`,
    /// with timestamps where `gpu` has them, and the bind group over them and `prep`'s inputs
    /// (the uploaded values or the spec's axis values; the shared poses or none).
    pub fn next(&mut self, gpu: &Gpu, prep: &Prepared, sizes: Sizes) -> Ready<'_> {
        let device = &gpu.device;
        let slot = &mut self.slots[self.next];
        self.next = (self.next + 1) % SLOTS;
        let uniform_bytes = std::mem::size_of::<SweepUniforms>() as u64;
        let (uploaded, shared) = (sizes.values > 0, sizes.poses > 0);
        let made = [
            reserve(device, &mut self.rows, ROWS, sizes.rows),
            shared && reserve(device, &mut self.poses, POSES, sizes.poses),
            reserve(device, &mut slot.uniforms, UNIFORMS, uniform_bytes),
            reserve(device, &mut slot.staging, STAGING, sizes.rows),
            uploaded && reserve(device, &mut slot.values, VALUES, sizes.values),
        ];
        if made.contains(&true) {
            self.made += 1;
        }
        if gpu.timestamps && slot.timestamps.is_none() {
            slot.timestamps = Some(Timestamps::new(device));
        }
        let (rows, uniforms) = (self.rows.as_ref().unwrap(), slot.uniforms.as_ref().unwrap());
        let values = slot.values.as_ref().filter(|_| uploaded);
        let key = (self.made, uploaded, shared);
        if slot.bind.as_ref().is_none_or(|(k, _)| *k != key) {
            let b = Bindings {
                sweep: uniforms,
                base: &prep.base,
                axes: &prep.axes,
                axis_values: values.unwrap_or(&prep.values),
                elements: &prep.elements,
                tables: &prep.tables,
                rows,
                poses: self
                    .poses
                    .as_ref()
                    .filter(|_| shared)
                    .unwrap_or(&gpu.no_poses),
            };
            slot.bind = Some((key, bind_group(device, &gpu.layout, &b)));
        }
        Ready {
            bind: &slot.bind.as_ref().unwrap().1,
            uniforms,
            values,
            rows,
            staging: slot.staging.as_ref().unwrap(),
            timestamps: slot.timestamps.as_ref(),
        }
    }
}

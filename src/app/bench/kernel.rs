//! What limits the GPU kernel on a hardware GPU, and what the pose pre-pass (`gpu::pose_run_len`,
//! `pose_main`) should buy there: the registers an invocation keeps live, the occupancy they
//! allow, and the memory traffic per combination. Estimated from the kernel's structs (parsed
//! from the generated shader) and the flop count of `bench::design`, not measured: lavapipe
//! has no register file, and a GPU compiler's report or a hardware run would settle it.

use super::design::{flops, Per};
use crate::backend::gpu::{self, POSE_FLOATS};
use crate::core::model;
use crate::core::params::N_SLOTS;
use crate::spec::Spec;

/// 32-bit registers an NVIDIA thread may hold, and an SM's register file and warp slots (every
/// NVIDIA part since Volta).
const REGISTERS_PER_THREAD: usize = 255;
const REGISTERS_PER_SM: usize = 65_536;
const WARPS_PER_SM: usize = 64;
/// Threads of a warp: the invocations that issue one load together.
const WARP: usize = 32;

/// The 32-bit scalars of a struct of the kernel (`f32`, `u32`, `bool`, vectors, nested
/// structs); 0 for a struct the source does not have.
pub fn scalars(src: &str, name: &str) -> usize {
    let head = format!("struct {name} {{");
    let Some(start) = src.find(&head) else {
        return 0;
    };
    let body = &src[start + head.len()..];
    let body = &body[..body.find('}').unwrap_or(body.len())];
    body.lines()
        .map(|l| l.split("//").next().unwrap_or("").trim())
        .filter_map(|l| l.split_once(':'))
        .map(|(_, ty)| match ty.trim().trim_end_matches(',') {
            "f32" | "u32" | "i32" | "bool" => 1,
            t if t.starts_with("vec2") => 2,
            t if t.starts_with("vec3") => 3,
            t if t.starts_with("vec4") => 4,
            t => scalars(src, t),
        })
        .sum()
}

/// The 32-bit values `fn evaluate` starts at zero (`var x = 0.0;`, `var v = vec3(0.0);`) before
/// its time loop: the stroke sums it carries through the loop.
pub fn loop_state(src: &str) -> usize {
    let Some(start) = src.find("fn evaluate(") else {
        return 0;
    };
    let body = &src[start..];
    let body = &body[..body.find("for (").unwrap_or(body.len())];
    body.lines()
        .filter_map(|l| l.trim().strip_prefix("var ")?.split_once(" = "))
        .map(|(_, init)| match init.trim_end_matches(';') {
            "vec3(0.0)" => 3,
            "0.0" => 1,
            _ => 0,
        })
        .sum()
}

/// Warps an SM holds at `regs` registers a thread (allocated in steps of 8).
fn warps(regs: usize) -> usize {
    (REGISTERS_PER_SM / (regs.div_ceil(8) * 8 * WARP)).min(WARPS_PER_SM)
}

/// The "What limits each path" paragraph on the kernel and its pose pre-pass, for `hover` (the
/// built-in hover map, whose fastest axis x̂0 is not kinematic).
pub fn kernel_paragraph(hover: &Spec) -> String {
    let src = gpu::SHADER.as_str();
    let run = gpu::pose_run_len(hover);
    let nt = hover.time_samples as f64;
    let wings = model::Consts::new(&hover.params(0).cast::<f32>()).wings as f64;
    let instant = flops(Per::Instant);
    let wing = wings * (flops(Per::WingInstant) + flops(Per::Collapsed));
    let alone = instant + wing;
    let shared = instant / run as f64 + wing;
    // Live through the time loop: the combination's constants and its stroke sums; per instant
    // the pose and the wing-instant's temporaries.
    let (consts, stroke, pose) = (
        scalars(src, "Consts"),
        loop_state(src),
        scalars(src, "Pose"),
    );
    let temporaries = scalars(src, "Section") + scalars(src, "Sums") + scalars(src, "Local");
    let regs = consts + stroke + pose + temporaries;
    let occupancy = warps(regs);
    let row = hover.layout().width() * 4;
    let pose_bytes = nt * (POSE_FLOATS * 4) as f64;
    // Shared: a run's invocations read the same pose (one load per warp and address), and the
    // pre-pass writes it once per run.
    let per_warp = (run as usize).min(WARP) as f64;
    let traffic = pose_bytes / per_warp + pose_bytes / run as f64 + row as f64;
    format!(
        "- **GPU kernel on a hardware GPU** (estimated from the kernel's structs and the flop count above; lavapipe has no register file, and no hardware GPU was measured for this record). *Registers*: an invocation evaluates one combination and keeps live through its time loop its `Consts` ({consts} values) and its stroke sums ({stroke}); per instant the pose ({pose}) and the wing-instant's temporaries (≈ {temporaries}): ≈ {regs} 32-bit values of the {REGISTERS_PER_THREAD} a thread may hold. *Occupancy*: an NVIDIA SM's {REGISTERS_PER_SM} registers then hold {occupancy} warps of its {WARPS_PER_SM} ({:.0} %), enough to hide arithmetic latency; the collapsed time loop touches no memory. *Memory traffic per combination* without sharing: one row of {row} B written and {} f32 read once (the base vector and the axis values, small cached buffers), against ≈ {:.0} kflop ({alone:.0} flops per instant): compute-bound, ≈ {:.0} flops per byte. *The pose pre-pass* (`pose_main`): where the fastest axes are not kinematic (the hover map's runs are {run} long, x̂0 fastest), it computes the kinematics and the pose (≈ {instant:.0} flops per instant) once per run and instant into a buffer, and each combination loads its run's {POSE_FLOATS} floats per instant instead: ≈ {shared:.0} flops per combination and instant instead of {alone:.0} ({:.2}× less work). Its traffic per combination is {:.1} kB of poses read, but the invocations of a run are consecutive and read the same addresses, so a warp loads each once (÷ {per_warp:.0}), plus the pre-pass's writes (÷ {run}): ≈ {:.1} kB, ≈ {:.0} flops per byte, still compute-bound on a GPU whose ratio of flops to DRAM bandwidth is below that (≈ 20 on an H100). Registers and occupancy do not grow: the shared pipeline (the override `SHARE_POSES`) loads the pose where the other computes it. *On lavapipe* the pre-pass is slower, as measured below and by `cargo bench --bench gpu_poses` (both side by side): there, loading a pose costs more than computing it, so it is on by default only on hardware adapters (`Gpu::share_poses`); the gain above is a bound to be measured on one.",
        100.0 * occupancy as f64 / WARPS_PER_SM as f64,
        N_SLOTS + hover.axes.len(),
        nt * alone / 1e3,
        nt * alone / row as f64,
        alone / shared,
        pose_bytes / 1e3,
        traffic / 1e3,
        nt * shared / traffic,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernel_structs_are_counted_from_the_source() {
        let src = gpu::SHADER.as_str();
        // Pose: five vec3 (the pre-pass's POSE_FLOATS); Consts nests SpanMoments (five f32).
        assert_eq!(scalars(src, "Pose"), 15);
        assert_eq!(scalars(src, "Pose"), POSE_FLOATS);
        assert_eq!(scalars(src, "SpanMoments"), 5);
        assert!(scalars(src, "Consts") > 5 + 3 * 3);
        assert_eq!(scalars(src, "NoSuchStruct"), 0);
        // force, torque (vec3 each), power, peak, rate peak, Σ u_tip.
        assert_eq!(loop_state(src), 10);
        // More registers, fewer warps.
        assert!(warps(64) > warps(128));
        assert_eq!(warps(8), WARPS_PER_SM);
    }

    #[test]
    fn the_paragraph_names_the_hover_map_runs() {
        let hover = Spec::parse(
            super::super::HOVER_SPEC,
            "<hover>",
            std::path::Path::new("."),
        )
        .unwrap();
        let text = kernel_paragraph(&hover);
        println!("{text}");
        assert!(text.contains("runs are 10 long"), "{text}");
        assert!(
            text.contains(&format!("its run's {POSE_FLOATS} floats")),
            "{text}"
        );
    }
}

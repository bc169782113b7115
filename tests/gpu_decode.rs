//! The kernel's decoding of a combination index (mixed radix, or the sampler, on the device):
//! the axis columns of GPU rows are the values
//! `Spec::params` gives on the CPU — exactly (as f32) for grids, across chunk boundaries that
//! do not divide the count and beyond 2³² combinations; to f32 rounding for random and Sobol'
//! sampling, whose continuous axes the kernel maps in f32 (`lo + (hi − lo)·u`).

mod common;

use flapsweep::backend::gpu::Gpu;
use flapsweep::backend::row_width;
use flapsweep::spec::Spec;

/// Small resolution: these tests check the decoding, not the model.
const RES: &str = "[resolution]\ntime_samples = 4\nblade_elements = 2\n";

fn hover_small() -> Spec {
    let text = flapsweep::spec::HOVER_MAP.replace(
        "time_samples = 128\nblade_elements = 16",
        "time_samples = 4\nblade_elements = 2",
    );
    let s = common::spec(&text);
    assert_eq!(s.time_samples, 4);
    s
}

/// Runs rows `start .. start + n` in chunks of `chunk` and returns them.
fn gpu_rows(g: &Gpu, spec: &Spec, start: u64, n: u64, chunk: u64) -> Vec<f32> {
    let prep = g.prepare(spec).expect("prepare");
    let mut out = Vec::new();
    let mut s = start;
    while s < start + n {
        let k = chunk.min(start + n - s);
        let rows = g.run_chunk(spec, &prep, s, k).expect("chunk runs");
        assert_eq!(rows.len(), k as usize * row_width(spec.axes.len()));
        out.extend(rows);
        s += k;
    }
    out
}

/// Grid rows: the axis columns equal `Spec::params(i)` rounded to f32, bit for bit.
fn assert_grid_exact(g: &Gpu, spec: &Spec, start: u64, n: u64, chunk: u64) {
    let w = row_width(spec.axes.len());
    let rows = gpu_rows(g, spec, start, n, chunk);
    for (k, r) in rows.chunks_exact(w).enumerate() {
        let i = start + k as u64;
        let p = spec.params(i);
        for (j, a) in spec.axes.iter().enumerate() {
            assert_eq!(
                r[j].to_bits(),
                (p[a.slot] as f32).to_bits(),
                "combination {i}, axis {} (chunks of {chunk} from {start}): GPU {} vs CPU {}",
                a.name(),
                r[j],
                p[a.slot]
            );
        }
        assert!(
            r[w - 1] == 0.0 || r[w - 1] == 1.0,
            "valid column is 0 or 1 at {i}"
        );
    }
}

#[test]
fn grid_axes_match_across_chunk_boundaries() {
    let Some(g) = common::gpu("grid_axes_match_across_chunk_boundaries") else {
        return;
    };
    let spec = hover_small();
    let n = spec.combinations();
    assert_eq!(n, 1_370_250);
    // 997 divides neither the count nor any axis product: chunks start mid-digit everywhere.
    assert_grid_exact(&g, &spec, 0, 3 * 997 + 5, 997);
    // The first axis steps every 29·21·3·3·10 rows: crossing it carries through every digit.
    let fastest_5 = 29 * 21 * 3 * 3 * 10;
    assert_grid_exact(&g, &spec, fastest_5 - 600, 1500, 997);
    // The end of the grid, a last chunk shorter than the others.
    assert_grid_exact(&g, &spec, n - 2 * 997 - 13, 2 * 997 + 13, 997);
}

/// A grid of 1.1·10¹¹ combinations: a chunk straddling 2³² and one far beyond it.
#[test]
fn grid_beyond_two_to_the_32() {
    let Some(g) = common::gpu("grid_beyond_two_to_the_32") else {
        return;
    };
    let spec = common::spec(&format!(
        "[wing]\npreset = \"robofly\"\n[kinematics]\nfamily = \"berman-wang\"\n\
         stroke_amplitude_deg = {{ from = 60, to = 180, steps = 100 }}\n\
         alpha_mid_deg = {{ from = 10, to = 80, steps = 90 }}\n\
         rotation_phase = {{ from = -0.25, to = 0.25, steps = 100 }}\n\
         stroke_shape_k = {{ from = 0.01, to = 0.9, steps = 50 }}\n\
         rotation_shape_c_eta = {{ from = 0.5, to = 5.0, steps = 50 }}\n\
         [model]\naxis = {{ from = 0.0, to = 0.75, steps = 50 }}\n{RES}"
    ));
    let n = spec.combinations();
    assert_eq!(n, 100 * 90 * 100 * 50 * 50 * 50);
    assert!(n > 1 << 32);
    assert_grid_exact(&g, &spec, (1u64 << 32) - 300, 700, 333);
    assert_grid_exact(&g, &spec, (1u64 << 32) * 17 + 12_345, 400, 333);
    assert_grid_exact(&g, &spec, n - 250, 250, 333);
}

/// Random / Sobol' sampling: list axes give the same listed value, continuous axes the same
/// value to f32 rounding of `lo + (hi − lo)·u` (three roundings: ≤ 2 ULP of max(|lo|, |hi|)),
/// log axes to the error of WGSL's `exp(log lo + (log hi − log lo)·u)`: y = the exponent has
/// |y| ≤ 14 here and an absolute error ≤ (3 roundings + log's 3 ULP)·|y|·2⁻²⁴ ≈ 5·10⁻⁶, which
/// exp turns into that relative error, plus exp's own ≤ 3 + 2|y| = 31 ULP ≈ 2·10⁻⁶: we allow
/// 2⁻¹⁶ ≈ 1.5·10⁻⁵ relative (observed on lavapipe: 1.3·10⁻⁶). The spec's unit hash and Sobol'
/// bits are exact in f32, so u itself agrees exactly.
fn assert_sampled(g: &Gpu, spec: &Spec, start: u64, n: u64, chunk: u64) {
    let w = row_width(spec.axes.len());
    let rows = gpu_rows(g, spec, start, n, chunk);
    let (mut worst_lin, mut worst_log) = (0.0f64, 0.0f64);
    for (k, r) in rows.chunks_exact(w).enumerate() {
        let i = start + k as u64;
        let p = spec.params(i);
        for (j, a) in spec.axes.iter().enumerate() {
            let cpu = p[a.slot];
            let gpu = r[j] as f64;
            if !a.continuous {
                assert_eq!(gpu, cpu as f32 as f64, "{i}: list axis {}", a.name());
                continue;
            }
            let (lo, hi) = (a.values[0], *a.values.last().unwrap());
            let tol = if a.log {
                cpu.abs() * 2f64.powi(-16)
            } else {
                2.0 * 2f64.powi(-23) * lo.abs().max(hi.abs())
            };
            if a.log {
                worst_log = worst_log.max((gpu - cpu).abs() / cpu.abs());
            } else {
                worst_lin =
                    worst_lin.max((gpu - cpu).abs() / (2f64.powi(-23) * lo.abs().max(hi.abs())));
            }
            assert!(
                (gpu - cpu).abs() <= tol,
                "combination {i}, axis {}: GPU {gpu} vs CPU {cpu} (tolerance {tol:e})",
                a.name()
            );
            assert!(
                gpu >= lo.min(hi) && gpu <= lo.max(hi),
                "{i}: {} in range",
                a.name()
            );
        }
    }
    eprintln!(
        "rows {start}..{}: worst linear axis {worst_lin:.2} ULP of max(|lo|, |hi|), log axis {worst_log:.2e} relative",
        start + n
    );
}

fn sampled_spec(mode: &str, count: u64, seed: u64) -> Spec {
    common::spec(&format!(
        "[wing]\npreset = \"robofly\"\n[kinematics]\nfamily = [\"berman-wang\", \"sane-dickinson\"]\n\
         stroke_amplitude_deg = {{ from = 60, to = 180, steps = 25 }}\n\
         alpha_mid_deg = {{ from = 10, to = 80, steps = 29 }}\n\
         rotation_phase = {{ from = -0.25, to = 0.25, steps = 21 }}\n\
         stroke_shape_k = [0.01, 0.5, 0.9]\n\
         frequency_hz = {{ from = 0.05, to = 50.0, steps = 4, spacing = \"log\" }}\n\
         [fluid]\nkinematic_viscosity_m2_s = {{ from = 1e-6, to = 1e-3, steps = 3, spacing = \"log\" }}\n\
         [model]\naxis = {{ from = 0.0, to = 0.75, steps = 10 }}\n\
         translational = [\"dickinson1999\", \"whitney-wood2010\", \"wang2004\"]\n\
         [sampling]\nmode = \"{mode}\"\ncount = {count}\nseed = {seed}\n{RES}"
    ))
}

#[test]
fn random_sampling_matches_cpu() {
    let Some(g) = common::gpu("random_sampling_matches_cpu") else {
        return;
    };
    let spec = sampled_spec("random", 5_000_000_000, 0xDEAD_BEEF_1234);
    assert!(spec.axes.iter().any(|a| a.log), "a log axis is sampled");
    assert_sampled(&g, &spec, 0, 2000, 777);
    // The counter's high word: a chunk straddling 2³², and one beyond it.
    assert_sampled(&g, &spec, (1u64 << 32) - 200, 500, 777);
    assert_sampled(&g, &spec, 4_999_999_000, 1000, 777);
}

#[test]
fn sobol_sampling_matches_cpu() {
    let Some(g) = common::gpu("sobol_sampling_matches_cpu") else {
        return;
    };
    for seed in [0, 42] {
        let spec = sampled_spec("sobol", 10_000, seed);
        assert_sampled(&g, &spec, 0, 10_000, 4093);
    }
}

/// A list axis of 6 values under Sobol' seed 33736299: point 0 of dimension 0 is
/// u = 13981013 / 2²⁴, for which u·6 = 4.99999988 (CPU, exact: value 4) rounds to 5.0 in f32.
/// The kernel must pick the listed value by integer arithmetic, floor(k·n / 2²⁴), as the CPU
/// effectively does, not by f32(u)·f32(n) (a 1-in-2²⁴ disagreement per draw, found by
/// enumerating every k for n ≤ 12).
#[test]
fn sampled_list_index_is_exact() {
    let Some(g) = common::gpu("sampled_list_index_is_exact") else {
        return;
    };
    let seed = 33_736_299u64;
    let k = flapsweep::sampling::sobol::shift(seed, 0) >> 8;
    let u = k as f32 / 16_777_216.0;
    assert_ne!(
        (u * 6.0) as u32,
        ((k as u64 * 6) >> 24) as u32,
        "the seed gives the draw where f32 rounding crosses an index"
    );
    let spec = common::spec(&format!(
        "[wing]\npreset = \"robofly\"\n[kinematics]\nfamily = \"berman-wang\"\n\
         alpha_mid_deg = [10, 20, 30, 40, 50, 60]\nrotation_phase = {{ from = -0.2, to = 0.2, steps = 3 }}\n\
         [sampling]\nmode = \"sobol\"\ncount = 8\nseed = {seed}\n{RES}"
    ));
    assert_eq!(
        spec.params(0)[flapsweep::core::params::Slot::AlphaMid],
        50.0
    );
    assert_sampled(&g, &spec, 0, 8, 8);
}

/// Hardening: an empty chunk is no rows (not a wgpu panic on mapping an empty buffer); Sobol'
/// over more axes than it has direction numbers is refused by name, not read out of bounds.
#[test]
fn empty_chunks_and_too_many_sobol_axes() {
    let Some(g) = common::gpu("empty_chunks_and_too_many_sobol_axes") else {
        return;
    };
    let spec = hover_small();
    let prep = g.prepare(&spec).unwrap();
    assert!(g.run_chunk(&spec, &prep, 5, 0).unwrap().is_empty());
    assert!(g.run_params(&spec, &prep, &[]).unwrap().is_empty());
    assert!(g.run_points(&spec, &prep, &[]).unwrap().is_empty());
    // Points of 6 axes take 6 values a row: 7 is refused by name, not read out of bounds.
    let err = g
        .run_points(&spec, &prep, &[1.0; 7])
        .unwrap_err()
        .to_string();
    assert!(err.contains("6 values a row") && err.contains("7"), "{err}");
    let keys = [
        "stroke_amplitude_deg",
        "alpha_mid_deg",
        "rotation_phase",
        "stroke_shape_k",
        "rotation_shape_c_eta",
        "frequency_hz",
        "stroke_offset_deg",
        "deviation_amplitude_deg",
        "deviation_phase_deg",
        "deviation_offset_deg",
        "body_roll_rate_deg_s",
        "body_pitch_rate_deg_s",
        "body_yaw_rate_deg_s",
        "body_velocity_x_m_s",
        "body_velocity_y_m_s",
        "body_velocity_z_m_s",
        "body_angle_deg",
    ];
    let mut text =
        String::from("[wing]\npreset = \"robofly\"\n[kinematics]\nfamily = \"berman-wang\"\n");
    for (i, k) in keys.iter().enumerate() {
        let (lo, hi) = if *k == "frequency_hz" {
            (0.1, 0.2)
        } else if *k == "stroke_shape_k" {
            (0.1, 0.5)
        } else if *k == "rotation_phase" {
            (-0.1, 0.1)
        } else {
            (1.0, 2.0 + i as f64)
        };
        text += &format!("{k} = {{ from = {lo}, to = {hi}, steps = 2 }}\n");
    }
    text += &format!("[sampling]\nmode = \"sobol\"\ncount = 10\n{RES}");
    // The spec itself refuses them (before any backend), naming the key and the limit.
    let err = flapsweep::spec::Spec::parse(&text, "t.toml", std::path::Path::new("."))
        .expect_err("17 Sobol' axes are refused")
        .to_string();
    assert!(err.contains("sampling.mode") && err.contains("16"), "{err}");
}

/// A chunk is split into dispatches of bounded work (`Gpu::max_work_per_dispatch`, so that no
/// single wait on the device nears its timeout), double-buffered (each dispatch is submitted
/// before the previous one is read back): the rows do not depend on the split, bit for bit,
/// for grid chunks, explicit parameter vectors and explicit points.
#[test]
fn split_dispatches_give_the_same_rows() {
    let Some(mut g) = common::gpu("split_dispatches_give_the_same_rows") else {
        return;
    };
    let spec = hover_small();
    let prep = g.prepare(&spec).unwrap();
    let whole = g.run_chunk(&spec, &prep, 12_345, 1000).unwrap();
    let params: Vec<_> = (0..300u64)
        .map(|i| spec.params(i * 4567).cast::<f32>())
        .collect();
    let whole_p = g.run_params(&spec, &prep, &params).unwrap();
    let points: Vec<f32> = params
        .iter()
        .flat_map(|p| spec.axes.iter().map(|a| p[a.slot]))
        .collect();
    let whole_u = g.run_points(&spec, &prep, &points).unwrap();
    // 64 rows per dispatch: 4 samples × 2 elements × 2 wings = 16 evaluations a row.
    g.max_work_per_dispatch = 64 * 16;
    let split = g.run_chunk(&spec, &prep, 12_345, 1000).unwrap();
    let split_p = g.run_params(&spec, &prep, &params).unwrap();
    let split_u = g.run_points(&spec, &prep, &points).unwrap();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(whole.len(), 1000 * row_width(spec.axes.len()));
    assert_eq!(bits(&whole), bits(&split));
    assert_eq!(whole_p.len(), 300 * row_width(spec.axes.len()));
    assert_eq!(bits(&whole_p), bits(&split_p));
    assert_eq!(bits(&whole_u), bits(&split_u));
    assert_eq!(
        bits(&whole_u),
        bits(&whole_p),
        "points are the whole vectors' rows"
    );
    assert!(split
        .iter()
        .skip(row_width(6) - 1)
        .step_by(row_width(6))
        .all(|v| *v == 1.0));
}

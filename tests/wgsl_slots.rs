//! The kernel is assembled from Rust (`backend::gpu::wgsl`): the generated constants carry the
//! Rust values (read back from the module naga builds, not from the text), the assembled module
//! validates, its structs have the layout of their Rust twins, nothing in `shaders/` declares a
//! generated constant by hand, every constant is used, and every `shaders/` file and every
//! kinematics family is part of the kernel.

use flapsweep::backend::gpu::wgsl::{self, FOURIER_STRIDE, SOBOL_OFFSET};
use flapsweep::backend::gpu::{
    self, AxisGpu, ElementGpu, SweepUniforms, MAX_AXES, POSE_FLOATS, SHADER,
};
use flapsweep::core::kinematics::{Fourier, MAX_FOURIER_TERMS};
use flapsweep::core::model::{CH10_CENTRE_OF_PRESSURE, QUANTITIES, SD02_TABLE1};
use flapsweep::core::params::{
    Choice, Family, RotationRate, Rotational, Slot, Torque, Translational, N_SLOTS,
};
use flapsweep::sampling::sobol;
use std::collections::BTreeMap;
use wgpu::naga;

fn module() -> naga::Module {
    naga::front::wgsl::parse_str(&SHADER).unwrap_or_else(|e| {
        panic!(
            "the assembled kernel does not parse:\n{}",
            e.emit_to_string(&SHADER)
        )
    })
}

/// A constant's value as naga evaluated it: scalars, or the flattened components.
#[derive(Debug, PartialEq)]
enum Value {
    U32(u32),
    F32(Vec<f32>),
}

fn flatten(m: &naga::Module, e: naga::Handle<naga::Expression>, out: &mut Vec<f32>) {
    match &m.global_expressions[e] {
        naga::Expression::Literal(naga::Literal::F32(v)) => out.push(*v),
        naga::Expression::Compose { components, .. } => {
            for &c in components {
                flatten(m, c, out);
            }
        }
        other => panic!("unexpected constant expression {other:?}"),
    }
}

fn constants(m: &naga::Module) -> BTreeMap<String, Value> {
    let mut out = BTreeMap::new();
    for (_, c) in m.constants.iter() {
        let name = c.name.clone().expect("named constant");
        let v = match &m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => Value::U32(*v),
            _ => {
                let mut f = Vec::new();
                flatten(m, c.init, &mut f);
                Value::F32(f)
            }
        };
        out.insert(name, v);
    }
    out
}

#[test]
fn the_assembled_kernel_validates() {
    let m = module();
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&m)
    .unwrap_or_else(|e| {
        panic!(
            "the kernel does not validate:\n{}",
            e.emit_to_string(&SHADER)
        )
    });
    for entry in ["sweep_main", "pose_main"] {
        assert!(m.entry_points.iter().any(|e| e.name == entry), "{entry}");
    }
}

#[test]
fn generated_constants_carry_the_rust_values() {
    let c = constants(&module());
    let u = |name: &str| match c.get(name) {
        Some(Value::U32(v)) => *v as usize,
        other => panic!("{name}: {other:?}"),
    };
    let f = |name: &str| match c.get(name) {
        Some(Value::F32(v)) => v.clone(),
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(u("N_SLOTS"), N_SLOTS);
    for &s in Slot::ALL {
        assert_eq!(u(&wgsl::slot_const(s)), s as usize, "{s:?}");
    }
    assert_eq!(wgsl::slot_const(Slot::VoltagePP), "S_VOLTAGE_P_P");
    fn ids<C: Choice>(u: &dyn Fn(&str) -> usize, used: &[C]) {
        for &x in used {
            assert_eq!(u(&wgsl::choice_const(x)), x.index(), "{x:?}");
        }
    }
    ids(&u, Family::ALL);
    ids(&u, Translational::ALL);
    ids(&u, Rotational::ALL);
    ids(&u, &[Torque::CentreOfPressure]);
    ids(&u, &[RotationRate::Spanwise]);
    assert_eq!(wgsl::choice_const(Family::BermanWang), "FAMILY_BERMAN_WANG");
    // The decoding modes the kernel names (`SAMPLING_SOBOL` is its `else`).
    for m in [
        gpu::SamplingMode::Grid,
        gpu::SamplingMode::Random,
        gpu::SamplingMode::Params,
        gpu::SamplingMode::Points,
    ] {
        assert_eq!(u(&wgsl::sampling_const(m)), m as usize, "{m:?}");
    }
    assert_eq!(
        wgsl::sampling_const(gpu::SamplingMode::Points),
        "SAMPLING_POINTS"
    );
    for (i, m) in gpu::SamplingMode::ALL.iter().enumerate() {
        assert_eq!(
            *m as usize, i,
            "SamplingMode::ALL lists every mode in order"
        );
    }
    assert_eq!(u("N_QUANTITIES"), QUANTITIES.len());
    for (i, q) in QUANTITIES.iter().enumerate() {
        assert_eq!(u(&q.wgsl_const()), i, "{}", q.name);
    }
    assert_eq!(QUANTITIES[0].wgsl_const(), "Q_LIFT_MEAN");
    assert_eq!(u("MAX_FOURIER_TERMS"), MAX_FOURIER_TERMS);
    assert_eq!(u("FOURIER_STRIDE"), FOURIER_STRIDE);
    assert_eq!(u("SOBOL_OFFSET"), SOBOL_OFFSET);
    assert_eq!(u("SOBOL_BITS"), sobol::BITS);
    assert_eq!(u("MAX_AXES"), MAX_AXES);
    assert_eq!(u("DYNAMIC"), gpu::Options::DYNAMIC as usize);
    assert_eq!(u("SD02_TABLE1_ROWS"), SD02_TABLE1.len());
    let table: Vec<f32> = SD02_TABLE1.iter().flatten().map(|&x| x as f32).collect();
    assert_eq!(f("SD02_TABLE1"), table, "bit for bit");
    // CH10_CENTRE_OF_PRESSURE is one of model::COEFFICIENTS, declared as an abstract constant
    // (naga folds those into their uses): see the_kernel_takes_every_model_coefficient_from_rust.
    assert!(wgsl::constants_block(&SHADER).contains(&format!(
        "const CH10_CENTRE_OF_PRESSURE = {CH10_CENTRE_OF_PRESSURE:?};"
    )));
    let pi = std::f64::consts::PI;
    assert_eq!(f("PI"), [pi as f32]);
    assert_eq!(f("TAU"), [(2.0 * pi) as f32]);
    // real::rad multiplies by the f32 of π/180.
    assert_eq!(f("DEG"), [(pi / 180.0) as f32]);
    // The tables binding: the series of gpu::fourier_flat, then the Sobol' numbers.
    assert_eq!(
        gpu::fourier_flat(&Fourier::zero()).len(),
        3 * FOURIER_STRIDE
    );
    assert_eq!(SOBOL_OFFSET, 3 * FOURIER_STRIDE);
}

/// The uniform and storage structs have the size of their `#[repr(C)]` Rust twins.
#[test]
fn structs_have_the_layout_of_their_rust_twins() {
    let m = module();
    let span = |name: &str| {
        m.types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .map(|(_, t)| match t.inner {
                naga::TypeInner::Struct { span, .. } => span as usize,
                _ => panic!("{name} is not a struct"),
            })
            .unwrap_or_else(|| panic!("no struct {name}"))
    };
    assert_eq!(span("Sweep"), std::mem::size_of::<SweepUniforms>());
    assert_eq!(span("Axis"), std::mem::size_of::<AxisGpu>());
    assert_eq!(span("Element"), std::mem::size_of::<ElementGpu>());
    // The pre-pass stores a Pose as POSE_FLOATS floats: its vec3 members, 3 floats each.
    let pose_members = m
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("Pose"))
        .map(|(_, t)| match &t.inner {
            naga::TypeInner::Struct { members, .. } => members.len(),
            _ => panic!("Pose is not a struct"),
        })
        .expect("struct Pose");
    assert_eq!(3 * pose_members, POSE_FLOATS);
}

/// No `shaders/` file declares a constant the generator provides, and the dispatch switches
/// name their cases instead of numbering them.
#[test]
fn shaders_declare_no_generated_constant() {
    let generated: Vec<String> = wgsl::constants().into_iter().map(|c| c.name).collect();
    for (path, src) in wgsl::sources() {
        for (i, line) in src.lines().enumerate() {
            let code = line.split("//").next().unwrap().trim();
            for kw in ["const ", "override "] {
                if let Some(rest) = code.strip_prefix(kw) {
                    let name = rest.split([':', '=', ' ']).next().unwrap();
                    assert!(
                        !generated.iter().any(|g| g == name),
                        "{path}:{}: `{name}` is generated from Rust, do not declare it",
                        i + 1
                    );
                    for prefix in ["S_", "FAMILY_", "TRANS_", "ROT_", "TORQUE_", "N_"] {
                        assert!(
                            !name.starts_with(prefix),
                            "{path}:{}: `{name}` looks like a slot, option or count: generate it",
                            i + 1
                        );
                    }
                }
            }
            if let Some(sel) = code.strip_prefix("case ") {
                assert!(
                    !sel.starts_with(|c: char| c.is_ascii_digit()),
                    "{path}:{}: `{code}` numbers a case: name it",
                    i + 1
                );
            }
        }
    }
}

/// Every module-scope constant of the assembled kernel is used, every slot is read, every
/// family is dispatched.
#[test]
fn every_constant_is_used() {
    let m = module();
    let code: String = SHADER
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    let words: Vec<&str> = code
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .collect();
    let names = m
        .constants
        .iter()
        .filter_map(|(_, c)| c.name.clone())
        .chain(m.overrides.iter().filter_map(|(_, o)| o.name.clone()));
    for name in names {
        let n = words.iter().filter(|w| **w == name).count();
        assert!(n >= 2, "`{name}` is declared but never used");
    }
    let hand_written: String = wgsl::sources().iter().map(|(_, s)| *s).collect();
    let used = wgsl::identifiers(&hand_written);
    for &s in Slot::ALL {
        assert!(
            used.contains(wgsl::slot_const(s).as_str()),
            "the kernel never reads {s:?}"
        );
    }
    let (_, dispatch) = &wgsl::sources()[1];
    for &f in Family::ALL {
        let id = wgsl::choice_const(f);
        assert!(
            dispatch.contains(&format!("case {id}")),
            "shaders/kinematics/mod.wgsl: `angles` has no `case {id}`"
        );
    }
}

/// The assembler takes every `.wgsl` file of `shaders/`, the families' in [`Family::ALL`]
/// order, and each family file holds its `family_<file>`.
#[test]
fn every_shader_file_is_assembled() {
    let sources = wgsl::sources();
    let paths: Vec<&str> = sources.iter().map(|(p, _)| p.as_str()).collect();
    let root = env!("CARGO_MANIFEST_DIR");
    let mut on_disk = Vec::new();
    for dir in ["shaders", "shaders/kinematics"] {
        for e in std::fs::read_dir(format!("{root}/{dir}")).unwrap() {
            let name = e.unwrap().file_name().into_string().unwrap();
            if name.ends_with(".wgsl") {
                on_disk.push(format!("{dir}/{name}"));
            }
        }
    }
    on_disk.sort();
    let mut listed: Vec<String> = paths.iter().map(|p| p.to_string()).collect();
    listed.sort();
    assert_eq!(listed, on_disk, "every shaders/ file is assembled, once");
    for (i, &f) in Family::ALL.iter().enumerate() {
        let (path, text) = gpu::shaders::family_file(f);
        assert_eq!(sources[2 + i].0, path);
        let stem = path
            .strip_prefix("shaders/kinematics/")
            .and_then(|p| p.strip_suffix(".wgsl"))
            .unwrap();
        assert!(
            text.contains(&format!("fn family_{stem}(")),
            "{path} defines family_{stem}"
        );
    }
    assert_eq!(paths.first(), Some(&"shaders/common.wgsl"));
    assert_eq!(paths.last(), Some(&"shaders/model.wgsl"));
}

#[test]
fn the_row_is_axes_quantities_valid() {
    // The row the kernel writes: the axes, the quantities, `valid`.
    assert_eq!(flapsweep::backend::row_width(3), 3 + QUANTITIES.len() + 1);
}

/// `evaluate` in the assembled kernel assigns every quantity exactly once, by its `Q_` name
/// (`q[Q_LIFT_MEAN] = …`), so a column of the table the kernel misses fails here by name.
#[test]
fn the_kernel_assigns_every_quantity_once() {
    let code: String = SHADER
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    let start = code
        .find("fn evaluate(")
        .expect("the kernel has fn evaluate");
    let body = &code[start..start + code[start..].find("\n}").expect("evaluate ends")];
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let wrong: Vec<String> = QUANTITIES
        .iter()
        .filter_map(|q| {
            let name = q.wgsl_const();
            let n = body
                .match_indices(&name)
                .filter(|&(i, _)| {
                    let after = body[i + name.len()..].trim_start();
                    !body[..i].ends_with(is_ident)
                        && after
                            .strip_prefix(']')
                            .map(str::trim_start)
                            .is_some_and(|r| r.starts_with('=') && !r.starts_with("=="))
                })
                .count();
            (n != 1).then(|| format!("{} (`{name}`) {n} times", q.name))
        })
        .collect();
    assert!(
        wrong.is_empty(),
        "shaders/model.wgsl: `evaluate` assigns each quantity once, not {}",
        wrong.join(", ")
    );
}

/// The kernel takes every force-model coefficient from Rust (`model::COEFFICIENTS`): each one is
/// named by the hand-written kernel and so declared by the generated block, and no hand-written
/// file declares it itself.
#[test]
fn the_kernel_takes_every_model_coefficient_from_rust() {
    let hand_written: String = wgsl::sources().iter().map(|(_, s)| *s).collect();
    let block = wgsl::constants_block(&hand_written);
    for &(name, value) in flapsweep::core::model::COEFFICIENTS {
        assert!(
            block.contains(&format!("const {name} = {value:?};")),
            "the generated block declares {name} = {value:?} (is it used by the kernel?)"
        );
        assert!(
            !hand_written.contains(&format!("const {name}")),
            "a shaders/ file declares {name} by hand"
        );
    }
}

//! The table as C for a flight controller: `NAME.h` and `NAME.c` with the kept axes, the table
//! of the chosen quantities (f32, f16 or scaled i16) and
//! `int NAME_eval(const float x[D], float out[Q], float jacobian[Q][D])`, the lookup of
//! [`ForceMap::interpolate`](crate::table::ForceMap::interpolate) with its derivative.
//!
//! The lookup, as `table query --clamp` does it: on each axis the cell is the last node ≤ x
//! (the last cell at the upper end), t = (c(x) − c_i)/(c_{i+1} − c_i) with c = ln x on log
//! axes and c = x otherwise, and the value is the multilinear blend of the cell's 2^D corners.
//! The C reduces the corners one axis at a time (v = a + t·(b − a)), carrying ∂/∂t_j of the
//! axes already reduced, so the Jacobian is exact for the interpolant:
//! ∂out/∂x_k = ∂out/∂t_k · dt_k/dx_k, dt_k/dx_k = 1/((c_{i+1} − c_i)·x) on a log axis. A value
//! outside [lo, hi] (or NaN) is clamped to the nearest end, its column of the Jacobian is 0,
//! and bit k of the return value says so (0: inside the box).
//!
//! Each emitted part has its own function below, in the order the files hold them.

use super::{Error, Provenance, Selection};
use std::fmt::Write;

/// The element type of the C table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// IEEE single precision, as the lookup computes.
    F32,
    /// IEEE half precision (11 significant bits), each quantity divided by a power of two so
    /// that its largest magnitude is about 1 (forces in N are far below half's normal range).
    F16,
    /// 16-bit integers, value = offset + scale · n with n ∈ [−32767, 32767] per quantity.
    I16,
}

impl Dtype {
    pub const NAMES: [&'static str; 3] = ["f32", "f16", "i16"];

    pub fn parse(s: &str) -> Option<Dtype> {
        match s {
            "f32" => Some(Dtype::F32),
            "f16" => Some(Dtype::F16),
            "i16" => Some(Dtype::I16),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Dtype::F32 => "f32",
            Dtype::F16 => "f16",
            Dtype::I16 => "i16",
        }
    }

    /// The C element type.
    fn c_type(self) -> &'static str {
        match self {
            Dtype::F32 => "float",
            Dtype::F16 => "uint16_t",
            Dtype::I16 => "int16_t",
        }
    }

    fn bytes(self) -> usize {
        match self {
            Dtype::F32 => 4,
            Dtype::F16 | Dtype::I16 => 2,
        }
    }
}

/// The table in its element type, with each quantity's decoding and quantisation error.
#[derive(Clone, Debug)]
pub struct Encoded {
    pub dtype: Dtype,
    /// Nodes × quantities, each element as C writes it.
    pub elements: Vec<String>,
    /// Per quantity: decoded = offset + scale · element (f32: 0 and 1).
    pub scale: Vec<f32>,
    pub offset: Vec<f32>,
    /// Per quantity, at the nodes: the table's value as the C decodes it (in f32).
    pub decoded: Vec<f32>,
    /// Per quantity: max |decoded − value| over the nodes (the value in f64).
    pub error: Vec<f64>,
    /// Per quantity: max |value| over the nodes.
    pub magnitude: Vec<f64>,
}

/// Encodes the selection's node values as `dtype`, measuring the error of each node's decoded
/// value against the f64 value.
pub fn encode(sel: &Selection, dtype: Dtype) -> Encoded {
    let q = sel.quantities.len();
    let n = sel.nodes();
    let column = |j: usize| (0..n).map(move |r| sel.values[r * q + j]);
    let magnitude: Vec<f64> = (0..q)
        .map(|j| column(j).fold(0.0f64, |m, v| m.max(v.abs())))
        .collect();
    let mut scale = vec![1.0f32; q];
    let mut offset = vec![0.0f32; q];
    for j in 0..q {
        match dtype {
            Dtype::F32 => {}
            Dtype::F16 => {
                if magnitude[j] > 0.0 {
                    scale[j] = 2f32.powi(magnitude[j].log2().ceil() as i32);
                }
            }
            Dtype::I16 => {
                let (lo, hi) = column(j).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
                offset[j] = (0.5 * (lo + hi)) as f32;
                if hi > lo {
                    scale[j] = ((hi - lo) / 65534.0) as f32;
                }
            }
        }
    }
    let mut elements = Vec::with_capacity(n * q);
    let mut decoded = Vec::with_capacity(n * q);
    for r in 0..n {
        for j in 0..q {
            let v = sel.values[r * q + j];
            let (text, back) = match dtype {
                Dtype::F32 => (c_float(v as f32), v as f32),
                Dtype::F16 => {
                    let h = half::f16::from_f64(v / f64::from(scale[j]));
                    (format!("0x{:04x}", h.to_bits()), h.to_f32() * scale[j])
                }
                Dtype::I16 => {
                    let raw = ((v - f64::from(offset[j])) / f64::from(scale[j]))
                        .round()
                        .clamp(-32767.0, 32767.0);
                    let raw = raw as i16;
                    (raw.to_string(), offset[j] + scale[j] * f32::from(raw))
                }
            };
            elements.push(text);
            decoded.push(back);
        }
    }
    let error = (0..q)
        .map(|j| {
            (0..n)
                .map(|r| (f64::from(decoded[r * q + j]) - sel.values[r * q + j]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    Encoded {
        dtype,
        elements,
        scale,
        offset,
        decoded,
        error,
        magnitude,
    }
}

/// The generated files.
#[derive(Clone, Debug)]
pub struct Generated {
    /// `NAME.h`.
    pub header: String,
    /// `NAME.c`.
    pub source: String,
    pub encoded: Encoded,
    /// The table's size in bytes (what goes into flash).
    pub table_bytes: usize,
}

/// The C of the selection's table in `dtype`, its identifiers prefixed with `name`.
pub fn generate(
    sel: &Selection,
    dtype: Dtype,
    name: &str,
    prov: &Provenance,
) -> Result<Generated, Error> {
    sel.check_table_axes()?;
    let enc = encode(sel, dtype);
    let table_bytes = enc.elements.len() * dtype.bytes();
    let comment = comment_block(name, sel, &enc, table_bytes, prov);
    let corners = format!(
        "#define {}_CORNERS {}\n",
        macro_prefix(name),
        1usize << sel.axes.len()
    );
    let header = format!("{comment}\n{}", header_file(name, sel, &corners));
    let mut source = format!("{comment}\n#include \"{name}.h\"\n#include <math.h>\n");
    if dtype != Dtype::F32 {
        source.push_str("#include <stdint.h>\n");
    }
    source.push('\n');
    source.push_str(&axis_tables(name, sel));
    source.push_str(&value_table(name, sel, &enc));
    source.push_str(&element_fn(name, dtype));
    source.push_str(&locate_fn(name));
    source.push_str(&eval_fn(name, dtype));
    Ok(Generated {
        header,
        source,
        encoded: enc,
        table_bytes,
    })
}

/// The comment block at the top of both files: where the table came from, its axes and
/// quantities with units, the quantisation error, the out-of-box rule, and the spec.
fn comment_block(
    name: &str,
    sel: &Selection,
    enc: &Encoded,
    table_bytes: usize,
    prov: &Provenance,
) -> String {
    let mut lines = vec![
        format!(
            "{name}: a force map for a controller, generated by flapsweep {}.",
            env!("CARGO_PKG_VERSION")
        ),
        String::new(),
        format!("Command:  {}", prov.command),
        format!("Map:      {} (computed by the {} backend)", prov.map, prov.backend),
        format!(
            "Lookup:   {name}_eval(x, out, jacobian): multilinear interpolation over {} axes (in ln x on",
            sel.axes.len()
        ),
        "          log axes), as `flapsweep table query --clamp` does it, and the exact derivative".into(),
        "          of that interpolant (jacobian may be NULL). Outside [lo, hi] (or NaN) an x[k] is".into(),
        "          clamped to the nearest end, its Jacobian column is 0, and bit k of the return".into(),
        "          value is set: 0 means inside the box.".into(),
        String::new(),
    ];
    lines.extend(axes_lines(sel));
    lines.push(format!("Fixed:    {}", sel.describe_fixed()));
    lines.push(format!(
        "Table:    {}, {} nodes x {} quantities = {table_bytes} bytes of const data",
        enc.dtype.name(),
        sel.nodes(),
        sel.quantities.len()
    ));
    lines.push("Quantities (out[q]), with the max quantisation error over the nodes:".into());
    for (j, (q, unit)) in sel.quantities.iter().enumerate() {
        lines.push(format!(
            "  {j} {q} [{}]  max error {:.3e} {unit} ({:.2e} of the max |value| {:.4e})",
            unit_or_dash(unit),
            enc.error[j],
            relative(enc.error[j], enc.magnitude[j]),
            enc.magnitude[j]
        ));
    }
    lines.extend(spec_lines(&prov.spec));
    comment(&lines)
}

/// The kept axes as comment lines.
pub(super) fn axes_lines(sel: &Selection) -> Vec<String> {
    let mut lines = vec!["Axes (x[k], in this order):".to_string()];
    for (k, a) in sel.axes.iter().enumerate() {
        lines.push(format!(
            "  {k} {} [{}]  {} ... {}, {} nodes, {}",
            a.name,
            unit_or_dash(&a.unit),
            a.lo(),
            a.hi(),
            a.values.len(),
            if a.log {
                "log (interpolated in ln x)"
            } else {
                "linear"
            }
        ));
    }
    lines
}

/// The spec's text as comment lines.
pub(super) fn spec_lines(spec: &str) -> Vec<String> {
    let mut lines = vec![String::new(), "Spec:".to_string()];
    lines.extend(spec.lines().map(|l| format!("  {l}")));
    lines
}

pub(super) fn unit_or_dash(u: &str) -> &str {
    if u.is_empty() {
        "-"
    } else {
        u
    }
}

/// `err` as a fraction of `magnitude` (0 when the quantity is 0 everywhere).
pub fn relative(err: f64, magnitude: f64) -> f64 {
    if magnitude > 0.0 {
        err / magnitude
    } else {
        0.0
    }
}

/// A C block comment of `lines` (a `*/` inside a line is broken up).
pub(super) fn comment(lines: &[String]) -> String {
    let mut s = String::from("/*\n");
    for l in lines {
        let l = l.replace("*/", "* /");
        if l.is_empty() {
            s.push_str(" *\n");
        } else {
            let _ = writeln!(s, " * {l}");
        }
    }
    s.push_str(" */\n");
    s
}

/// An f32 as a C float literal that reads back to the same float.
pub(super) fn c_float(x: f32) -> String {
    format!("{x:e}f")
}

/// `name` for macros: upper case.
pub(super) fn macro_prefix(name: &str) -> String {
    name.to_ascii_uppercase()
}

/// A name as a C macro suffix (upper case, anything else `_`).
fn macro_suffix(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect()
}

/// The index macros of the axes (`NAME_X_<AXIS>`) and quantities (`NAME_Q_<QUANTITY>`).
pub(super) fn index_macros(name: &str, sel: &Selection) -> String {
    let p = macro_prefix(name);
    let mut s = String::new();
    for (k, a) in sel.axes.iter().enumerate() {
        let _ = writeln!(s, "#define {p}_X_{} {k}", macro_suffix(&a.name));
    }
    for (j, (q, _)) in sel.quantities.iter().enumerate() {
        let _ = writeln!(s, "#define {p}_Q_{} {j}", macro_suffix(q));
    }
    s
}

/// `NAME.h`: the sizes (and the format's own `defines`), the indices and the prototype.
pub(super) fn header_file(name: &str, sel: &Selection, defines: &str) -> String {
    let p = macro_prefix(name);
    format!(
        "#ifndef {p}_H\n#define {p}_H\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n\
         #define {p}_DIMS {d}\n#define {p}_QUANTITIES {q}\n{defines}\n\
         /* Index of each axis in x and of each quantity in out. */\n{idx}\n\
         /* out[q] and (unless jacobian is NULL) jacobian[q][k] = d out[q] / d x[k] at x, in the\n   \
         units of the quantities and axes above. Returns 0 inside the box, else bit k set for\n   \
         each axis k that was clamped. No allocation, no state: safe to call from any context. */\n\
         int {name}_eval(const float x[{p}_DIMS], float out[{p}_QUANTITIES],\n    \
         float jacobian[{p}_QUANTITIES][{p}_DIMS]);\n\n\
         #ifdef __cplusplus\n}}\n#endif\n\n#endif\n",
        d = sel.axes.len(),
        q = sel.quantities.len(),
        idx = index_macros(name, sel),
    )
}

/// Per axis: nodes, stride, the box, log flag, the node coordinates c (ln x on log axes), the
/// cells' 1/(c_{i+1} − c_i) and, for evenly spaced coordinates, 1/step (the cell then comes
/// from floorf; else a bisection); the corners' row offsets.
fn axis_tables(name: &str, sel: &Selection) -> String {
    let p = macro_prefix(name);
    let strides = sel.strides();
    let list = |v: Vec<String>| v.join(", ");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "static const int {name}_size[{p}_DIMS] = {{{}}};",
        list(sel.dims().iter().map(|n| n.to_string()).collect())
    );
    let _ = writeln!(
        s,
        "static const long {name}_stride[{p}_DIMS] = {{{}}};",
        list(strides.iter().map(|n| n.to_string()).collect())
    );
    for (what, f) in [("lo", 0usize), ("hi", 1)] {
        let _ = writeln!(
            s,
            "static const float {name}_{what}[{p}_DIMS] = {{{}}};",
            list(
                sel.axes
                    .iter()
                    .map(|a| c_float(if f == 0 { a.lo() } else { a.hi() } as f32))
                    .collect()
            )
        );
    }
    let _ = writeln!(
        s,
        "static const int {name}_is_log[{p}_DIMS] = {{{}}};",
        list(sel.axes.iter().map(|a| (a.log as u8).to_string()).collect())
    );
    let _ = writeln!(
        s,
        "static const float {name}_inv_step[{p}_DIMS] = {{{}}};",
        list(sel.axes.iter().map(|a| c_float(inverse_step(a))).collect())
    );
    for (k, a) in sel.axes.iter().enumerate() {
        let _ = writeln!(
            s,
            "static const float {name}_nodes_{k}[{}] = {{{}}};",
            a.values.len(),
            list(coords(a).iter().map(|c| c_float(*c as f32)).collect())
        );
    }
    for (k, a) in sel.axes.iter().enumerate() {
        let c = coords(a);
        let _ = writeln!(
            s,
            "static const float {name}_inv_width_{k}[{}] = {{{}}};",
            a.values.len() - 1,
            list(
                c.windows(2)
                    .map(|w| c_float((1.0 / (w[1] - w[0])) as f32))
                    .collect()
            )
        );
    }
    for (what, table) in [("nodes", "nodes"), ("inv_widths", "inv_width")] {
        let _ = writeln!(
            s,
            "static const float *const {name}_{what}[{p}_DIMS] = {{{}}};",
            list(
                (0..sel.axes.len())
                    .map(|k| format!("{name}_{table}_{k}"))
                    .collect()
            )
        );
    }
    // Each corner's row offset from the cell's first corner: bit k of the corner is axis k.
    let corners: Vec<String> = (0..1usize << sel.axes.len())
        .map(|c| {
            (0..sel.axes.len())
                .filter(|k| c >> k & 1 == 1)
                .map(|k| strides[k])
                .sum::<usize>()
                .to_string()
        })
        .collect();
    let _ = writeln!(
        s,
        "static const long {name}_corner[{p}_CORNERS] = {{{}}};\n",
        list(corners)
    );
    s
}

/// The interpolation coordinates of an axis's nodes: ln x on log axes.
pub(super) fn coords(a: &crate::table::MapAxis) -> Vec<f64> {
    a.values
        .iter()
        .map(|&v| if a.log { v.ln() } else { v })
        .collect()
}

/// 1/step of evenly spaced coordinates (to 1e-9 of the span), else 0.
fn inverse_step(a: &crate::table::MapAxis) -> f32 {
    let c = coords(a);
    let n = c.len();
    let step = (c[n - 1] - c[0]) / (n - 1) as f64;
    let even = c
        .iter()
        .enumerate()
        .all(|(i, v)| (v - (c[0] + i as f64 * step)).abs() <= 1e-9 * (c[n - 1] - c[0]));
    if even {
        (1.0 / step) as f32
    } else {
        0.0
    }
}

/// The table: one row per node (C order over the axes), one element per quantity, and the
/// decoding of scaled tables.
fn value_table(name: &str, sel: &Selection, enc: &Encoded) -> String {
    let p = macro_prefix(name);
    let q = sel.quantities.len();
    let mut s = String::new();
    if enc.dtype != Dtype::F32 {
        let list = |v: &[f32]| v.iter().map(|x| c_float(*x)).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            s,
            "/* Decoding: value = offset[q] + scale[q] * element. */\n\
             static const float {name}_scale[{p}_QUANTITIES] = {{{}}};\n\
             static const float {name}_offset[{p}_QUANTITIES] = {{{}}};",
            list(&enc.scale),
            list(&enc.offset)
        );
    }
    let _ = writeln!(
        s,
        "static const {} {name}_table[{}][{p}_QUANTITIES] = {{",
        enc.dtype.c_type(),
        sel.nodes()
    );
    for row in enc.elements.chunks(q) {
        let _ = writeln!(s, "    {{{}}},", row.join(", "));
    }
    s.push_str("};\n\n");
    s
}

/// The table's element as a float (before the decoding's scale and offset, which are linear
/// and so are applied once, after the interpolation).
fn element_fn(name: &str, dtype: Dtype) -> String {
    let body = match dtype {
        Dtype::F32 | Dtype::I16 => format!("    return (float){name}_table[row][q];\n"),
        Dtype::F16 => format!(
            r#"    /* IEEE binary16 to float, exactly (every half is a float). */
    union {{ uint32_t u; float f; }} r;
    uint16_t h = {name}_table[row][q];
    uint32_t sign = (uint32_t)(h & 0x8000u) << 16;
    uint32_t exponent = (uint32_t)(h >> 10) & 0x1fu;
    uint32_t mantissa = (uint32_t)h & 0x3ffu;
    if (exponent == 0) {{
        /* zero or subnormal: mantissa * 2^-24 */
        r.f = (float)mantissa * 5.9604644775390625e-8f;
        r.u |= sign;
    }} else {{
        /* normal (the tables hold no infinity or NaN) */
        r.u = sign | ((exponent + 112u) << 23) | (mantissa << 13);
    }}
    return r.f;
"#
        ),
    };
    format!("static float {name}_element(long row, int q)\n{{\n{body}}}\n\n")
}

/// Where x falls on axis k: as `ForceMap::place` with clamping, in the coordinate c.
fn locate_fn(name: &str) -> String {
    format!(
        r#"/* Where x falls on axis k: the cell i (its lower node), the fraction of the way through it,
   t = (c - c_i) / (c_{{i+1}} - c_i) with c = ln x on log axes, and dt/dx. Returns 1 when x was
   outside [lo, hi] or NaN: it is then clamped to the nearest end and dt/dx is 0. */
static int {name}_locate(int k, float x, long *cell, float *t, float *dtdx)
{{
    const float *c = {name}_nodes[k];
    int n = {name}_size[k];
    int i, outside = 0;
    float u, w;
    if (!(x >= {name}_lo[k])) {{
        x = {name}_lo[k];
        outside = 1;
    }} else if (x > {name}_hi[k]) {{
        x = {name}_hi[k];
        outside = 1;
    }}
    u = {name}_is_log[k] ? logf(x) : x;
    if ({name}_inv_step[k] > 0.0f) {{
        i = (int)floorf((u - c[0]) * {name}_inv_step[k]);
    }} else {{
        int lo = 0, hi = n - 1;
        while (hi - lo > 1) {{
            int mid = (lo + hi) / 2;
            if (c[mid] <= u) {{
                lo = mid;
            }} else {{
                hi = mid;
            }}
        }}
        i = lo;
    }}
    /* The last node <= u, within the cells (the upper end belongs to the last cell). */
    if (i < 0) {{
        i = 0;
    }}
    if (i > n - 2) {{
        i = n - 2;
    }}
    while (i > 0 && u < c[i]) {{
        i--;
    }}
    while (i < n - 2 && u >= c[i + 1]) {{
        i++;
    }}
    w = {name}_inv_widths[k][i];
    *cell = i;
    *t = (u - c[i]) * w;
    if (*t < 0.0f) {{
        *t = 0.0f;
    }}
    if (*t > 1.0f) {{
        *t = 1.0f;
    }}
    if (outside) {{
        *dtdx = 0.0f;
    }} else {{
        *dtdx = {name}_is_log[k] ? w / x : w;
    }}
    return outside;
}}

"#
    )
}

/// `NAME_eval`: locate each axis, gather the cell's corners, reduce them one axis at a time
/// with the partial derivatives, decode.
fn eval_fn(name: &str, dtype: Dtype) -> String {
    let p = macro_prefix(name);
    let (value, slope) = match dtype {
        Dtype::F32 => ("v[0][q]".to_string(), "g[k][0][q]".to_string()),
        Dtype::F16 | Dtype::I16 => (
            format!("{name}_offset[q] + {name}_scale[q] * v[0][q]"),
            format!("{name}_scale[q] * g[k][0][q]"),
        ),
    };
    format!(
        r#"int {name}_eval(const float x[{p}_DIMS], float out[{p}_QUANTITIES],
    float jacobian[{p}_QUANTITIES][{p}_DIMS])
{{
    /* v: the corners' values, reduced in place one axis at a time (corner bit k = axis k);
       g[j]: d v / d t_j of the axes j already reduced. */
    float v[{p}_CORNERS][{p}_QUANTITIES];
    float g[{p}_DIMS][{p}_CORNERS / 2][{p}_QUANTITIES];
    float t[{p}_DIMS], dtdx[{p}_DIMS];
    long base = 0;
    int k, j, q, c, m, n = {p}_CORNERS, status = 0;
    for (k = 0; k < {p}_DIMS; k++) {{
        long cell;
        if ({name}_locate(k, x[k], &cell, &t[k], &dtdx[k])) {{
            status |= 1 << k;
        }}
        base += cell * {name}_stride[k];
    }}
    for (c = 0; c < {p}_CORNERS; c++) {{
        for (q = 0; q < {p}_QUANTITIES; q++) {{
            v[c][q] = {name}_element(base + {name}_corner[c], q);
        }}
    }}
    for (k = 0; k < {p}_DIMS; k++) {{
        n /= 2;
        for (m = 0; m < n; m++) {{
            for (q = 0; q < {p}_QUANTITIES; q++) {{
                float a = v[2 * m][q], b = v[2 * m + 1][q];
                v[m][q] = a + t[k] * (b - a);
                if (!jacobian) {{
                    continue;
                }}
                for (j = 0; j < k; j++) {{
                    float ga = g[j][2 * m][q], gb = g[j][2 * m + 1][q];
                    g[j][m][q] = ga + t[k] * (gb - ga);
                }}
                g[k][m][q] = b - a;
            }}
        }}
    }}
    for (q = 0; q < {p}_QUANTITIES; q++) {{
        out[q] = {value};
    }}
    if (jacobian) {{
        for (q = 0; q < {p}_QUANTITIES; q++) {{
            for (k = 0; k < {p}_DIMS; k++) {{
                jacobian[q][k] = {slope} * dtdx[k];
            }}
        }}
    }}
    return status;
}}
"#
    )
}

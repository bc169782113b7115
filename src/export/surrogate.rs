//! A smooth surrogate of a map for a controller: per quantity, the least-squares polynomial of
//! total degree ≤ N in the scaled axes, fitted to the map's nodes, written as C (coefficients,
//! evaluation and analytic Jacobian) and as JSON.
//!
//! Each kept axis is scaled to s ∈ [−1, 1]: s = (c − mid)·inv_half, c = ln x on log axes (as
//! the map interpolates them) and c = x otherwise, mid and inv_half from the axis's ends. The
//! basis is every monomial Π s_k^e_k with Σ e_k ≤ N (C(N + D, D) terms, graded lexicographic
//! order); the fit is the SVD least-squares solution in f64, its coefficients stored as f32.
//! A tensor grid supports degree N exactly when every axis has at least N + 1 nodes (a
//! polynomial that vanishes on n nodes of an axis has degree ≥ n along it).
//!
//! The errors reported are those of the evaluation the C makes ([`Surrogate::eval`] is its
//! twin, operation for operation, in f32): at the nodes against the map, and at the held-out
//! cell centres against the model itself ([`super::model_values`]).

use super::c::{axes_lines, c_float, comment, header_file, macro_prefix, relative, spec_lines};
use super::{Error, HeldOut, Provenance, Selection, Source};
use nalgebra::DMatrix;
use std::fmt::Write;

/// The highest degree offered (beyond it monomials on [−1, 1] are too ill-conditioned for f32).
pub const MAX_DEGREE: usize = 8;

/// The most held-out cell centres evaluated (every n-th cell beyond).
pub const MAX_HELD_OUT: usize = 4096;

/// Rms and max of |surrogate − truth| for one quantity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors {
    pub rms: f64,
    pub max: f64,
}

impl Errors {
    fn of(diffs: impl Iterator<Item = f64>) -> Errors {
        let (mut n, mut sq, mut max) = (0usize, 0.0f64, 0.0f64);
        for d in diffs {
            n += 1;
            sq += d * d;
            max = max.max(d.abs());
        }
        Errors {
            rms: (sq / n.max(1) as f64).sqrt(),
            max,
        }
    }
}

/// A fitted surrogate.
#[derive(Clone, Debug)]
pub struct Surrogate {
    pub degree: usize,
    /// Per term, the exponent of each axis.
    pub exponents: Vec<Vec<u8>>,
    /// Per quantity, one coefficient per term.
    pub coefficients: Vec<Vec<f32>>,
    /// Per axis: the box (in x) and the scaling s = (c − mid)·inv_half.
    pub lo: Vec<f32>,
    pub hi: Vec<f32>,
    pub log: Vec<bool>,
    pub mid: Vec<f32>,
    pub inv_half: Vec<f32>,
    /// Per quantity, at the nodes and at the held-out points.
    pub node_errors: Vec<Errors>,
    pub held_out_errors: Vec<Errors>,
    pub held_out: HeldOut,
    pub held_out_points: usize,
    /// Per quantity, max |value| over the nodes.
    pub magnitude: Vec<f64>,
}

/// The exponents of every monomial of total degree ≤ `degree` in `dims` variables, by degree,
/// then lexicographically (the first axis's exponent highest first).
pub fn exponents(dims: usize, degree: usize) -> Vec<Vec<u8>> {
    fn fill(k: usize, left: usize, cur: &mut Vec<u8>, out: &mut Vec<Vec<u8>>) {
        if k + 1 == cur.len() {
            cur[k] = left as u8;
            out.push(cur.clone());
            return;
        }
        for e in (0..=left).rev() {
            cur[k] = e as u8;
            fill(k + 1, left - e, cur, out);
        }
    }
    let mut out = vec![];
    for total in 0..=degree {
        fill(0, total, &mut vec![0; dims], &mut out);
    }
    out
}

/// Checks that the selection's nodes support `degree`.
pub fn check_degree(sel: &Selection, degree: usize) -> Result<(), Error> {
    if degree == 0 || degree > MAX_DEGREE {
        return Err(Error::Invalid(format!(
            "--degree {degree}: allowed are 1 … {MAX_DEGREE}"
        )));
    }
    let most = sel.dims().iter().min().unwrap() - 1;
    if let Some(a) = sel.axes.iter().find(|a| a.values.len() < degree + 1) {
        return Err(Error::Invalid(format!(
            "--degree {degree}: the axis {} supports a degree of at most {} along it (degree N needs N + 1 nodes on every kept axis); these nodes support --degree ≤ {most}",
            a.describe(),
            a.values.len() - 1
        )));
    }
    Ok(())
}

impl Surrogate {
    /// Fits the selection's quantities by least squares at its nodes, and measures the errors
    /// at the nodes and at the held-out cell centres (the model's values from `source`).
    pub fn fit(source: &Source, sel: &Selection, degree: usize) -> Result<Surrogate, Error> {
        check_degree(sel, degree)?;
        let d = sel.axes.len();
        let q = sel.quantities.len();
        let exps = exponents(d, degree);
        let (mut mid, mut inv_half) = (vec![0.0; d], vec![0.0; d]);
        for (k, a) in sel.axes.iter().enumerate() {
            let c = super::c::coords(a);
            let (c0, c1) = (c[0], *c.last().unwrap());
            mid[k] = 0.5 * (c0 + c1);
            inv_half[k] = 2.0 / (c1 - c0);
        }
        let n = sel.nodes();
        let design = DMatrix::from_fn(n, exps.len(), |r, t| {
            let x = sel.node_point(r);
            (0..d)
                .map(|k| {
                    let c = if sel.axes[k].log { x[k].ln() } else { x[k] };
                    ((c - mid[k]) * inv_half[k]).powi(i32::from(exps[t][k]))
                })
                .product::<f64>()
        });
        let values = DMatrix::from_fn(n, q, |r, j| sel.values[r * q + j]);
        let svd = design.svd(true, true);
        let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
        if smin.is_nan() || smin <= 1e-10 * smax {
            return Err(Error::Invalid(format!(
                "--degree {degree}: the least-squares problem is singular at these nodes (condition {:.1e}); use a lower degree",
                smax / smin
            )));
        }
        let solution = svd
            .solve(&values, 0.0)
            .map_err(|e| Error::Invalid(format!("--degree {degree}: the fit failed: {e}")))?;
        let coefficients = (0..q)
            .map(|j| (0..exps.len()).map(|t| solution[(t, j)] as f32).collect())
            .collect();
        let magnitude = (0..q)
            .map(|j| (0..n).fold(0.0f64, |m, r| m.max(sel.values[r * q + j].abs())))
            .collect();
        let mut s = Surrogate {
            degree,
            exponents: exps,
            coefficients,
            lo: sel.axes.iter().map(|a| a.lo() as f32).collect(),
            hi: sel.axes.iter().map(|a| a.hi() as f32).collect(),
            log: sel.axes.iter().map(|a| a.log).collect(),
            mid: mid.iter().map(|v| *v as f32).collect(),
            inv_half: inv_half.iter().map(|v| *v as f32).collect(),
            node_errors: vec![],
            held_out_errors: vec![],
            held_out: HeldOut::Model,
            held_out_points: 0,
            magnitude,
        };
        let nodes: Vec<Vec<f64>> = (0..n).map(|r| sel.node_point(r)).collect();
        s.node_errors = s.errors(&nodes, &sel.values);
        let centres = sel.cell_centres(MAX_HELD_OUT);
        let (truth, how) = super::model_values(source, sel, &centres)?;
        s.held_out_errors = s.errors(&centres, &truth);
        s.held_out = how;
        s.held_out_points = centres.len();
        Ok(s)
    }

    /// Per quantity, the errors of [`Surrogate::eval`] at `points` (f32 inputs, as a
    /// controller passes them) against `truth` (points × quantities).
    pub fn errors(&self, points: &[Vec<f64>], truth: &[f64]) -> Vec<Errors> {
        let q = self.coefficients.len();
        let got: Vec<f32> = points
            .iter()
            .flat_map(|p| {
                let x: Vec<f32> = p.iter().map(|v| *v as f32).collect();
                let mut out = vec![0.0; q];
                self.eval(&x, &mut out, None);
                out
            })
            .collect();
        (0..q)
            .map(|j| {
                Errors::of((0..points.len()).map(|i| f64::from(got[i * q + j]) - truth[i * q + j]))
            })
            .collect()
    }

    /// The C's evaluation, operation for operation in f32: `out` (and the Jacobian, row-major
    /// quantities × axes); returns the clamped axes' bits.
    pub fn eval(&self, x: &[f32], out: &mut [f32], mut jacobian: Option<&mut [f32]>) -> u32 {
        let d = self.lo.len();
        let mut status = 0;
        let mut p = vec![vec![1.0f32; self.degree + 1]; d];
        let mut dsdx = vec![0.0f32; d];
        for k in 0..d {
            let (mut xk, mut outside) = (x[k], false);
            // Below lo, or NaN: the lower end (as the C's `!(x >= lo)`).
            if xk.is_nan() || xk < self.lo[k] {
                xk = self.lo[k];
                outside = true;
            } else if xk > self.hi[k] {
                xk = self.hi[k];
                outside = true;
            }
            let c = if self.log[k] { xk.ln() } else { xk };
            let s = (c - self.mid[k]) * self.inv_half[k];
            if outside {
                status |= 1 << k;
            } else {
                dsdx[k] = if self.log[k] {
                    self.inv_half[k] / xk
                } else {
                    self.inv_half[k]
                };
            }
            for e in 1..=self.degree {
                p[k][e] = p[k][e - 1] * s;
            }
        }
        out.iter_mut().for_each(|o| *o = 0.0);
        if let Some(j) = jacobian.as_deref_mut() {
            j.iter_mut().for_each(|v| *v = 0.0);
        }
        for (i, ex) in self.exponents.iter().enumerate() {
            let mut mono = 1.0f32;
            for k in 0..d {
                mono *= p[k][ex[k] as usize];
            }
            for (o, c) in out.iter_mut().zip(&self.coefficients) {
                *o += c[i] * mono;
            }
            if let Some(jac) = jacobian.as_deref_mut() {
                for k in 0..d {
                    if ex[k] == 0 {
                        continue;
                    }
                    let mut dm = f32::from(ex[k]) * p[k][ex[k] as usize - 1];
                    for j in 0..d {
                        if j != k {
                            dm *= p[j][ex[j] as usize];
                        }
                    }
                    for (qi, c) in self.coefficients.iter().enumerate() {
                        jac[qi * d + k] += c[i] * dm;
                    }
                }
            }
        }
        if let Some(jac) = jacobian {
            for row in jac.chunks_exact_mut(d) {
                for (v, s) in row.iter_mut().zip(&dsdx) {
                    *v *= s;
                }
            }
        }
        status
    }

    /// The JSON record: the basis, the scaling, the coefficients and the errors.
    pub fn to_json(&self, name: &str, sel: &Selection, prov: &Provenance) -> serde_json::Value {
        let errors = |e: &[Errors]| -> serde_json::Value {
            sel.quantities
                .iter()
                .zip(e)
                .map(|((n, _), e)| (n.clone(), serde_json::json!({"rms": e.rms, "max": e.max})))
                .collect::<serde_json::Map<_, _>>()
                .into()
        };
        serde_json::json!({
            "format": "flapsweep surrogate",
            "name": name,
            "crate_version": env!("CARGO_PKG_VERSION"),
            "command": prov.command,
            "map": prov.map,
            "backend": prov.backend,
            "basis": "monomials prod_k s_k^e_k of total degree <= degree; s_k = (c_k - mid_k) * inv_half_k, c_k = ln x_k on log axes, else x_k",
            "degree": self.degree,
            "axes": sel.axes.iter().enumerate().map(|(k, a)| serde_json::json!({
                "name": a.name, "unit": a.unit, "log": a.log,
                "lo": a.lo(), "hi": a.hi(), "nodes": a.values.len(),
                "mid": self.mid[k], "inv_half": self.inv_half[k],
            })).collect::<Vec<_>>(),
            "fixed": sel.fixed.iter().map(|(n, v)| (n.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
            "quantities": sel.quantities.iter().map(|(n, u)| serde_json::json!({"name": n, "unit": u})).collect::<Vec<_>>(),
            "exponents": self.exponents,
            "coefficients": self.coefficients,
            "errors": {
                "evaluated_as": "the f32 evaluation of the generated C",
                "nodes": errors(&self.node_errors),
                "nodes_count": sel.nodes(),
                "held_out": errors(&self.held_out_errors),
                "held_out_count": self.held_out_points,
                "held_out_source": self.held_out.describe(),
            },
            "spec": prov.spec,
        })
    }

    /// The error lines (printed, and in the C's comment).
    pub fn error_lines(&self, sel: &Selection) -> Vec<String> {
        let mut lines = vec![format!(
            "Errors (rms / max of |surrogate - truth|, the f32 evaluation): at the {} nodes, and at {} held-out points: {}",
            sel.nodes(),
            self.held_out_points,
            self.held_out.describe()
        )];
        for (j, (q, unit)) in sel.quantities.iter().enumerate() {
            let (n, h) = (self.node_errors[j], self.held_out_errors[j]);
            lines.push(format!(
                "  {j} {q} [{}]: nodes {:.3e} / {:.3e}, held out {:.3e} / {:.3e} ({:.2e} of the max |value| {:.4e})",
                super::c::unit_or_dash(unit),
                n.rms,
                n.max,
                h.rms,
                h.max,
                relative(h.max.max(n.max), self.magnitude[j]),
                self.magnitude[j]
            ));
        }
        lines
    }

    /// `NAME.h` and `NAME.c`.
    pub fn c_files(&self, name: &str, sel: &Selection, prov: &Provenance) -> (String, String) {
        let p = macro_prefix(name);
        let mut lines = vec![
            format!(
                "{name}: a polynomial surrogate of a force map for a controller, generated by flapsweep {}.",
                env!("CARGO_PKG_VERSION")
            ),
            String::new(),
            format!("Command:  {}", prov.command),
            format!("Map:      {} (computed by the {} backend)", prov.map, prov.backend),
            format!(
                "Model:    per quantity, the least-squares polynomial of total degree <= {} in",
                self.degree
            ),
            "          s_k = (c_k - mid_k) * inv_half_k in [-1, 1], c_k = ln x_k on log axes, else x_k,".into(),
            format!(
                "          fitted to the map's {} nodes: {} monomial terms. {name}_eval(x, out, jacobian)",
                sel.nodes(),
                self.exponents.len()
            ),
            "          gives the values and the exact derivative (jacobian may be NULL). Outside [lo, hi]".into(),
            "          (or NaN) an x[k] is clamped to the nearest end, its Jacobian column is 0, and bit k".into(),
            "          of the return value is set: 0 means inside the box.".into(),
            String::new(),
        ];
        lines.extend(axes_lines(sel));
        lines.push(format!("Fixed:    {}", sel.describe_fixed()));
        lines.extend(self.error_lines(sel));
        lines.extend(spec_lines(&prov.spec));
        let comment = comment(&lines);
        let defines = format!(
            "#define {p}_DEGREE {}\n#define {p}_TERMS {}\n",
            self.degree,
            self.exponents.len()
        );
        let header = format!("{comment}\n{}", header_file(name, sel, &defines));
        let source = format!(
            "{comment}\n#include \"{name}.h\"\n#include <math.h>\n\n{}{}",
            self.tables(name),
            eval_fn(name)
        );
        (header, source)
    }

    /// The constants: the box, the scaling, the exponents and the coefficients.
    fn tables(&self, name: &str) -> String {
        let p = macro_prefix(name);
        let floats = |v: &[f32]| v.iter().map(|x| c_float(*x)).collect::<Vec<_>>().join(", ");
        let mut s = String::new();
        for (what, v) in [
            ("lo", &self.lo),
            ("hi", &self.hi),
            ("mid", &self.mid),
            ("inv_half", &self.inv_half),
        ] {
            let _ = writeln!(
                s,
                "static const float {name}_{what}[{p}_DIMS] = {{{}}};",
                floats(v)
            );
        }
        let logs: Vec<String> = self.log.iter().map(|l| (*l as u8).to_string()).collect();
        let _ = writeln!(
            s,
            "static const int {name}_is_log[{p}_DIMS] = {{{}}};",
            logs.join(", ")
        );
        let _ = writeln!(
            s,
            "/* Term i is the product over k of s_k^exponent[i][k]. */\nstatic const unsigned char {name}_exponent[{p}_TERMS][{p}_DIMS] = {{"
        );
        for e in &self.exponents {
            let e: Vec<String> = e.iter().map(|v| v.to_string()).collect();
            let _ = writeln!(s, "    {{{}}},", e.join(", "));
        }
        let _ = writeln!(
            s,
            "}};\nstatic const float {name}_coefficient[{p}_QUANTITIES][{p}_TERMS] = {{"
        );
        for c in &self.coefficients {
            let _ = writeln!(s, "    {{{}}},", floats(c));
        }
        s.push_str("};\n\n");
        s
    }
}

/// `NAME_eval`: scale each axis, its powers, then every term and its derivatives
/// ([`Surrogate::eval`] is its twin).
fn eval_fn(name: &str) -> String {
    let p = macro_prefix(name);
    format!(
        r#"int {name}_eval(const float x[{p}_DIMS], float out[{p}_QUANTITIES],
    float jacobian[{p}_QUANTITIES][{p}_DIMS])
{{
    float power[{p}_DIMS][{p}_DEGREE + 1]; /* power[k][e] = s_k^e */
    float dsdx[{p}_DIMS];
    int i, j, k, e, q, status = 0;
    for (k = 0; k < {p}_DIMS; k++) {{
        float xk = x[k], s;
        int outside = 0;
        if (!(xk >= {name}_lo[k])) {{
            xk = {name}_lo[k];
            outside = 1;
        }} else if (xk > {name}_hi[k]) {{
            xk = {name}_hi[k];
            outside = 1;
        }}
        s = (({name}_is_log[k] ? logf(xk) : xk) - {name}_mid[k]) * {name}_inv_half[k];
        if (outside) {{
            status |= 1 << k;
            dsdx[k] = 0.0f;
        }} else {{
            dsdx[k] = {name}_is_log[k] ? {name}_inv_half[k] / xk : {name}_inv_half[k];
        }}
        power[k][0] = 1.0f;
        for (e = 1; e <= {p}_DEGREE; e++) {{
            power[k][e] = power[k][e - 1] * s;
        }}
    }}
    for (q = 0; q < {p}_QUANTITIES; q++) {{
        out[q] = 0.0f;
        if (jacobian) {{
            for (k = 0; k < {p}_DIMS; k++) {{
                jacobian[q][k] = 0.0f;
            }}
        }}
    }}
    for (i = 0; i < {p}_TERMS; i++) {{
        const unsigned char *ex = {name}_exponent[i];
        float mono = 1.0f;
        for (k = 0; k < {p}_DIMS; k++) {{
            mono *= power[k][ex[k]];
        }}
        for (q = 0; q < {p}_QUANTITIES; q++) {{
            out[q] += {name}_coefficient[q][i] * mono;
        }}
        if (!jacobian) {{
            continue;
        }}
        for (k = 0; k < {p}_DIMS; k++) {{
            float dm;
            if (ex[k] == 0) {{
                continue;
            }}
            dm = (float)ex[k] * power[k][ex[k] - 1];
            for (j = 0; j < {p}_DIMS; j++) {{
                if (j != k) {{
                    dm *= power[j][ex[j]];
                }}
            }}
            for (q = 0; q < {p}_QUANTITIES; q++) {{
                jacobian[q][k] += {name}_coefficient[q][i] * dm;
            }}
        }}
    }}
    if (jacobian) {{
        for (q = 0; q < {p}_QUANTITIES; q++) {{
            for (k = 0; k < {p}_DIMS; k++) {{
                jacobian[q][k] *= dsdx[k];
            }}
        }}
    }}
    return status;
}}
"#
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// C(N + D, D) terms, each once, of total degree ≤ N.
    #[test]
    fn the_basis_is_every_monomial_of_total_degree_up_to_n() {
        for (d, n, terms) in [(1, 3, 4), (2, 2, 6), (3, 2, 10), (4, 2, 15), (4, 3, 35)] {
            let e = exponents(d, n);
            assert_eq!(e.len(), terms, "D={d} N={n}");
            let mut sorted = e.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), terms);
            assert!(e
                .iter()
                .all(|t| t.iter().map(|&v| v as usize).sum::<usize>() <= n));
        }
    }
}

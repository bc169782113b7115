//! `flapsweep trim`: the kinematics that minimise an objective subject to constraints, over the
//! box of a spec's swept axes (the free parameters) — globally searched, then locally exact.
//!
//! * [`Problem`]: the free parameters and their bounds (a range's `from`/`to`, a list's min and
//!   max), the objective and the constraints, written in the reductions' expression language
//!   (`crate::reduce::expr`) over the outputs, the parameters and `body_drag`.
//! * [`global`]: a scrambled Sobol' sample of the box streamed through any backend
//!   ([`crate::run::drive`]), keeping the best seeds by a merit (objective plus a penalty on the
//!   constraints' violation).
//! * [`sqp`]: from each seed, sequential quadratic programming in f64 on the reference path with
//!   exact gradients from forward-mode dual numbers ([`dual`]), the quadratic subproblems solved
//!   by the dual active-set method of Goldfarb & Idnani ([`qp`]); the multipliers and the KKT
//!   residual from the stationarity condition over the active set.
//! * [`solve`]: both stages and the report ([`Trim`]); [`sweep`]: a warm-started sequence.

pub mod dual;
pub mod global;
pub mod qp;
pub mod sqp;

use crate::backend::Backend;
use crate::core::kinematics::{self, Fourier};
use crate::core::model;
use crate::core::params::{Kind, Params, Slot, SLOTS};
use crate::core::real::Real;
use crate::core::wing::Element;
use crate::reduce::expr::{Expr, Type};
use crate::spec::Spec;
use dual::{Dual, GRAD};
use std::fmt;
use std::time::{Duration, Instant};

/// Standard gravity (m s⁻²), for `--weight-mg`.
pub const G: f64 = 9.806_65;

/// A trim refused or failed: the message names the field and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct Error(pub String);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Error {}

fn err<T>(m: impl Into<String>) -> Result<T, Error> {
    Err(Error(m.into()))
}

/// A free parameter: its slot and bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Free {
    pub slot: Slot,
    pub lo: f64,
    pub hi: f64,
}

impl Free {
    pub fn name(&self) -> &'static str {
        self.slot.info().name
    }
    /// The value at scaled coordinate z ∈ [0, 1].
    pub fn at(&self, z: f64) -> f64 {
        self.lo + (self.hi - self.lo) * z
    }
    /// The scaled coordinate of a value.
    pub fn scaled(&self, x: f64) -> f64 {
        (x - self.lo) / (self.hi - self.lo)
    }
}

/// How a constraint's two sides compare.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Relation {
    #[serde(rename = "=")]
    Eq,
    #[serde(rename = "<=")]
    Le,
    #[serde(rename = ">=")]
    Ge,
}

/// `LHS = RHS`, `LHS <= RHS` or `LHS >= RHS`: both sides expressions.
#[derive(Clone, Debug)]
pub struct Constraint {
    pub text: String,
    pub lhs: Expr,
    pub rel: Relation,
    pub rhs: Expr,
    /// Added to the right side (what `--over weight_mg` and the multiplier test move).
    pub shift: f64,
}

impl Constraint {
    /// The signed residual LHS − RHS − shift at a row of names.
    pub fn residual<T: Real>(&self, names: &[T]) -> T {
        self.lhs.eval_as(names) - self.rhs.eval_as(names) - T::k(self.shift)
    }
    /// How far the residual `g` is outside the allowed side (0 where it holds).
    pub fn violation(&self, g: f64) -> f64 {
        match self.rel {
            Relation::Eq => g.abs(),
            Relation::Le => g.max(0.0),
            Relation::Ge => (-g).max(0.0),
        }
    }
}

/// The names a trim's expressions may use: every output quantity, every parameter slot whose
/// name is a plain identifier, and `body_drag`.
pub fn names() -> Vec<String> {
    model::QUANTITIES
        .iter()
        .map(|q| q.name.to_string())
        .chain(
            SLOTS
                .iter()
                .filter(|s| {
                    s.name
                        .bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b == b'_')
                })
                .map(|s| s.name.to_string()),
        )
        .chain(std::iter::once(BODY_DRAG.to_string()))
        .collect()
}

/// The name of the body drag, ½ ρ V² S_b (`body.drag_area_m2`, docs/MODEL.md §10).
pub const BODY_DRAG: &str = "body_drag";

/// The slots whose names are plain identifiers, in [`names`] order.
fn named_slots() -> impl Iterator<Item = Slot> {
    Slot::ALL.iter().copied().filter(|s| {
        s.info()
            .name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_')
    })
}

/// A trim problem, checked.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The spec: its base holds the fixed parameters.
    pub spec: Spec,
    pub free: Vec<Free>,
    pub objective: Expr,
    pub constraints: Vec<Constraint>,
    elements: Vec<Element>,
    fourier: Fourier<Dual>,
}

/// Splits `LHS = RHS` (or `<=`, `>=`) at its relation.
fn split_relation(text: &str) -> Result<(String, Relation, String), Error> {
    let b = text.as_bytes();
    let mut found = None;
    let mut i = 0;
    while i < b.len() {
        let two = &text[i..(i + 2).min(b.len())];
        let (rel, len) = match two {
            "<=" => (Some(Relation::Le), 2),
            ">=" => (Some(Relation::Ge), 2),
            "==" => (Some(Relation::Eq), 2),
            "!=" => (None, 2),
            _ if b[i] == b'=' => (Some(Relation::Eq), 1),
            _ => (None, 1),
        };
        if let Some(r) = rel {
            if found.is_some() {
                return err(format!(
                    "--require \"{text}\": one relation (=, <= or >=) per constraint"
                ));
            }
            found = Some((i, r, len));
        }
        i += len;
    }
    match found {
        Some((i, r, len)) => Ok((text[..i].trim().to_string(), r, text[i + len..].trim().to_string())),
        None => err(format!(
            "--require \"{text}\": needs a relation, `EXPR = VALUE`, `EXPR <= VALUE` or `EXPR >= VALUE` (e.g. \"vertical_force_mean = 9.81e-6\")"
        )),
    }
}

impl Problem {
    /// Checks a trim of `spec`: its swept axes are the free parameters; `objective` is
    /// minimised subject to `require` (each `LHS = RHS`, `LHS <= RHS` or `LHS >= RHS`).
    pub fn new(spec: Spec, objective: &str, require: &[String]) -> Result<Problem, Error> {
        let mut free = Vec::new();
        for a in &spec.axes {
            let info = a.slot.info();
            if !matches!(info.kind, Kind::Real { .. }) {
                return err(format!(
                    "{}.{} is swept over options ({}): a trim's free parameters are real numbers; fix it to one option, or trim once per option",
                    info.section,
                    info.name,
                    a.values.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(", ")
                ));
            }
            let lo = a.values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = a.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
                return err(format!(
                    "{}.{} spans no interval (from = to = {lo}): a free parameter needs from < to",
                    info.section, info.name
                ));
            }
            free.push(Free {
                slot: a.slot,
                lo,
                hi,
            });
        }
        if free.is_empty() {
            return err(format!(
                "{} sweeps no parameter: a trim's free parameters are the spec's swept axes; give each one a range, e.g. stroke_amplitude_deg = {{ from = 100, to = 180, steps = 2 }}",
                spec.source
            ));
        }
        if free.len() > GRAD {
            return err(format!(
                "{} sweeps {} parameters: a trim takes at most {GRAD} free parameters",
                spec.source,
                free.len()
            ));
        }
        let names = names();
        let compile = |what: &str, t: &str| {
            Expr::compile(t, &names, Type::Number).map_err(|e| Error(format!("{what} {e}")))
        };
        let objective = compile("--minimize", objective)?;
        let mut constraints = Vec::new();
        for text in require {
            let (l, rel, r) = split_relation(text)?;
            let lhs = compile("--require", &l)?;
            let rhs = compile("--require", &r)?;
            constraints.push(Constraint {
                text: text.clone(),
                lhs,
                rel,
                rhs,
                shift: 0.0,
            });
        }
        let p = Problem {
            elements: spec.elements(),
            fourier: spec.fourier.cast(),
            spec,
            free,
            objective,
            constraints,
        };
        for c in &p.constraints {
            p.check_varies(&c.text, [&c.lhs, &c.rhs])?;
        }
        p.check_varies(&p.objective.text.clone(), [&p.objective, &p.objective])?;
        Ok(p)
    }

    /// Refuses an expression that depends on nothing free: no output and no free parameter.
    fn check_varies(&self, text: &str, exprs: [&Expr; 2]) -> Result<(), Error> {
        let names = names();
        let n_q = model::N_QUANTITIES;
        let free: Vec<&str> = self.free.iter().map(Free::name).collect();
        let mut fixed = Vec::new();
        for e in exprs {
            for v in e.variables() {
                let name = names[v].as_str();
                if v < n_q || free.contains(&name) {
                    return Ok(());
                }
                if name == BODY_DRAG {
                    if free.contains(&"flight_speed_m_s") || free.contains(&"density_kg_m3") {
                        return Ok(());
                    }
                } else if !fixed.contains(&name) {
                    fixed.push(name);
                }
            }
        }
        let which = if fixed.is_empty() {
            String::new()
        } else {
            format!(
                " ({} {} not free: {})",
                fixed.join(", "),
                if fixed.len() == 1 { "is" } else { "are" },
                fixed
                    .iter()
                    .map(|n| format!("{n} = {}", self.spec.base[Slot::by_name(n).unwrap()]))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        err(format!(
            "\"{text}\" depends on no output and no free parameter{which}; the free parameters are {}",
            free.join(", ")
        ))
    }

    /// The parameter vector at scaled coordinates `z` (f64).
    pub fn params(&self, z: &[f64]) -> Params<f64> {
        let mut p = self.spec.base;
        for (f, &zi) in self.free.iter().zip(z) {
            p[f.slot] = f.at(zi);
        }
        p
    }

    /// The values of [`names`] at a parameter vector and its outputs.
    pub fn name_values<T: Real>(&self, p: &Params<T>, outputs: &[T]) -> Vec<T> {
        let mut v: Vec<T> = outputs.to_vec();
        v.extend(named_slots().map(|s| p[s]));
        let speed = p[Slot::FlightSpeed];
        v.push(T::k(0.5) * p[Slot::Density] * speed * speed * T::k(self.spec.body_drag_area_m2));
        v
    }

    /// The parameter vector at `z` in dual numbers, each free slot seeded with its derivative
    /// with respect to its scaled coordinate (hi − lo); `None` where it is not valid kinematics.
    fn dual_params(&self, z: &[f64]) -> Option<Params<Dual>> {
        let pf = self.params(z);
        kinematics::validate(&pf).ok()?;
        let mut p: Params<Dual> = self.spec.base.cast();
        for (i, f) in self.free.iter().enumerate() {
            let mut d = Dual::constant(pf[f.slot]);
            d.d[i] = f.hi - f.lo;
            p[f.slot] = d;
        }
        Some(p)
    }

    /// Every output quantity (`QUANTITIES` order) at `z` with its gradient with respect to the
    /// scaled coordinates: one dual evaluation of the reference model (`model::evaluate`).
    pub fn outputs(&self, z: &[f64]) -> Option<(Params<Dual>, [Dual; model::N_QUANTITIES])> {
        let p = self.dual_params(z)?;
        let (summary, _) =
            model::evaluate(&p, &self.fourier, &self.elements, self.spec.time_samples);
        Some((p, summary.to_array()))
    }

    /// Every output, the objective and each constraint's residual, with their gradients with
    /// respect to the scaled coordinates `z`. `None` where the point is not valid kinematics
    /// or a value is not finite.
    pub fn evaluate(&self, z: &[f64]) -> Option<Point> {
        let (p, outputs) = self.outputs(z)?;
        let names = self.name_values(&p, &outputs);
        let objective = self.objective.eval_as(&names);
        let residuals: Vec<Dual> = self
            .constraints
            .iter()
            .map(|c| c.residual(&names))
            .collect();
        let sides = |e: &Expr| e.eval_as(&names).v;
        let n = self.free.len();
        let finite = |d: &Dual| num_traits::Float::is_finite(*d);
        if !(finite(&objective) && residuals.iter().all(finite) && outputs.iter().all(finite)) {
            return None;
        }
        let grad = |d: &Dual| d.d[..n].to_vec();
        Some(Point {
            z: z.to_vec(),
            outputs: outputs.iter().map(|d| d.v).collect(),
            objective: objective.v,
            objective_grad: grad(&objective),
            residuals: residuals.iter().map(|d| d.v).collect(),
            lhs: self.constraints.iter().map(|c| sides(&c.lhs)).collect(),
            rhs: self
                .constraints
                .iter()
                .map(|c| sides(&c.rhs) + c.shift)
                .collect(),
            residual_grads: residuals.iter().map(grad).collect(),
        })
    }

    /// The free parameters' values at `z`, as (name, value).
    pub fn values(&self, z: &[f64]) -> Vec<(String, f64)> {
        self.free
            .iter()
            .zip(z)
            .map(|(f, &zi)| (f.name().to_string(), f.at(zi)))
            .collect()
    }
}

/// One evaluation with gradients (with respect to the scaled coordinates).
#[derive(Clone, Debug)]
pub struct Point {
    pub z: Vec<f64>,
    /// Every quantity, in `QUANTITIES` order.
    pub outputs: Vec<f64>,
    pub objective: f64,
    pub objective_grad: Vec<f64>,
    /// LHS − RHS − shift of each constraint.
    pub residuals: Vec<f64>,
    /// Each constraint's left side, and its right side with the shift.
    pub lhs: Vec<f64>,
    pub rhs: Vec<f64>,
    pub residual_grads: Vec<Vec<f64>>,
}

/// A constraint at the optimum.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ConstraintReport {
    pub text: String,
    pub relation: Relation,
    pub lhs: f64,
    pub rhs: f64,
    /// LHS − RHS.
    pub residual: f64,
    /// |residual| / the constraint's scale.
    pub relative: f64,
    pub active: bool,
    /// ∂(optimal objective)/∂(right-hand side): for a weight, the marginal cost of a newton.
    pub multiplier: f64,
}

/// A bound at which a free parameter rests at the optimum.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BoundReport {
    pub parameter: String,
    pub side: &'static str,
    pub value: f64,
    /// ∂(optimal objective)/∂(bound).
    pub multiplier: f64,
}

/// A local optimum: where, its objective, its constraints and multipliers, its KKT residual.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Optimum {
    pub parameters: Vec<(String, f64)>,
    #[serde(skip)]
    pub z: Vec<f64>,
    pub objective: f64,
    pub outputs: Vec<(String, f64)>,
    pub constraints: Vec<ConstraintReport>,
    pub bounds: Vec<BoundReport>,
    /// ‖∇f − Σλ∇c − Σν e‖∞ over the active set, in the scaled problem, ÷ max(1, ‖∇f‖∞).
    pub kkt_residual: f64,
    /// The largest relative constraint violation.
    pub max_violation: f64,
    pub iterations: usize,
    pub evaluations: usize,
    /// How many starts ended here.
    pub starts: usize,
}

/// No point of the box meets a constraint: the best the box reaches for it, and where.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Infeasible {
    pub constraint: String,
    /// The needed right-hand side, and the closest the box comes (LHS − RHS reached).
    pub needed: f64,
    pub reached_lhs: f64,
    pub reached_residual: f64,
    pub parameters: Vec<(String, f64)>,
}

/// What a stage spent.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Stage {
    pub evaluations: u64,
    pub seconds: f64,
}

/// A trim's result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Trim {
    pub objective: String,
    pub free: Vec<(String, f64, f64)>,
    /// The best local optimum (`None`: infeasible, or no start converged).
    pub optimum: Option<Optimum>,
    /// The distinct local optima among the starts, best first.
    pub local_optima: Vec<Optimum>,
    pub infeasible: Option<Infeasible>,
    pub global: Stage,
    pub local: Stage,
    pub backend: String,
}

/// How a trim runs.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Sobol' points of the global stage (0: start from the box's centre only).
    pub global: u64,
    pub starts: usize,
    pub seed: u64,
    /// Warm starts (scaled coordinates), tried before the global stage's seeds.
    pub warm: Vec<Vec<f64>>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            global: 1 << 14,
            starts: 8,
            seed: 1,
            warm: Vec::new(),
        }
    }
}

/// Two optima are the same where every scaled coordinate is within this.
const DISTINCT: f64 = 1e-4;

/// Runs a trim: the global stage on `backend` (unless `settings.global` is 0), then the local
/// stage from each seed.
pub fn solve(problem: &Problem, backend: &dyn Backend, settings: &Settings) -> Result<Trim, Error> {
    let t0 = Instant::now();
    let found = if settings.global > 0 {
        global::search(
            problem,
            backend,
            settings.global,
            settings.seed,
            settings.starts,
        )?
    } else {
        let z = settings
            .warm
            .first()
            .cloned()
            .unwrap_or_else(|| vec![0.5; problem.free.len()]);
        global::Found::at(problem, z)
    };
    let global = Stage {
        evaluations: settings.global,
        seconds: t0.elapsed().as_secs_f64(),
    };
    let t1 = Instant::now();
    let scales = found.scales.clone();
    let mut starts: Vec<Vec<f64>> = settings.warm.clone();
    if settings.global > 0 || settings.warm.is_empty() {
        starts.extend(found.seeds.iter().map(|s| s.z.clone()));
    }
    starts.truncate(settings.starts.max(settings.warm.len()));
    let mut evaluations = 0u64;
    let mut optima: Vec<Optimum> = Vec::new();
    for start in &starts {
        let out = sqp::minimize(problem, &scales, start);
        evaluations += out.evaluations as u64;
        if let Some(o) = out.optimum {
            match optima
                .iter_mut()
                .find(|q| q.z.iter().zip(&o.z).all(|(a, b)| (a - b).abs() < DISTINCT))
            {
                Some(q) => q.starts += 1,
                None => optima.push(o),
            }
        }
    }
    optima.sort_by(|a, b| a.objective.total_cmp(&b.objective));
    let mut infeasible = None;
    if optima.is_empty() {
        // The closest the box comes to each violated constraint, from its best sample point.
        let (inf, evals) = global::closest(problem, &scales, &found);
        evaluations += evals;
        infeasible = inf;
    }
    let local = Stage {
        evaluations,
        seconds: t1.elapsed().as_secs_f64(),
    };
    Ok(Trim {
        objective: problem.objective.text.clone(),
        free: problem
            .free
            .iter()
            .map(|f| (f.name().to_string(), f.lo, f.hi))
            .collect(),
        optimum: optima.first().cloned(),
        local_optima: optima,
        infeasible,
        global,
        local,
        backend: backend.info().short_name(),
    })
}

/// A sequence of trims, one per value: `set` puts the value into the problem (a fixed
/// parameter, a constraint's shift); each trim after the first starts from the last optimum
/// found (with no global stage), so that the sequence follows one branch of optima.
pub fn sequence(
    problem: &Problem,
    backend: &dyn Backend,
    settings: &Settings,
    values: &[f64],
    mut set: impl FnMut(&mut Problem, f64),
) -> Vec<Result<Trim, Error>> {
    let mut p = problem.clone();
    let mut warm: Option<Vec<f64>> = None;
    let mut out = Vec::new();
    for &v in values {
        set(&mut p, v);
        let s = match &warm {
            Some(z) => Settings {
                global: 0,
                starts: 1,
                warm: vec![z.clone()],
                ..settings.clone()
            },
            None => settings.clone(),
        };
        let t = solve(&p, backend, &s);
        if let Ok(Trim {
            optimum: Some(o), ..
        }) = &t
        {
            warm = Some(o.z.clone());
        }
        out.push(t);
    }
    out
}

/// Sobol' points for about `seconds` of the global stage on `backend`: a probe of
/// [`global::PILOT`] points timed, scaled, rounded to a power of 2 within 2¹⁰ … 2²⁰.
pub fn global_size(problem: &Problem, backend: &dyn Backend, seconds: f64) -> Result<u64, Error> {
    let probe = 4 * global::PILOT as u64;
    let t = Instant::now();
    global::search(problem, backend, probe, 0, 1)?;
    let rate = probe as f64 / t.elapsed().as_secs_f64().max(1e-6);
    let n = (rate * seconds).max(1.0).log2().round().clamp(10.0, 20.0);
    Ok(1u64 << n as u32)
}

/// Time spent, for the reports.
pub fn seconds(d: Duration) -> f64 {
    d.as_secs_f64()
}

//! The global stage: a scrambled Sobol' sample of the free parameters' box streamed through a
//! backend ([`run::drive`] into [`SeedSink`]), keeping the best seeds by a merit,
//! f / s_f + [`PENALTY`] · Σ violationᵢ / sᵢ, with the scales s the median magnitudes of the
//! first [`PILOT`] rows. Bounded memory whatever the sample's size.

use super::sqp::{self, Scales};
use super::{Error, Infeasible, Problem, Relation};
use crate::backend::Backend;
use crate::reduce::expr::{Expr, Type};
use crate::run::{
    self, Cancel, Chunk, Control, FaultPlan, Finished, OnDeviceError, Resume, Silent, Sink, Work,
};
use crate::sampling::{Axis, Sampling};

/// Rows whose median magnitudes set the merit's scales.
pub const PILOT: usize = 1024;
/// The weight of the constraints' relative violation in the merit.
pub const PENALTY: f64 = 10.0;
/// Seeds closer than this (scaled, every coordinate) to a better one are not kept.
const APART: f64 = 0.05;

/// A start for the local stage.
#[derive(Clone, Debug)]
pub struct Seed {
    pub z: Vec<f64>,
    pub merit: f64,
}

/// What the global stage found.
#[derive(Clone, Debug)]
pub struct Found {
    /// The best seeds, best first, each apart from the better ones.
    pub seeds: Vec<Seed>,
    pub scales: Scales,
    /// Per constraint: the sample points of its largest and smallest residual LHS − RHS, and
    /// the residuals.
    pub extremes: Vec<Option<Extremes>>,
}

impl Found {
    /// No sample: `z` (a warm start, or the box's centre) is the one seed, and sets the scales.
    pub fn at(problem: &Problem, z: Vec<f64>) -> Found {
        let m = problem.constraints.len();
        let scales = match problem.evaluate(&z) {
            Some(p) => Scales::at(&p, None),
            None => Scales {
                objective: 1.0,
                constraints: vec![1.0; m],
            },
        };
        Found {
            seeds: vec![Seed {
                z: z.clone(),
                merit: 0.0,
            }],
            scales,
            extremes: vec![None; m],
        }
    }
}

/// Where a constraint's residual was largest and smallest in the sample.
#[derive(Clone, Debug)]
pub struct Extremes {
    pub max: (Vec<f64>, f64),
    pub min: (Vec<f64>, f64),
}

/// One sample row's values: where, the objective, each constraint's left and right side.
#[derive(Clone, Debug)]
struct Sample {
    z: Vec<f64>,
    f: f64,
    lhs: Vec<f64>,
    rhs: Vec<f64>,
}

/// The sink of the global stage.
pub struct SeedSink<'a> {
    problem: &'a Problem,
    keep: usize,
    pilot: Vec<Sample>,
    scales: Option<Scales>,
    /// The best samples, best first (a short sorted list: `keep` · 4 at most).
    best: Vec<Seed>,
    extremes: Vec<Option<Extremes>>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return 1.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

impl<'a> SeedSink<'a> {
    pub fn new(problem: &'a Problem, keep: usize) -> SeedSink<'a> {
        SeedSink {
            problem,
            keep: keep.max(1),
            pilot: Vec::new(),
            scales: None,
            best: Vec::new(),
            extremes: vec![None; problem.constraints.len()],
        }
    }

    fn scales_of(&self) -> Scales {
        let m = self.problem.constraints.len();
        let objective = median(self.pilot.iter().map(|s| s.f.abs()).collect());
        let constraints = (0..m)
            .map(|i| {
                let r = median(self.pilot.iter().map(|s| s.rhs[i].abs()).collect());
                if r > 0.0 {
                    r
                } else {
                    median(self.pilot.iter().map(|s| s.lhs[i].abs()).collect())
                }
            })
            .map(|s| if s > 0.0 { s } else { 1.0 })
            .collect();
        Scales {
            objective: if objective > 0.0 { objective } else { 1.0 },
            constraints: sqp::floored(constraints),
        }
    }

    fn take(&mut self, s: Sample) {
        let scales = self.scales.as_ref().expect("set after the pilot");
        let mut merit = s.f / scales.objective;
        for (i, c) in self.problem.constraints.iter().enumerate() {
            let g = s.lhs[i] - s.rhs[i];
            let v = c.violation(g) / scales.constraints[i];
            merit += PENALTY * v;
            if g.is_finite() {
                let e = self.extremes[i].get_or_insert_with(|| Extremes {
                    max: (s.z.clone(), g),
                    min: (s.z.clone(), g),
                });
                if g > e.max.1 {
                    e.max = (s.z.clone(), g);
                }
                if g < e.min.1 {
                    e.min = (s.z.clone(), g);
                }
            }
        }
        if !merit.is_finite() {
            return;
        }
        let cap = 4 * self.keep;
        if self.best.len() >= cap && merit >= self.best[cap - 1].merit {
            return;
        }
        let at = self.best.partition_point(|b| b.merit <= merit);
        self.best.insert(at, Seed { z: s.z, merit });
        self.best.truncate(cap);
    }

    /// The seeds: the best, each at least [`APART`] from the better ones kept.
    pub fn seeds(&self) -> Vec<Seed> {
        let mut out: Vec<Seed> = Vec::new();
        for s in &self.best {
            if out.len() == self.keep {
                break;
            }
            let near = out
                .iter()
                .any(|o| o.z.iter().zip(&s.z).all(|(a, b)| (a - b).abs() < APART));
            if !near {
                out.push(s.clone());
            }
        }
        out
    }

    fn flush_pilot(&mut self) {
        if self.scales.is_none() {
            self.scales = Some(self.scales_of());
            for s in std::mem::take(&mut self.pilot) {
                self.take(s);
            }
        }
    }
}

impl Sink for SeedSink<'_> {
    fn begin(&mut self) -> Result<Resume, run::Error> {
        Ok(Resume::Fresh)
    }
    fn create(&mut self) -> Result<(), run::Error> {
        Ok(())
    }
    fn write(&mut self, chunk: Chunk) -> Result<(), run::Error> {
        let p = self.problem;
        let layout = p.spec.layout();
        let values = chunk.rows.as_f64();
        for row in values.chunks(layout.width()) {
            if !layout.is_valid(row) {
                continue;
            }
            let z: Vec<f64> = p.free.iter().zip(row).map(|(f, &x)| f.scaled(x)).collect();
            let params = p.params(&z);
            let names = p.name_values(&params, &row[layout.quantities()]);
            let sample = Sample {
                z,
                f: p.objective.eval(&names),
                lhs: p.constraints.iter().map(|c| c.lhs.eval(&names)).collect(),
                rhs: p
                    .constraints
                    .iter()
                    .map(|c| c.rhs.eval(&names) + c.shift)
                    .collect(),
            };
            if self.scales.is_some() {
                self.take(sample);
            } else {
                self.pilot.push(sample);
                if self.pilot.len() >= PILOT {
                    self.flush_pilot();
                }
            }
        }
        Ok(())
    }
    fn finish(&mut self, _: &Finished) -> Result<(), run::Error> {
        self.flush_pilot();
        Ok(())
    }
    fn stopped(&mut self) -> u64 {
        0
    }
    fn failed(&mut self, cause: crate::backend::Error) -> run::Error {
        run::Error::Backend(cause)
    }
}

/// The spec of the sample: the free parameters as continuous axes over their bounds, `n`
/// scrambled Sobol' points.
pub fn sample_spec(problem: &Problem, n: u64, seed: u64) -> crate::spec::Spec {
    let mut spec = problem.spec.clone();
    spec.axes = problem
        .free
        .iter()
        .map(|f| Axis {
            slot: f.slot,
            values: vec![f.lo, f.hi],
            log: false,
            continuous: true,
        })
        .collect();
    spec.sampling = Sampling::Sobol { count: n, seed };
    spec
}

/// Runs the global stage: `n` points on `backend`, keeping `keep` seeds.
pub fn search(
    problem: &Problem,
    backend: &dyn Backend,
    n: u64,
    seed: u64,
    keep: usize,
) -> Result<Found, Error> {
    let spec = sample_spec(problem, n, seed);
    let mut sink = SeedSink::new(problem, keep);
    let control = Control {
        cancel: &Cancel::new(),
        observer: &mut Silent,
        chunk_rows: None,
        on_device_error: OnDeviceError::Fail,
        faults: &FaultPlan::default(),
    };
    run::drive(&spec, backend, Work::Range(&(0..n)), &mut sink, control)
        .map_err(|e| Error(format!("the global stage: {e}")))?;
    let seeds = sink.seeds();
    if seeds.is_empty() {
        return Err(Error(format!(
            "the global stage: none of the {n} sample points gave finite values of the objective and constraints"
        )));
    }
    Ok(Found {
        seeds,
        scales: sink.scales.clone().expect("set at the end"),
        extremes: sink.extremes.clone(),
    })
}

/// Where no start reached an optimum: for each constraint that the whole sample violates (an
/// equality whose residual keeps one sign, an inequality never met), the local extreme of its
/// residual towards feasibility, subject to the bounds only, from the sample point nearest to
/// it; the first that still falls short is reported infeasible, with the value reached and
/// where. Returns it and the evaluations spent.
pub fn closest(problem: &Problem, scales: &Scales, found: &Found) -> (Option<Infeasible>, u64) {
    let mut evaluations = 0u64;
    for (i, c) in problem.constraints.iter().enumerate() {
        let Some(e) = &found.extremes[i] else {
            continue;
        };
        // Up: the residual must grow to reach the allowed side.
        let up = match c.rel {
            Relation::Eq if e.max.1 < 0.0 => true,
            Relation::Eq if e.min.1 > 0.0 => false,
            Relation::Ge if e.max.1 < 0.0 => true,
            Relation::Le if e.min.1 > 0.0 => false,
            _ => continue,
        };
        let z = if up { &e.max.0 } else { &e.min.0 };
        let text = format!(
            "{}(({}) - ({}))",
            if up { "-" } else { "" },
            c.lhs.text,
            c.rhs.text
        );
        let Ok(obj) = Expr::compile(&text, &super::names(), Type::Number) else {
            continue;
        };
        let mut single = problem.clone();
        single.objective = obj;
        single.constraints.clear();
        let s = Scales {
            objective: scales.constraints[i],
            constraints: Vec::new(),
        };
        let out = sqp::minimize(&single, &s, z);
        evaluations += out.evaluations as u64;
        let Some(last) = out.last else { continue };
        let Some(p) = problem.evaluate(&last.z) else {
            continue;
        };
        evaluations += 1;
        let r = p.residuals[i];
        if (up && r < 0.0) || (!up && r > 0.0) {
            return (
                Some(Infeasible {
                    constraint: c.text.clone(),
                    needed: p.rhs[i],
                    reached_lhs: p.lhs[i],
                    reached_residual: r,
                    parameters: problem.values(&p.z),
                }),
                evaluations,
            );
        }
    }
    (None, evaluations)
}

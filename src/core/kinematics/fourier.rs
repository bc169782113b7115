//! `fourier` (MFI Fig. 8): each angle is its own series
//! x(τ) = a0 + Σ_k a_k cos 2πkτ + b_k sin 2πkτ (coefficients in radians, see [`Fourier`]), and
//! the derivatives follow by the chain rule (factor 2πkn). No slot adds to the series.

use super::{harmonic, Jet, Kinematics};
use crate::core::params::{Params, Slot};
use crate::core::real::{cos_cyc, rad, sin_cyc, Real};
use nalgebra::{DMatrix, SVD};
use std::fmt;
use std::path::{Path, PathBuf};

/// Most harmonics a [`Fourier`] series holds (measured rotation angles need about 19; the
/// kernel's `tables` layout follows from it, `gpu::wgsl::FOURIER_STRIDE`).
pub const MAX_FOURIER_TERMS: usize = 32;

/// Fourier series of the three angles (radians): x(τ) = a0 + Σ_k a_k cos(2πkτ) + b_k sin(2πkτ),
/// k = 1..terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fourier<T> {
    /// Harmonics in use, at most [`MAX_FOURIER_TERMS`].
    pub terms: usize,
    pub phi: Series<T>,
    pub theta: Series<T>,
    pub psi: Series<T>,
}

/// One angle's series; `a[k-1]`, `b[k-1]` multiply cos 2πkτ and sin 2πkτ (radians).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Series<T> {
    pub a0: T,
    pub a: [T; MAX_FOURIER_TERMS],
    pub b: [T; MAX_FOURIER_TERMS],
}

impl<T: Real> Series<T> {
    fn cast<U: Real>(&self) -> Series<U> {
        Series {
            a0: U::k(self.a0.f64()),
            a: self.a.map(|x| U::k(x.f64())),
            b: self.b.map(|x| U::k(x.f64())),
        }
    }
}

impl<T: Real> Fourier<T> {
    /// Converts the coefficients (f64 → f32 for the kernel, or back).
    pub fn cast<U: Real>(&self) -> Fourier<U> {
        Fourier {
            terms: self.terms,
            phi: self.phi.cast(),
            theta: self.theta.cast(),
            psi: self.psi.cast(),
        }
    }
}

impl Fourier<f64> {
    /// No harmonics and all coefficients zero.
    pub fn zero() -> Self {
        Fourier {
            terms: 0,
            phi: Series::default(),
            theta: Series::default(),
            psi: Series::default(),
        }
    }

    /// Least-squares fit (nalgebra SVD) of `terms` harmonics to sampled angles: CSV with header
    /// `t,phi_deg,theta_deg,psi_deg` where t is the fraction of the cycle in [0,1) (theta column
    /// optional; without it θ ≡ 0). Like MFI did with 4 terms (MFI Fig. 8). Lines starting with
    /// `#` are comments. Errors name file, line, column; need at least 2*terms+1 samples.
    /// Returns the series and its [`FitReport`] (the residuals at the samples).
    pub fn fit_csv(path: &Path, terms: usize) -> Result<(Self, FitReport), FitError> {
        let csv_error = |source| FitError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(csv_error)?;
        let header = rdr.headers().map_err(csv_error)?.clone();
        let header_line = header.position().map_or(1, |p| p.line());
        let column = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &'static str| {
            column(name).ok_or_else(|| FitError::MissingColumn {
                path: path.to_path_buf(),
                line: header_line,
                name,
            })
        };
        let (ct, cphi, cpsi) = (need("t")?, need("phi_deg")?, need("psi_deg")?);
        let ctheta = column("theta_deg");

        let mut samples = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(csv_error)?;
            let line = rec.position().map_or(0, |p| p.line());
            let bad = |c: usize, problem: String| FitError::Value {
                path: path.to_path_buf(),
                line,
                column: c + 1,
                name: header[c].to_string(),
                problem,
            };
            let get = |c: usize| -> Result<f64, FitError> {
                let field = rec
                    .get(c)
                    .ok_or_else(|| bad(c, "missing value".to_string()))?;
                let v: f64 = field
                    .parse()
                    .map_err(|_| bad(c, format!("`{field}` is not a number")))?;
                if !v.is_finite() {
                    return Err(bad(c, format!("`{field}` is not finite")));
                }
                Ok(v)
            };
            let t = get(ct)?;
            if !(0.0..1.0).contains(&t) {
                return Err(bad(
                    ct,
                    format!(
                        "t = {t} is out of range: must be the fraction of the cycle, in [0, 1)"
                    ),
                ));
            }
            let theta = match ctheta {
                Some(c) => get(c)?,
                None => 0.0,
            };
            samples.push((t, [get(cphi)?, theta, get(cpsi)?]));
        }
        let fit = Self::fit(&samples, terms).map_err(|e| FitError::Samples {
            path: path.to_path_buf(),
            error: Box::new(e),
        })?;
        let report = FitReport::new(&fit, &samples, [true, ctheta.is_some(), true]);
        Ok((fit, report))
    }

    /// Least-squares fit of `terms` harmonics to samples (τ, [φ, θ, ψ] in degrees); τ in cycles.
    pub fn fit(samples: &[(f64, [f64; 3])], terms: usize) -> Result<Self, FitError> {
        if terms > MAX_FOURIER_TERMS {
            return Err(FitError::TooManyTerms { terms });
        }
        let cols = 2 * terms + 1;
        if samples.len() < cols {
            return Err(FitError::TooFewSamples {
                samples: samples.len(),
                terms,
            });
        }
        if let Some((i, _)) = samples
            .iter()
            .enumerate()
            .find(|(_, (t, x))| !t.is_finite() || x.iter().any(|v| !v.is_finite()))
        {
            return Err(FitError::NotFinite { sample: i + 1 });
        }
        let basis = |tau: f64, j: usize| -> f64 {
            if j == 0 {
                1.0
            } else {
                let k = j.div_ceil(2) as f64;
                if j % 2 == 1 {
                    cos_cyc(k * tau)
                } else {
                    sin_cyc(k * tau)
                }
            }
        };
        let a = DMatrix::from_fn(samples.len(), cols, |i, j| basis(samples[i].0, j));
        let y = DMatrix::from_fn(samples.len(), 3, |i, j| rad(samples[i].1[j]));
        let svd = SVD::new(a, true, true);
        let smax = svd.singular_values.max();
        let tol = 1e-10 * smax.max(f64::MIN_POSITIVE);
        let rank = svd.rank(tol);
        if rank < cols {
            return Err(FitError::Rank { terms, rank });
        }
        let x = svd
            .solve(&y, tol)
            .expect("U and Vᵗ are computed and the tolerance is > 0");
        let series = |c: usize| {
            let mut s = Series {
                a0: x[(0, c)],
                ..Series::default()
            };
            for k in 0..terms {
                s.a[k] = x[(2 * k + 1, c)];
                s.b[k] = x[(2 * k + 2, c)];
            }
            s
        };
        Ok(Fourier {
            terms,
            phi: series(0),
            theta: series(1),
            psi: series(2),
        })
    }
}

/// Why [`Fourier::fit_csv`] or [`Fourier::fit`] failed; the CSV's errors name the file, line and
/// column.
#[derive(Debug)]
pub enum FitError {
    /// The file cannot be opened or read as CSV.
    Csv { path: PathBuf, source: csv::Error },
    /// The header (on `line`) lacks the column `name`.
    MissingColumn {
        path: PathBuf,
        line: u64,
        name: &'static str,
    },
    /// A value that is missing, not a finite number, or (for `t`) outside [0, 1): `problem`
    /// says which; `column` counts from 1.
    Value {
        path: PathBuf,
        line: u64,
        column: usize,
        name: String,
        problem: String,
    },
    /// More harmonics than [`MAX_FOURIER_TERMS`].
    TooManyTerms { terms: usize },
    /// Fewer samples than the `2 terms + 1` coefficients of a series.
    TooFewSamples { samples: usize, terms: usize },
    /// A sample (counted from 1) whose time or an angle is not finite.
    NotFinite { sample: usize },
    /// Sample times that cannot separate the harmonics: the basis matrix has rank `rank`.
    Rank { terms: usize, rank: usize },
    /// The samples of the file at `path` cannot be fitted (`error` says why).
    Samples { path: PathBuf, error: Box<FitError> },
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FitError::Csv { path, source } => write!(f, "{}: {source}", path.display()),
            FitError::MissingColumn { path, line, name } => write!(
                f,
                "{}: line {line}: no column `{name}` in the header \
                 (expected t,phi_deg,theta_deg,psi_deg; theta_deg is optional)",
                path.display()
            ),
            FitError::Value {
                path,
                line,
                column,
                name,
                problem,
            } => write!(
                f,
                "{}: line {line}, column {column} (`{name}`): {problem}",
                path.display()
            ),
            FitError::TooManyTerms { terms } => write!(
                f,
                "{terms} Fourier terms requested: at most {MAX_FOURIER_TERMS} are supported"
            ),
            FitError::TooFewSamples { samples, terms } => write!(
                f,
                "{samples} samples cannot determine {terms} harmonics: need at least {}",
                2 * terms + 1
            ),
            FitError::NotFinite { sample } => write!(f, "sample {sample} is not finite"),
            FitError::Rank { terms, rank } => write!(
                f,
                "the sample times cannot separate {terms} harmonics (rank {rank} < {}): \
                 spread the samples over the cycle",
                2 * terms + 1
            ),
            FitError::Samples { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for FitError {}

/// How far a fitted series is from the samples it was fitted to, per angle (φ, θ, ψ): the rms
/// and the largest |series − data| over the samples, of the angle (degrees) and of its rate
/// (degrees per cycle, d/dτ). The data have no rate of their own: it is taken as the slope at
/// the samples of the periodic cubic spline through them ([`periodic_spline_slopes`]), and
/// compared with the series' analytic derivative there. For samples evenly spaced by h, the
/// spline's slope of a harmonic of k cycles is the true slope times
/// g(kh) = 6 sin θ / (θ (4 + 2 cos θ)), θ = 2πkh, i.e. 1 − θ⁴/180 + …; so the rate residual of
/// an exact fit is of that order, and a dropped harmonic adds its full rate.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    pub terms: usize,
    pub samples: usize,
    /// `None` for an angle that the data do not give (θ without a `theta_deg` column).
    pub angles: [Option<Residual>; 3],
}

/// The residuals of one angle's fit ([`FitReport`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    pub angle_rms_deg: f64,
    pub angle_max_deg: f64,
    /// `None` where the samples have no spline (fewer than 3 distinct times).
    pub rate: Option<RateResidual>,
}

/// The rms and largest residual of the rate, degrees per cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateResidual {
    pub rms_deg_per_cycle: f64,
    pub max_deg_per_cycle: f64,
}

impl FitReport {
    /// The residuals of series `fit` at `samples` (τ in cycles, [φ, θ, ψ] in degrees), for
    /// the angles marked `given`.
    pub fn new(fit: &Fourier<f64>, samples: &[(f64, [f64; 3])], given: [bool; 3]) -> Self {
        let mut sorted = samples.to_vec();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let t: Vec<f64> = sorted.iter().map(|s| s.0).collect();
        let distinct =
            t.len() >= 3 && t.windows(2).all(|w| w[1] > w[0]) && t[0] + 1.0 > t[t.len() - 1];
        let rms_max = |r: &mut dyn Iterator<Item = f64>| {
            let (mut sq, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
            for x in r {
                sq += x * x;
                max = max.max(x.abs());
                n += 1;
            }
            ((sq / n.max(1) as f64).sqrt(), max)
        };
        let series = [&fit.phi, &fit.theta, &fit.psi];
        let angles = std::array::from_fn(|i| {
            if !given[i] {
                return None;
            }
            let s = series[i];
            let y: Vec<f64> = sorted.iter().map(|x| x.1[i]).collect();
            let (angle_rms_deg, angle_max_deg) = rms_max(
                &mut t
                    .iter()
                    .zip(&y)
                    .map(|(&tau, &yi)| series_value(s, fit.terms, tau).0.to_degrees() - yi),
            );
            let rate = distinct.then(|| {
                let slopes = periodic_spline_slopes(&t, &y);
                let (rms, max) = rms_max(
                    &mut t
                        .iter()
                        .zip(&slopes)
                        .map(|(&tau, &m)| series_value(s, fit.terms, tau).1.to_degrees() - m),
                );
                RateResidual {
                    rms_deg_per_cycle: rms,
                    max_deg_per_cycle: max,
                }
            });
            Some(Residual {
                angle_rms_deg,
                angle_max_deg,
                rate,
            })
        });
        FitReport {
            terms: fit.terms,
            samples: samples.len(),
            angles,
        }
    }
}

impl std::fmt::Display for FitReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{} harmonics fitted to {} samples; residual (series − data) at the samples:",
            self.terms, self.samples
        )?;
        for (name, r) in ["phi", "theta", "psi"].iter().zip(&self.angles) {
            match r {
                None => writeln!(f, "  {name:<5}  not in the CSV (≡ 0)")?,
                Some(r) => {
                    write!(
                        f,
                        "  {name:<5}  angle rms {:.3e}°, max {:.3e}°",
                        r.angle_rms_deg, r.angle_max_deg
                    )?;
                    match r.rate {
                        Some(q) => writeln!(
                            f,
                            "; rate rms {:.3e}°/cycle, max {:.3e}°/cycle",
                            q.rms_deg_per_cycle, q.max_deg_per_cycle
                        )?,
                        None => writeln!(f, "; rate not checked (fewer than 3 distinct times)")?,
                    }
                }
            }
        }
        write!(
            f,
            "  (rate: d/dτ of the series against the slope of the periodic cubic spline \
             through the samples; if the residuals are large, raise `terms`, at most \
             {MAX_FOURIER_TERMS})"
        )
    }
}

/// A series' value and derivative d/dτ (radians, radians per cycle) at τ, in f64.
fn series_value(s: &Series<f64>, terms: usize, tau: f64) -> (f64, f64) {
    let (mut x, mut dx) = (s.a0, 0.0);
    for k in 0..terms.min(MAX_FOURIER_TERMS) {
        let m = (k + 1) as f64;
        let (c, sn) = (cos_cyc(m * tau), sin_cyc(m * tau));
        x += s.a[k] * c + s.b[k] * sn;
        dx += std::f64::consts::TAU * m * (s.b[k] * c - s.a[k] * sn);
    }
    (x, dx)
}

/// Slopes at the knots of the periodic cubic spline (period 1) through (t_j, y_j), t strictly
/// increasing in [t_0, t_0 + 1), at least 3 knots. C² continuity at knot j, with
/// h₋ = t_j − t_{j−1} and h₊ = t_{j+1} − t_j (wrapped), gives
/// m_{j−1}/h₋ + 2(1/h₋ + 1/h₊) m_j + m_{j+1}/h₊ = 3[(y_j − y_{j−1})/h₋² + (y_{j+1} − y_j)/h₊²],
/// a cyclic tridiagonal system, solved by the Thomas algorithm with a Sherman–Morrison
/// correction for the two corner entries (diagonally dominant, so no pivoting is needed).
pub fn periodic_spline_slopes(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    assert!(n >= 3 && y.len() == n);
    let h = |j: usize| {
        // t_{j+1} − t_j, wrapped.
        if j + 1 < n {
            t[j + 1] - t[j]
        } else {
            t[0] + 1.0 - t[n - 1]
        }
    };
    let (mut sub, mut diag, mut sup, mut rhs) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let (jm, jp) = ((j + n - 1) % n, (j + 1) % n);
        let (hm, hp) = (h(jm), h(j));
        sub[j] = 1.0 / hm;
        sup[j] = 1.0 / hp;
        diag[j] = 2.0 * (sub[j] + sup[j]);
        rhs[j] = 3.0 * ((y[j] - y[jm]) / (hm * hm) + (y[jp] - y[j]) / (hp * hp));
    }
    // Corners: row 0 holds sub[0] at column n−1, row n−1 holds sup[n−1] at column 0.
    let (beta, alpha) = (sub[0], sup[n - 1]);
    let gamma = -diag[0];
    let mut d = diag.clone();
    d[0] -= gamma;
    d[n - 1] -= alpha * beta / gamma;
    let solve = |r: &[f64]| -> Vec<f64> {
        // Thomas algorithm on (sub[1..], d, sup[..n−1]).
        let (mut c, mut x) = (vec![0.0; n], vec![0.0; n]);
        c[0] = sup[0] / d[0];
        x[0] = r[0] / d[0];
        for j in 1..n {
            let m = d[j] - sub[j] * c[j - 1];
            c[j] = if j + 1 < n { sup[j] / m } else { 0.0 };
            x[j] = (r[j] - sub[j] * x[j - 1]) / m;
        }
        for j in (0..n - 1).rev() {
            x[j] -= c[j] * x[j + 1];
        }
        x
    };
    let x = solve(&rhs);
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = alpha;
    let z = solve(&u);
    let fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
    x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect()
}

/// One Fourier series as a jet in time.
#[inline(always)]
fn fourier_series<T: Real>(s: &Series<T>, terms: usize, n: T, tau: T) -> Jet<T> {
    let mut j = Jet::new(s.a0, T::zero(), T::zero());
    for k in 0..terms.min(MAX_FOURIER_TERMS) {
        let (c, sn) = harmonic(T::k((k + 1) as f64), n, tau, T::zero());
        j = j.plus(c.scale(s.a[k])).plus(sn.scale(s.b[k]));
    }
    j
}

#[inline(always)]
fn family_fourier<T: Real>(f: &Fourier<T>, n: T, tau: T) -> [Jet<T>; 3] {
    [
        fourier_series(&f.phi, f.terms, n, tau),
        fourier_series(&f.theta, f.terms, n, tau),
        fourier_series(&f.psi, f.terms, n, tau),
    ]
}

/// The `fourier` family (`shaders/kinematics/fourier.wgsl`).
pub(super) struct FourierSeries;

impl Kinematics for FourierSeries {
    const SLOTS: &'static [Slot] = &[];
    #[inline(always)]
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3] {
        let _ = (p, t);
        family_fourier(fourier, n, tau)
    }
    /// [`fourier_series`] with the harmonics outside and the lanes inside (each lane adds its
    /// terms in the same order, so the values are those of [`Self::jets`]).
    #[inline(always)]
    fn jets_lanes<T: Real, const L: usize>(
        p: &Params<T>,
        f: &Fourier<T>,
        n: T,
        t: &[T; L],
        out: &mut [[T; L]; 9],
    ) {
        let _ = p;
        let series = [&f.phi, &f.theta, &f.psi];
        let mut acc = series.map(|s| [Jet::new(s.a0, T::zero(), T::zero()); L]);
        for k in 0..f.terms.min(MAX_FOURIER_TERMS) {
            let m = T::k((k + 1) as f64);
            for l in 0..L {
                let (c, sn) = harmonic(m, n, n * t[l], T::zero());
                for (j, s) in acc.iter_mut().zip(series) {
                    j[l] = j[l].plus(c.scale(s.a[k])).plus(sn.scale(s.b[k]));
                }
            }
        }
        for (i, j) in acc.iter().enumerate() {
            for l in 0..L {
                out[i][l] = j[l].v;
                out[3 + i][l] = j[l].d;
                out[6 + i][l] = j[l].dd;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::angles;
    use super::super::testing::*;
    use super::*;
    use crate::core::params::{Choice, Family};

    fn known_fourier() -> Fourier<f64> {
        let mut f = Fourier::zero();
        f.terms = 4;
        f.phi.a0 = 0.1;
        f.phi.a[..4].copy_from_slice(&[1.1, 0.05, -0.08, 0.02]);
        f.phi.b[..4].copy_from_slice(&[0.2, -0.1, 0.03, 0.01]);
        f.theta.a0 = -0.05;
        f.theta.a[..4].copy_from_slice(&[0.02, 0.15, 0.0, -0.01]);
        f.theta.b[..4].copy_from_slice(&[0.0, 0.05, 0.02, 0.0]);
        f.psi.a0 = 0.02;
        f.psi.a[..4].copy_from_slice(&[0.1, 0.0, 0.12, 0.0]);
        f.psi.b[..4].copy_from_slice(&[0.7, 0.02, 0.1, -0.03]);
        f
    }

    /// Samples (τ, degrees) of a series at 18 points of the cycle (as MFI).
    fn sample(f: &Fourier<f64>, taus: &[f64]) -> Vec<(f64, [f64; 3])> {
        let mut p = Params::<f64>::defaults();
        p[Slot::Family] = Family::Fourier.value();
        p[Slot::Frequency] = 1.0;
        taus.iter()
            .map(|&tau| {
                let a = angles(&p, f, tau);
                (tau, v(&a).map(f64::to_degrees))
            })
            .collect()
    }

    fn assert_series_close(a: &Series<f64>, b: &Series<f64>, tol: f64) {
        assert!((a.a0 - b.a0).abs() < tol, "{a:?} vs {b:?}");
        for k in 0..MAX_FOURIER_TERMS {
            assert!((a.a[k] - b.a[k]).abs() < tol, "a{}: {a:?} vs {b:?}", k + 1);
            assert!((a.b[k] - b.b[k]).abs() < tol, "b{}: {a:?} vs {b:?}", k + 1);
        }
    }

    #[test]
    fn fourier_fit_recovers_coefficients() {
        let known = known_fourier();
        let even: Vec<f64> = (0..18).map(|i| i as f64 / 18.0).collect();
        let mut g = Lcg(11);
        let mut uneven: Vec<f64> = (0..18).map(|_| g.next()).collect();
        uneven.sort_by(f64::total_cmp);
        for taus in [even, uneven] {
            let fit = Fourier::fit(&sample(&known, &taus), 4).unwrap();
            assert_eq!(fit.terms, 4);
            assert_series_close(&fit.phi, &known.phi, 1e-10);
            assert_series_close(&fit.theta, &known.theta, 1e-10);
            assert_series_close(&fit.psi, &known.psi, 1e-10);
        }
        // Too few samples, too many terms, and degenerate times.
        let s = sample(&known, &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
        assert!(Fourier::fit(&s, 4)
            .unwrap_err()
            .to_string()
            .contains("need at least 9"));
        let over = MAX_FOURIER_TERMS + 1;
        assert!(Fourier::fit(&s, over)
            .unwrap_err()
            .to_string()
            .contains(&format!("at most {MAX_FOURIER_TERMS}")));
        let s = sample(&known, &[0.25; 9]);
        assert!(Fourier::fit(&s, 4)
            .unwrap_err()
            .to_string()
            .contains("rank"));
    }

    /// `n` harmonics in every angle with coefficients ∝ 1/k (radians), so that no two
    /// harmonics have the same weight.
    fn harmonics(n: usize) -> Fourier<f64> {
        let mut f = Fourier::zero();
        f.terms = n;
        for (i, s) in [&mut f.phi, &mut f.theta, &mut f.psi]
            .into_iter()
            .enumerate()
        {
            s.a0 = 0.1 * i as f64;
            for k in 0..n {
                let w = 1.0 / (k + 1) as f64;
                s.a[k] = w * (0.6 - 0.2 * i as f64 + 0.01 * k as f64);
                s.b[k] = w * (0.3 + 0.15 * i as f64 - 0.02 * k as f64);
            }
        }
        f
    }

    /// Samples (τ, degrees) of `f` at `m` evenly spaced times, offset from τ = 0.
    fn even(f: &Fourier<f64>, m: usize) -> Vec<(f64, [f64; 3])> {
        (0..m)
            .map(|j| {
                let tau = (j as f64 + 0.3) / m as f64;
                let v = [&f.phi, &f.theta, &f.psi]
                    .map(|s| series_value(s, f.terms, tau).0.to_degrees());
                (tau, v)
            })
            .collect()
    }

    /// The residuals of an N-term series sampled at M even times and fitted with n terms, by
    /// Parseval (discrete orthogonality holds for every harmonic below M/2, so the fit is the
    /// series truncated to n terms, and mean squares are sums over harmonics): angle rms
    /// √(Σ_{k>n} (a_k² + b_k²)/2); with P_k = (2πk)²(a_k² + b_k²)/2 the harmonic's mean squared
    /// rate and g_k the spline's slope factor of `FitReport` (θ = 2πk/M), rate rms
    /// √(Σ_{k≤n} (1 − g_k)² P_k + Σ_{k>n} g_k² P_k). Fitted with n ≥ N terms the angle residual
    /// is round-off, and the rate residual is the spline's alone (θ⁴/180 ≈ 1e-4 of the slope
    /// of the 20th harmonic at M = 240). Parseval's sums are met to 1e-9 (angle) and 1e-7 (rate,
    /// whose residual is a small difference of slopes ~1e4 °/cycle) relative.
    #[test]
    fn fit_residuals_follow_parseval() {
        let (big_n, m) = (20, 240);
        let f = harmonics(big_n);
        let samples = even(&f, m);
        for n in [4, 8, 12, 19, 20, 24, MAX_FOURIER_TERMS] {
            let fit = Fourier::fit(&samples, n).unwrap();
            let report = FitReport::new(&fit, &samples, [true; 3]);
            assert_eq!((report.terms, report.samples), (n, m));
            for (i, s) in [&f.phi, &f.theta, &f.psi].into_iter().enumerate() {
                let r = report.angles[i].unwrap();
                let q = r.rate.unwrap();
                let (mut angle2, mut rate2, mut dropped_amplitude) = (0.0, 0.0, 0.0);
                for k in 1..=big_n {
                    let amp2 = s.a[k - 1].to_degrees().powi(2) + s.b[k - 1].to_degrees().powi(2);
                    let p = (std::f64::consts::TAU * k as f64).powi(2) * amp2 / 2.0;
                    let th = std::f64::consts::TAU * k as f64 / m as f64;
                    let g = 6.0 * th.sin() / (th * (4.0 + 2.0 * th.cos()));
                    if k <= n {
                        rate2 += (1.0 - g).powi(2) * p;
                    } else {
                        angle2 += amp2 / 2.0;
                        rate2 += g * g * p;
                        dropped_amplitude += amp2.sqrt();
                    }
                }
                let ctx = format!("angle {i}, {n} terms: {r:?}");
                if n >= big_n {
                    assert!(r.angle_rms_deg < 1e-10 && r.angle_max_deg < 1e-10, "{ctx}");
                } else {
                    let want = angle2.sqrt();
                    assert!(
                        (r.angle_rms_deg - want).abs() <= 1e-9 * want,
                        "{ctx}: {want}"
                    );
                    assert!(r.angle_max_deg >= r.angle_rms_deg, "{ctx}");
                    assert!(r.angle_max_deg <= dropped_amplitude * (1.0 + 1e-9), "{ctx}");
                }
                let want = rate2.sqrt();
                assert!(
                    (q.rms_deg_per_cycle - want).abs() <= 1e-7 * want,
                    "{ctx}: rate rms {want}"
                );
                assert!(q.max_deg_per_cycle >= q.rms_deg_per_cycle, "{ctx}");
            }
        }
    }

    /// The periodic spline's slopes at uneven knots approach the true slope (h⁴-accurate at
    /// the knots for even spacing, h³ for uneven): 200 random knots of one harmonic are within
    /// 1e-4 of its peak slope 2π. The residual of an exact fit at uneven samples is then the
    /// spline's alone.
    #[test]
    fn spline_slopes_and_uneven_fit() {
        let mut g = Lcg(5);
        let mut t: Vec<f64> = (0..200).map(|_| g.next()).collect();
        t.sort_by(f64::total_cmp);
        let y: Vec<f64> = t.iter().map(|&tau| sin_cyc(tau + 0.1)).collect();
        let m = periodic_spline_slopes(&t, &y);
        let tau2pi = std::f64::consts::TAU;
        for (&tau, &mj) in t.iter().zip(&m) {
            assert!(
                (mj - tau2pi * cos_cyc(tau + 0.1)).abs() < 1e-4 * tau2pi,
                "{tau}: {mj}"
            );
        }
        // A 4-term series at those times, unsorted, fitted exactly.
        let f = harmonics(4);
        let samples: Vec<(f64, [f64; 3])> = t
            .iter()
            .rev()
            .map(|&tau| {
                let v = [&f.phi, &f.theta, &f.psi]
                    .map(|s| series_value(s, f.terms, tau).0.to_degrees());
                (tau, v)
            })
            .collect();
        let fit = Fourier::fit(&samples, 6).unwrap();
        let r = FitReport::new(&fit, &samples, [true, false, true]);
        assert!(r.angles[1].is_none());
        for (a, s) in [
            (r.angles[0].unwrap(), &f.phi),
            (r.angles[2].unwrap(), &f.psi),
        ] {
            assert!(a.angle_max_deg < 1e-10, "{a:?}");
            // Against the bound Σ 2πk |c_k| of the series' slope (≈ 1000 °/cycle): the
            // spline's own error at these random gaps, 2e-4 of it here.
            let peak: f64 = (0..4)
                .map(|k| tau2pi * (k + 1) as f64 * s.a[k].hypot(s.b[k]).to_degrees())
                .sum();
            assert!(
                a.rate.unwrap().max_deg_per_cycle < 1e-3 * peak,
                "{a:?} {peak}"
            );
        }
        let text = r.to_string();
        assert!(text.contains("6 harmonics fitted to 200 samples"), "{text}");
        assert!(text.contains("theta  not in the CSV"), "{text}");
        assert!(
            text.contains("periodic cubic spline through the samples"),
            "{text}"
        );
    }

    fn temp_csv(name: &str, text: &str) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!(
            "flapsweep_kinematics_{}_{name}.csv",
            std::process::id()
        ));
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn fourier_fit_csv() {
        let known = known_fourier();
        let taus: Vec<f64> = (0..18).map(|i| i as f64 / 18.0).collect();
        let s = sample(&known, &taus);
        let mut text = String::from("# sampled MFI-like angles\nt,phi_deg,theta_deg,psi_deg\n");
        let mut no_theta = String::from("t, psi_deg, phi_deg\n");
        for (tau, [phi, theta, psi]) in &s {
            text += &format!("{tau:.17},{phi:.17},{theta:.17},{psi:.17}\n");
            no_theta += &format!("{tau:.17}, {psi:.17}, {phi:.17}\n");
        }
        let path = temp_csv("full", &text);
        let (fit, _) = Fourier::fit_csv(&path, 4).unwrap();
        assert_series_close(&fit.phi, &known.phi, 1e-10);
        assert_series_close(&fit.theta, &known.theta, 1e-10);
        assert_series_close(&fit.psi, &known.psi, 1e-10);
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("no_theta", &no_theta);
        let (fit, report) = Fourier::fit_csv(&path, 4).unwrap();
        assert!(report.angles[1].is_none() && report.angles[0].is_some());
        assert!(
            report.angles[2].unwrap().angle_max_deg < 1e-10,
            "{report:?}"
        );
        assert_series_close(&fit.phi, &known.phi, 1e-10);
        assert_series_close(&fit.theta, &Series::default(), 1e-15);
        assert_series_close(&fit.psi, &known.psi, 1e-10);
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("bad", "t,phi_deg,psi_deg\n0,1,2\n0.5,x,3\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err().to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains("line 3, column 2 (`phi_deg`)"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("range", "t,phi_deg,psi_deg\n0,1,2\n1.0,2,3\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err().to_string();
        assert!(
            e.contains("line 3, column 1 (`t`)") && e.contains("[0, 1)"),
            "{e}"
        );
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("header", "t,phi,psi_deg\n0,1,2\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("`phi_deg`"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("few", "t,phi_deg,psi_deg\n0,1,2\n0.5,2,3\n");
        let e = Fourier::fit_csv(&path, 1).unwrap_err().to_string();
        assert!(e.contains("need at least 3"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let e = Fourier::fit_csv(Path::new("/nonexistent/angles.csv"), 4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/angles.csv"), "{e}");
    }
}

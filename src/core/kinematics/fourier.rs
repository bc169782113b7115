//! `fourier` (MFI Fig. 8): each angle is its own series
//! x(τ) = a0 + Σ_k a_k cos 2πkτ + b_k sin 2πkτ (coefficients in radians, see [`Fourier`]), and
//! the derivatives follow by the chain rule (factor 2πkn). No slot adds to the series.

use super::{harmonic, Jet, Kinematics};
use crate::core::params::{Params, Slot};
use crate::core::real::{cos_cyc, rad, sin_cyc, Real};
use nalgebra::{DMatrix, SVD};
use std::path::Path;

/// Most harmonics a [`Fourier`] series holds.
pub const MAX_FOURIER_TERMS: usize = 8;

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
    pub fn fit_csv(path: &Path, terms: usize) -> Result<Self, String> {
        let file = path.display();
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| format!("{file}: {e}"))?;
        let header = rdr.headers().map_err(|e| format!("{file}: {e}"))?.clone();
        let header_line = header.position().map_or(1, |p| p.line());
        let column = |name: &str| header.iter().position(|h| h == name);
        let need = |name: &str| {
            column(name).ok_or_else(|| {
                format!(
                    "{file}: line {header_line}: no column `{name}` in the header \
                     (expected t,phi_deg,theta_deg,psi_deg; theta_deg is optional)"
                )
            })
        };
        let (ct, cphi, cpsi) = (need("t")?, need("phi_deg")?, need("psi_deg")?);
        let ctheta = column("theta_deg");

        let mut samples = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| format!("{file}: {e}"))?;
            let line = rec.position().map_or(0, |p| p.line());
            let get = |c: usize| -> Result<f64, String> {
                let name = &header[c];
                let col = c + 1;
                let field = rec.get(c).ok_or_else(|| {
                    format!("{file}: line {line}, column {col} (`{name}`): missing value")
                })?;
                let v: f64 = field.parse().map_err(|_| {
                    format!(
                        "{file}: line {line}, column {col} (`{name}`): `{field}` is not a number"
                    )
                })?;
                if !v.is_finite() {
                    return Err(format!(
                        "{file}: line {line}, column {col} (`{name}`): `{field}` is not finite"
                    ));
                }
                Ok(v)
            };
            let t = get(ct)?;
            if !(0.0..1.0).contains(&t) {
                return Err(format!(
                    "{file}: line {line}, column {} (`t`): t = {t} is out of range: \
                     must be the fraction of the cycle, in [0, 1)",
                    ct + 1
                ));
            }
            let theta = match ctheta {
                Some(c) => get(c)?,
                None => 0.0,
            };
            samples.push((t, [get(cphi)?, theta, get(cpsi)?]));
        }
        Self::fit(&samples, terms).map_err(|e| format!("{file}: {e}"))
    }

    /// Least-squares fit of `terms` harmonics to samples (τ, [φ, θ, ψ] in degrees); τ in cycles.
    pub fn fit(samples: &[(f64, [f64; 3])], terms: usize) -> Result<Self, String> {
        if terms > MAX_FOURIER_TERMS {
            return Err(format!(
                "{terms} Fourier terms requested: at most {MAX_FOURIER_TERMS} are supported"
            ));
        }
        let cols = 2 * terms + 1;
        if samples.len() < cols {
            return Err(format!(
                "{} samples cannot determine {terms} harmonics: need at least {cols}",
                samples.len()
            ));
        }
        if let Some((i, _)) = samples
            .iter()
            .enumerate()
            .find(|(_, (t, x))| !t.is_finite() || x.iter().any(|v| !v.is_finite()))
        {
            return Err(format!("sample {} is not finite", i + 1));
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
            return Err(format!(
                "the sample times cannot separate {terms} harmonics (rank {rank} < {cols}): \
                 spread the samples over the cycle"
            ));
        }
        let x = svd.solve(&y, tol)?;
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
    const WGSL: (&'static str, &'static str) = wgsl!("fourier");
    #[inline(always)]
    fn jets<T: Real>(p: &Params<T>, fourier: &Fourier<T>, n: T, tau: T, t: T) -> [Jet<T>; 3] {
        let _ = (p, t);
        family_fourier(fourier, n, tau)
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
        assert!(Fourier::fit(&s, 4).unwrap_err().contains("need at least 9"));
        assert!(Fourier::fit(&s, 9).unwrap_err().contains("at most 8"));
        let s = sample(&known, &[0.25; 9]);
        assert!(Fourier::fit(&s, 4).unwrap_err().contains("rank"));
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
        let fit = Fourier::fit_csv(&path, 4).unwrap();
        assert_series_close(&fit.phi, &known.phi, 1e-10);
        assert_series_close(&fit.theta, &known.theta, 1e-10);
        assert_series_close(&fit.psi, &known.psi, 1e-10);
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("no_theta", &no_theta);
        let fit = Fourier::fit_csv(&path, 4).unwrap();
        assert_series_close(&fit.phi, &known.phi, 1e-10);
        assert_series_close(&fit.theta, &Series::default(), 1e-15);
        assert_series_close(&fit.psi, &known.psi, 1e-10);
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("bad", "t,phi_deg,psi_deg\n0,1,2\n0.5,x,3\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err();
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains("line 3, column 2 (`phi_deg`)"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("range", "t,phi_deg,psi_deg\n0,1,2\n1.0,2,3\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err();
        assert!(
            e.contains("line 3, column 1 (`t`)") && e.contains("[0, 1)"),
            "{e}"
        );
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("header", "t,phi,psi_deg\n0,1,2\n");
        let e = Fourier::fit_csv(&path, 0).unwrap_err();
        assert!(e.contains("line 1") && e.contains("`phi_deg`"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let path = temp_csv("few", "t,phi_deg,psi_deg\n0,1,2\n0.5,2,3\n");
        let e = Fourier::fit_csv(&path, 1).unwrap_err();
        assert!(e.contains("need at least 3"), "{e}");
        std::fs::remove_file(&path).unwrap();

        let e = Fourier::fit_csv(Path::new("/nonexistent/angles.csv"), 4).unwrap_err();
        assert!(e.contains("/nonexistent/angles.csv"), "{e}");
    }
}

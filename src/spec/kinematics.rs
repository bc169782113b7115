//! `[kinematics]`'s keys besides its slots: `preset` (a CH10 Table 1 set) and `fourier` (the
//! series of family "fourier", given as coefficients in degrees or fitted to a CSV), and the
//! checks of the whole kinematics: family "fourier" has its series, and every family's own
//! limits hold at the base and at every axis value.

use super::document::{num_value, section, str_value, Ctx};
use super::{keys, Axis, SpecError};
use crate::core::kinematics::{self, FitReport, Fourier};
use crate::core::params::{Choice, Family, Invalid, Params, Slot};
use std::ops::Range;
use std::path::PathBuf;
use toml_edit::{Item, Table, TableLike};

/// Harmonics in a `fourier` table without `terms`.
pub(super) const DEFAULT_FOURIER_TERMS: usize = 4;

/// The angles of a series, each with the keys `{angle}_a0`, `{angle}_a` and `{angle}_b`.
const ANGLES: [&str; 3] = ["phi", "theta", "psi"];

/// The series, and where it was fitted (the CSV and the fit's residuals) if it was.
pub(super) type FourierAndFit = (Fourier<f64>, Option<(PathBuf, FitReport)>);

/// `kinematics.preset` (into `base`, so that the slots given after it override it) and
/// `kinematics.fourier`.
pub(super) fn parse(
    cx: &Ctx,
    t: Option<&dyn TableLike>,
    base: &mut Params<f64>,
) -> Result<FourierAndFit, SpecError> {
    let Some(t) = t else {
        return Ok((Fourier::zero(), None));
    };
    if let Some((k, item)) = t.get_key_value("preset") {
        let name = str_value(cx, "kinematics.preset", item)?;
        let pairs = kinematics::ch10_preset(&name)
            .map_err(|m| cx.err(item.span().or(k.span()), format!("kinematics.preset: {m}")))?;
        for (slot, v) in pairs {
            base[slot] = v;
        }
    }
    match t.get("fourier") {
        Some(item) => parse_fourier(cx, item),
        None => Ok((Fourier::zero(), None)),
    }
}

/// Family "fourier" (not swept) needs a series.
pub(super) fn check_family(
    cx: &Ctx,
    t: Option<&dyn TableLike>,
    base: &Params<f64>,
    fourier: &Fourier<f64>,
    axes: &[Axis],
) -> Result<(), SpecError> {
    if base.choice(Slot::Family) == Family::Fourier.index()
        && fourier.terms == 0
        && !axes.iter().any(|a| a.slot == Slot::Family)
    {
        let span = t.and_then(|t| t.get("family")).and_then(|i| i.span());
        return Err(cx.err(span, "kinematics.family = \"fourier\" needs `fourier = { csv = \"angles.csv\", terms = 4 }` or `fourier = { terms = N, phi_a0 = …, phi_a = […], phi_b = […], … }`"));
    }
    check_axes_read(cx, t, base, axes)
}

/// Every swept `[kinematics]` slot is read by the family (by one of the swept families): a
/// slot the family ignores would give a map that is flat along its axis.
fn check_axes_read(
    cx: &Ctx,
    t: Option<&dyn TableLike>,
    base: &Params<f64>,
    axes: &[Axis],
) -> Result<(), SpecError> {
    let families: Vec<usize> = match axes.iter().find(|a| a.slot == Slot::Family) {
        Some(a) => a.values.iter().map(|&v| v as usize).collect(),
        None => vec![base.choice(Slot::Family)],
    };
    for a in axes {
        let info = a.slot.info();
        if info.section != "kinematics" || matches!(a.slot, Slot::Family | Slot::Frequency) {
            continue;
        }
        if families
            .iter()
            .any(|&f| kinematics::family_slots(f).contains(&a.slot))
        {
            continue;
        }
        let names: Vec<String> = families
            .iter()
            .filter_map(|&f| Family::from_index(f))
            .map(|f| format!("\"{}\"", f.name()))
            .collect();
        let readers: Vec<String> = Family::ALL
            .iter()
            .filter(|f| kinematics::family_slots(f.index()).contains(&a.slot))
            .map(|f| format!("\"{}\"", f.name()))
            .collect();
        let span = t.and_then(|t| t.get(info.name)).and_then(|i| i.span());
        return Err(cx.err(
            span,
            format!(
                "kinematics.{} is swept, but family {} does not read it: every value would give the same rows; it is read by {}",
                info.name,
                names.join(", "),
                if readers.is_empty() { "no family".to_string() } else { readers.join(", ") }
            ),
        ));
    }
    Ok(())
}

/// [`kinematics::validate`] on the base vector and with each axis at each of its values (the
/// other slots at the base), each error placed at the key it names.
pub(super) fn check_vectors(
    cx: &Ctx,
    root: &Table,
    base: &Params<f64>,
    axes: &[Axis],
) -> Result<(), SpecError> {
    let check = |p: &Params<f64>, what: String| -> Result<(), SpecError> {
        kinematics::validate(p).map_err(|Invalid { slot, message: m }| {
            cx.err(
                span_of_slot(root, slot),
                if what.is_empty() {
                    m
                } else {
                    format!("{m} ({what})")
                },
            )
        })
    };
    check(base, String::new())?;
    for a in axes {
        for v in &a.values {
            let mut p = *base;
            p[a.slot] = *v;
            check(&p, format!("at {} = {}", a.name(), v))?;
        }
    }
    Ok(())
}

/// The place of `slot`'s key (body slots may sit in `[kinematics]` too), or of
/// `kinematics.preset` that set it.
fn span_of_slot(root: &Table, slot: Slot) -> Option<Range<usize>> {
    let info = slot.info();
    for s in [info.section, "kinematics"] {
        if let Some(t) = section(root, s) {
            if let Some((k, item)) = t.get_key_value(info.name) {
                return item.span().or(k.span());
            }
        }
    }
    section(root, "kinematics")?
        .get("preset")
        .and_then(|i| i.span())
}

/// `terms, csv, phi_a0, phi_a, phi_b (and theta_…, psi_…)`: the keys of `kinematics.fourier`,
/// the angles after the first shortened.
fn fourier_keys_text() -> String {
    let [_, rest @ ..] = ANGLES;
    let shown: Vec<&str> = keys::names("kinematics.fourier")
        .filter(|k| !rest.iter().any(|a| k.starts_with(&format!("{a}_"))))
        .collect();
    let others: Vec<String> = rest.iter().map(|a| format!("{a}_…")).collect();
    format!("{} (and {})", shown.join(", "), others.join(", "))
}

/// `kinematics.fourier`: coefficients, or a fit to a CSV (with its residuals).
fn parse_fourier(cx: &Ctx, item: &Item) -> Result<FourierAndFit, SpecError> {
    let t = item
        .as_table_like()
        .ok_or_else(|| cx.err(item.span(), "kinematics.fourier must be a table"))?;
    let terms = match t.get("terms") {
        None => DEFAULT_FOURIER_TERMS,
        Some(v) => match v.as_integer() {
            Some(n) if n >= 1 && n as usize <= kinematics::MAX_FOURIER_TERMS => n as usize,
            _ => {
                return Err(cx.err(
                    v.span(),
                    format!(
                        "kinematics.fourier.terms must be a whole number from 1 to {}",
                        kinematics::MAX_FOURIER_TERMS
                    ),
                ))
            }
        },
    };
    for (key, v) in t.iter() {
        if !keys::names("kinematics.fourier").any(|k| k == key) {
            return Err(cx.err(
                v.span(),
                format!(
                    "unknown key `kinematics.fourier.{key}`: allowed are {}, in degrees",
                    fourier_keys_text()
                ),
            ));
        }
    }
    if let Some(c) = t.get("csv") {
        let rel = str_value(cx, "kinematics.fourier.csv", c)?;
        let path = cx.dir.join(rel);
        let (fit, report) = Fourier::fit_csv(&path, terms)
            .map_err(|m| cx.err(c.span(), format!("kinematics.fourier.csv: {m}")))?;
        return Ok((fit, Some((path, report))));
    }
    let mut f = Fourier::zero();
    f.terms = terms;
    for (name, series) in ANGLES
        .into_iter()
        .zip([&mut f.phi, &mut f.theta, &mut f.psi])
    {
        if let Some(v) = t.get(&format!("{name}_a0")).and_then(|i| i.as_value()) {
            series.a0 = num_value(cx, &format!("kinematics.fourier.{name}_a0"), v)?.to_radians();
        }
        for (suffix, out) in [("a", &mut series.a), ("b", &mut series.b)] {
            let key = format!("kinematics.fourier.{name}_{suffix}");
            let Some(item) = t.get(&format!("{name}_{suffix}")) else {
                continue;
            };
            let arr = item.as_array().ok_or_else(|| {
                cx.err(
                    item.span(),
                    format!("{key} must be a list of {terms} numbers"),
                )
            })?;
            if arr.len() > terms {
                return Err(cx.err(
                    item.span(),
                    format!("{key} has {} numbers but terms = {terms}", arr.len()),
                ));
            }
            for (i, v) in arr.iter().enumerate() {
                out[i] = num_value(cx, &key, v)?.to_radians();
            }
        }
    }
    Ok((f, None))
}

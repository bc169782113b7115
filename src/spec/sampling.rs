//! `[sampling]`: every combination of the axes (`grid`), or `count` points drawn at random or
//! from the Sobol' sequence, what those modes need of the axes, and a grid that fits its count.

use super::document::{either, key_span, str_value, suggest, Ctx};
use super::keys::{self, SAMPLING_MODES};
use super::{Axis, Sampling, SpecError};
use crate::sampling::sobol;
use toml_edit::TableLike;

/// The mode without `mode`.
pub(super) const DEFAULT_MODE: &str = "grid";
/// The seed without `seed`.
pub(super) const DEFAULT_SEED: u64 = 0;

/// `[sampling]`, or a grid without it.
pub(super) fn parse(cx: &Ctx, t: Option<&dyn TableLike>) -> Result<Sampling, SpecError> {
    let Some(t) = t else {
        return Ok(Sampling::Grid);
    };
    for (key, v) in t.iter() {
        if !keys::names("sampling").any(|k| k == key) {
            return Err(cx.err(
                v.span().or(key_span(t, key)),
                format!(
                    "unknown key `sampling.{key}`{}",
                    suggest(key, keys::names("sampling"))
                ),
            ));
        }
    }
    let mode = match t.get("mode") {
        None => DEFAULT_MODE.to_string(),
        Some(m) => str_value(cx, "sampling.mode", m)?,
    };
    let mode_span = || t.get("mode").and_then(|m| m.span());
    // `sampling.k`, at least `min`; without a default the mode needs it.
    let int = |k: &str, min: i64, default: Option<u64>| -> Result<u64, SpecError> {
        match t.get(k) {
            None => default.ok_or_else(|| {
                cx.err(
                    mode_span(),
                    format!(
                        "sampling.mode = \"{mode}\" needs sampling.{k} (a whole number ≥ 1: how many points)"
                    ),
                )
            }),
            Some(v) => match v.as_integer() {
                Some(n) if n >= min => Ok(n as u64),
                _ => Err(cx.err(
                    v.span(),
                    format!("sampling.{k} must be a whole number ≥ {min}"),
                )),
            },
        }
    };
    let count = || int("count", 1, None);
    let seed = || int("seed", 0, Some(DEFAULT_SEED));
    match mode.as_str() {
        "grid" => Ok(Sampling::Grid),
        "random" => Ok(Sampling::Random {
            count: count()?,
            seed: seed()?,
        }),
        "sobol" => Ok(Sampling::Sobol {
            count: count()?,
            seed: seed()?,
        }),
        other => Err(cx.err(
            mode_span(),
            format!(
                "sampling.mode = \"{other}\" is unknown: choose {}{}",
                either(SAMPLING_MODES),
                suggest(other, SAMPLING_MODES.iter().copied())
            ),
        )),
    }
}

/// What the drawn modes need: Sobol' direction numbers for every axis and indices that fit
/// their bits, and log axes above 0 (a log axis is drawn log-uniformly).
pub(super) fn check_axes(
    cx: &Ctx,
    t: Option<&dyn TableLike>,
    sampling: Sampling,
    axes: &[Axis],
) -> Result<(), SpecError> {
    if let Sampling::Sobol { count, .. } = sampling {
        let span = t.and_then(|t| t.get("mode")).and_then(|i| i.span());
        if axes.len() > sobol::MAX_DIMS {
            return Err(cx.err(span, format!(
                "sampling.mode = \"sobol\" takes at most {} axes (the direction numbers shipped); this spec sweeps {}: use mode = \"random\"",
                sobol::MAX_DIMS,
                axes.len()
            )));
        }
        if count > 1 << sobol::BITS {
            return Err(cx.err(span, format!("sampling.count = {count} is out of range for \"sobol\": at most 2³² points (the sequence uses 32-bit indices)")));
        }
    }
    Ok(())
}

/// A grid's combinations are counted in a u64.
pub(super) fn grid_size(cx: &Ctx, sampling: Sampling, axes: &[Axis]) -> Result<(), SpecError> {
    let fits = axes
        .iter()
        .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64))
        .is_some();
    if fits || !matches!(sampling, Sampling::Grid) {
        return Ok(());
    }
    let sizes: Vec<String> = axes
        .iter()
        .map(|a| format!("{} ({})", a.name(), a.values.len()))
        .collect();
    Err(cx.err(
        None,
        format!(
            "the grid has more than 2⁶⁴ combinations ({}): sweep fewer values, or use [sampling] mode = \"random\" or \"sobol\" with a count",
            sizes.join(" × ")
        ),
    ))
}

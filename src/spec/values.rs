//! A slot's value in the spec: one value, a list, a range `{ from, to, steps }` or
//! `{ from, to, step }` (optionally `spacing = "log"`), each checked against the slot's allowed
//! values; and a vector key's one number per component.

use super::document::{num_value, one_of, show, suggest, Ctx};
use super::{Axis, SpecError, MAX_AXIS_VALUES};
use crate::core::params::{self, Kind, Slot};
use crate::sampling::linspace;
use std::ops::Range;
use toml_edit::{InlineTable, Item, Value};

/// The keys of a range.
const RANGE_KEYS: [&str; 5] = ["from", "to", "steps", "step", "spacing"];

/// Slack on `(to − from) / step`, so that a step that divides the range up to rounding reaches
/// `to`.
const STEP_SLACK: f64 = 1e-9;

/// [`params::check`] at `span`, with the allowed range added where its message lacks one
/// (NaN, ±∞).
fn check(cx: &Ctx, span: Option<Range<usize>>, slot: Slot, x: f64) -> Result<(), SpecError> {
    params::check(slot, x).map_err(|params::Invalid { message: m, .. }| {
        let m = match slot.info().kind {
            Kind::Real { .. } if !m.contains("must be") => {
                format!("{m}; allowed: {}", allowed_text(slot))
            }
            _ => m,
        };
        cx.err(span, m)
    })
}

/// A real slot's bounds in words, "> 0 Hz", "0 … 360 deg", "≥ 0 m/s", or `None` when it has
/// none; a choice's or a flag's values.
pub(super) fn bounds_text(s: Slot) -> Option<String> {
    let i = s.info();
    match i.kind {
        Kind::Choice(names) => Some(one_of(names)),
        Kind::Bool => Some("true or false".into()),
        Kind::Real { min, max } => match (min.is_finite(), max.is_finite()) {
            (true, true) => Some(format!("{min} … {max} {}", i.unit)),
            (true, false) if min == f64::MIN_POSITIVE => Some(format!("> 0 {}", i.unit)),
            (true, false) => Some(format!("≥ {min} {}", i.unit)),
            _ => None,
        },
    }
}

/// What a slot accepts, in words: "> 0 Hz", "0 … 360 deg", "one of …", "any value in deg".
fn allowed_text(s: Slot) -> String {
    bounds_text(s)
        .unwrap_or_else(|| format!("any value in {}", s.info().unit))
        .trim_end()
        .to_string()
}

/// One slot's value(s).
pub(super) fn parse_slot(cx: &Ctx, sec: &str, slot: Slot, item: &Item) -> Result<Axis, SpecError> {
    let info = slot.info();
    let key = format!("{sec}.{}", info.name);
    let Some(value) = item.as_value() else {
        return Err(cx.err(
            item.span(),
            format!("{key} must be a value, a list or {{ from, to, steps }}, not a table"),
        ));
    };
    let one = |v: &Value| -> Result<f64, SpecError> {
        let x = match info.kind {
            Kind::Real { .. } => num_value(cx, &key, v)?,
            Kind::Choice(names) => {
                let s = v.as_str().ok_or_else(|| {
                    cx.err(
                        v.span(),
                        format!(
                            "{key} must be {}, not {}",
                            one_of(names),
                            v.to_string().trim()
                        ),
                    )
                })?;
                names.iter().position(|n| *n == s).ok_or_else(|| {
                    cx.err(
                        v.span(),
                        format!(
                            "{key} = \"{s}\" is unknown: choose {}{}",
                            one_of(names),
                            suggest(s, names.iter().copied())
                        ),
                    )
                })? as f64
            }
            Kind::Bool => v.as_bool().ok_or_else(|| {
                cx.err(
                    v.span(),
                    format!("{key} must be true or false, not {}", v.to_string().trim()),
                )
            })? as u8 as f64,
        };
        check(cx, v.span(), slot, x)?;
        Ok(x)
    };
    let span = value.span();
    let (values, log, continuous) = match value {
        Value::Array(arr) => {
            if arr.is_empty() {
                return Err(cx.err(
                    span,
                    format!("{key} = [] is empty: give at least one value"),
                ));
            }
            let values = arr.iter().map(one).collect::<Result<Vec<_>, _>>()?;
            (values, false, false)
        }
        Value::InlineTable(t) => {
            if !matches!(info.kind, Kind::Real { .. }) {
                return Err(cx.err(
                    span,
                    format!("{key} is categorical: give a value or a list, not a range"),
                ));
            }
            parse_range(cx, &key, slot, t)?
        }
        v => (vec![one(v)?], false, false),
    };
    Ok(Axis {
        slot,
        values,
        log,
        continuous,
    })
}

/// A vector key (`lift_coefficients = [c0, c1]`, [`params::VECTOR_KEYS`]): exactly one number
/// per component. A list of axis values is a component's own key (`"lift_coefficients[0]"`).
pub(super) fn parse_vector(
    cx: &Ctx,
    sec: &str,
    key: &str,
    parts: &[Slot],
    item: &Item,
) -> Result<Vec<f64>, SpecError> {
    let n = parts.len();
    let sweep_hint = format!(
        "to sweep a component, give it its own key, e.g. `\"{}\" = [0.1, 0.2, 0.3]`",
        parts[0].info().name
    );
    let arr = item.as_value().and_then(Value::as_array).ok_or_else(|| {
        cx.err(
            item.span(),
            format!(
                "{sec}.{key} must be a list of {n} numbers [{}], not {}; {sweep_hint}",
                (0..n)
                    .map(|i| format!("x{i}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                show(item)
            ),
        )
    })?;
    if arr.len() != n {
        return Err(cx.err(
            item.span(),
            format!(
                "{sec}.{key} takes exactly {n} numbers (the vector), not {}; {sweep_hint}",
                arr.len()
            ),
        ));
    }
    parts
        .iter()
        .zip(arr.iter())
        .map(|(&slot, v)| {
            let comp = format!("{sec}.{}", slot.info().name);
            let x = match v {
                Value::Integer(_) | Value::Float(_) => num_value(cx, &comp, v)?,
                _ => {
                    return Err(cx.err(
                        v.span(),
                        format!(
                            "{comp} (in {sec}.{key}) must be one number, not {}; {sweep_hint}",
                            v.to_string().trim()
                        ),
                    ))
                }
            };
            check(cx, v.span(), slot, x)?;
            Ok(x)
        })
        .collect()
}

/// `{ from, to, steps }`, `{ from, to, step }`, optionally `spacing = "log"`.
fn parse_range(
    cx: &Ctx,
    key: &str,
    slot: Slot,
    t: &InlineTable,
) -> Result<(Vec<f64>, bool, bool), SpecError> {
    let span = t.span();
    for (k, v) in t.iter() {
        if !RANGE_KEYS.contains(&k) {
            return Err(cx.err(
                v.span().or(span.clone()),
                format!("unknown key `{k}` in {key}{}", suggest(k, RANGE_KEYS)),
            ));
        }
    }
    let get = |k: &str| -> Result<Option<f64>, SpecError> {
        t.get(k)
            .map(|v| num_value(cx, &format!("{key}.{k}"), v))
            .transpose()
    };
    let from =
        get("from")?.ok_or_else(|| cx.err(span.clone(), format!("{key}: a range needs `from`")))?;
    let to =
        get("to")?.ok_or_else(|| cx.err(span.clone(), format!("{key}: a range needs `to`")))?;
    let log = match t.get("spacing") {
        None => false,
        Some(v) => match v.as_str() {
            Some("linear") => false,
            Some("log") => true,
            _ => {
                return Err(cx.err(
                    v.span(),
                    format!(
                        "{key}.spacing must be \"linear\" or \"log\", not {}",
                        v.to_string().trim()
                    ),
                ))
            }
        },
    };
    for (name, x) in [("from", from), ("to", to)] {
        check(cx, span.clone(), slot, x).map_err(|mut e| {
            e.message = format!("{} (in `{name}`)", e.message);
            e
        })?;
    }
    if !(to - from).is_finite() {
        return Err(cx.err(
            span,
            format!("{key}: the range from {from} to {to} spans more than the largest number (about 1.8e308): give a narrower range"),
        ));
    }
    if log && (from <= 0.0 || to <= 0.0) {
        return Err(cx.err(
            span,
            format!("{key}: a log axis must stay above 0, but it runs from {from} to {to}"),
        ));
    }
    let values = match (t.get("steps"), t.get("step")) {
        (Some(_), Some(_)) => {
            return Err(cx.err(span, format!("{key}: give `steps` or `step`, not both")))
        }
        (Some(v), None) => {
            let n = v.as_integer().ok_or_else(|| {
                cx.err(
                    v.span(),
                    format!(
                        "{key}.steps must be a whole number ≥ 1, not {}",
                        v.to_string().trim()
                    ),
                )
            })?;
            if n < 1 {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.steps = {n} is out of range: must be ≥ 1"),
                ));
            }
            if n == 1 && from != to {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.steps = 1 but from ≠ to: use steps ≥ 2, or a single value"),
                ));
            }
            if n as u64 > MAX_AXIS_VALUES {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.steps = {n} is out of range: one axis may have at most {MAX_AXIS_VALUES} values (10⁸)"),
                ));
            }
            let n = n as usize;
            if log {
                // In the log, with the top end exact.
                let mut v: Vec<f64> = linspace(from.ln(), to.ln(), n)
                    .into_iter()
                    .map(f64::exp)
                    .collect();
                v[n - 1] = to;
                v
            } else {
                linspace(from, to, n)
            }
        }
        (None, Some(v)) => {
            if log {
                return Err(cx.err(
                    v.span(),
                    format!("{key}: a log axis takes `steps`, not `step`"),
                ));
            }
            let step = num_value(cx, &format!("{key}.step"), v)?;
            if step == 0.0 || !step.is_finite() {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.step = {step} must be a finite non-zero number"),
                ));
            }
            if (to - from) * step < 0.0 {
                return Err(cx.err(v.span(), format!("{key}: from = {from}, to = {to} with step = {step} never reaches `to`: the step must have the sign of to − from")));
            }
            // Counted in f64 first: a tiny step gives more values than a u64 holds.
            let n = ((to - from) / step + STEP_SLACK).floor() + 1.0;
            if n.is_nan() || n > MAX_AXIS_VALUES as f64 {
                return Err(cx.err(
                    v.span(),
                    format!("{key}.step = {step}: from {from} to {to} makes {n:.3e} values, more than one axis may have ({MAX_AXIS_VALUES}, 10⁸): give a larger step"),
                ));
            }
            (0..n as u64).map(|i| from + step * i as f64).collect()
        }
        (None, None) => return Err(cx.err(span, format!("{key}: a range needs `steps` or `step`"))),
    };
    Ok((values, log, true))
}

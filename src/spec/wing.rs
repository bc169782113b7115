//! `[wing]`: a preset, a planform of a given size, or a tabulated wing (`csv`, whose `x_le_m`
//! column is a measured rotation axis), with an optional straight `axis_line`; and the check
//! that the rotation axis is given once (docs/MODEL.md §3).

use super::document::{either, key_span, num_value, str_value, suggest, Ctx};
use super::keys::{self, PLANFORMS};
use super::values::parse_slot;
use super::SpecError;
use crate::core::params::Slot;
use crate::core::wing::{AxisLine, LeadingEdge, Planform, Wing, WingError};
use toml_edit::{Item, TableLike};

/// The wing of a spec without `preset`, `planform` or `csv`.
pub(super) const DEFAULT_PRESET: &str = "robofly";

/// The wing, its axis line and its measured axis (`x_le_m` column), if given.
pub(super) type WingAndAxis = (Wing, Option<AxisLine>, Option<LeadingEdge>);

/// The preset [`DEFAULT_PRESET`].
fn default_wing() -> Wing {
    Wing::preset(DEFAULT_PRESET).expect("the default preset exists")
}

/// `[wing]`, or the default preset without it.
pub(super) fn parse(cx: &Ctx, t: Option<&dyn TableLike>) -> Result<WingAndAxis, SpecError> {
    let Some(t) = t else {
        return Ok((default_wing(), None, None));
    };
    let span_of = |k: &str| t.get(k).and_then(|i| i.span()).or(key_span(t, k));
    let allowed = keys::accepted("wing");
    for (key, _) in t.iter() {
        if !allowed.contains(&key) {
            return Err(cx.err(
                key_span(t, key),
                format!(
                    "unknown key `wing.{key}`{}; allowed are {}",
                    suggest(key, allowed.iter().copied()),
                    allowed.join(", ")
                ),
            ));
        }
    }
    let num = |k: &str| -> Result<Option<f64>, SpecError> {
        match t.get(k) {
            None => Ok(None),
            Some(item) => match item.as_value() {
                Some(v) => num_value(cx, &format!("wing.{k}"), v).map(Some),
                None => Err(cx.err(item.span(), format!("wing.{k} must be a number"))),
            },
        }
    };
    let mut leading_edge = None;
    let mut wing = match (t.get("preset"), t.get("planform"), t.get("csv")) {
        (Some(p), None, None) => {
            let name = str_value(cx, "wing.preset", p)?;
            Wing::preset(&name).map_err(|m| cx.err(p.span(), format!("wing.preset: {m}")))?
        }
        (None, _, Some(c)) => {
            let rel = str_value(cx, "wing.csv", c)?;
            let path = cx.dir.join(&rel);
            let (w, le) =
                Wing::read_csv(&path).map_err(|m| cx.err(c.span(), format!("wing.csv: {m}")))?;
            // The table fixes the size: R, c̄ (and x_le) are not stretched by the slots.
            for slot in [Slot::WingLength, Slot::MeanChord] {
                let key = slot.info().name;
                if t.contains_key(key) {
                    return Err(cx.err(
                        key_span(t, key),
                        format!(
                            "wing.{key} cannot be given with wing.csv: a tabulated wing's size is its table's (R = {} m, c̄ = S/R = {} m from {rel}); scale the r, chord and x_le columns of the file instead",
                            w.length_m, w.mean_chord_m
                        ),
                    ));
                }
            }
            if le.is_some() && t.contains_key("axis_line") {
                return Err(cx.err(
                    key_span(t, "axis_line"),
                    format!("wing.axis_line and the x_le_m column of wing.csv ({rel}) both give the rotation axis: keep one"),
                ));
            }
            leading_edge = le;
            w
        }
        (None, Some(p), None) => {
            let kind = str_value(cx, "wing.planform", p)?;
            let planform = match kind.as_str() {
                "rectangular" => Planform::Rectangular,
                "elliptic" => Planform::Elliptic,
                "beta" => Planform::Beta {
                    r1_hat: num("r1_hat")?
                        .ok_or_else(|| cx.err(p.span(), "wing.planform = \"beta\" needs wing.r1_hat (a fraction of the wing length, 0 … 1)"))?,
                    r2_hat: num("r2_hat")?
                        .ok_or_else(|| cx.err(p.span(), "wing.planform = \"beta\" needs wing.r2_hat (a fraction of the wing length, 0 … 1)"))?,
                },
                other => {
                    return Err(cx.err(p.span(), format!("wing.planform = \"{other}\" is unknown: choose {} (or give `csv` for a tabulated chord, or `preset`){}", either(PLANFORMS), suggest(other, PLANFORMS.iter().copied()))));
                }
            };
            let length = first_value(cx, t, Slot::WingLength)?.ok_or_else(|| {
                cx.err(
                    p.span(),
                    format!(
                        "wing.planform = \"{kind}\" needs wing.length_m (the wing length R, > 0 m)"
                    ),
                )
            })?;
            let chord = first_value(cx, t, Slot::MeanChord)?.ok_or_else(|| {
                cx.err(
                    p.span(),
                    format!("wing.planform = \"{kind}\" needs wing.mean_chord_m (the mean chord S/R, > 0 m)"),
                )
            })?;
            Wing {
                name: kind.clone(),
                planform,
                length_m: length,
                mean_chord_m: chord,
                root_offset_m: 0.0,
            }
        }
        (None, None, None) => default_wing(),
        _ => {
            return Err(cx.err(
                t.iter().next().and_then(|(k, _)| span_of(k)),
                "wing: give one of `preset`, `planform` or `csv`",
            ))
        }
    };
    if let Some(off) = num("root_offset_m")? {
        wing.root_offset_m = off;
    }
    wing.validate()
        .map_err(|m| cx.err(None, format!("wing: {m}")))?;
    let axis_line = t
        .get("axis_line")
        .map(|item| parse_axis_line(cx, item))
        .transpose()?;
    Ok((wing, axis_line, leading_edge))
}

/// `wing.axis_line = { angle_deg = …, point_m = [x, y] }`.
fn parse_axis_line(cx: &Ctx, item: &Item) -> Result<AxisLine, SpecError> {
    let tl = item.as_table_like().ok_or_else(|| {
        cx.err(
            item.span(),
            "wing.axis_line must be { angle_deg = …, point_m = [x, y] }",
        )
    })?;
    for (key, _) in tl.iter() {
        if !keys::names("wing.axis_line").any(|k| k == key) {
            return Err(cx.err(
                key_span(tl, key),
                format!(
                    "unknown key `wing.axis_line.{key}`{}; allowed are {}",
                    suggest(key, keys::names("wing.axis_line")),
                    keys::listed("wing.axis_line")
                ),
            ));
        }
    }
    let angle = tl
        .get("angle_deg")
        .and_then(|v| v.as_value())
        .map(|v| num_value(cx, "wing.axis_line.angle_deg", v))
        .transpose()?
        .unwrap_or(0.0);
    let point = match tl.get("point_m").and_then(|v| v.as_array()) {
        Some(a) if a.len() == 2 => [
            num_value(cx, "wing.axis_line.point_m", a.get(0).unwrap())?,
            num_value(cx, "wing.axis_line.point_m", a.get(1).unwrap())?,
        ],
        _ => {
            return Err(cx.err(
                item.span(),
                "wing.axis_line.point_m must be [x, y] in metres",
            ))
        }
    };
    let line = AxisLine {
        angle_deg: angle,
        point_m: point,
    };
    line.validate().map_err(|e| match e {
        WingError::Axis { field, message } => cx.err(
            tl.get(field).and_then(|i| i.span()).or(item.span()),
            format!("wing.axis_line.{message}"),
        ),
        other => cx.err(item.span(), other.to_string()),
    })?;
    Ok(line)
}

/// The first value of a possibly-swept wing size slot (the planform is built at that size).
fn first_value(cx: &Ctx, t: &dyn TableLike, slot: Slot) -> Result<Option<f64>, SpecError> {
    t.get(slot.info().name)
        .map(|item| Ok(parse_slot(cx, "wing", slot, item)?.values[0]))
        .transpose()
}

/// One source of the rotation axis: `[model] axis` (when written), `wing.axis_line` or the
/// `x_le_m` column of the wing CSV (docs/MODEL.md §3).
pub(super) fn check_one_axis(
    cx: &Ctx,
    model: Option<&dyn TableLike>,
    (_, axis_line, leading_edge): &WingAndAxis,
) -> Result<(), SpecError> {
    let Some((key, item)) = model.and_then(|t| t.get_key_value(Slot::Axis.info().name)) else {
        return Ok(());
    };
    let other = match (axis_line, leading_edge) {
        (Some(_), _) => "wing.axis_line",
        (_, Some(_)) => "the x_le_m column of wing.csv",
        _ => return Ok(()),
    };
    Err(cx.err(
        key.span().or(item.span()),
        format!("model.axis and {other} both give the rotation axis: keep one (model.axis is a constant x̂0; {other} gives each blade element its own x̂0)"),
    ))
}

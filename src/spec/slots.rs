//! The slots of `[fluid]`, `[kinematics]`, `[body]`, `[model]` and the wing's size in `[wing]`:
//! each key a single value (into the base vector) or a sweep axis, the vector keys, and the
//! checks between keys (a slot given twice, the flight given both ways, coefficients that the
//! chosen set ignores).

use super::document::{key_span, num_value, section, suggest, Ctx};
use super::keys::{self, section_slots, vector_keys};
use super::values::{parse_slot, parse_vector};
use super::{Axis, SpecError};
use crate::core::params::{Choice, Params, Slot, Translational, VECTOR_KEYS};
use toml_edit::{Table, TableLike};

/// The sections holding only slots (and, in `[kinematics]`, the keys of [`keys::KEYS`]).
const SLOT_SECTIONS: [&str; 4] = ["fluid", "kinematics", "body", "model"];

/// Reads every slot key into `base` (one value) or the returned axes (several).
pub(super) fn parse(
    cx: &Ctx,
    root: &Table,
    base: &mut Params<f64>,
) -> Result<Vec<Axis>, SpecError> {
    let mut axes: Vec<Axis> = Vec::new();
    // Slots given by a key so far (a vector key and its component's key clash).
    let mut given: Vec<Slot> = Vec::new();
    for sec in SLOT_SECTIONS {
        let Some(t) = section(root, sec) else {
            continue;
        };
        let slots = section_slots(sec);
        for (key, item) in t.iter() {
            let span = key_span(t, key);
            if keys::names(sec).any(|k| k == key) {
                continue;
            }
            if let Some((_, parts)) = vector_keys(sec).find(|(name, _)| *name == key) {
                let values = parse_vector(cx, sec, key, parts, item)?;
                for (&slot, v) in parts.iter().zip(values) {
                    if given.contains(&slot) {
                        return Err(cx.err(span, format!("`{key}` and `{}` are both given: give the vector or its components, not both", slot.info().name)));
                    }
                    given.push(slot);
                    base[slot] = v;
                }
                continue;
            }
            let Some(slot) = slots.iter().copied().find(|s| s.info().name == key) else {
                return Err(cx.err(
                    span,
                    format!(
                        "unknown key `{sec}.{key}`{}; `flapsweep params` lists every key",
                        suggest(key, keys::accepted(sec))
                    ),
                ));
            };
            if axes.iter().any(|a| a.slot == slot) || given.contains(&slot) {
                return Err(cx.err(
                    span,
                    format!("`{key}` is given twice (or also by its vector key)"),
                ));
            }
            given.push(slot);
            put(base, &mut axes, parse_slot(cx, sec, slot, item)?);
        }
    }
    check_flight(cx, root)?;
    // Wing size axes.
    if let Some(t) = section(root, "wing") {
        for slot in [Slot::WingLength, Slot::MeanChord] {
            if let Some(item) = t.get(slot.info().name) {
                put(base, &mut axes, parse_slot(cx, "wing", slot, item)?);
            }
        }
    }
    Ok(axes)
}

/// `body.drag_area_m2` (a key of [`keys::KEYS`], not a slot): a finite number ≥ 0, 0 if absent.
pub(super) fn drag_area(cx: &Ctx, t: Option<&dyn TableLike>) -> Result<f64, SpecError> {
    let Some(item) = t.and_then(|t| t.get("drag_area_m2")) else {
        return Ok(0.0);
    };
    let bad = |v: String| {
        cx.err(
            item.span(),
            format!("body.drag_area_m2 must be a number ≥ 0 (m^2), not {v}"),
        )
    };
    let v = match item.as_value() {
        Some(v) => num_value(cx, "body.drag_area_m2", v)?,
        None => return Err(bad(item.type_name().to_string())),
    };
    if !(v.is_finite() && v >= 0.0) {
        return Err(bad(v.to_string()));
    }
    Ok(v)
}

/// A slot's one value into the base, or its values as an axis.
fn put(base: &mut Params<f64>, axes: &mut Vec<Axis>, axis: Axis) {
    if axis.values.len() == 1 {
        base[axis.slot] = axis.values[0];
    } else {
        axes.push(axis);
    }
}

/// The flight through the air is given once: in the lab frame (docs/MODEL.md §10), or as
/// stroke-plane components of the body velocity.
fn check_flight(cx: &Ctx, root: &Table) -> Result<(), SpecError> {
    for lab in [Slot::FlightSpeed, Slot::ClimbAngle] {
        let Some((key, item)) =
            section(root, "fluid").and_then(|t| t.get_key_value(lab.info().name))
        else {
            continue;
        };
        for old in [Slot::BodyVelocityX, Slot::BodyVelocityZ] {
            if section(root, "body").is_some_and(|t| t.contains_key(old.info().name)) {
                return Err(cx.err(
                    key.span().or(item.span()),
                    format!(
                        "fluid.{} and body.{} both give the body's velocity through the air: give the flight in the lab frame (fluid.flight_speed_m_s, fluid.climb_angle_deg, with body.stroke_plane_angle_deg) or its stroke-plane components (body.body_velocity_x_m_s, body.body_velocity_z_m_s), not both",
                        lab.info().name,
                        old.info().name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The Dickinson-form coefficients do nothing under another set: refuse them there.
pub(super) fn check_dickinson_form(
    cx: &Ctx,
    root: &Table,
    base: &Params<f64>,
    axes: &[Axis],
) -> Result<(), SpecError> {
    let form = Translational::DickinsonForm.value::<f64>();
    let form_possible = base[Slot::Translational] == form
        || axes
            .iter()
            .any(|a| a.slot == Slot::Translational && a.values.contains(&form));
    let Some(t) = section(root, "model").filter(|_| !form_possible) else {
        return Ok(());
    };
    for (name, parts) in VECTOR_KEYS {
        let keys = std::iter::once(*name).chain(parts.iter().map(|s| s.info().name));
        for key in keys {
            if let Some((k, _)) = t.get_key_value(key) {
                return Err(cx.err(k.span(), format!("model.{key} is used only with model.translational = \"dickinson-form\" (C_L = c0 + c1 sin(2.13α − 7.20°), C_D = d0 + d1 cos(2.04α − 9.82°)); this spec's set ignores it")));
            }
        }
    }
    Ok(())
}

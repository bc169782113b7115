//! `[resolution]`: how finely a wingbeat is sampled in time and the wing cut into blade
//! elements.

use super::document::{key_span, show, suggest, Ctx};
use super::{keys, SpecError, MAX_BLADE_ELEMENTS, MAX_TIME_SAMPLES};
use toml_edit::TableLike;

/// Time samples per wingbeat without `time_samples`.
pub(super) const DEFAULT_TIME_SAMPLES: usize = 128;
/// Blade elements without `blade_elements`.
pub(super) const DEFAULT_BLADE_ELEMENTS: usize = 16;

/// The time samples and blade elements.
pub(super) fn parse(cx: &Ctx, t: Option<&dyn TableLike>) -> Result<(usize, usize), SpecError> {
    let mut time_samples = DEFAULT_TIME_SAMPLES;
    let mut blade_elements = DEFAULT_BLADE_ELEMENTS;
    let Some(t) = t else {
        return Ok((time_samples, blade_elements));
    };
    for (key, item) in t.iter() {
        let span = item.span().or(key_span(t, key));
        let (target, max) = match key {
            "time_samples" => (&mut time_samples, MAX_TIME_SAMPLES),
            "blade_elements" => (&mut blade_elements, MAX_BLADE_ELEMENTS),
            _ => {
                return Err(cx.err(
                    key_span(t, key),
                    format!(
                        "unknown key `resolution.{key}`{}",
                        suggest(key, keys::names("resolution"))
                    ),
                ))
            }
        };
        let v = item.as_integer().ok_or_else(|| {
            cx.err(
                span.clone(),
                format!(
                    "resolution.{key} must be a whole number from 1 to {max}, not {}",
                    show(item)
                ),
            )
        })?;
        if v < 1 || v as usize > max {
            return Err(cx.err(
                span,
                format!("resolution.{key} = {v} is out of range: must be from 1 to {max}"),
            ));
        }
        *target = v as usize;
    }
    Ok((time_samples, blade_elements))
}

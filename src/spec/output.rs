//! The spec's `[output]` table: the reductions of a sweep (`keep`, `top`, `by`, `min`,
//! `pareto`, `summary`), the same keys as the `sweep` flags (which override them). Only the
//! text is checked here; the expressions are compiled against the sweep's columns by
//! `reduce::Reducer::new`, before the sweep starts.

use super::document::{key_span, show, suggest, Ctx};
use super::{keys, SpecError};
use toml_edit::TableLike;

/// The reductions asked for.
/// As a record, it is what `reductions.json` writes under `request`.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Output {
    /// A condition: only the rows where it holds are written.
    pub keep: Option<String>,
    /// How many best rows to keep, ranked by `by`.
    pub top: Option<usize>,
    pub by: Option<String>,
    /// Rank `top` by the smallest `by` instead of the largest.
    pub min: bool,
    /// `"max:a,min:b[,…]"`: the objectives of a Pareto front.
    pub pareto: Option<String>,
    /// Write a summary of every output.
    pub summary: bool,
}

/// `[output]`, or no reductions without it.
pub(super) fn parse(cx: &Ctx, t: Option<&dyn TableLike>) -> Result<Output, SpecError> {
    let mut out = Output::default();
    let Some(t) = t else {
        return Ok(out);
    };
    for (key, item) in t.iter() {
        let span = item.span().or(key_span(t, key));
        let text = || {
            item.as_str().map(str::to_string).ok_or_else(|| {
                cx.err(
                    span.clone(),
                    format!(
                        "output.{key} must be a string (an expression), not {}",
                        show(item)
                    ),
                )
            })
        };
        let flag = || {
            item.as_bool().ok_or_else(|| {
                cx.err(
                    span.clone(),
                    format!("output.{key} must be true or false, not {}", show(item)),
                )
            })
        };
        match key {
            "keep" => out.keep = Some(text()?),
            "by" => out.by = Some(text()?),
            "pareto" => out.pareto = Some(text()?),
            "min" => out.min = flag()?,
            "summary" => out.summary = flag()?,
            "top" => match item.as_integer() {
                Some(k) if k >= 1 => out.top = Some(k as usize),
                _ => {
                    return Err(cx.err(
                        span,
                        format!(
                            "output.top must be a whole number ≥ 1 (how many rows), not {}",
                            show(item)
                        ),
                    ))
                }
            },
            _ => {
                return Err(cx.err(
                    key_span(t, key),
                    format!(
                        "unknown key `output.{key}`{}; allowed are {}",
                        suggest(key, keys::names("output")),
                        keys::listed("output")
                    ),
                ))
            }
        }
    }
    Ok(out)
}

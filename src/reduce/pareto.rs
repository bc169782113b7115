//! `--pareto "max:a,min:b[,…]"` (2–4 objectives): the exact non-dominated set, kept as an
//! archive while chunks stream.
//!
//! Objectives are turned into minimisation (a `max:` objective is negated). Point p dominates q
//! when p ≤ q in every objective and p < q in one, or p = q in all and p's index is lower — so of
//! equal objective vectors only the lowest index stays (−0 and +0 are equal). This is a strict
//! partial order, so the front of a union is the front of the union of the parts' fronts,
//! whatever the split.
//!
//! The filter (Kung's sort-based idea): sort by the objectives lexicographically, then by index;
//! a point can be dominated only by one before it, and if by any, then by one already kept. For
//! 2 objectives that is a running minimum of the second (O(n log n)); for 3–4 each point is
//! checked against the kept ones. Each chunk's candidates are merged with the archive this way.
//!
//! [`Front`] is the kind: its objectives, compiled, and the archive, written as `pareto.csv`.

use super::expr::{Expr, Type};
use super::state::floats;
use super::{numeric_cmp, Chunk, Columns, Context, Error, Folder, Key, Reducer, Reduction};
use super::{Request, Row, Sees, Takes};
use std::fmt;
use std::path::PathBuf;

/// The objectives' senses and the smallest and largest count allowed.
pub const MIN_OBJECTIVES: usize = 2;
pub const MAX_OBJECTIVES: usize = 4;

/// A point on (or offered to) the front: its objectives as minimised, index and columns.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Point {
    #[serde(with = "floats")]
    pub obj: Vec<f64>,
    pub index: u64,
    #[serde(with = "floats")]
    pub row: Vec<f64>,
}

fn dominates(p: &Point, q: &Point) -> bool {
    let mut strict = false;
    for (a, b) in p.obj.iter().zip(&q.obj) {
        if a > b {
            return false;
        }
        strict |= a < b;
    }
    strict || p.index < q.index
}

/// The non-dominated points of `pts` (each with finite objectives), sorted lexicographically.
pub fn front(mut pts: Vec<Point>) -> Vec<Point> {
    pts.sort_by(|p, q| {
        p.obj
            .iter()
            .zip(&q.obj)
            .map(|(a, b)| numeric_cmp(*a, *b))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(p.index.cmp(&q.index))
    });
    let mut kept: Vec<Point> = Vec::new();
    if pts.first().is_some_and(|p| p.obj.len() == 2) {
        let mut best = f64::INFINITY;
        for p in pts {
            if p.obj[1] < best {
                best = p.obj[1];
                kept.push(p);
            }
        }
    } else {
        for p in pts {
            if !kept.iter().any(|k| dominates(k, &p)) {
                kept.push(p);
            }
        }
    }
    kept
}

/// The archive: the front of every point offered so far.
#[derive(Clone, Debug, Default)]
pub struct Archive {
    pub points: Vec<Point>,
    pending: Vec<Point>,
}

impl Archive {
    /// Offers a point; one with a non-finite objective is never on the front.
    pub fn offer(&mut self, obj: Vec<f64>, index: u64, row: &[f64]) {
        if obj.iter().all(|v| v.is_finite()) {
            self.pending.push(Point {
                obj,
                index,
                row: row.to_vec(),
            });
        }
    }

    /// Merges the points offered since the last flush into the front (after each chunk).
    pub fn flush(&mut self) {
        self.flush_with(|_| None);
    }

    /// [`Archive::flush`], filling in the row of each point that survives the chunk's own
    /// front from `row(index)` (so that a chunk's rows are copied only for its front).
    pub fn flush_with(&mut self, row: impl Fn(u64) -> Option<Vec<f64>>) {
        if self.pending.is_empty() {
            return;
        }
        let mut chunk = front(std::mem::take(&mut self.pending));
        for p in &mut chunk {
            if let Some(r) = row(p.index) {
                p.row = r;
            }
        }
        let mut all = std::mem::take(&mut self.points);
        all.append(&mut chunk);
        self.points = front(all);
    }

    /// Takes in another part's archive (of disjoint combinations).
    pub fn merge(&mut self, mut other: Archive) {
        self.flush();
        other.flush();
        self.points.append(&mut other.points);
        self.points = front(std::mem::take(&mut self.points));
    }
}

/// One `--pareto` objective.
#[derive(Clone, Debug)]
pub struct Objective {
    pub maximize: bool,
    pub expr: Expr,
}

/// A `--pareto` text that is not 2–4 objectives, each `max:` or `min:` an expression.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Refused {
    /// Fewer or more objectives than allowed.
    Count { text: String, given: usize },
    /// An objective that starts with neither `max:` nor `min:`.
    Sense { text: String, objective: String },
}

impl fmt::Display for Refused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refused::Count { text, given } => write!(
                f,
                "--pareto \"{text}\": {given} objective{} given, {MIN_OBJECTIVES}–{MAX_OBJECTIVES} allowed (as \"max:lift_mean,min:power_mean\")",
                if *given == 1 { "" } else { "s" },
            ),
            Refused::Sense { text, objective } => write!(
                f,
                "--pareto \"{text}\": objective \"{objective}\" must start with `max:` or `min:`"
            ),
        }
    }
}

impl std::error::Error for Refused {}

/// Splits `max:a,min:b` at the commas outside parentheses.
fn split_objectives(text: &str) -> Vec<&str> {
    let (mut depth, mut from, mut out) = (0i32, 0, Vec::new());
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                out.push(&text[from..i]);
                from = i + 1;
            }
            _ => {}
        }
    }
    out.push(&text[from..]);
    out
}

/// Parses `--pareto "max:lift_mean,min:power_mean[,…]"` over `cx`'s columns.
pub fn objectives(text: &str, cx: &Context<'_>) -> Result<Vec<Objective>, Error> {
    let refused = |r: Refused| Error::Refused(Box::new(r));
    let parts = split_objectives(text);
    if !(MIN_OBJECTIVES..=MAX_OBJECTIVES).contains(&parts.len()) {
        return Err(refused(Refused::Count {
            text: text.to_string(),
            given: parts.len(),
        }));
    }
    parts
        .iter()
        .map(|p| {
            let p = p.trim();
            let (maximize, rest) = if let Some(r) = p.strip_prefix("max:") {
                (true, r)
            } else if let Some(r) = p.strip_prefix("min:") {
                (false, r)
            } else {
                return Err(refused(Refused::Sense {
                    text: text.to_string(),
                    objective: p.to_string(),
                }));
            };
            let expr = cx.compile("--pareto", rest.trim(), Type::Number)?;
            Ok(Objective { maximize, expr })
        })
        .collect()
}

/// The Pareto front kind: the objectives and the archive of the front so far.
#[derive(Clone, Debug)]
pub struct Front {
    pub objectives: Vec<Objective>,
    pub archive: Archive,
    /// Valid rows left off the front because an objective is not finite there, for the message.
    pub unranked: u64,
}

impl Front {
    /// The front's points, sorted by index.
    pub fn points(&self) -> Vec<&Point> {
        let mut v: Vec<&Point> = self.archive.points.iter().collect();
        v.sort_by_key(|p| p.index);
        v
    }
}

impl Reduction for Front {
    const KEYS: &'static [Key] = &[Key {
        name: "pareto",
        takes: Takes::Text {
            value: "OBJECTIVES",
            words: "a string, \"max:a,min:b[,…]\"",
        },
        help: "The exact Pareto front of 2–4 objectives (pareto.csv): \"max:lift_mean,min:power_mean\"",
        doc: "keep the Pareto front of these objectives (sweep --pareto)",
    }];
    const FILES: &'static [&'static str] = &["pareto.csv"];
    const SEES: Sees = Sees::Passed;
    const UNLIKE: &'static str = "a front where none is asked, or none";
    /// By index.
    type State = Vec<Point>;

    fn new(request: &Request, cx: &Context<'_>) -> Result<Option<Front>, Error> {
        let Some(text) = &request.pareto else {
            return Ok(None);
        };
        Ok(Some(Front {
            objectives: objectives(text, cx)?,
            archive: Archive::default(),
            unranked: 0,
        }))
    }

    /// Offers the row's objectives (as minimised); its row is copied at the chunk's end, only if
    /// the point survives the chunk's front.
    fn take(&mut self, row: &Row<'_>) -> bool {
        let obj: Vec<f64> = self
            .objectives
            .iter()
            .map(|o| {
                let v = o.expr.eval(row.columns);
                if o.maximize {
                    -v
                } else {
                    v
                }
            })
            .collect();
        if !obj.iter().all(|v| v.is_finite()) {
            self.unranked += 1;
        }
        self.archive.offer(obj, row.index, &[]);
        true
    }

    fn end_chunk(&mut self, chunk: &Chunk<'_>) {
        self.archive
            .flush_with(|index| Some(chunk.row(index).to_vec()));
    }

    fn merge(&mut self, other: Front) {
        self.unranked += other.unranked;
        self.archive.merge(other.archive);
    }

    fn state(&self) -> Vec<Point> {
        self.points().into_iter().cloned().collect()
    }

    fn load(&mut self, points: Vec<Point>, columns: &Columns) -> Result<(), Error> {
        let m = self.objectives.len();
        if points
            .iter()
            .any(|p| p.obj.len() != m || p.row.len() != columns.row_width())
        {
            return Err(Error::BadState(
                "a front point of other objectives or width",
            ));
        }
        for p in points {
            self.archive.offer(p.obj, p.index, &p.row);
        }
        self.archive.flush();
        Ok(())
    }

    /// `pareto.csv`: index, each objective (as asked, not minimised), then the row; by index.
    fn write(&self, folder: &Folder<'_>) -> Result<Vec<PathBuf>, Error> {
        let mut head = vec!["index".to_string()];
        for o in &self.objectives {
            let sense = if o.maximize { "max" } else { "min" };
            head.push(format!("{sense}:{}", o.expr.text));
        }
        head.extend(folder.row_labels());
        let (mut text, mut line) = (String::new(), String::new());
        for p in self.points() {
            let obj: Vec<f64> = p
                .obj
                .iter()
                .zip(&self.objectives)
                .map(|(v, o)| if o.maximize { -v } else { *v })
                .collect();
            folder.line(&mut line, &[p.index], &obj, &p.row);
            text.push_str(&line);
        }
        Ok(vec![folder.csv("pareto.csv", &head, &text)?])
    }

    fn counts(this: Option<&Front>) -> Vec<(&'static str, serde_json::Value)> {
        vec![("pareto_points", this.map(|f| f.archive.points.len()).into())]
    }

    fn said(&self) -> Option<String> {
        let off = match self.unranked {
            0 => String::new(),
            n => format!(" ({n} valid rows left off: an objective is not finite there)"),
        };
        Some(format!(
            "{} on the Pareto front{off}",
            self.archive.points.len()
        ))
    }
}

impl Reducer {
    /// The Pareto front's points, sorted by index (none without `--pareto`).
    pub fn front_points(&self) -> Vec<&Point> {
        self.pareto.as_ref().map_or_else(Vec::new, Front::points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(pts: &[Point]) -> Vec<u64> {
        let mut v: Vec<u64> = pts
            .iter()
            .filter(|q| !pts.iter().any(|p| dominates(p, q)))
            .map(|p| p.index)
            .collect();
        v.sort();
        v
    }

    #[test]
    fn matches_brute_force_with_ties_in_2_3_and_4_objectives() {
        for m in 2..=4 {
            // Coarse integer objectives: many ties and duplicates.
            let pts: Vec<Point> = (0..400u64)
                .map(|i| Point {
                    obj: (0..m)
                        .map(|j| (crate::sampling::pcg::pcg((i * 7 + j) as u32) % 6) as f64)
                        .collect(),
                    index: i,
                    row: vec![],
                })
                .collect();
            let mut got: Vec<u64> = front(pts.clone()).iter().map(|p| p.index).collect();
            got.sort();
            assert_eq!(got, brute(&pts), "{m} objectives");
            // Streamed in chunks of 7 and merged in two shards: the same set.
            let mut a = Archive::default();
            let mut b = Archive::default();
            for (c, chunk) in pts.chunks(7).enumerate() {
                let arc = if c % 2 == 0 { &mut a } else { &mut b };
                for p in chunk {
                    arc.offer(p.obj.clone(), p.index, &[]);
                }
                arc.flush();
            }
            a.merge(b);
            let mut got: Vec<u64> = a.points.iter().map(|p| p.index).collect();
            got.sort();
            assert_eq!(got, brute(&pts), "{m} objectives, streamed");
        }
    }

    /// −0 and +0 are equal objectives: of points equal but for the sign of zero, only the
    /// lowest index stays, whichever comes first.
    #[test]
    fn signed_zeros_are_equal_objectives() {
        for m in 2..=4 {
            let pts: Vec<Point> = [(-0.0, 9), (0.0, 1), (-0.0, 4)]
                .iter()
                .map(|(z, index)| Point {
                    obj: vec![*z; m],
                    index: *index,
                    row: vec![],
                })
                .collect();
            assert_eq!(brute(&pts), [1]);
            let got: Vec<u64> = front(pts).iter().map(|p| p.index).collect();
            assert_eq!(got, [1], "{m} objectives");
        }
    }
}

//! `--top K --by EXPR [--min]`: the K best rows by an objective, ties broken by the lower
//! index, so the answer is one whatever the chunking ([`Top`], written as `top.csv`). A bounded
//! heap whose top is the worst row kept; two heaps merge by pushing one's rows into the other, so
//! the top K of a union is the top K of the parts' top K. Keys are compared as numbers (−0 and +0
//! tie).

use super::expr::{Expr, Type};
use super::state::{float, floats};
use super::Takes;
use super::{numeric_cmp, Columns, Context, Error, Folder, Key, Reduction, Request, Row, Sees};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::fmt;
use std::path::PathBuf;

/// A row kept: its objective, its combination index and its columns.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Ranked {
    #[serde(with = "float")]
    pub key: f64,
    pub index: u64,
    #[serde(with = "floats")]
    pub row: Vec<f64>,
    /// `--min`: smaller keys rank higher (the [`TopK`]'s, not stored).
    #[serde(skip)]
    minimize: bool,
}

impl Ranked {
    /// Better rows compare *less*: the heap's greatest element is the worst kept.
    fn rank(&self, other: &Self) -> Ordering {
        let by_key = if self.minimize {
            numeric_cmp(self.key, other.key)
        } else {
            numeric_cmp(other.key, self.key)
        };
        by_key.then(self.index.cmp(&other.index))
    }
}

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.rank(other) == Ordering::Equal
    }
}
impl Eq for Ranked {}
impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> Ordering {
        self.rank(other)
    }
}

/// The best `k` rows seen so far.
#[derive(Clone, Debug)]
pub struct TopK {
    pub k: usize,
    pub minimize: bool,
    heap: BinaryHeap<Ranked>,
}

impl TopK {
    pub fn new(k: usize, minimize: bool) -> TopK {
        TopK {
            k,
            minimize,
            // Grown as rows enter: `k` may be far more than the rows a sweep has.
            heap: BinaryHeap::new(),
        }
    }

    /// Would a row with this key and index enter? (Checked before its columns are copied.) A NaN
    /// or infinite key never does.
    pub fn admits(&self, key: f64, index: u64) -> bool {
        if !key.is_finite() || self.k == 0 {
            return false;
        }
        match self.heap.peek() {
            Some(worst) if self.heap.len() >= self.k => {
                let probe = Ranked {
                    key,
                    index,
                    row: Vec::new(),
                    minimize: self.minimize,
                };
                probe < *worst
            }
            _ => true,
        }
    }

    /// Offers a row (ignored unless [`TopK::admits`] it).
    pub fn offer(&mut self, key: f64, index: u64, row: &[f64]) {
        if !self.admits(key, index) {
            return;
        }
        self.heap.push(Ranked {
            key,
            index,
            row: row.to_vec(),
            minimize: self.minimize,
        });
        if self.heap.len() > self.k {
            self.heap.pop();
        }
    }

    /// Takes in another part's rows (of disjoint combinations).
    pub fn merge(&mut self, other: TopK) {
        for r in other.heap.into_vec() {
            self.offer(r.key, r.index, &r.row);
        }
    }

    /// The rows kept, best first.
    pub fn sorted(&self) -> Vec<Ranked> {
        let mut v = self.heap.clone().into_vec();
        v.sort();
        v
    }
}

/// The top K kind: the objective and the best rows by it.
#[derive(Clone, Debug)]
pub struct Top {
    pub by: Expr,
    pub top: TopK,
    /// Valid rows not ranked because `by` is not finite there (NaN or ±∞), for the message.
    pub unranked: u64,
}

impl Top {
    /// The rows kept, best first.
    pub fn sorted(&self) -> Vec<Ranked> {
        self.top.sorted()
    }
}

/// Keys of `--top` that do not go together.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refused {
    /// `--top 0`.
    OutOfRange,
    /// `--top` without `--by`.
    NeedsBy,
    /// `--by` without `--top`.
    ByNeedsTop,
    /// `--min` without `--top`.
    MinNeedsTop,
}

impl fmt::Display for Refused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Refused::OutOfRange => "--top 0 is out of range: must be ≥ 1",
            Refused::NeedsBy => {
                "--top needs --by EXPR, the objective to rank by (as --by \"lift_mean / power_mean\")"
            }
            Refused::ByNeedsTop => "--by ranks rows for --top K: give --top too",
            Refused::MinNeedsTop => "--min applies to --top: give --top K --by EXPR",
        })
    }
}

impl std::error::Error for Refused {}

impl Reduction for Top {
    const KEYS: &'static [Key] = &[
        Key {
            name: "top",
            takes: Takes::Count {
                value: "K",
                what: "how many rows",
            },
            help: "Keep the K best rows by --by (top.csv); ties go to the lower index",
            doc: "keep the best rows, ranked by `by` (sweep --top)",
        },
        Key {
            name: "by",
            takes: Takes::Text {
                value: "EXPR",
                words: "a string, an expression",
            },
            help: "The objective --top ranks by, an expression: \"lift_mean / power_mean\"",
            doc: "what `top` ranks by (sweep --by)",
        },
        Key {
            name: "min",
            takes: Takes::Switch,
            help: "--top takes the smallest --by values instead of the largest",
            doc: "rank `top` by the smallest `by` (sweep --min)",
        },
    ];
    const FILES: &'static [&'static str] = &["top.csv"];
    const SEES: Sees = Sees::Passed;
    const UNLIKE: &'static str = "a top K where none is asked, or none";
    /// Best first.
    type State = Vec<Ranked>;

    fn new(request: &Request, cx: &Context<'_>) -> Result<Option<Top>, Error> {
        let refused = |r: Refused| Err(Error::Refused(Box::new(r)));
        match (request.top, &request.by) {
            (Some(0), Some(_)) => refused(Refused::OutOfRange),
            (Some(k), Some(by)) => Ok(Some(Top {
                by: cx.compile("--by", by, Type::Number)?,
                top: TopK::new(k, request.min),
                unranked: 0,
            })),
            (Some(_), None) => refused(Refused::NeedsBy),
            (None, Some(_)) => refused(Refused::ByNeedsTop),
            (None, None) if request.min => refused(Refused::MinNeedsTop),
            (None, None) => Ok(None),
        }
    }

    fn take(&mut self, row: &Row<'_>) -> bool {
        let key = self.by.eval(row.columns);
        if !key.is_finite() {
            self.unranked += 1;
        }
        self.top.offer(key, row.index, row.values());
        true
    }

    fn merge(&mut self, other: Top) {
        self.unranked += other.unranked;
        self.top.merge(other.top);
    }

    fn state(&self) -> Vec<Ranked> {
        self.sorted()
    }

    fn load(&mut self, rows: Vec<Ranked>, columns: &Columns) -> Result<(), Error> {
        if rows.iter().any(|t| t.row.len() != columns.row_width()) {
            return Err(Error::BadState("a top row of another width"));
        }
        for t in rows {
            self.top.offer(t.key, t.index, &t.row);
        }
        Ok(())
    }

    fn said(&self) -> Option<String> {
        (self.unranked > 0).then(|| {
            format!(
                "{} valid rows not ranked by --top (--by {} is not finite there)",
                self.unranked, self.by.text
            )
        })
    }

    /// `top.csv`: rank, index, the objective, then the row.
    fn write(&self, folder: &Folder<'_>) -> Result<Vec<PathBuf>, Error> {
        let sense = if self.top.minimize { "min" } else { "max" };
        let mut head = vec![
            "rank".to_string(),
            "index".to_string(),
            format!("{sense} {}", self.by.text),
        ];
        head.extend(folder.row_labels());
        let (mut text, mut line) = (String::new(), String::new());
        for (r, t) in self.sorted().iter().enumerate() {
            folder.line(&mut line, &[(r + 1) as u64, t.index], &[t.key], &t.row);
            text.push_str(&line);
        }
        Ok(vec![folder.csv("top.csv", &head, &text)?])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_go_to_the_lower_index_and_nan_never_enters() {
        let mut t = TopK::new(3, false);
        for (i, k) in [1.0, 5.0, f64::NAN, 5.0, 2.0, 5.0, f64::INFINITY]
            .iter()
            .enumerate()
        {
            t.offer(*k, i as u64, &[*k]);
        }
        let idx: Vec<u64> = t.sorted().iter().map(|r| r.index).collect();
        assert_eq!(idx, [1, 3, 5]);
        let mut t = TopK::new(2, true);
        for (i, k) in [3.0, 1.0, f64::NAN, 1.0, 0.5].iter().enumerate() {
            t.offer(*k, i as u64, &[]);
        }
        let idx: Vec<u64> = t.sorted().iter().map(|r| r.index).collect();
        assert_eq!(idx, [4, 1]);
    }

    /// −0 and +0 are one key: the lower index wins, in one heap or merged from two.
    #[test]
    fn signed_zeros_tie() {
        for k in 1..=3 {
            let rows = [(0.0, 5), (-0.0, 2), (0.0, 1), (-0.0, 7), (-1.0, 0)];
            let mut whole = TopK::new(k, false);
            let (mut a, mut b) = (TopK::new(k, false), TopK::new(k, false));
            for (i, (key, index)) in rows.iter().enumerate() {
                whole.offer(*key, *index, &[]);
                if i % 2 == 0 { &mut a } else { &mut b }.offer(*key, *index, &[]);
            }
            a.merge(b);
            let idx = |t: &TopK| t.sorted().iter().map(|r| r.index).collect::<Vec<_>>();
            assert_eq!(idx(&whole), [1, 2, 5][..k]);
            assert_eq!(idx(&a), idx(&whole));
        }
    }
}

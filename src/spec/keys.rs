//! The spec's keys that are not parameter slots, in one table ([`KEYS`]): the wing's shape, the
//! kinematics preset and Fourier series, the resolution and the sampling. Each entry names its
//! table, what it takes, its default and what it does. The section parsers take their lists of
//! allowed keys (and the suggestions for unknown ones) from here, and `flapsweep params` prints it
//! after the slots ([`slot_reference`], [`key_reference`]), so a new key is one entry here plus
//! its parsing. The keys of `[output]` are the reductions' (`crate::reduce`), printed in the same
//! format ([`key_line`]).

use super::document::one_of;
use super::kinematics::DEFAULT_FOURIER_TERMS;
use super::resolution::{DEFAULT_BLADE_ELEMENTS, DEFAULT_TIME_SAMPLES};
use super::sampling::{DEFAULT_MODE, DEFAULT_SEED};
use super::values::bounds_text;
use super::wing::DEFAULT_PRESET;
use super::{MAX_BLADE_ELEMENTS, MAX_TIME_SAMPLES};
use crate::core::kinematics::MAX_FOURIER_TERMS;
use crate::core::params::{Kind, Slot, VECTOR_KEYS};
use crate::core::wing;

/// The top-level tables of a spec, in the order errors list them.
pub const SECTIONS: &[&str] = &[
    "wing",
    "fluid",
    "kinematics",
    "body",
    "model",
    "resolution",
    "sampling",
    "output",
];

/// The names `wing.planform` takes.
pub const PLANFORMS: &[&str] = &["rectangular", "elliptic", "beta"];
/// The names `sampling.mode` takes.
pub const SAMPLING_MODES: &[&str] = &["grid", "random", "sobol"];

/// What a key takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Takes {
    /// One of these strings.
    Choice(&'static [&'static str]),
    /// A whole number from `min` to `max` (`u64::MAX`: no upper bound).
    Whole { min: u64, max: u64 },
    /// `true` or `false`.
    Bool,
    /// An inline table of the keys whose [`Key::table`] is `<table>.<name>`.
    Table,
    /// Anything else, in words.
    Words(&'static str),
}

/// A key's value when it is absent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DefaultValue {
    /// None: the key is optional, or required where its doc says.
    None,
    /// A whole number.
    Whole(u64),
    /// A string.
    Name(&'static str),
    /// This TOML value.
    Toml(&'static str),
}

/// One non-slot key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    /// The table it lives in: a section (`"wing"`) or an inline table (`"wing.axis_line"`).
    pub table: &'static str,
    pub name: &'static str,
    pub takes: Takes,
    pub default: DefaultValue,
    pub doc: &'static str,
}

impl Key {
    /// The section (`[wing]`) and the key's path inside it (`axis_line.angle_deg`).
    pub fn place(&self) -> (&'static str, String) {
        match self.table.split_once('.') {
            Some((section, sub)) => (section, format!("{sub}.{}", self.name)),
            None => (self.table, self.name.to_string()),
        }
    }
}

/// One entry of [`KEYS`] (a `const fn`, so that the table holds one line a key).
const fn key(
    table: &'static str,
    name: &'static str,
    takes: Takes,
    default: DefaultValue,
    doc: &'static str,
) -> Key {
    Key {
        table,
        name,
        takes,
        default,
        doc,
    }
}

const DEGREES: Takes = Takes::Words("a number, deg");
const DEGREE_LIST: Takes = Takes::Words("a list of at most `terms` numbers, deg");
/// No upper bound on a [`Takes::Whole`].
pub const NO_MAX: u64 = u64::MAX;

/// Every non-slot key, section by section in [`SECTIONS`] order; within a table in the order
/// error messages list them.
#[rustfmt::skip]
pub const KEYS: &[Key] = &[
    key("wing", "preset", Takes::Choice(wing::PRESETS), DefaultValue::Name(DEFAULT_PRESET), "a built-in wing; give one of `preset`, `planform` or `csv`"),
    key("wing", "planform", Takes::Choice(PLANFORMS), DefaultValue::None, "a chord distribution sized by length_m and mean_chord_m (both required)"),
    key("wing", "r1_hat", Takes::Words("a fraction of the wing length, 0 … 1"), DefaultValue::None, "first moment of area r̂1 of planform = \"beta\" (required there)"),
    key("wing", "r2_hat", Takes::Words("a fraction of the wing length, 0 … 1"), DefaultValue::None, "second moment of area r̂2 of planform = \"beta\" (required there)"),
    key("wing", "csv", Takes::Words("a path, relative to the spec"), DefaultValue::None, "a tabulated wing: columns r_m, chord_m and optionally x_le_m (or the same in mm); fixes length_m and mean_chord_m"),
    key("wing", "root_offset_m", Takes::Words("a number, m"), DefaultValue::None, "where the wing starts, from the hinge (default: the preset's or the table's, 0 for a planform)"),
    key("wing", "axis_line", Takes::Table, DefaultValue::None, "a straight rotation axis at an angle to the span, instead of model.axis"),
    key("wing.axis_line", "angle_deg", Takes::Words("a number, −90 … 90 deg"), DefaultValue::Toml("0"), "angle of the rotation axis to the span"),
    key("wing.axis_line", "point_m", Takes::Words("a list [x, y], m"), DefaultValue::None, "a point of the rotation axis in the wing plane (required)"),
    key("kinematics", "preset", Takes::Words("a CH10 Table 1 set, \"A\" … \"H\""), DefaultValue::None, "sets family = \"sinusoid\" and its angles; the section's slots override them"),
    key("kinematics", "fourier", Takes::Table, DefaultValue::None, "the series of family = \"fourier\": coefficients, or a fit to a CSV"),
    key("kinematics.fourier", "terms", Takes::Whole { min: 1, max: MAX_FOURIER_TERMS as u64 }, DefaultValue::Whole(DEFAULT_FOURIER_TERMS as u64), "harmonics in each angle's series"),
    key("kinematics.fourier", "csv", Takes::Words("a path, relative to the spec"), DefaultValue::None, "fit the series to sampled angles: columns t, phi_deg, psi_deg and optionally theta_deg"),
    key("kinematics.fourier", "phi_a0", DEGREES, DefaultValue::Toml("0"), "stroke φ: mean"),
    key("kinematics.fourier", "phi_a", DEGREE_LIST, DefaultValue::Toml("[]"), "stroke φ: cosine coefficients a_k"),
    key("kinematics.fourier", "phi_b", DEGREE_LIST, DefaultValue::Toml("[]"), "stroke φ: sine coefficients b_k"),
    key("kinematics.fourier", "theta_a0", DEGREES, DefaultValue::Toml("0"), "deviation θ: mean"),
    key("kinematics.fourier", "theta_a", DEGREE_LIST, DefaultValue::Toml("[]"), "deviation θ: cosine coefficients a_k"),
    key("kinematics.fourier", "theta_b", DEGREE_LIST, DefaultValue::Toml("[]"), "deviation θ: sine coefficients b_k"),
    key("kinematics.fourier", "psi_a0", DEGREES, DefaultValue::Toml("0"), "rotation ψ: mean"),
    key("kinematics.fourier", "psi_a", DEGREE_LIST, DefaultValue::Toml("[]"), "rotation ψ: cosine coefficients a_k"),
    key("kinematics.fourier", "psi_b", DEGREE_LIST, DefaultValue::Toml("[]"), "rotation ψ: sine coefficients b_k"),
    key("body", "drag_area_m2", Takes::Words("a number ≥ 0, m^2"), DefaultValue::Toml("0"), "body drag area S_b: `flapsweep trim`'s body_drag = ½ ρ V² S_b at the flight speed V (docs/MODEL.md §10)"),
    key("resolution", "time_samples", Takes::Whole { min: 1, max: MAX_TIME_SAMPLES as u64 }, DefaultValue::Whole(DEFAULT_TIME_SAMPLES as u64), "time samples per wingbeat"),
    key("resolution", "blade_elements", Takes::Whole { min: 1, max: MAX_BLADE_ELEMENTS as u64 }, DefaultValue::Whole(DEFAULT_BLADE_ELEMENTS as u64), "blade elements along the span"),
    key("sampling", "mode", Takes::Choice(SAMPLING_MODES), DefaultValue::Name(DEFAULT_MODE), "every combination of the axes, or `count` random or Sobol' points"),
    key("sampling", "count", Takes::Whole { min: 1, max: NO_MAX }, DefaultValue::None, "how many points mode = \"random\" or \"sobol\" draws (required there)"),
    key("sampling", "seed", Takes::Whole { min: 0, max: NO_MAX }, DefaultValue::Whole(DEFAULT_SEED), "seed of the random points or of the Sobol' scrambling"),
];

/// The keys of `table` (a section or an inline table), in table order.
pub fn names(table: &str) -> impl Iterator<Item = &'static str> + Clone + '_ {
    KEYS.iter()
        .filter(move |k| k.table == table)
        .map(|k| k.name)
}

/// The keys of `table`, as errors list them: `a, b, c`.
pub(super) fn listed(table: &str) -> String {
    names(table).collect::<Vec<_>>().join(", ")
}

/// The slots a section accepts (body slots are also accepted in `[kinematics]`).
pub(super) fn section_slots(section: &str) -> Vec<Slot> {
    Slot::ALL
        .iter()
        .copied()
        .filter(|s| {
            let sec = s.info().section;
            sec == section || (section == "kinematics" && sec == "body")
        })
        .collect()
}

/// The vector keys of a section with their component slots ([`VECTOR_KEYS`]).
pub(super) fn vector_keys(
    section: &str,
) -> impl Iterator<Item = &'static (&'static str, &'static [Slot])> + '_ {
    VECTOR_KEYS
        .iter()
        .filter(move |(_, parts)| parts[0].info().section == section)
}

/// Every key a section accepts: its keys here, its slots, then its vector keys.
pub fn accepted(section: &str) -> Vec<&'static str> {
    names(section)
        .chain(section_slots(section).iter().map(|s| s.info().name))
        .chain(vector_keys(section).map(|(name, _)| *name))
        .collect()
}

/// The names of the parameter slots, for `--help` and docs: `section.key (unit): doc`.
pub fn slot_reference() -> String {
    let mut out = String::new();
    for (name, parts) in VECTOR_KEYS {
        let keys: Vec<&str> = parts.iter().map(|s| s.info().name).collect();
        out.push_str(&format!(
            "  [{}] {name} = [{}]  (vector key: a list of {} numbers; sweep a component by its own key, e.g. \"{}\" = [0.1, 0.2])\n",
            parts[0].info().section,
            parts.iter().map(|s| default_text(*s)).collect::<Vec<_>>().join(", "),
            parts.len(),
            keys[0]
        ));
    }
    for s in Slot::ALL {
        let i = s.info();
        let allowed = bounds_text(*s).unwrap_or_else(|| i.unit.to_string());
        out.push_str(&format!(
            "  [{}] {} = {}  ({allowed}) {}\n",
            i.section,
            i.name,
            default_text(*s),
            i.doc
        ));
    }
    out
}

/// A slot's default as the spec would write it.
fn default_text(s: Slot) -> String {
    let i = s.info();
    match i.kind {
        Kind::Choice(names) => format!("\"{}\"", names[i.default as usize]),
        Kind::Bool => (i.default != 0.0).to_string(),
        _ => format!("{}", i.default),
    }
}

/// The keys that are not slots (they take one setting and are never swept), in the slots'
/// format: `[section] key = default  (what it takes) doc`, section by section; the keys of
/// `[output]`, last, are the reductions' (`crate::reduce::key_reference`).
pub fn key_reference() -> String {
    let mut out = String::from("Settings (one value each, never swept):\n");
    for section in SECTIONS {
        for key in KEYS.iter().filter(|k| k.place().0 == *section) {
            out.push_str(&key_line(key));
        }
    }
    out
}

/// One key in the format of [`key_reference`]: `  [section] key = default  (what it takes) doc`.
pub fn key_line(key: &Key) -> String {
    let (section, path) = key.place();
    let default = match key.default {
        DefaultValue::None => String::new(),
        DefaultValue::Whole(n) => format!(" = {n}"),
        DefaultValue::Name(s) => format!(" = \"{s}\""),
        DefaultValue::Toml(s) => format!(" = {s}"),
    };
    let takes = match key.takes {
        Takes::Choice(names) => one_of(names),
        Takes::Whole { min, max: NO_MAX } => format!("a whole number ≥ {min}"),
        Takes::Whole { min, max } => format!("a whole number from {min} to {max}"),
        Takes::Bool => "true or false".into(),
        Takes::Table => format!(
            "a table {{ {} }}",
            listed(&format!("{}.{}", key.table, key.name))
        ),
        Takes::Words(w) => w.to_string(),
    };
    format!("  [{section}] {path}{default}  ({takes}) {}\n", key.doc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;
    use std::collections::HashSet;
    use std::path::Path;
    use toml_edit::ImDocument;

    /// Specs that between them give every key of the table (besides slots).
    const SPECS: [&str; 3] = [
        r#"[wing]
planform = "beta"
r1_hat = 0.49
r2_hat = 0.55
length_m = 0.25
mean_chord_m = 0.067
root_offset_m = 0.01
axis_line = { angle_deg = 5.0, point_m = [0.0, -0.001] }
[kinematics]
preset = "A"
fourier = { terms = 2, phi_a0 = 1, phi_a = [70, 2], phi_b = [0], theta_a0 = 0, theta_a = [1], theta_b = [1], psi_a0 = 0, psi_a = [1], psi_b = [45] }
[body]
drag_area_m2 = 2e-7
[resolution]
time_samples = 16
blade_elements = 4
[sampling]
mode = "random"
count = 8
seed = 3
"#,
        "[wing]\npreset = \"mfi\"\n[kinematics]\nfamily = \"fourier\"\n\
         fourier = { csv = \"angles.csv\", terms = 2 }\n",
        "[wing]\ncsv = \"wing.csv\"\n",
    ];

    /// The `(table, key)` pairs a spec gives, the keys of inline tables of [`KEYS`] included.
    fn keys_of(text: &str) -> HashSet<(String, String)> {
        let doc = ImDocument::parse(text).unwrap();
        let mut seen = HashSet::new();
        for (sec, item) in doc.as_table().iter() {
            for (key, v) in item.as_table_like().unwrap().iter() {
                seen.insert((sec.to_string(), key.to_string()));
                let table = format!("{sec}.{key}");
                if names(&table).next().is_some() {
                    for (sub, _) in v.as_table_like().unwrap().iter() {
                        seen.insert((table.clone(), sub.to_string()));
                    }
                }
            }
        }
        seen
    }

    #[test]
    fn every_key_of_the_table_is_accepted() {
        let dir = std::env::temp_dir().join(format!("flapsweep-keys-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("wing.csv"), "r_mm,chord_mm\n3,2\n8,4\n11,0\n").unwrap();
        let mut angles = String::from("t,phi_deg,theta_deg,psi_deg\n");
        for j in 0..20 {
            let w = std::f64::consts::TAU * j as f64 / 20.0;
            angles += &format!(
                "{},{},0,{}\n",
                j as f64 / 20.0,
                70.0 * w.cos(),
                45.0 * w.sin()
            );
        }
        std::fs::write(dir.join("angles.csv"), angles).unwrap();
        let mut seen = HashSet::new();
        for text in SPECS {
            Spec::parse(text, "keys.toml", &dir).unwrap_or_else(|e| panic!("{e}\n{text}"));
            seen.extend(keys_of(text));
        }
        std::fs::remove_dir_all(&dir).ok();
        for k in KEYS {
            let pair = (k.table.to_string(), k.name.to_string());
            assert!(
                seen.contains(&pair),
                "no spec here gives {}.{}",
                k.table,
                k.name
            );
        }
    }

    /// Each section and inline table refuses a key that is neither in the table nor a slot
    /// (but `[output]`, whose keys the reductions check: `crate::reduce`).
    #[test]
    fn a_key_outside_the_table_is_refused() {
        let mut cases: Vec<(String, String)> = SECTIONS
            .iter()
            .filter(|s| **s != "output")
            .map(|s| (format!("[{s}]\nnot_a_key = 1\n"), s.to_string()))
            .collect();
        for k in KEYS.iter().filter(|k| k.takes == Takes::Table) {
            let text = format!("[{}]\n{} = {{ not_a_key = 1 }}\n", k.table, k.name);
            cases.push((text, format!("{}.{}", k.table, k.name)));
        }
        for (text, table) in cases {
            let e = Spec::parse(&text, "keys.toml", Path::new(".")).unwrap_err();
            let want = format!("unknown key `{table}.not_a_key`");
            assert!(e.message.starts_with(&want), "{text}: {e}");
        }
    }

    #[test]
    fn the_table_fits_the_sections_and_slots() {
        for s in Slot::ALL {
            assert!(SECTIONS.contains(&s.info().section), "{s:?}");
        }
        let mut pairs = HashSet::new();
        for k in KEYS {
            assert!(SECTIONS.contains(&k.place().0), "{}", k.table);
            assert!(
                pairs.insert((k.table, k.name)),
                "{}.{} twice",
                k.table,
                k.name
            );
            assert!(
                !section_slots(k.table)
                    .iter()
                    .any(|s| s.info().name == k.name),
                "{}.{} is also a slot",
                k.table,
                k.name
            );
            let sub = format!("{}.{}", k.table, k.name);
            assert_eq!(
                k.takes == Takes::Table,
                names(&sub).next().is_some(),
                "{sub}"
            );
        }
    }
}

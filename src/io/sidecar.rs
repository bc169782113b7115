//! The JSON sidecar of a sweep's output: what made the rows (spec, backend, crate version) and
//! how to read them (axes, columns with units, fixed parameters, wing morphology). Written by
//! [`super::run`], read by `table` (and through it `plot`) and anything that merges outputs.
//!
//! The file is the struct through `serde_json::Value`, whose object keys are sorted, pretty
//! printed; the fields are declared in that (alphabetical) order too.

use crate::core::model::{self, QUANTITIES};
use crate::core::params::{Kind, Slot};
use crate::core::wing::Morphology;
use crate::io::{Dtype, Error};
use crate::sampling::shard::ShardRecord;
use crate::sampling::Sampling;
use crate::spec::Spec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// What [`Sidecar::format`] says for a sweep's output.
pub const FORMAT: &str = "flapsweep sweep";

/// The row order, as recorded.
pub const ROW_ORDER: &str = "C order; grid sampling: mixed radix over the axes, last axis fastest";

/// The rule of [`SpanIntegration`], as recorded.
pub const COLLAPSE_RULE: &str = "collapse when u0 = v_b + Ω_b × h = 0 for both wings and the axis is constant; it equals the element loop to round-off";

/// The sidecar of a sweep's output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    pub axes: Vec<AxisRecord>,
    pub backend: BackendInfo,
    pub blade_elements: usize,
    /// Every column of a row: the axes, the quantities, `valid`.
    pub columns: Vec<Column>,
    pub crate_version: String,
    /// Set when the device failed and the remaining chunks ran on the CPU path.
    pub device_error_fallback: Option<Fallback>,
    /// The NPY element type, `<f4` or `<f8`.
    pub dtype: String,
    /// Every slot that is not an axis, as `section.name` → value (choices: their index).
    pub fixed_parameters: BTreeMap<String, f64>,
    /// [`FORMAT`].
    pub format: String,
    pub quantities: Vec<Quantity>,
    pub row_order: String,
    pub rows: u64,
    /// The checksum of the rows (`io::checksum`: `xxh3-128:` and 32 hex digits) of the table
    /// this sidecar describes; checked by every reader. Absent in sidecars written before there
    /// were checksums, and in a Zarr store's (whose chunks carry their own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows_checksum: Option<String>,
    #[serde(with = "sampling_text")]
    pub sampling: Sampling,
    /// Set on a shard's output (`sweep --shard`): which slice of the sweep it holds. `rows` is
    /// then the shard's row count; `flapsweep merge` removes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardRecord>,
    pub span_integration: SpanIntegration,
    /// The spec's TOML text as given.
    pub spec: String,
    /// Where the spec came from.
    pub spec_source: String,
    pub time_samples: usize,
    /// The f32 paths' forward-error bound (`validate::Tolerance`), where the sweep records it.
    pub tolerance: Option<ToleranceRecord>,
    pub wing: WingRecord,
}

/// One swept axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisRecord {
    /// Option names of a choice slot (the values are their indices); `None` otherwise.
    pub choices: Option<Vec<String>>,
    pub continuous: bool,
    pub log: bool,
    pub name: String,
    pub section: String,
    pub unit: String,
    pub values: Vec<f64>,
}

/// A column's name and unit (empty for none).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Column {
    pub name: String,
    pub unit: String,
}

/// A quantity of [`QUANTITIES`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quantity {
    pub meaning: String,
    pub name: String,
    pub unit: String,
}

/// A device error after which the sweep finished on the CPU path (`--on-device-error cpu`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fallback {
    pub chunks_on_cpu: u64,
    pub reason: String,
}

/// Which span integration the combinations take (see [`span_integration`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpanIntegration {
    pub collapse: String,
    /// [`COLLAPSE_RULE`].
    pub rule: String,
}

/// The validation tolerance as `validate::Tolerance::describe` states it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToleranceRecord {
    pub bound: String,
    pub delta_trig: f64,
    pub ops: f64,
    pub paths: f64,
    pub reference: String,
    pub u: f64,
}

/// The wing: its preset or file name, and its morphology.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WingRecord {
    pub morphology: Morphology,
    pub name: String,
}

/// A backend as the sidecar records it: `{"kind": "gpu", "adapter": {…}}`, `{"kind": "cpu",
/// "precision": "f32"}` or `{"kind": "reference", "precision": "f64"}`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum BackendInfo {
    Gpu { adapter: AdapterSummary },
    Cpu { precision: String },
    Reference { precision: String },
}

impl BackendInfo {
    /// What a partial or complete output must have been made by to be resumed: the kind, and
    /// for a GPU the adapter's name.
    pub fn short_name(&self) -> String {
        match self {
            BackendInfo::Gpu { adapter } => format!("gpu:{}", adapter.name),
            BackendInfo::Cpu { .. } => "cpu".into(),
            BackendInfo::Reference { .. } => "reference".into(),
        }
    }
}

/// An adapter as reported to the user and stored in the sidecar.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
}

impl AdapterSummary {
    /// True for a software rasteriser (lavapipe, llvmpipe, WARP, SwiftShader).
    pub fn is_software(&self) -> bool {
        self.device_type == "Cpu"
    }
}

/// What the last column, `valid`, means (`backend::reference::row`).
pub const VALID_MEANING: &str = "1 where every quantity of the combination is finite, else 0";

/// Column names and units of a sweep's rows: the axes, [`QUANTITIES`], `valid`.
pub fn columns(spec: &Spec) -> (Vec<String>, Vec<String>) {
    let mut names: Vec<String> = spec.axes.iter().map(|a| a.name().to_string()).collect();
    let mut units: Vec<String> = spec
        .axes
        .iter()
        .map(|a| a.slot.info().unit.to_string())
        .collect();
    for q in QUANTITIES {
        names.push(q.name.to_string());
        units.push(q.unit.to_string());
    }
    names.push("valid".into());
    units.push(String::new());
    (names, units)
}

impl Sidecar {
    /// The sidecar of a finished sweep of `spec` on `backend`, rows of `dtype`.
    pub fn new(
        spec: &Spec,
        backend: BackendInfo,
        dtype: Dtype,
        fallback: Option<Fallback>,
        tolerance: Option<ToleranceRecord>,
    ) -> Sidecar {
        let (names, units) = columns(spec);
        let axes = spec
            .axes
            .iter()
            .map(|a| {
                let info = a.slot.info();
                AxisRecord {
                    choices: match info.kind {
                        Kind::Choice(c) => Some(c.iter().map(|s| s.to_string()).collect()),
                        _ => None,
                    },
                    continuous: a.continuous,
                    log: a.log,
                    name: a.name().to_string(),
                    section: info.section.to_string(),
                    unit: info.unit.to_string(),
                    values: a.values.clone(),
                }
            })
            .collect();
        let fixed_parameters = Slot::ALL
            .iter()
            .filter(|s| !spec.axes.iter().any(|a| a.slot == **s))
            .map(|s| {
                (
                    format!("{}.{}", s.info().section, s.info().name),
                    spec.base[*s],
                )
            })
            .collect();
        Sidecar {
            axes,
            backend,
            blade_elements: spec.blade_elements,
            columns: names
                .into_iter()
                .zip(units)
                .map(|(name, unit)| Column { name, unit })
                .collect(),
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            device_error_fallback: fallback,
            dtype: dtype.descr().to_string(),
            fixed_parameters,
            format: FORMAT.to_string(),
            quantities: QUANTITIES
                .iter()
                .map(|q| Quantity {
                    meaning: q.doc.to_string(),
                    name: q.name.to_string(),
                    unit: q.unit.to_string(),
                })
                .collect(),
            row_order: ROW_ORDER.to_string(),
            rows: spec.combinations(),
            rows_checksum: None,
            sampling: spec.sampling,
            shard: None,
            span_integration: span_integration(spec),
            spec: spec.text.clone(),
            spec_source: spec.source.clone(),
            time_samples: spec.time_samples,
            tolerance,
            wing: WingRecord {
                morphology: spec.wing.morphology(),
                name: spec.wing.name.clone(),
            },
        }
    }

    /// As written to the file.
    /// The sidecar of shard `shard` of this sweep: its rows only, and the record.
    pub fn for_shard(mut self, shard: ShardRecord) -> Sidecar {
        self.rows = shard.end - shard.start;
        self.shard = Some(shard);
        self
    }

    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a sidecar is plain data")
    }

    /// Parses a sidecar's text; `side` names the file in errors.
    pub fn parse(text: &str, side: &Path) -> Result<Sidecar, Error> {
        let bad = |e: serde_json::Error| Error::format(side, e.to_string());
        let v: serde_json::Value = serde_json::from_str(text).map_err(bad)?;
        match v.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            Some(other) => {
                return Err(Error::format(
                    side,
                    format!(
                        "the sidecar of a `{other}` output, not of a sweep's (\"format\": \"{FORMAT}\")"
                    ),
                ))
            }
            None => {
                return Err(Error::format(
                    side,
                    "no \"format\"; not the sidecar of a sweep's output",
                ))
            }
        }
        serde_json::from_value(v).map_err(bad)
    }

    /// Reads the sidecar file `side`.
    pub fn read(side: &Path) -> Result<Sidecar, Error> {
        let text = std::fs::read_to_string(side).map_err(|e| Error::os(side, e))?;
        Sidecar::parse(&text, side)
    }
}

/// Which span integration the sweep's combinations take (recorded in the sidecar): the exact
/// span-moment collapse (`model::collapses`: no body translation, and no body rotation or no
/// hinge offset, with a constant axis) or the blade-element loop.
pub fn span_integration(spec: &Spec) -> SpanIntegration {
    use crate::core::params::Slot as S;
    let deciding = [
        S::BodyVelocityX,
        S::BodyVelocityY,
        S::BodyVelocityZ,
        S::BodyRollRate,
        S::BodyPitchRate,
        S::BodyYawRate,
        S::HingeX,
        S::HingeY,
        S::HingeZ,
    ];
    let elements = spec.elements();
    let constant_axis = model::span_moments(&elements).is_some();
    let swept = spec.axes.iter().any(|a| deciding.contains(&a.slot));
    let taken = if !constant_axis {
        "none: the rotation axis varies along the span (blade-element loop)"
    } else if swept {
        "per combination: body motion or hinge position is swept"
    } else if model::collapses(&model::Consts::new(&spec.base)) {
        "all: exact span-moment collapse"
    } else {
        "none: body motion with a hinge offset (blade-element loop)"
    };
    SpanIntegration {
        collapse: taken.to_string(),
        rule: COLLAPSE_RULE.to_string(),
    }
}

/// [`Sampling`] as the sidecar writes it: `"Grid"`, `"Random { count: N, seed: S }"` or
/// `"Sobol { count: N, seed: S }"`.
mod sampling_text {
    use crate::sampling::Sampling;
    use serde::{de::Error, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(s: &Sampling, ser: S) -> Result<S::Ok, S::Error> {
        ser.serialize_str(&match s {
            Sampling::Grid => "Grid".to_string(),
            Sampling::Random { count, seed } => {
                format!("Random {{ count: {count}, seed: {seed} }}")
            }
            Sampling::Sobol { count, seed } => format!("Sobol {{ count: {count}, seed: {seed} }}"),
        })
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<Sampling, D::Error> {
        let text = String::deserialize(de)?;
        parse(&text).ok_or_else(|| {
            D::Error::custom(format!(
                "sampling {text:?}: expected \"Grid\", \"Random {{ count: N, seed: S }}\" or \"Sobol {{ count: N, seed: S }}\""
            ))
        })
    }

    fn parse(text: &str) -> Option<Sampling> {
        if text == "Grid" {
            return Some(Sampling::Grid);
        }
        let (kind, rest) = text.split_once(" { ")?;
        let rest = rest.strip_suffix(" }")?;
        let (count, seed) = rest.split_once(", ")?;
        let count = count.strip_prefix("count: ")?.parse().ok()?;
        let seed = seed.strip_prefix("seed: ")?.parse().ok()?;
        match kind {
            "Random" => Some(Sampling::Random { count, seed }),
            "Sobol" => Some(Sampling::Sobol { count, seed }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(extra: &str) -> Spec {
        let text = format!("[kinematics]\nfamily = \"berman-wang\"\nstroke_amplitude_deg = [90, 120]\n{extra}\n[resolution]\ntime_samples = 8\nblade_elements = 4\n");
        Spec::parse(&text, "t.toml", Path::new(".")).unwrap()
    }

    /// The sidecar records which span integration the combinations take.
    #[test]
    fn span_integration_is_recorded() {
        let all = span_integration(&spec(""));
        assert!(all.collapse.starts_with("all"), "{all:?}");
        let some = span_integration(&spec("[body]\nbody_velocity_x_m_s = [0.0, 0.1]"));
        assert!(some.collapse.starts_with("per combination"), "{some:?}");
        let none = span_integration(&spec("[body]\nbody_velocity_x_m_s = 0.1"));
        assert!(none.collapse.starts_with("none"), "{none:?}");
    }

    /// Every sampling is written as its text and read back as itself; other text is an error.
    #[test]
    fn sampling_round_trips_through_its_text() {
        #[derive(Serialize, Deserialize, PartialEq, Debug)]
        struct S(#[serde(with = "sampling_text")] Sampling);
        for (s, text) in [
            (Sampling::Grid, "\"Grid\""),
            (
                Sampling::Random {
                    count: 100,
                    seed: 7,
                },
                "\"Random { count: 100, seed: 7 }\"",
            ),
            (
                Sampling::Sobol {
                    count: 1 << 40,
                    seed: u64::MAX,
                },
                "\"Sobol { count: 1099511627776, seed: 18446744073709551615 }\"",
            ),
        ] {
            // The text the sidecars have always had: the enum's `Debug` form.
            assert_eq!(text, format!("\"{s:?}\""));
            assert_eq!(serde_json::to_string(&S(s)).unwrap(), text);
            assert_eq!(serde_json::from_str::<S>(text).unwrap(), S(s));
        }
        for bad in [
            "\"grid\"",
            "\"Random { count: 1 }\"",
            "\"Halton { count: 1, seed: 2 }\"",
        ] {
            let e = serde_json::from_str::<S>(bad).unwrap_err().to_string();
            assert!(
                e.contains("expected \\\"Grid\\\"") || e.contains("expected \"Grid\""),
                "{e}"
            );
        }
    }

    /// A sidecar of another command's output is refused with its format named.
    #[test]
    fn another_format_is_named() {
        let e = Sidecar::parse(r#"{"format": "flapsweep trace"}"#, Path::new("t.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("flapsweep trace") && e.contains(FORMAT), "{e}");
    }
}

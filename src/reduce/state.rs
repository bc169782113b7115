//! A [`Reducer`]'s state, saved and loaded, so that the parts of a sweep (its shards) reduce
//! apart and merge into the files one unsplit sweep writes, byte for byte ([`write_merged`]).
//!
//! The state ([`State`], a field per kind) is everything [`Reducer::write`] reads, with the
//! request and the columns it was made for (a state loads only into a reducer of the same): the
//! counts and each kind's own state (the top K best first, the front's points by index, the
//! summary's exact sums stored as canonical expansions). Kept rows are not in it: each part
//! streams its own `kept.csv`. As JSON (serde_json's `float_roundtrip` reads every number back
//! exactly), a non-finite value is the string `"NaN"`, `"inf"` or `"-inf"` ([`float`]).

use super::{Error, Reducer, Request, State};
use crate::spec::Spec;
use std::path::{Path, PathBuf};

impl Reducer {
    /// A reducer of `request` over `spec`'s rows holding a saved state: refused when the state
    /// is of another request or other columns, or does not fit its own.
    pub fn from_state(spec: &Spec, request: &Request, state: State) -> Result<Reducer, Error> {
        let mut r = Reducer::new(spec, request)?;
        let here = r.request.describe();
        if state.request != here {
            return Err(Error::OtherState {
                what: "request",
                saved: state.request.to_string(),
                here: here.to_string(),
            });
        }
        if state.columns != r.columns.names {
            return Err(Error::OtherState {
                what: "set of columns",
                saved: state.columns.join(", "),
                here: r.columns.names.join(", "),
            });
        }
        r.load(state)?;
        Ok(r)
    }

    /// The reductions of a whole sweep from its parts' states (of disjoint combinations, as
    /// [`Reducer::merge`]): the same, bit for bit, as one reducer fed every row.
    pub fn from_states(
        spec: &Spec,
        request: &Request,
        states: impl IntoIterator<Item = State>,
    ) -> Result<Reducer, Error> {
        let mut states = states.into_iter();
        let mut whole = match states.next() {
            Some(s) => Reducer::from_state(spec, request, s)?,
            None => Reducer::new(spec, request)?,
        };
        for s in states {
            whole.merge(Reducer::from_state(spec, request, s)?);
        }
        Ok(whole)
    }
}

/// Merges the states of a sweep's parts (in index order) and writes the reductions into `dir`
/// as [`Reducer::write`] (all but `kept.csv`, the parts' own files concatenated).
pub fn write_merged(
    spec: &Spec,
    request: &Request,
    states: impl IntoIterator<Item = State>,
    dir: &Path,
    record: serde_json::Value,
) -> Result<Vec<PathBuf>, Error> {
    Reducer::from_states(spec, request, states)?.write(spec, dir, record)
}

/// An f64 in a state: a number when finite, else `"NaN"`, `"inf"` or `"-inf"` (plain JSON
/// has no such numbers), read back exactly. For `#[serde(with = "float")]`.
pub(super) mod float {
    use serde::{de, Deserialize, Deserializer, Serialize, Serializer};
    use std::fmt;

    /// One value, as stored.
    pub(super) struct Float(pub f64);

    impl Serialize for Float {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            match self.0 {
                x if x.is_finite() => s.serialize_f64(x),
                x if x.is_nan() => s.serialize_str("NaN"),
                x if x > 0.0 => s.serialize_str("inf"),
                _ => s.serialize_str("-inf"),
            }
        }
    }

    struct Visitor;

    impl de::Visitor<'_> for Visitor {
        type Value = Float;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a number, \"NaN\", \"inf\" or \"-inf\"")
        }
        fn visit_f64<E>(self, x: f64) -> Result<Float, E> {
            Ok(Float(x))
        }
        fn visit_u64<E>(self, x: u64) -> Result<Float, E> {
            Ok(Float(x as f64))
        }
        fn visit_i64<E>(self, x: i64) -> Result<Float, E> {
            Ok(Float(x as f64))
        }
        fn visit_str<E: de::Error>(self, s: &str) -> Result<Float, E> {
            match s {
                "NaN" => Ok(Float(f64::NAN)),
                "inf" => Ok(Float(f64::INFINITY)),
                "-inf" => Ok(Float(f64::NEG_INFINITY)),
                _ => Err(E::invalid_value(de::Unexpected::Str(s), &self)),
            }
        }
    }

    impl<'de> Deserialize<'de> for Float {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Float, D::Error> {
            d.deserialize_any(Visitor)
        }
    }

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        Float(*x).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Float::deserialize(d).map(|f| f.0)
    }
}

/// A list of f64 in a state, each as [`float`]. For `#[serde(with = "floats")]`.
pub(super) mod floats {
    use super::float::Float;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|x| Float(*x)))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let v = Vec::<Float>::deserialize(d)?;
        Ok(v.into_iter().map(|f| f.0).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::float::Float;

    /// Every kind of f64 reads back bit for bit (NaN as NaN).
    #[test]
    fn floats_round_trip_through_json() {
        let xs = [
            0.0,
            -0.0,
            1.0 / 3.0,
            -1.5e-310,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for x in xs {
            let js = serde_json::to_string(&Float(x)).unwrap();
            let back: Float = serde_json::from_str(&js).unwrap();
            assert_eq!(back.0.to_bits(), x.to_bits(), "{x} as {js}");
        }
        let nan: Float =
            serde_json::from_str(&serde_json::to_string(&Float(f64::NAN)).unwrap()).unwrap();
        assert!(nan.0.is_nan());
        assert!(serde_json::from_str::<Float>("\"infinity\"").is_err());
    }
}

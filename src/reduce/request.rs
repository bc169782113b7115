//! A [`Request`] (its fields are generated from the registry, a field per key): read from the
//! spec's `[output]` table, laid over it by the flags, and written as `reductions.json` records
//! it. A key's value travels as a [`Value`], so that the spec, the flags and the scripts that
//! pass them on handle every key alike.

use super::{keys, Error, Request};
use crate::spec::output::Output;

/// A key's value, as given.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Text(String),
    Count(usize),
    Switch(bool),
}

/// How a [`Request`] field holds its key's value.
pub trait Field {
    /// The value given (`None`: not given).
    fn value(&self) -> Option<Value>;
    /// Takes `v`; false when it is of another kind.
    fn set(&mut self, v: Value) -> bool;
    /// This field if given, else `under`.
    fn or(&self, under: Self) -> Self;
}

impl Field for Option<String> {
    fn value(&self) -> Option<Value> {
        self.clone().map(Value::Text)
    }
    fn set(&mut self, v: Value) -> bool {
        match v {
            Value::Text(s) => *self = Some(s),
            _ => return false,
        }
        true
    }
    fn or(&self, under: Self) -> Self {
        self.clone().or(under)
    }
}

impl Field for Option<usize> {
    fn value(&self) -> Option<Value> {
        self.map(Value::Count)
    }
    fn set(&mut self, v: Value) -> bool {
        match v {
            Value::Count(k) => *self = Some(k),
            _ => return false,
        }
        true
    }
    fn or(&self, under: Self) -> Self {
        Option::or(*self, under)
    }
}

/// A switch is given when on.
impl Field for bool {
    fn value(&self) -> Option<Value> {
        self.then_some(Value::Switch(true))
    }
    fn set(&mut self, v: Value) -> bool {
        match v {
            Value::Switch(on) => *self = on,
            _ => return false,
        }
        true
    }
    fn or(&self, under: Self) -> Self {
        *self || under
    }
}

impl Request {
    /// This request (the flags) over `spec`'s `[output]` table ([`Request::over`]).
    pub fn over_spec(&self, spec: &crate::spec::Spec) -> Result<Request, Error> {
        Request::from_table(&spec.output).map(|table| self.over(table))
    }

    /// The request of the spec's `[output]` table: each key one of the registry's, each value
    /// of its kind, else the spec's error at its place.
    pub fn from_table(table: &Output) -> Result<Request, Error> {
        let mut request = Request::default();
        for entry in &table.keys {
            let Some(key) = keys().find(|k| k.name == entry.key) else {
                let allowed: Vec<&str> = keys().map(|k| k.name).collect();
                return Err(Error::Spec(table.unknown(entry, &allowed)));
            };
            let value = key
                .takes
                .read(&entry.value)
                .ok_or_else(|| Error::Spec(table.wrong(entry, &key.takes.wants())))?;
            request.set(key.name, value);
        }
        Ok(request)
    }

    /// The request as recorded in `reductions.json` (and in a shard's saved state).
    pub fn describe(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("plain data")
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Takes, KINDS};
    use super::*;
    use crate::spec::Spec;
    use std::path::Path;

    /// A value of the kind `t` takes.
    fn sample(t: Takes) -> (Value, &'static str) {
        match t {
            Takes::Text { .. } => (Value::Text("x".into()), "\"x\""),
            Takes::Count { .. } => (Value::Count(3), "3"),
            Takes::Switch => (Value::Switch(true), "true"),
        }
    }

    /// Every key of the registry is a field of its name and kind, and the request has no other.
    #[test]
    fn the_request_has_a_field_per_key() {
        let mut r = Request::default();
        for k in keys() {
            let (v, _) = sample(k.takes);
            assert_eq!(r.get(k.name), None, "{}", k.name);
            assert!(r.set(k.name, v.clone()), "{}", k.name);
            assert_eq!(r.get(k.name), Some(v), "{}", k.name);
        }
        let fields = r.describe().as_object().unwrap().len();
        assert_eq!(fields, keys().count());
        assert!(!Request::default().any());
        for kind in KINDS {
            let mut only = Request::default();
            only.set(kind.name(), sample(kind.keys[0].takes).0);
            assert!(only.any(), "{}", kind.name());
        }
    }

    /// A table giving every key is read; a key not in the registry is refused at its place.
    #[test]
    fn the_table_takes_the_registry_keys_and_refuses_others() {
        let mut text = String::from("[output]\n");
        for k in keys() {
            text += &format!("{} = {}\n", k.name, sample(k.takes).1);
        }
        let spec = Spec::parse(&text, "o.toml", Path::new(".")).unwrap();
        let r = Request::from_table(&spec.output).unwrap();
        for k in keys() {
            assert_eq!(r.get(k.name), Some(sample(k.takes).0), "{}", k.name);
        }
        let spec = Spec::parse("[output]\nnot_a_key = 1\n", "o.toml", Path::new(".")).unwrap();
        let e = Request::from_table(&spec.output).unwrap_err().to_string();
        assert!(
            e.starts_with("o.toml:2:1: unknown key `output.not_a_key`"),
            "{e}"
        );
        let spec = Spec::parse("[output]\ntop = 0\n", "o.toml", Path::new(".")).unwrap();
        let e = Request::from_table(&spec.output).unwrap_err().to_string();
        assert_eq!(
            e,
            "o.toml:2:7: output.top must be a whole number ≥ 1 (how many rows), not 0"
        );
    }
}

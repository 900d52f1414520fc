//! A strict, path-aware reader over a parsed TOML table.
//!
//! Why hand-written on top of the `toml` crate rather than `#[derive(Deserialize)]`: the schema's
//! errors must carry the full TOML path (`spring[1].stiffness`), suggest the nearest known key for
//! an unknown one, and treat integers as numbers, and the source table is kept verbatim so that
//! `to_toml()`/`to_dict()` round-trip exactly. The parsing itself is the `toml` crate's.

use crate::error::{Error, Result};
use toml::{Table, Value};

/// Describes a value's type in words, for error messages.
pub fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "a list",
        Value::Table(_) => "a table",
    }
}

/// The known key nearest to `key` (Jaro–Winkler similarity ≥ 0.8, or a prefix match).
pub fn suggest<'k>(key: &str, known: &[&'k str]) -> Option<&'k str> {
    let lower = key.to_ascii_lowercase();
    let mut best: Option<(&str, f64)> = None;
    for &k in known {
        let s = strsim::jaro_winkler(&lower, k).max(if k.starts_with(&lower) && lower.len() >= 3 { 0.9 } else { 0.0 });
        if s >= 0.8 && best.is_none_or(|(_, b)| s > b) {
            best = Some((k, s));
        }
    }
    best.map(|(k, _)| k)
}

/// A table being read, with its path and its allowed keys.
pub struct Tbl<'a> {
    table: &'a Table,
    path: String,
}

impl<'a> Tbl<'a> {
    /// Opens a table at `path`, refusing keys not in `known` (with a suggestion).
    pub fn open(table: &'a Table, path: impl Into<String>, known: &[&str]) -> Result<Self> {
        let path = path.into();
        for key in table.keys() {
            if !known.contains(&key.as_str()) {
                let at = join(&path, key);
                let hint = match suggest(key, known) {
                    Some(s) => format!(" (did you mean `{s}`?)"),
                    None => String::new(),
                };
                return Err(Error::scenario(at, format!("unknown key{hint}. Allowed here: {}.", known.join(", "))));
            }
        }
        Ok(Tbl { table, path })
    }

    /// Path of a key of this table.
    pub fn at(&self, key: &str) -> String {
        join(&self.path, key)
    }

    /// This table's path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Raw value of a key.
    pub fn get(&self, key: &str) -> Option<&'a Value> {
        self.table.get(key)
    }

    /// An optional number (integer or float).
    pub fn number_opt(&self, key: &str) -> Result<Option<f64>> {
        match self.table.get(key) {
            None => Ok(None),
            Some(v) => number(v, &self.at(key)).map(Some),
        }
    }

    /// A required number.
    pub fn number(&self, key: &str, what: &str) -> Result<f64> {
        self.number_opt(key)?.ok_or_else(|| Error::scenario(self.at(key), format!("missing; required: {what}")))
    }

    /// An optional list of exactly N numbers.
    pub fn numbers_opt<const N: usize>(&self, key: &str) -> Result<Option<[f64; N]>> {
        match self.table.get(key) {
            None => Ok(None),
            Some(v) => numbers::<N>(v, &self.at(key)).map(Some),
        }
    }

    /// A required list of exactly N numbers.
    pub fn numbers<const N: usize>(&self, key: &str, what: &str) -> Result<[f64; N]> {
        self.numbers_opt::<N>(key)?.ok_or_else(|| Error::scenario(self.at(key), format!("missing; required: {what}")))
    }

    /// An optional string.
    pub fn string_opt(&self, key: &str) -> Result<Option<&'a str>> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(Error::scenario(self.at(key), format!("expected a string, got {}", type_name(v)))),
        }
    }

    /// An optional sub-table.
    pub fn table_opt(&self, key: &str) -> Result<Option<&'a Table>> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(Error::scenario(self.at(key), format!("expected a table, got {}", type_name(v)))),
        }
    }

    /// An optional array of tables (`[[spring]]`), empty when absent.
    pub fn tables(&self, key: &str) -> Result<Vec<&'a Table>> {
        match self.table.get(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => Ok(t),
                    v => Err(Error::scenario(
                        format!("{}[{i}]", self.at(key)),
                        format!("expected a table ([[{key}]] entry), got {}", type_name(v)),
                    )),
                })
                .collect(),
            Some(Value::Table(_)) => Err(Error::scenario(
                self.at(key),
                format!("expected a list of tables; write [[{key}]] (double brackets), not [{key}]"),
            )),
            Some(v) => Err(Error::scenario(self.at(key), format!("expected a list of tables, got {}", type_name(v)))),
        }
    }
}

/// `path.key`, or `key` at the top level.
pub fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// A number: TOML integer or float (non-finite values pass here and are refused by validation).
pub fn number(v: &Value, path: &str) -> Result<f64> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Integer(i) => Ok(*i as f64),
        v => Err(Error::scenario(path, format!("expected a number, got {}", type_name(v)))),
    }
}

/// A list of exactly N numbers.
pub fn numbers<const N: usize>(v: &Value, path: &str) -> Result<[f64; N]> {
    let items = match v {
        Value::Array(a) => a,
        v => return Err(Error::scenario(path, format!("expected a list of {N} numbers, got {}", type_name(v)))),
    };
    if items.len() != N {
        return Err(Error::scenario(path, format!("expected a list of {N} numbers, got {} entries", items.len())));
    }
    let mut out = [0.0; N];
    for (i, (o, x)) in out.iter_mut().zip(items).enumerate() {
        *o = number(x, &format!("{path}[{i}]"))?;
    }
    Ok(out)
}

//! Change paths: `drum.center`, `spring[0].rotation_deg`, `spring[*].stiffness`, `tub.inertia[1]`.

use crate::error::{Error, Result};
use toml::{Table, Value};

/// One segment of a change path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PathSeg {
    /// A table key.
    Key(String),
    /// A list index.
    Index(usize),
    /// Every entry of a list (`[*]`).
    All,
}

/// Parses `a.b[2].c[*]` into segments.
pub fn parse_path(path: &str) -> Result<Vec<PathSeg>> {
    let bad = |why: &str| {
        Error::argument(
            "path",
            format!("{path:?}: {why}; expected dotted keys with optional [index] or [*], e.g. \"spring[0].rotation_deg\""),
        )
    };
    if path.is_empty() {
        return Err(bad("empty path"));
    }
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad("bad key"));
        }
        segs.push(PathSeg::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| bad("unclosed ["))?;
            let inner = &rest[1..close];
            if inner == "*" {
                segs.push(PathSeg::All);
            } else {
                segs.push(PathSeg::Index(inner.parse::<usize>().map_err(|_| bad("index must be a number or *"))?));
            }
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad("unexpected text after ]"));
            }
        }
    }
    Ok(segs)
}

fn set_in_value(target: &mut Value, segs: &[PathSeg], v: &Value, full: &str, at: &str) -> Result<()> {
    match segs.split_first() {
        None => {
            *target = v.clone();
            Ok(())
        }
        Some((PathSeg::Key(k), rest)) => match target {
            Value::Table(t) => set_in_table(t, k, rest, v, full, at),
            _ => Err(Error::scenario(at, format!("cannot set {full:?}: {at} is not a table"))),
        },
        Some((PathSeg::Index(i), rest)) => match target {
            Value::Array(a) => {
                let n = a.len();
                let item = a.get_mut(*i).ok_or_else(|| {
                    Error::scenario(format!("{at}[{i}]"), format!("index out of range: the list has {n} entries"))
                })?;
                set_in_value(item, rest, v, full, &format!("{at}[{i}]"))
            }
            _ => Err(Error::scenario(at, format!("cannot index {at}: it is not a list"))),
        },
        Some((PathSeg::All, rest)) => match target {
            Value::Array(a) => {
                let mut applied = 0;
                for (i, item) in a.iter_mut().enumerate() {
                    if let (Some(PathSeg::Key(k)), Value::Table(t)) = (rest.first(), &*item) {
                        if rest.len() == 1 && !applies(t, k) {
                            continue;
                        }
                    }
                    set_in_value(item, rest, v, full, &format!("{at}[{i}]"))?;
                    applied += 1;
                }
                if applied == 0 && !a.is_empty() {
                    return Err(Error::scenario(
                        format!("{at}[*]"),
                        format!("{full:?} applies to no entry (none is given in a form that has this field)"),
                    ));
                }
                Ok(())
            }
            _ => Err(Error::scenario(at, format!("cannot use [*] on {at}: it is not a list"))),
        },
    }
}

/// Whether `[*].key` applies to an element entry given in the form of `t`: angle fields only to
/// entries given by angles, `anchor` only to anchored ones, `components` only to component ones,
/// axial and lateral constants and `projection` to every entry not given by components. Other keys
/// apply to every entry. So `spring[*].rotation_deg` rotates every angled spring and leaves a
/// door bellows given by `components` alone.
pub fn applies(t: &Table, key: &str) -> bool {
    let by_angles = ["angle_deg", "splay", "rotation_deg"].iter().any(|k| t.contains_key(*k));
    let by_anchor = t.contains_key("anchor");
    let by_components = t.contains_key("components");
    match key {
        "angle_deg" | "splay" | "rotation_deg" => by_angles || !(by_anchor || by_components),
        "anchor" => by_anchor || !(by_angles || by_components),
        "components" => by_components || !(by_angles || by_anchor),
        "stiffness" | "damping" | "lateral_stiffness" | "lateral_damping" | "projection" | "preload" | "friction"
        | "mount_stiffness" => !by_components,
        // a drawn length belongs to an element given by angles (an anchor implies it)
        "length" => by_angles || !(by_anchor || by_components),
        _ => true,
    }
}

fn set_in_table(t: &mut Table, key: &str, rest: &[PathSeg], v: &Value, full: &str, at: &str) -> Result<()> {
    let here = super::reader::join(at, key);
    if rest.is_empty() {
        t.insert(key.to_string(), v.clone());
        return Ok(());
    }
    if !t.contains_key(key) {
        match rest.first() {
            Some(PathSeg::Key(_)) => {
                t.insert(key.to_string(), Value::Table(Table::new()));
            }
            _ => return Err(Error::scenario(here, format!("cannot set {full:?}: {key} is absent"))),
        }
    }
    match t.get_mut(key) {
        Some(child) => set_in_value(child, rest, v, full, &here),
        None => Err(Error::scenario(here, "absent")),
    }
}

/// Sets `v` at `segs` inside `table` (creating intermediate tables, never list entries).
pub fn set_path(table: &mut Table, segs: &[PathSeg], v: &Value, full: &str) -> Result<()> {
    match segs.split_first() {
        Some((PathSeg::Key(k), rest)) => set_in_table(table, k, rest, v, full, ""),
        _ => Err(Error::argument("path", format!("{full:?} must start with a key"))),
    }
}

/// The concrete paths that `path` names in `table`, each with the value the scenario gives there
/// (`None` where the path is absent). `[*]` expands to every entry of the list that sets the rest
/// of the path (an entry that leaves it out is skipped: a Monte Carlo over `spring[*].stiffness`
/// draws the springs that have a stiffness, not the bellows given by `components`); a `[*]` that
/// matches no entry is an error naming `field`. A path without `[*]` is returned as it is.
pub fn resolve(table: &Table, path: &str, field: &str) -> Result<Vec<(String, Option<Value>)>> {
    let segs = parse_path(path).map_err(|e| Error::argument(field, e.to_string()))?;
    let mut out = Vec::new();
    let root = Value::Table(table.clone());
    walk(Some(&root), &segs, String::new(), field, &mut out)?;
    Ok(out)
}

fn walk(
    here: Option<&Value>,
    segs: &[PathSeg],
    at: String,
    field: &str,
    out: &mut Vec<(String, Option<Value>)>,
) -> Result<()> {
    match segs.split_first() {
        None => {
            out.push((at, here.cloned()));
            Ok(())
        }
        Some((PathSeg::Key(k), rest)) => {
            let next = here.and_then(|v| v.as_table()).and_then(|t| t.get(k));
            walk(next, rest, super::reader::join(&at, k), field, out)
        }
        Some((PathSeg::Index(i), rest)) => {
            let next = here.and_then(|v| v.as_array()).and_then(|a| a.get(*i));
            walk(next, rest, format!("{at}[{i}]"), field, out)
        }
        Some((PathSeg::All, rest)) => {
            let entries = here.and_then(|v| v.as_array()).map_or(&[][..], |a| a.as_slice());
            let before = out.len();
            for (i, item) in entries.iter().enumerate() {
                let mut found = Vec::new();
                walk(Some(item), rest, format!("{at}[{i}]"), field, &mut found)?;
                out.extend(found.into_iter().filter(|(_, v)| v.is_some()));
            }
            if out.len() == before {
                let tail: Vec<String> = rest
                    .iter()
                    .map(|s| match s {
                        PathSeg::Key(k) => k.clone(),
                        PathSeg::Index(i) => format!("[{i}]"),
                        PathSeg::All => "[*]".into(),
                    })
                    .collect();
                return Err(Error::argument(
                    field,
                    format!("no {at} entry sets {:?} ({} entries); name entries explicitly (e.g. \"{at}[0]...\")", tail.join("."), entries.len()),
                ));
            }
            Ok(())
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod resolve_tests {
    use super::*;

    #[test]
    fn expands_only_entries_that_set_the_field() {
        let t: Table = toml::from_str(
            "[drum]\ncenter = 0.1\n[[spring]]\nstiffness = 1.0\n[[spring]]\ncomponents = [1.0, 2.0, 3.0]\n[[spring]]\nstiffness = 3.0\n",
        )
        .unwrap();
        let r = resolve(&t, "spring[*].stiffness", "f").unwrap();
        let names: Vec<&str> = r.iter().map(|(p, _)| p.as_str()).collect();
        assert_eq!(names, ["spring[0].stiffness", "spring[2].stiffness"]);
        assert_eq!(r[1].1, Some(Value::Float(3.0)));
        assert_eq!(resolve(&t, "drum.center", "f").unwrap()[0].1, Some(Value::Float(0.1)));
        assert_eq!(resolve(&t, "drum.radius", "f").unwrap()[0].1, None);
        assert_eq!(resolve(&t, "spring[1].components[2]", "f").unwrap()[0].1, Some(Value::Float(3.0)));
        let e = resolve(&t, "damper[*].damping", "f").unwrap_err().to_string();
        assert!(e.contains("no damper entry") && e.starts_with("f"), "{e}");
        assert!(resolve(&t, "spring[x].stiffness", "f").is_err());
    }
}

//! Scene patches: a JSON Patch (RFC 6902) applied to a scene's definition
//! ([`armplan_api::patch`] says the wire form, with its one extension: a name where an
//! array index would be). Pure: no HTTP, no I/O.
//!
//! [`apply`] is atomic (the document is changed only if every operation applies) and
//! costs `O(ops x document)` at most (each operation walks its pointers; a name token
//! scans its array; `copy` and `test` clone or compare the values they name).

use armplan_api::PatchOp;
use serde_json::Value;

/// Most operations in one patch.
pub const MAX_OPS: usize = 1000;

/// Why a patch was not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PatchError {
    /// Operation `index`'s `field` (`path` or `from`) cannot be followed or used.
    #[error("[{index}].{field}: {reason}")]
    Invalid {
        /// The operation's index in the patch.
        index: usize,
        /// `path` or `from`.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Operation `index` is a `test` whose value differs from the document's.
    #[error("[{index}]: test failed: the value at {path:?} is not the expected one")]
    Conflict {
        /// The operation's index in the patch.
        index: usize,
        /// Its path.
        path: String,
    },
    /// More than [`MAX_OPS`] operations.
    #[error("{0} operations; a patch has at most {MAX_OPS}")]
    TooLong(usize),
}

impl PatchError {
    /// The body field the error is about (`[i].path`, `[i].from`, `[i]`, or none).
    pub fn field(&self) -> Option<String> {
        match self {
            Self::Invalid { index, field, .. } => Some(format!("[{index}].{field}")),
            Self::Conflict { index, .. } => Some(format!("[{index}].value")),
            Self::TooLong(_) => None,
        }
    }
}

/// Applies `ops` in order to `doc`: all of them, or none (then `doc` is unchanged).
///
/// # Errors
/// [`PatchError`] naming the first operation that does not apply.
pub fn apply(doc: &mut Value, ops: &[PatchOp]) -> Result<(), PatchError> {
    if ops.len() > MAX_OPS {
        return Err(PatchError::TooLong(ops.len()));
    }
    let mut work = doc.clone();
    for (index, op) in ops.iter().enumerate() {
        apply_one(&mut work, op).map_err(|e| match e {
            Fault::At(field, reason) => PatchError::Invalid {
                index,
                field,
                reason,
            },
            Fault::Test(path) => PatchError::Conflict { index, path },
        })?;
    }
    *doc = work;
    Ok(())
}

enum Fault {
    At(&'static str, String),
    Test(String),
}

fn apply_one(doc: &mut Value, op: &PatchOp) -> Result<(), Fault> {
    match op {
        PatchOp::Add { path, value } => add(doc, path, value.clone(), "path"),
        PatchOp::Remove { path } => remove(doc, path, "path").map(drop),
        PatchOp::Replace { path, value } => {
            *target(doc, path, "path")? = value.clone();
            Ok(())
        }
        PatchOp::Move { from, path } => {
            let (f, p) = (tokens(from, "from")?, tokens(path, "path")?);
            if f == p {
                // Moving a value onto itself changes nothing (it must exist).
                return target(doc, from, "from").map(drop);
            }
            if p.len() > f.len() && p[..f.len()] == f[..] {
                return Err(Fault::At(
                    "path",
                    format!("{path:?} is inside {from:?}: a value cannot move into itself"),
                ));
            }
            let value = remove(doc, from, "from")?;
            add(doc, path, value, "path")
        }
        PatchOp::Copy { from, path } => {
            let value = target(doc, from, "from")?.clone();
            add(doc, path, value, "path")
        }
        PatchOp::Test { path, value } => {
            if same(target(doc, path, "path")?, value) {
                Ok(())
            } else {
                Err(Fault::Test(path.clone()))
            }
        }
    }
}

/// The unescaped reference tokens of a JSON Pointer (`""` is the whole document).
fn tokens(pointer: &str, field: &'static str) -> Result<Vec<String>, Fault> {
    if pointer.is_empty() {
        return Ok(Vec::new());
    }
    let Some(rest) = pointer.strip_prefix('/') else {
        return Err(Fault::At(
            field,
            format!("{pointer:?} is not a JSON Pointer: it must be empty or start with '/'"),
        ));
    };
    rest.split('/')
        .map(|t| {
            let mut out = String::with_capacity(t.len());
            let mut chars = t.chars();
            while let Some(c) = chars.next() {
                if c != '~' {
                    out.push(c);
                    continue;
                }
                match chars.next() {
                    Some('0') => out.push('~'),
                    Some('1') => out.push('/'),
                    _ => {
                        return Err(Fault::At(
                            field,
                            format!("{pointer:?}: '~' must be followed by '0' or '1'"),
                        ));
                    }
                }
            }
            Ok(out)
        })
        .collect()
}

/// Where `token` points in `array`: an index (`0`, `17`, no leading zeros; up to
/// `len` when `end_ok`, the end), or the element whose `name` member is `token`.
fn array_index(
    array: &[Value],
    token: &str,
    end_ok: bool,
    field: &'static str,
) -> Result<usize, Fault> {
    let len = array.len();
    // The largest valid index (none: an empty array where an element is needed).
    let end = if end_ok {
        Some(len)
    } else {
        len.checked_sub(1)
    };
    let range = |i: usize| match end {
        Some(e) if i <= e => Ok(i),
        Some(e) => Err(Fault::At(
            field,
            format!("index {i} is out of range (0 to {e})"),
        )),
        None => Err(Fault::At(field, format!("index {i}: the array is empty"))),
    };
    if token == "-" {
        return if end_ok {
            Ok(len)
        } else {
            Err(Fault::At(
                field,
                "'-' (past the end) names no element here".to_owned(),
            ))
        };
    }
    if !token.is_empty() && token.bytes().all(|b| b.is_ascii_digit()) {
        if token.len() > 1 && token.starts_with('0') {
            return Err(Fault::At(
                field,
                format!("{token:?}: an index has no leading zeros"),
            ));
        }
        return token
            .parse::<usize>()
            .map_err(|_| Fault::At(field, format!("index {token} is out of range")))
            .and_then(range);
    }
    array
        .iter()
        .position(|e| e.get("name").and_then(Value::as_str) == Some(token))
        .ok_or_else(|| Fault::At(field, format!("no element is named {token:?}")))
}

/// The parent of `pointer`'s target, and its last token (none for the whole document).
fn parent<'a>(
    doc: &'a mut Value,
    pointer: &str,
    field: &'static str,
) -> Result<Option<(&'a mut Value, String)>, Fault> {
    let mut t = tokens(pointer, field)?;
    let Some(last) = t.pop() else {
        return Ok(None);
    };
    let mut at = doc;
    for token in &t {
        at = step(at, token, field, pointer)?;
    }
    Ok(Some((at, last)))
}

fn step<'a>(
    at: &'a mut Value,
    token: &str,
    field: &'static str,
    pointer: &str,
) -> Result<&'a mut Value, Fault> {
    match at {
        Value::Object(m) => m
            .get_mut(token)
            .ok_or_else(|| Fault::At(field, format!("{pointer:?}: no member {token:?}"))),
        Value::Array(a) => {
            let i = array_index(a, token, false, field)?;
            Ok(&mut a[i])
        }
        _ => Err(Fault::At(
            field,
            format!("{pointer:?}: {token:?} is inside a value that is neither object nor array"),
        )),
    }
}

/// The value `pointer` names (it must exist).
fn target<'a>(
    doc: &'a mut Value,
    pointer: &str,
    field: &'static str,
) -> Result<&'a mut Value, Fault> {
    if pointer.is_empty() {
        return Ok(doc);
    }
    let (p, last) = parent(doc, pointer, field)?.expect("a non-empty pointer has a parent");
    step(p, &last, field, pointer)
}

fn add(doc: &mut Value, pointer: &str, value: Value, field: &'static str) -> Result<(), Fault> {
    if pointer.is_empty() {
        *doc = value;
        return Ok(());
    }
    let (p, last) = parent(doc, pointer, field)?.expect("a non-empty pointer has a parent");
    match p {
        Value::Object(m) => {
            m.insert(last, value);
            Ok(())
        }
        Value::Array(a) => {
            let i = array_index(a, &last, true, field)?;
            a.insert(i, value);
            Ok(())
        }
        _ => Err(Fault::At(
            field,
            format!("{pointer:?}: its parent is neither object nor array"),
        )),
    }
}

fn remove(doc: &mut Value, pointer: &str, field: &'static str) -> Result<Value, Fault> {
    if pointer.is_empty() {
        return Err(Fault::At(
            field,
            "the whole document cannot be removed".to_owned(),
        ));
    }
    let (p, last) = parent(doc, pointer, field)?.expect("a non-empty pointer has a parent");
    match p {
        Value::Object(m) => m
            .remove(&last)
            .ok_or_else(|| Fault::At(field, format!("{pointer:?}: no member {last:?}"))),
        Value::Array(a) => {
            let i = array_index(a, &last, false, field)?;
            Ok(a.remove(i))
        }
        _ => Err(Fault::At(
            field,
            format!("{pointer:?}: its parent is neither object nor array"),
        )),
    }
}

/// JSON equality with numbers compared by value (RFC 6902 section 4.6: `1` equals `1.0`).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            x == y || matches!((x.as_f64(), y.as_f64()), (Some(p), Some(q)) if p == q)
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn ops(v: Value) -> Vec<PatchOp> {
        serde_json::from_value(v).unwrap()
    }

    fn scene() -> Value {
        json!({
            "robot": "pi-5dof",
            "obstacles": [
                {"type": "box", "name": "table", "center": [0, 0, -1], "size": [50, 50, 2]},
                {"type": "sphere", "center": [10, 10, 10], "radius": 2}
            ],
            "roadmap": {"samples": 2000}
        })
    }

    #[test]
    fn operations_follow_rfc_6902() {
        let mut d = scene();
        apply(
            &mut d,
            &ops(json!([
                {"op": "add", "path": "/obstacles/-", "value": {"type": "sphere", "name": "part", "center": [1, 2, 3], "radius": 1}},
                {"op": "replace", "path": "/obstacles/table/center", "value": [0, 0, -2]},
                {"op": "test", "path": "/obstacles/1/radius", "value": 2.0},
                {"op": "remove", "path": "/obstacles/1"},
                {"op": "copy", "from": "/obstacles/part", "path": "/obstacles/0"},
                {"op": "replace", "path": "/obstacles/0/name", "value": "part2"},
                {"op": "move", "from": "/roadmap/samples", "path": "/roadmap/seed"},
                {"op": "add", "path": "/a~1b", "value": {"~": 1}},
                {"op": "remove", "path": "/a~1b/~0"}
            ])),
        )
        .unwrap();
        assert_eq!(
            d,
            json!({
                "robot": "pi-5dof",
                "obstacles": [
                    {"type": "sphere", "name": "part2", "center": [1, 2, 3], "radius": 1},
                    {"type": "box", "name": "table", "center": [0, 0, -2], "size": [50, 50, 2]},
                    {"type": "sphere", "name": "part", "center": [1, 2, 3], "radius": 1}
                ],
                "roadmap": {"seed": 2000},
                "a/b": {}
            })
        );
    }

    #[test]
    fn a_patch_applies_whole_or_not_at_all_and_names_the_failing_operation() {
        let mut d = scene();
        let cases = [
            (json!({"op": "remove", "path": "/obstacles/2"}), "[1].path"),
            (json!({"op": "remove", "path": "/obstacles/01"}), "[1].path"),
            (json!({"op": "remove", "path": "/obstacles/-"}), "[1].path"),
            (
                json!({"op": "remove", "path": "/obstacles/nothing"}),
                "[1].path",
            ),
            (
                json!({"op": "replace", "path": "/none", "value": 1}),
                "[1].path",
            ),
            (
                json!({"op": "add", "path": "/obstacles/3", "value": 1}),
                "[1].path",
            ),
            (
                json!({"op": "add", "path": "obstacles", "value": 1}),
                "[1].path",
            ),
            (
                json!({"op": "add", "path": "/robot/x", "value": 1}),
                "[1].path",
            ),
            (json!({"op": "remove", "path": "/a~2"}), "[1].path"),
            (json!({"op": "remove", "path": ""}), "[1].path"),
            (
                json!({"op": "copy", "from": "/x", "path": "/y"}),
                "[1].from",
            ),
            (
                json!({"op": "move", "from": "/obstacles", "path": "/obstacles/0"}),
                "[1].path",
            ),
            (
                json!({"op": "test", "path": "/roadmap/samples", "value": 2001}),
                "[1].value",
            ),
            (
                json!({"op": "test", "path": "/obstacles/0/center", "value": [10, 10]}),
                "[1].value",
            ),
        ];
        for (op, field) in cases {
            let patch = ops(json!([{"op": "remove", "path": "/obstacles/0"}, op]));
            let e = apply(&mut d, &patch).unwrap_err();
            assert_eq!(e.field().as_deref(), Some(field), "{op}: {e}");
            assert_eq!(d, scene(), "{op}: the document is unchanged");
        }
        let conflict = ops(json!([{"op": "test", "path": "/robot", "value": "ur5"}]));
        assert!(matches!(
            apply(&mut d, &conflict),
            Err(PatchError::Conflict { index: 0, .. })
        ));
        let long = vec![
            ops(json!([{"op": "test", "path": "/robot", "value": "pi-5dof"}]))[0]
                .clone();
            MAX_OPS + 1
        ];
        assert_eq!(apply(&mut d, &long), Err(PatchError::TooLong(MAX_OPS + 1)));
        assert!(apply(&mut d, &long[..MAX_OPS]).is_ok());
    }

    #[test]
    fn the_whole_document_can_be_replaced_and_tested() {
        let mut d = scene();
        apply(
            &mut d,
            &ops(json!([
                {"op": "test", "path": "", "value": scene()},
                {"op": "move", "from": "", "path": ""},
                {"op": "move", "from": "/obstacles/table", "path": "/obstacles/table"},
                {"op": "replace", "path": "", "value": {"robot": "ur5"}}
            ])),
        )
        .unwrap();
        assert_eq!(d, json!({"robot": "ur5"}));
        let nothing = ops(json!([{"op": "move", "from": "/x", "path": "/x"}]));
        assert_eq!(
            apply(&mut d, &nothing).unwrap_err().field().as_deref(),
            Some("[0].from")
        );
    }
}

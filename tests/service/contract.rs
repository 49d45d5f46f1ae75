//! `openapi.yaml` against the service: the router's routes and the spec's paths are the
//! same set, every example file validates against the schema it illustrates, and the
//! spec's inlined example copies (tagged `x-file`) equal the files.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use crate::common::*;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub(crate) fn spec() -> Value {
    let text = std::fs::read_to_string(root().join("openapi.yaml")).unwrap();
    serde_norway::from_str(&text).expect("openapi.yaml parses")
}

const METHODS: [&str; 8] = [
    "get", "put", "post", "delete", "options", "head", "patch", "trace",
];

#[tokio::test]
async fn the_router_and_the_spec_have_the_same_routes() {
    let spec = spec();
    let mut in_spec = BTreeSet::new();
    for (path, item) in spec["paths"].as_object().unwrap() {
        for (k, _) in item.as_object().unwrap() {
            if METHODS.contains(&k.as_str()) {
                in_spec.insert((k.to_uppercase(), path.clone()));
            }
        }
    }
    let in_router: BTreeSet<(String, String)> = armplan::routes::ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    assert_eq!(in_spec, in_router);

    // Every listed route is really routed: no `not_found` / `method_not_allowed`.
    let (app, _) = service(config(None));
    let asset = armplan::routes::web::asset_paths()
        .next()
        .expect("the viewer has assets");
    for (method, path) in &in_router {
        let uri = path
            .replace("{scene_id}", "0123456789abcdef0123456789abcdef")
            .replace("/assets/{file}", &asset);
        let body = (method == "POST").then(|| json!({}));
        let r = call(&app, method, &uri, body.as_ref()).await;
        assert!(
            !["not_found", "method_not_allowed"].contains(&r.code()),
            "{method} {path}: {:?}",
            r.body
        );
    }
}

/// JSON equality where numbers compare by value (`10` equals `10.0`) to within one part in
/// 10^15: the YAML parser's float parsing is not always correctly rounded (it reads
/// `0.9238795325112867` as `0.9238795325112868`).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() <= 1e-15 * x.abs().max(y.abs())
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same(x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

/// Every media-type object (`schema` + `examples`) of the spec, with its location.
fn media_types<'a>(v: &'a Value, at: String, out: &mut Vec<(String, &'a Value)>) {
    match v {
        Value::Object(m) => {
            if m.contains_key("schema") && m.contains_key("examples") {
                out.push((at.clone(), v));
            }
            for (k, w) in m {
                media_types(w, format!("{at}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, w) in a.iter().enumerate() {
                media_types(w, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// A validator for `schema` (a fragment of the spec whose `$ref`s point into it).
pub(crate) fn validator(spec: &Value, schema: &Value) -> jsonschema::Validator {
    let mut doc = schema.clone();
    if let Value::Object(m) = &mut doc {
        m.insert("components".into(), spec["components"].clone());
        m.insert(
            "$schema".into(),
            json!("https://json-schema.org/draft/2020-12/schema"),
        );
    }
    jsonschema::options()
        .with_draft(jsonschema::Draft::Draft202012)
        .build(&doc)
        .expect("the schema compiles")
}

#[test]
fn every_example_file_validates_and_its_inlined_copy_equals_it() {
    let spec = spec();
    let mut found = Vec::new();
    media_types(&spec, String::new(), &mut found);
    let mut files_checked = BTreeSet::new();
    for (at, media) in found {
        let v = validator(&spec, &media["schema"]);
        for (name, example) in media["examples"].as_object().unwrap() {
            let value = &example["value"];
            let errors: Vec<String> = v.iter_errors(value).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{at} example {name}: {errors:?}");
            let Some(file) = example.get("x-file").and_then(Value::as_str) else {
                continue;
            };
            let text = std::fs::read_to_string(root().join(file))
                .unwrap_or_else(|e| panic!("{at}: {file}: {e}"));
            let content: Value = serde_json::from_str(&text).unwrap();
            assert!(
                same(&content, value),
                "{at} example {name}: the inlined copy differs from {file}:\n{value}\n{content}"
            );
            let errors: Vec<String> = v.iter_errors(&content).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{file} against {at}: {errors:?}");
            files_checked.insert(file.to_owned());
        }
    }
    let all: BTreeSet<String> = std::fs::read_dir(root().join("api/examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            Path::new("api/examples")
                .join(p.file_name().unwrap())
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    assert_eq!(
        all, files_checked,
        "every example file is tagged in the spec"
    );
}

#[test]
fn the_spec_lists_every_problem_code() {
    let spec = spec();
    let listed: BTreeSet<String> = spec["components"]["schemas"]["ProblemCode"]["enum"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_owned())
        .collect();
    let codes: BTreeSet<String> = armplan_api::ProblemCode::ALL
        .iter()
        .map(|c| c.as_str().to_owned())
        .collect();
    assert_eq!(listed, codes);
}

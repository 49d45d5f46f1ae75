//! Request extractors whose rejections are our problem bodies.
//!
//! [`Json`] reads a JSON body the way every route wants it: `415 unsupported_media_type`
//! unless the `Content-Type` is `application/json` (or another `+json` type), `413
//! body_too_large` past the configured limit, `400 malformed_json` for a syntax error, and
//! `422 invalid_request` with the path of the offending field (e.g.
//! `scene.obstacles[0].size`) for JSON of the wrong shape.

use armplan_api::ProblemCode;
use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::Error;

/// A JSON body (extractor) or a JSON answer (response) with `Content-Type:
/// application/json`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Json<T>(pub T);

fn is_json(content_type: &str) -> bool {
    let essence = content_type
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

impl<S, T> FromRequest<S> for Json<T>
where
    S: Send + Sync,
    T: DeserializeOwned,
{
    type Rejection = Error;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let json = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(is_json);
        if !json {
            return Err(Error::client(
                ProblemCode::UnsupportedMediaType,
                "expected Content-Type: application/json",
            ));
        }
        let bytes = Bytes::from_request(req, state).await.map_err(|rejection| {
            if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
                Error::client(
                    ProblemCode::BodyTooLarge,
                    "the body exceeds the service's size limit",
                )
            } else {
                Error::client(
                    ProblemCode::MalformedJson,
                    format!("the body could not be read: {rejection}"),
                )
            }
        })?;
        parse(&bytes).map(Json)
    }
}

/// Parses a JSON body into `T`, with our error codes (see the module documentation).
///
/// # Errors
/// `malformed_json` for a syntax error (or an empty body), `invalid_request` with the
/// field's path for the wrong shape.
pub fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, Error> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        match inner.classify() {
            serde_json::error::Category::Syntax | serde_json::error::Category::Eof => {
                Error::client(ProblemCode::MalformedJson, inner.to_string())
            }
            // A shape error may come before a syntax error further on (`{} trailing`):
            // JSON that is not well-formed is malformed, whatever its shape.
            _ if serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_err() => Error::client(
                ProblemCode::MalformedJson,
                serde_json::from_slice::<serde::de::IgnoredAny>(bytes)
                    .err()
                    .map_or_else(|| inner.to_string(), |e| e.to_string()),
            ),
            serde_json::error::Category::Data | serde_json::error::Category::Io => {
                // serde_json's message ends with " at line L column C"; kept: it helps.
                match (!path.is_empty() && path != ".").then_some(path) {
                    Some(f) => Error::field(ProblemCode::InvalidRequest, f, inner.to_string()),
                    None => Error::client(ProblemCode::InvalidRequest, inner.to_string()),
                }
            }
        }
    })?;
    de.end()
        .map_err(|e| Error::client(ProblemCode::MalformedJson, e.to_string()))?;
    // Optional fields are left out for their default, never `null` (as the spec says);
    // serde would read `null` as "absent", so look for it, in the rare bodies that hold
    // the word at all.
    if memchr_null(bytes)
        && let Ok(v) = serde_json::from_slice::<serde_json::Value>(bytes)
        && let Some(at) = find_null(&v, String::new())
    {
        return Err(Error::field(
            ProblemCode::InvalidRequest,
            at,
            "null is not a value here: leave an optional field out for its default",
        ));
    }
    Ok(value)
}

fn memchr_null(bytes: &[u8]) -> bool {
    bytes.windows(4).any(|w| w == b"null")
}

/// The path of the first `null` in `v`, e.g. `options.wait_ms` or `queries[2].goal`.
fn find_null(v: &serde_json::Value, at: String) -> Option<String> {
    use serde_json::Value;
    match v {
        Value::Null => Some(if at.is_empty() { ".".to_owned() } else { at }),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| find_null(x, format!("{at}[{i}]"))),
        Value::Object(m) => m.iter().find_map(|(k, x)| {
            find_null(
                x,
                if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                },
            )
        }),
        _ => None,
    }
}

impl<T: Serialize> IntoResponse for Json<T> {
    fn into_response(self) -> Response {
        match serde_json::to_vec(&self.0) {
            Ok(body) => (
                [(
                    header::CONTENT_TYPE,
                    axum::http::HeaderValue::from_static("application/json"),
                )],
                body,
            )
                .into_response(),
            Err(e) => Error::internal(format!("serializing the answer: {e}")).into_response(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scene ids hash the parsed numbers, and `GET /v1/scenes/{id}` writes them back: a
    /// number must survive write-then-parse bit for bit, or a re-posted definition could
    /// name another scene (serde_json's fast float path is 1 ulp off on some inputs, e.g.
    /// `0.9238795325112867`; the `float_roundtrip` feature fixes it).
    #[test]
    fn numbers_round_trip_bit_for_bit() {
        let x: f64 = parse(b"0.9238795325112867").unwrap();
        assert_eq!(serde_json::to_string(&x).unwrap(), "0.9238795325112867");
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..200_000 {
            // splitmix64: arbitrary bit patterns, every exponent and mantissa.
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            let x = f64::from_bits(z ^ (z >> 31));
            if !x.is_finite() {
                continue;
            }
            let text = serde_json::to_string(&x).unwrap();
            let back: f64 = parse(text.as_bytes()).unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{text}");
        }
    }

    #[test]
    fn json_content_types() {
        assert!(is_json("application/json"));
        assert!(is_json("Application/JSON; charset=utf-8"));
        assert!(is_json("application/problem+json"));
        assert!(!is_json("text/plain"));
        assert!(!is_json("application/jsonx"));
    }

    #[test]
    fn errors_name_their_code_and_field() {
        #[derive(serde::Deserialize, Debug)]
        #[allow(dead_code)]
        struct T {
            a: Vec<u32>,
        }
        let e = parse::<T>(b"{\"a\": [1, \"x\"]}").unwrap_err();
        assert_eq!(e.code(), ProblemCode::InvalidRequest);
        assert_eq!(e.problem().field.as_deref(), Some("a[1]"));
        assert_eq!(
            parse::<T>(b"{\"a\": [1,").unwrap_err().code(),
            ProblemCode::MalformedJson
        );
        assert_eq!(
            parse::<T>(b"{\"a\": []} x").unwrap_err().code(),
            ProblemCode::MalformedJson
        );
        assert_eq!(
            parse::<T>(b"").unwrap_err().code(),
            ProblemCode::MalformedJson
        );
    }
}

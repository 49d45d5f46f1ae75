//! Request extractors whose rejections are our problem bodies.
//!
//! [`Json`] reads a JSON body the way every route wants it:
//! - `415 unsupported_media_type` unless the `Content-Type` is JSON: `application/json`,
//!   or any `application/*+json` type (RFC 6839: the `+json` suffix says the content is
//!   JSON, e.g. `application/vnd.api+json`, `application/merge-patch+json`); parameters
//!   such as `charset` are ignored.
//! - `413 body_too_large` past the configured limit: from the `Content-Length` header
//!   before any byte of the body is read, or as the bytes arrive when there is none.
//! - `408 request_timeout` when the whole body has not arrived within the body-read
//!   timeout (the connection is closed).
//! - `400 malformed_json` for a syntax error, and `422 invalid_request` with the path of
//!   the offending field (e.g. `scene.obstacles[0].size`) for JSON of the wrong shape.
//!
//! Two readings follow JSON Schema rather than serde's defaults (see [`parse`]): an
//! object is never read from an array (serde would fill a struct from one by position),
//! and an integral number written as a float (`200.0`, `2e2`) is an integer.

use std::time::Duration;

use armplan_api::ProblemCode;
use axum::body::Bytes;
use axum::extract::{FromRequest, Request};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::Error;

/// A JSON body (extractor) or a JSON answer (response) with `Content-Type:
/// application/json`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Json<T>(pub T);

/// How [`Json`] reads bodies: a request extension the router sets (absent: no
/// `Content-Length` check and no deadline, only axum's `DefaultBodyLimit`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BodyPolicy {
    /// Largest body (bytes).
    pub max_bytes: usize,
    /// Longest time to receive the whole body.
    pub read_timeout: Duration,
}

/// Whether `content_type` names JSON: `application/json` or `application/*+json`
/// (RFC 6839 structured-syntax suffix), any case, parameters ignored.
pub fn is_json(content_type: &str) -> bool {
    let essence = content_type
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/")
            && essence.len() > "application/+json".len()
            && essence.ends_with("+json"))
}

/// The problem of a body over the limit; the connection is closed after it (the rest
/// of the body is not read).
fn too_large(max_bytes: Option<usize>) -> Error {
    Error::client(
        ProblemCode::BodyTooLarge,
        match max_bytes {
            Some(n) => format!("the body exceeds the service's size limit of {n} bytes"),
            None => "the body exceeds the service's size limit".to_owned(),
        },
    )
}

impl<S, T> FromRequest<S> for Json<T>
where
    S: Send + Sync,
    T: DeserializeOwned,
{
    type Rejection = Response;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let json = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(is_json);
        if !json {
            return Err(Error::client(
                ProblemCode::UnsupportedMediaType,
                "expected Content-Type: application/json (or an application/*+json type)",
            )
            .into_response());
        }
        let policy = req.extensions().get::<BodyPolicy>().copied();
        if let Some(policy) = policy {
            let declared = req
                .headers()
                .get(header::CONTENT_LENGTH)
                .and_then(|v| v.to_str().ok())
                .and_then(|v| v.trim().parse::<u64>().ok());
            if declared.is_some_and(|n| n > policy.max_bytes as u64) {
                return Err(closing(too_large(Some(policy.max_bytes))));
            }
        }
        let read = Bytes::from_request(req, state);
        let read = match policy {
            Some(p) => match tokio::time::timeout(p.read_timeout, read).await {
                Ok(r) => r,
                Err(_) => {
                    return Err(closing(Error::client(
                        ProblemCode::RequestTimeout,
                        format!(
                            "the body did not arrive within {} ms",
                            p.read_timeout.as_millis()
                        ),
                    )));
                }
            },
            None => read.await,
        };
        let bytes = read.map_err(|rejection| {
            if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
                closing(too_large(policy.map(|p| p.max_bytes)))
            } else {
                Error::client(
                    ProblemCode::MalformedJson,
                    format!("the body could not be read: {rejection}"),
                )
                .into_response()
            }
        })?;
        parse(&bytes).map(Json).map_err(IntoResponse::into_response)
    }
}

/// `error`'s answer with `Connection: close`: the body was not read to its end, so the
/// connection cannot carry another request.
fn closing(error: Error) -> Response {
    let mut response = error.into_response();
    response
        .headers_mut()
        .insert(header::CONNECTION, HeaderValue::from_static("close"));
    response
}

/// Parses a JSON body into `T`, with our error codes (see the module documentation).
///
/// Objects are read as JSON Schema reads them: a struct only from a JSON object (serde
/// alone also takes an array, field by field), and an integer field also from an
/// integral number written as a float (`200.0`, `2e2`, not `-0.0`). Linear in the body.
///
/// # Errors
/// `malformed_json` for a syntax error (or an empty body), `invalid_request` with the
/// field's path for the wrong shape.
pub fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, Error> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(strict::Strict(&mut de)).map_err(|e| {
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

/// A serde deserializer adapter that reads JSON the way JSON Schema does (see [`parse`]):
/// structs only from objects, integers also from integral floats. It wraps every nested
/// deserializer, so the rules hold at any depth (values that serde buffers first, as in
/// internally tagged enums, see the integral floats already converted).
mod strict {
    use std::fmt;

    use serde::de::{
        DeserializeSeed, Deserializer, EnumAccess, MapAccess, SeqAccess, VariantAccess, Visitor,
    };

    /// The adapter over a deserializer.
    pub(super) struct Strict<D>(pub(super) D);

    /// How a [`Wrap`] visits floats.
    #[derive(Clone, Copy, PartialEq, Eq)]
    enum Floats {
        /// As floats.
        Plain,
        /// Integral ones as integers, but `-0.0` as a float (the target may be a float,
        /// read later from a buffer: its sign must survive).
        Any,
        /// Integral ones as integers, `-0.0` as 0 (the target is an integer).
        Integer,
    }

    /// A visitor whose nested values are read through [`Strict`].
    struct Wrap<V> {
        inner: V,
        floats: Floats,
    }

    impl<V> Wrap<V> {
        fn plain(inner: V) -> Self {
            Self {
                inner,
                floats: Floats::Plain,
            }
        }
    }

    /// `v` as an integer when it is integral and exactly representable as one; `-0.0`
    /// only when `negative_zero` (it is 0, but not bit for bit).
    fn integral(v: f64, negative_zero: bool) -> Option<Result<u64, i64>> {
        const TWO_63: f64 = 9_223_372_036_854_775_808.0;
        if v.fract() != 0.0 || (v == 0.0 && v.is_sign_negative() && !negative_zero) {
            return None;
        }
        if v == 0.0 {
            return Some(Ok(0));
        }
        if (0.0..2.0 * TWO_63).contains(&v) {
            Some(Ok(v as u64))
        } else if (-TWO_63..0.0).contains(&v) {
            Some(Err(v as i64))
        } else {
            None
        }
    }

    macro_rules! forward_plain {
        ($($method:ident)*) => {$(
            fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
                self.0.$method(Wrap::plain(visitor))
            }
        )*};
    }

    macro_rules! forward_integer {
        ($($method:ident)*) => {$(
            fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
                self.0.deserialize_any(Wrap { inner: visitor, floats: Floats::Integer })
            }
        )*};
    }

    impl<'de, D: Deserializer<'de>> Deserializer<'de> for Strict<D> {
        type Error = D::Error;

        fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            self.0.deserialize_any(Wrap {
                inner: visitor,
                floats: Floats::Any,
            })
        }

        forward_integer! {
            deserialize_i8 deserialize_i16 deserialize_i32 deserialize_i64
            deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64
        }

        forward_plain! {
            deserialize_bool deserialize_i128 deserialize_u128 deserialize_f32 deserialize_f64
            deserialize_char deserialize_str deserialize_string deserialize_bytes
            deserialize_byte_buf deserialize_option deserialize_unit deserialize_seq
            deserialize_map deserialize_identifier deserialize_ignored_any
        }

        fn deserialize_unit_struct<V: Visitor<'de>>(
            self,
            name: &'static str,
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0.deserialize_unit_struct(name, Wrap::plain(visitor))
        }

        fn deserialize_newtype_struct<V: Visitor<'de>>(
            self,
            name: &'static str,
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0
                .deserialize_newtype_struct(name, Wrap::plain(visitor))
        }

        fn deserialize_tuple<V: Visitor<'de>>(
            self,
            len: usize,
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0.deserialize_tuple(len, Wrap::plain(visitor))
        }

        fn deserialize_tuple_struct<V: Visitor<'de>>(
            self,
            name: &'static str,
            len: usize,
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0
                .deserialize_tuple_struct(name, len, Wrap::plain(visitor))
        }

        /// A struct is an object: read as a map, so an array is refused.
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            _fields: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0.deserialize_map(Wrap::plain(visitor))
        }

        fn deserialize_enum<V: Visitor<'de>>(
            self,
            name: &'static str,
            variants: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0
                .deserialize_enum(name, variants, Wrap::plain(visitor))
        }

        fn is_human_readable(&self) -> bool {
            self.0.is_human_readable()
        }
    }

    macro_rules! visit_forward {
        ($($method:ident: $t:ty)*) => {$(
            fn $method<E: serde::de::Error>(self, v: $t) -> Result<V::Value, E> {
                self.inner.$method(v)
            }
        )*};
    }

    impl<'de, V: Visitor<'de>> Visitor<'de> for Wrap<V> {
        type Value = V::Value;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            self.inner.expecting(f)
        }

        visit_forward! {
            visit_bool: bool visit_i8: i8 visit_i16: i16 visit_i32: i32 visit_i64: i64
            visit_i128: i128 visit_u8: u8 visit_u16: u16 visit_u32: u32 visit_u64: u64
            visit_u128: u128 visit_f32: f32 visit_char: char visit_str: &str
            visit_borrowed_str: &'de str visit_string: String visit_bytes: &[u8]
            visit_borrowed_bytes: &'de [u8] visit_byte_buf: Vec<u8>
        }

        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<V::Value, E> {
            let as_integer = match self.floats {
                Floats::Plain => None,
                Floats::Any => integral(v, false),
                Floats::Integer => integral(v, true),
            };
            match as_integer {
                Some(Ok(u)) => self.inner.visit_u64(u),
                Some(Err(i)) => self.inner.visit_i64(i),
                None => self.inner.visit_f64(v),
            }
        }

        fn visit_none<E: serde::de::Error>(self) -> Result<V::Value, E> {
            self.inner.visit_none()
        }

        fn visit_unit<E: serde::de::Error>(self) -> Result<V::Value, E> {
            self.inner.visit_unit()
        }

        fn visit_some<D2: Deserializer<'de>>(self, d: D2) -> Result<V::Value, D2::Error> {
            self.inner.visit_some(Strict(d))
        }

        fn visit_newtype_struct<D2: Deserializer<'de>>(self, d: D2) -> Result<V::Value, D2::Error> {
            self.inner.visit_newtype_struct(Strict(d))
        }

        /// An internally tagged enum (an obstacle: `{"type": "box", ...}`) is an object:
        /// serde also takes a sequence with the tag first (`["box", ...]`), refused here.
        /// Only values read through `deserialize_any` (what such an enum asks for) pay the
        /// check of the visitor's description.
        fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
            if self.floats == Floats::Any && describes_tagged_enum(&self.inner) {
                return Err(serde::de::Error::invalid_type(
                    serde::de::Unexpected::Seq,
                    &self.inner,
                ));
            }
            self.inner.visit_seq(Access(seq))
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
            self.inner.visit_map(Access(map))
        }

        fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
            self.inner.visit_enum(Access(data))
        }
    }

    /// Whether `visitor` expects an internally tagged enum (serde's derive describes
    /// its visitor so: "internally tagged enum Obstacle").
    fn describes_tagged_enum<'de, V: Visitor<'de>>(visitor: &V) -> bool {
        struct Expecting<'a, V>(&'a V);
        impl<'de, V: Visitor<'de>> fmt::Display for Expecting<'_, V> {
            fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
                self.0.expecting(f)
            }
        }
        Expecting(visitor)
            .to_string()
            .starts_with("internally tagged enum")
    }

    /// A seed whose deserializer is wrapped in [`Strict`].
    struct Seed<T>(T);

    impl<'de, T: DeserializeSeed<'de>> DeserializeSeed<'de> for Seed<T> {
        type Value = T::Value;

        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<T::Value, D::Error> {
            self.0.deserialize(Strict(d))
        }
    }

    /// Sequence, map, enum and variant access whose values are read through [`Strict`].
    struct Access<A>(A);

    impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for Access<A> {
        type Error = A::Error;

        fn next_element_seed<T: DeserializeSeed<'de>>(
            &mut self,
            seed: T,
        ) -> Result<Option<T::Value>, A::Error> {
            self.0.next_element_seed(Seed(seed))
        }

        fn size_hint(&self) -> Option<usize> {
            self.0.size_hint()
        }
    }

    impl<'de, A: MapAccess<'de>> MapAccess<'de> for Access<A> {
        type Error = A::Error;

        fn next_key_seed<K: DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, A::Error> {
            self.0.next_key_seed(Seed(seed))
        }

        fn next_value_seed<T: DeserializeSeed<'de>>(
            &mut self,
            seed: T,
        ) -> Result<T::Value, A::Error> {
            self.0.next_value_seed(Seed(seed))
        }

        fn size_hint(&self) -> Option<usize> {
            self.0.size_hint()
        }
    }

    impl<'de, A: EnumAccess<'de>> EnumAccess<'de> for Access<A> {
        type Error = A::Error;
        type Variant = Access<A::Variant>;

        fn variant_seed<T: DeserializeSeed<'de>>(
            self,
            seed: T,
        ) -> Result<(T::Value, Self::Variant), A::Error> {
            self.0
                .variant_seed(Seed(seed))
                .map(|(value, variant)| (value, Access(variant)))
        }
    }

    impl<'de, A: VariantAccess<'de>> VariantAccess<'de> for Access<A> {
        type Error = A::Error;

        fn unit_variant(self) -> Result<(), A::Error> {
            self.0.unit_variant()
        }

        fn newtype_variant_seed<T: DeserializeSeed<'de>>(
            self,
            seed: T,
        ) -> Result<T::Value, A::Error> {
            self.0.newtype_variant_seed(Seed(seed))
        }

        fn tuple_variant<V: Visitor<'de>>(
            self,
            len: usize,
            visitor: V,
        ) -> Result<V::Value, A::Error> {
            self.0.tuple_variant(len, Wrap::plain(visitor))
        }

        fn struct_variant<V: Visitor<'de>>(
            self,
            fields: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, A::Error> {
            self.0.struct_variant(fields, Wrap::plain(visitor))
        }
    }

    #[cfg(test)]
    mod tests {
        use super::integral;

        #[test]
        fn integral_floats_are_exact_integers() {
            assert_eq!(integral(200.0, false), Some(Ok(200)));
            assert_eq!(integral(0.0, false), Some(Ok(0)));
            assert_eq!(integral(-3.0, false), Some(Err(-3)));
            assert_eq!(integral(-0.0, false), None);
            assert_eq!(integral(-0.0, true), Some(Ok(0)));
            assert_eq!(integral(0.5, true), None);
            assert_eq!(integral(1.8446744073709552e19, true), None);
            assert_eq!(
                integral(u64::MAX as f64 - 2048.0, true),
                Some(Ok(18_446_744_073_709_549_568))
            );
            assert_eq!(integral(i64::MIN as f64, true), Some(Err(i64::MIN)));
            assert_eq!(integral(f64::NAN, true), None);
            assert_eq!(integral(f64::INFINITY, true), None);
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

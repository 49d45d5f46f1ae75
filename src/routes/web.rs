//! The web viewer: `GET /` and its assets, embedded from `web/dist` at compile time.
//!
//! The built bundle is committed (so `cargo build` needs no Node); `web/dist/embed.rs`,
//! written by the bundle's build, lists its files with a strong ETag each. `index.html` is
//! `no-cache` (it names the current assets, so a browser revalidates it every time and
//! gets `304` while it is unchanged); files under `assets/` carry a content hash in their
//! names and are `immutable` for a year. `index.html` also carries a Content-Security-Policy
//! that allows this origin only, so the page cannot come to depend on a CDN unnoticed.

use armplan_api::ProblemCode;
use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use crate::error::Error;

/// The viewer's routes: `(method, path pattern)`.
pub const ROUTES: &[(&str, &str)] = &[("GET", "/"), ("GET", "/assets/{file}")];

/// `(path under web/dist, ETag, bytes)` of every built file.
static FILES: &[(&str, &str, &[u8])] = include!("../../web/dist/embed.rs");

const INDEX: &str = "index.html";
const IMMUTABLE: &str = "public, max-age=31536000, immutable";
const NO_CACHE: &str = "no-cache";
const CSP: &str = "default-src 'self'; img-src 'self' data:; style-src 'self'; \
                   script-src 'self'; connect-src 'self'; object-src 'none'; base-uri 'none'; \
                   frame-ancestors 'none'";

/// The viewer's router, to be merged into the service's (state-independent).
pub fn router<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route("/", get(index))
        .route("/assets/{file}", get(asset))
}

/// The paths of the embedded assets, `/assets/...` (for tests that fetch each one).
pub fn asset_paths() -> impl Iterator<Item = String> {
    FILES
        .iter()
        .filter(|(path, _, _)| *path != INDEX)
        .map(|(path, _, _)| format!("/{path}"))
}

async fn index(headers: HeaderMap) -> Response {
    match find(INDEX) {
        Some(file) => serve(file, &headers),
        None => Error::internal("the viewer bundle has no index.html").into_response(),
    }
}

async fn asset(Path(file): Path<String>, headers: HeaderMap) -> Response {
    match find(&format!("assets/{file}")) {
        Some(f) => serve(f, &headers),
        None => {
            Error::client(ProblemCode::NotFound, format!("no asset /assets/{file}")).into_response()
        }
    }
}

fn find(path: &str) -> Option<&'static (&'static str, &'static str, &'static [u8])> {
    FILES.iter().find(|(p, _, _)| *p == path)
}

fn serve(file: &'static (&'static str, &'static str, &'static [u8]), req: &HeaderMap) -> Response {
    let (path, etag, bytes) = *file;
    let cache = if path.starts_with("assets/") {
        IMMUTABLE
    } else {
        NO_CACHE
    };
    let mut headers = HeaderMap::new();
    headers.insert(header::ETAG, HeaderValue::from_static(etag));
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static(cache));
    if matches(req.get(header::IF_NONE_MATCH), etag) {
        return (StatusCode::NOT_MODIFIED, headers).into_response();
    }
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(content_type(path)),
    );
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    if path == INDEX {
        headers.insert(
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CSP),
        );
    }
    (StatusCode::OK, headers, bytes).into_response()
}

/// Whether `If-None-Match` names `etag` (weak comparison, as RFC 9110 asks for it).
fn matches(if_none_match: Option<&HeaderValue>, etag: &str) -> bool {
    let Some(v) = if_none_match.and_then(|v| v.to_str().ok()) else {
        return false;
    };
    v.split(',')
        .map(str::trim)
        .any(|tag| tag == "*" || tag.strip_prefix("W/").unwrap_or(tag) == etag)
}

fn content_type(path: &str) -> &'static str {
    match path.rsplit_once('.').map(|(_, ext)| ext) {
        Some("html") => "text/html; charset=utf-8",
        Some("js" | "mjs") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("json" | "map") => "application/json",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("ico") => "image/x-icon",
        Some("woff2") => "font/woff2",
        Some("wasm") => "application/wasm",
        Some("txt") => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::body::{Body, to_bytes};
    use axum::http::Request;
    use tower::ServiceExt;

    async fn get(path: &str, if_none_match: Option<&str>) -> Response {
        let mut req = Request::get(path);
        if let Some(tag) = if_none_match {
            req = req.header(header::IF_NONE_MATCH, tag);
        }
        router::<()>()
            .oneshot(req.body(Body::empty()).unwrap())
            .await
            .unwrap()
    }

    fn header(r: &Response, name: header::HeaderName) -> &str {
        r.headers().get(name).unwrap().to_str().unwrap()
    }

    #[tokio::test]
    async fn index_is_html_revalidated_every_time_and_names_every_asset() {
        let r = get("/", None).await;
        assert_eq!(r.status(), StatusCode::OK);
        assert_eq!(header(&r, header::CONTENT_TYPE), "text/html; charset=utf-8");
        assert_eq!(header(&r, header::CACHE_CONTROL), "no-cache");
        assert!(header(&r, header::CONTENT_SECURITY_POLICY).starts_with("default-src 'self'"));
        let body = to_bytes(r.into_body(), usize::MAX).await.unwrap();
        let html = std::str::from_utf8(&body).unwrap();
        assert!(html.contains("armplan viewer"));
        let assets: Vec<String> = asset_paths().collect();
        assert!(assets.iter().any(|a| a.ends_with(".js")), "{assets:?}");
        for a in &assets {
            assert!(html.contains(a.as_str()), "index.html does not name {a}");
        }
        // No address outside this origin: the page works offline.
        assert!(!html.contains("http://") && !html.contains("https://"));
    }

    #[tokio::test]
    async fn assets_have_their_type_and_are_immutable() {
        for path in asset_paths() {
            let r = get(&path, None).await;
            assert_eq!(r.status(), StatusCode::OK, "{path}");
            let want = if path.ends_with(".js") {
                "text/javascript; charset=utf-8"
            } else if path.ends_with(".css") {
                "text/css; charset=utf-8"
            } else {
                continue;
            };
            assert_eq!(header(&r, header::CONTENT_TYPE), want, "{path}");
            assert_eq!(header(&r, header::CACHE_CONTROL), IMMUTABLE, "{path}");
            assert_eq!(header(&r, header::X_CONTENT_TYPE_OPTIONS), "nosniff");
            let len = to_bytes(r.into_body(), usize::MAX).await.unwrap().len();
            assert_eq!(len, find(&path[1..]).unwrap().2.len());
        }
    }

    #[tokio::test]
    async fn a_matching_etag_answers_304_without_a_body() {
        let r = get("/", None).await;
        let etag = header(&r, header::ETAG).to_owned();
        assert!(etag.starts_with('"') && etag.ends_with('"'));
        for tag in [
            etag.clone(),
            format!("W/{etag}"),
            format!("\"x\", {etag}"),
            "*".into(),
        ] {
            let r = get("/", Some(&tag)).await;
            assert_eq!(r.status(), StatusCode::NOT_MODIFIED, "{tag}");
            assert_eq!(header(&r, header::ETAG), etag);
            assert!(
                to_bytes(r.into_body(), usize::MAX)
                    .await
                    .unwrap()
                    .is_empty()
            );
        }
        assert_eq!(get("/", Some("\"other\"")).await.status(), StatusCode::OK);
    }

    #[tokio::test]
    async fn an_unknown_asset_is_a_not_found_problem() {
        let r = get("/assets/nope.js", None).await;
        assert_eq!(r.status(), StatusCode::NOT_FOUND);
        assert_eq!(
            header(&r, header::CONTENT_TYPE),
            armplan_api::PROBLEM_CONTENT_TYPE
        );
        let body = to_bytes(r.into_body(), usize::MAX).await.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(v["code"], "not_found");
    }

    #[test]
    fn content_types_by_extension() {
        assert_eq!(content_type("a/b.mjs"), "text/javascript; charset=utf-8");
        assert_eq!(content_type("x.woff2"), "font/woff2");
        assert_eq!(content_type("noext"), "application/octet-stream");
    }
}

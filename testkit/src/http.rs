//! A minimal HTTP/1.1 client over tokio for tests and tools that talk to a real server:
//! [`Conn`] keeps one connection alive across requests (reconnecting once when the
//! server closed it); [`request`] sends one request on a fresh connection
//! (`Connection: close`). Bodies by `Content-Length` or chunked; no TLS, no redirects.

use std::io;
use std::net::SocketAddr;

use serde_json::Value;
use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::TcpStream;

/// One answer: status, headers (names lower-cased, in order) and body bytes.
#[derive(Clone, Debug)]
pub struct Answer {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Answer {
    /// The first header called `name` (lower case).
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// `Retry-After` as whole seconds, when present and a number.
    pub fn retry_after(&self) -> Option<u64> {
        self.header("retry-after")?.trim().parse().ok()
    }

    /// The body as JSON (`Null` when it is not JSON).
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or(Value::Null)
    }

    /// The body as text (lossy).
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// A keep-alive connection to one server.
pub struct Conn {
    addr: SocketAddr,
    stream: Option<BufReader<TcpStream>>,
}

impl Conn {
    /// A client of `addr` (connects on the first request).
    pub fn new(addr: SocketAddr) -> Self {
        Self { addr, stream: None }
    }

    /// Sends a request with a JSON body (or none) and reads the answer; a connection the
    /// server had closed is retried once on a new one.
    ///
    /// # Errors
    /// I/O errors of the second attempt, or a malformed answer.
    pub async fn request(
        &mut self,
        method: &str,
        path: &str,
        body: Option<&Value>,
    ) -> io::Result<Answer> {
        let body = body.map(|b| b.to_string()).unwrap_or_default();
        match self.try_request(method, path, &body, false).await {
            Ok(a) => Ok(a),
            Err(_) => {
                self.stream = None;
                self.try_request(method, path, &body, false).await
            }
        }
    }

    async fn try_request(
        &mut self,
        method: &str,
        path: &str,
        body: &str,
        close: bool,
    ) -> io::Result<Answer> {
        if self.stream.is_none() {
            let s = TcpStream::connect(self.addr).await?;
            s.set_nodelay(true)?;
            self.stream = Some(BufReader::new(s));
        }
        let s = self.stream.as_mut().expect("connected");
        let head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\n{}\r\n",
            self.addr,
            body.len(),
            if close { "Connection: close\r\n" } else { "" }
        );
        s.get_mut().write_all(head.as_bytes()).await?;
        s.get_mut().write_all(body.as_bytes()).await?;
        let answer = read_answer(s, method == "HEAD").await;
        let keep = answer.as_ref().is_ok_and(|a| {
            !close
                && !a
                    .header("connection")
                    .is_some_and(|v| v.eq_ignore_ascii_case("close"))
        });
        if !keep {
            self.stream = None;
        }
        answer
    }
}

/// One request on a fresh connection (`Connection: close`).
///
/// # Errors
/// I/O errors, or a malformed answer.
pub async fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    body: Option<&Value>,
) -> io::Result<Answer> {
    let body = body.map(|b| b.to_string()).unwrap_or_default();
    Conn::new(addr).try_request(method, path, &body, true).await
}

async fn read_answer(s: &mut BufReader<TcpStream>, head_only: bool) -> io::Result<Answer> {
    let mut line = String::new();
    if s.read_line(&mut line).await? == 0 {
        return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "closed"));
    }
    let status: u16 = line
        .split(' ')
        .nth(1)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| io::Error::other(format!("bad status line {line:?}")))?;
    let mut headers = Vec::new();
    loop {
        line.clear();
        if s.read_line(&mut line).await? == 0 {
            return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "in headers"));
        }
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        let (k, v) = l.split_once(':').unwrap_or((l, ""));
        headers.push((k.trim().to_ascii_lowercase(), v.trim().to_owned()));
    }
    let get = |name: &str| {
        headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.clone())
    };
    let mut body = Vec::new();
    let no_body = head_only || status == 204 || status == 304 || (100..200).contains(&status);
    if no_body {
    } else if get("transfer-encoding").is_some_and(|v| v.eq_ignore_ascii_case("chunked")) {
        loop {
            line.clear();
            s.read_line(&mut line).await?;
            let size = line.trim().split(';').next().unwrap_or("");
            let n = usize::from_str_radix(size, 16)
                .map_err(|_| io::Error::other(format!("bad chunk size {line:?}")))?;
            let mut chunk = vec![0; n + 2];
            s.read_exact(&mut chunk).await?;
            if n == 0 {
                break;
            }
            body.extend_from_slice(&chunk[..n]);
        }
    } else if let Some(n) = get("content-length") {
        let n: usize = n
            .parse()
            .map_err(|_| io::Error::other(format!("bad content-length {n:?}")))?;
        body.resize(n, 0);
        s.read_exact(&mut body).await?;
    } else {
        s.read_to_end(&mut body).await?;
    }
    Ok(Answer {
        status,
        headers,
        body,
    })
}

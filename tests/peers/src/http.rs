//! One raw HTTP/1.1 request over loopback TCP, for tests of the console's routes: no client
//! library, so that what is sent (headers, a wrong content type, no token) is exactly what the
//! test wrote.

use tokio::io::{AsyncReadExt, AsyncWriteExt};

/// Send `method path` with `headers` (each `Name: value`) and `body` to `url`
/// (`http://host:port`); the status code and the whole response.
pub async fn request(
    url: &str,
    method: &str,
    path: &str,
    headers: &[&str],
    body: &str,
) -> (u16, String) {
    let addr = url.trim_start_matches("http://").trim_end_matches('/');
    let mut stream = tokio::net::TcpStream::connect(addr)
        .await
        .unwrap_or_else(|e| panic!("connecting to {addr}: {e}"));
    let mut head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    for h in headers {
        head.push_str(h);
        head.push_str("\r\n");
    }
    stream
        .write_all(format!("{head}\r\n{body}").as_bytes())
        .await
        .unwrap_or_else(|e| panic!("writing to {addr}: {e}"));
    let mut text = String::new();
    stream
        .read_to_string(&mut text)
        .await
        .unwrap_or_else(|e| panic!("reading from {addr}: {e}"));
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, text)
}

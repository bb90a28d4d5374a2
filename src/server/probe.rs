//! `powderbed health`: asks a running service for `GET /health`, at the address its settings
//! (the same file, environment and flags as `serve`) say it listens on, for a container's
//! `HEALTHCHECK` or a supervisor. One HTTP/1.1 request over a plain TCP connection: no
//! HTTP client, no curl in the image.

use std::io::{Read, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// Longest the whole probe (connect, request, answer) may take.
pub const HEALTH_TIMEOUT: Duration = Duration::from_secs(3);
/// Longest answer read (`{"status":"ok"}` and its headers are far shorter).
const MAX_ANSWER_BYTES: u64 = 64 * 1024;

/// The address to probe for a service bound to `bind`: a wildcard address is reached on
/// the loopback of its family (0.0.0.0 -> 127.0.0.1, [::] -> [::1]).
pub fn probe_addr(bind: SocketAddr) -> SocketAddr {
    let ip = match bind.ip() {
        IpAddr::V4(v4) if v4.is_unspecified() => IpAddr::V4(Ipv4Addr::LOCALHOST),
        IpAddr::V6(v6) if v6.is_unspecified() => IpAddr::V6(Ipv6Addr::LOCALHOST),
        ip => ip,
    };
    SocketAddr::new(ip, bind.port())
}

/// `GET /health` on `addr` within `timeout`: `Ok` on a 200 whose body is
/// `{"status":"ok"}`, else why not.
pub fn check_health(addr: SocketAddr, timeout: Duration) -> Result<(), String> {
    if addr.port() == 0 {
        return Err(format!("{addr}: port 0 names no listening service (set bind)"));
    }
    let deadline = Instant::now() + timeout;
    let left = || deadline.saturating_duration_since(Instant::now()).max(Duration::from_millis(1));
    let mut conn = TcpStream::connect_timeout(&addr, timeout)
        .map_err(|e| format!("cannot connect to {addr}: {e}"))?;
    let io = |e: std::io::Error| format!("{addr}: {e}");
    conn.set_write_timeout(Some(left())).map_err(io)?;
    let request = format!(
        "GET /health HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nUser-Agent: powderbed-health\r\n\r\n"
    );
    conn.write_all(request.as_bytes()).map_err(io)?;
    let mut answer = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        conn.set_read_timeout(Some(left())).map_err(io)?;
        match conn.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => answer.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(format!("{addr}: no whole answer within {timeout:?}: {e}")),
        }
        if answer.len() as u64 > MAX_ANSWER_BYTES {
            return Err(format!("{addr}: answer longer than {MAX_ANSWER_BYTES} bytes"));
        }
    }
    judge(&answer).map_err(|why| format!("{addr}: {why}"))
}

/// Whether a raw HTTP answer is a 200 with `{"status":"ok"}`.
fn judge(answer: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(answer);
    let Some((head, body)) = text.split_once("\r\n\r\n") else {
        return Err("the answer is not HTTP".into());
    };
    let status_line = head.lines().next().unwrap_or_default();
    let code = status_line.split_whitespace().nth(1).unwrap_or_default();
    if code != "200" {
        return Err(format!("answered `{status_line}`"));
    }
    let doc: serde_json::Value = serde_json::from_str(body.trim())
        .map_err(|e| format!("the body is not the health document: {e}"))?;
    if doc["status"] != "ok" {
        return Err(format!("the body says {doc}, not {{\"status\":\"ok\"}}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wildcards_are_probed_on_their_loopback() {
        let p = |s: &str| probe_addr(s.parse().unwrap()).to_string();
        assert_eq!(p("0.0.0.0:8080"), "127.0.0.1:8080");
        assert_eq!(p("[::]:9000"), "[::1]:9000");
        assert_eq!(p("10.1.2.3:81"), "10.1.2.3:81");
    }

    #[test]
    fn only_a_200_with_status_ok_is_healthy() {
        let ok = b"HTTP/1.1 200 OK\r\ncontent-length: 15\r\n\r\n{\"status\":\"ok\"}";
        assert_eq!(judge(ok), Ok(()));
        let e = judge(b"HTTP/1.1 503 Service Unavailable\r\n\r\n{}").unwrap_err();
        assert!(e.contains("503"), "{e}");
        assert!(judge(b"HTTP/1.1 200 OK\r\n\r\n{\"status\":\"no\"}").is_err());
        assert!(judge(b"HTTP/1.1 200 OK\r\n\r\n<html>").is_err());
        assert!(judge(b"garbage").is_err());
        assert!(check_health("127.0.0.1:0".parse().unwrap(), HEALTH_TIMEOUT).is_err());
    }
}

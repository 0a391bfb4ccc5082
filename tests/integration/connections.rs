//! Connections a slow or greedy client holds: request heads sent half-way are closed at the header
//! timeout, and connections past the per-address cap are refused until some close.

use super::server::{Server, config};
use std::time::{Duration, Instant};

/// Reads `stream` until the server closes it (or resets it), at most `limit`; returns what it sent
/// and when it closed, or `None` when it was still open at `limit`.
async fn read_until_closed(stream: &mut tokio::net::TcpStream, limit: Duration) -> Option<(String, Duration)> {
    use tokio::io::AsyncReadExt;
    let started = Instant::now();
    let mut received = Vec::new();
    let mut buf = [0u8; 1024];
    loop {
        let left = limit.checked_sub(started.elapsed())?;
        match tokio::time::timeout(left, stream.read(&mut buf)).await {
            Err(_) => return None,
            Ok(Ok(0)) | Ok(Err(_)) => {
                return Some((String::from_utf8_lossy(&received).into_owned(), started.elapsed()));
            }
            Ok(Ok(n)) => received.extend_from_slice(&buf[..n]),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn half_sent_request_heads_are_closed_when_the_header_timeout_runs_out() {
    use tokio::io::AsyncWriteExt;
    let db = super::server::Database::new();
    let mut c = config(&db.url());
    c.header_timeout_seconds = 1.0;
    let server = Server::start_with(c).await;
    let addr = server.base.trim_start_matches("http://").to_string();
    // Slow clients: half a request head each, and one that sends nothing at all.
    let mut slow = Vec::new();
    for _ in 0..8 {
        let mut s = tokio::net::TcpStream::connect(&addr).await.unwrap();
        s.write_all(b"GET / HTTP/1.1\r\nHost: x\r\n").await.unwrap();
        slow.push(s);
    }
    slow.push(tokio::net::TcpStream::connect(&addr).await.unwrap());
    let started = Instant::now();
    for (k, s) in slow.iter_mut().enumerate() {
        let left = Duration::from_secs(4).saturating_sub(started.elapsed());
        let closed = read_until_closed(s, left).await;
        assert!(closed.is_some(), "slow connection {k} still open after 4 s with a 1 s header timeout");
        assert!(!closed.unwrap().0.contains(" 200 "), "a half-sent request is not answered as if whole");
    }
    let elapsed = started.elapsed();
    assert!(elapsed >= Duration::from_millis(800), "closed after {elapsed:?}: before the timeout ran out");
    // A client that sends its request head in time is served as usual.
    let r = server.get("/livez").await;
    assert_eq!(r.status().as_u16(), 200);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connections_past_the_per_address_cap_are_refused_and_the_cap_frees_up() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let db = super::server::Database::new();
    let mut c = config(&db.url());
    c.max_connections_per_address = 4;
    c.header_timeout_seconds = 10.0;
    let server = Server::start_with(c).await;
    let addr = server.base.trim_start_matches("http://").to_string();
    let mut held = Vec::new();
    for _ in 0..4 {
        held.push(tokio::net::TcpStream::connect(&addr).await.unwrap());
    }
    // Let the server accept them before the fifth arrives.
    tokio::time::sleep(Duration::from_millis(200)).await;
    for _ in 0..3 {
        let mut extra = tokio::net::TcpStream::connect(&addr).await.unwrap();
        let (text, _) =
            read_until_closed(&mut extra, Duration::from_secs(2)).await.expect("a fifth connection is closed at once");
        assert!(text.is_empty() || text.starts_with("HTTP/1.1 429"), "{text}");
        assert!(text.is_empty() || text.contains("connections open"), "{text}");
    }
    // One held connection closes: its place is given back to the address.
    drop(held.pop());
    let deadline = Instant::now() + Duration::from_secs(3);
    loop {
        let mut s = tokio::net::TcpStream::connect(&addr).await.unwrap();
        s.write_all(b"GET /livez HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").await.unwrap();
        let mut text = String::new();
        let _ = tokio::time::timeout(Duration::from_secs(2), s.read_to_string(&mut text)).await;
        if text.starts_with("HTTP/1.1 200") {
            break;
        }
        assert!(Instant::now() < deadline, "the freed place was not given back: {text}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    drop(held);
    server.stop().await;
}

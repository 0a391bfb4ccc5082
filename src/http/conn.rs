//! The accept loop: every connection is served by hyper's HTTP/1 server with a header-read timeout
//! (a client that sends nothing, or half a request head, is closed when it runs out), and the open
//! connections are capped in all and per client address (a connection past a cap is answered 503 or
//! 429 at once and closed).

use axum::Router;
use axum::body::Body;
use axum::extract::ConnectInfo;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tower::Service;

/// What one client may hold open, and for how long it may take to send a request head.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConnectionLimits {
    /// Time from the connection (or the end of the previous response) to a complete request head.
    pub header_read_timeout: Duration,
    /// Open connections in all.
    pub max_connections: usize,
    /// Open connections from one client address.
    pub max_connections_per_address: usize,
}

impl ConnectionLimits {
    /// The header-read timeout and the connection caps `config` asks for.
    pub fn of(config: &crate::config::ServeConfig) -> Self {
        ConnectionLimits {
            header_read_timeout: Duration::try_from_secs_f64(config.header_timeout_seconds)
                .unwrap_or(Duration::from_secs(10)),
            max_connections: config.max_connections as usize,
            max_connections_per_address: config.max_connections_per_address as usize,
        }
    }
}

#[derive(Debug, Default)]
struct Counts {
    total: usize,
    by_address: HashMap<IpAddr, usize>,
}

/// One open connection's place in the counts, given back when it closes.
struct Slot {
    counts: Arc<Mutex<Counts>>,
    ip: IpAddr,
}

impl Drop for Slot {
    fn drop(&mut self) {
        let mut c = self.counts.lock().unwrap_or_else(|e| e.into_inner());
        c.total = c.total.saturating_sub(1);
        if let Some(n) = c.by_address.get_mut(&self.ip) {
            *n -= 1;
            if *n == 0 {
                c.by_address.remove(&self.ip);
            }
        }
    }
}

/// Why a connection is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Refusal {
    Total(usize),
    Address(usize),
}

fn admit(counts: &Arc<Mutex<Counts>>, ip: IpAddr, limits: &ConnectionLimits) -> Result<Slot, Refusal> {
    let mut c = counts.lock().unwrap_or_else(|e| e.into_inner());
    if c.total >= limits.max_connections {
        return Err(Refusal::Total(limits.max_connections));
    }
    if c.by_address.get(&ip).is_some_and(|&n| n >= limits.max_connections_per_address) {
        return Err(Refusal::Address(limits.max_connections_per_address));
    }
    *c.by_address.entry(ip).or_insert(0) += 1;
    c.total += 1;
    Ok(Slot { counts: counts.clone(), ip })
}

/// Answers a refused connection without reading from it (best effort: a full socket buffer drops
/// the answer) and closes it.
fn refuse(stream: TcpStream, refusal: Refusal) {
    let (status, detail) = match refusal {
        Refusal::Total(n) => ("503 Service Unavailable", format!("the server has its {n} connections open")),
        Refusal::Address(n) => ("429 Too Many Requests", format!("your address has its {n} connections open")),
    };
    let code = &status[..3];
    let body = format!(
        "{{\"type\":\"about:blank\",\"title\":\"{}\",\"status\":{code},\"detail\":\"{detail}\"}}",
        &status[4..]
    );
    let head = format!(
        "HTTP/1.1 {status}\r\ncontent-type: application/problem+json\r\ncontent-length: {}\r\nretry-after: 1\r\nconnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.try_write(format!("{head}{body}").as_bytes());
    tracing::debug!(?refusal, "connection refused");
}

/// Serves `router` on `listener` until `shutdown` completes; then stops accepting, lets every open
/// connection finish its request in flight and returns when all are closed.
pub(crate) async fn serve(
    listener: TcpListener,
    router: Router,
    limits: ConnectionLimits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let counts = Arc::new(Mutex::new(Counts::default()));
    // Dropping `signal_tx` tells every connection to shut down gracefully; each holds a `close_rx`,
    // so that `close_tx.closed()` completes once they all have.
    let (signal_tx, signal_rx) = watch::channel(());
    let (close_tx, close_rx) = watch::channel(());
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        let (stream, addr) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(a) => a,
                Err(e) => {
                    use std::io::ErrorKind::{ConnectionAborted, ConnectionRefused, ConnectionReset};
                    if !matches!(e.kind(), ConnectionAborted | ConnectionRefused | ConnectionReset) {
                        // Out of file descriptors, say: wait for some to close.
                        tracing::error!(error = %e, "accepting a connection failed");
                        tokio::time::sleep(Duration::from_secs(1)).await;
                    }
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        let slot = match admit(&counts, addr.ip(), &limits) {
            Ok(slot) => slot,
            Err(refusal) => {
                refuse(stream, refusal);
                continue;
            }
        };
        let _ = stream.set_nodelay(true);
        let router = router.clone();
        let service = hyper::service::service_fn(move |mut request: hyper::Request<Incoming>| {
            request.extensions_mut().insert(ConnectInfo(addr));
            let mut router = router.clone();
            async move { router.call(request.map(Body::new)).await }
        });
        let mut signal = signal_rx.clone();
        let close = close_rx.clone();
        tokio::spawn(async move {
            let _slot = slot;
            let _close = close;
            let mut builder = hyper::server::conn::http1::Builder::new();
            builder.timer(TokioTimer::new()).header_read_timeout(limits.header_read_timeout);
            let connection = builder.serve_connection(TokioIo::new(stream), service).with_upgrades();
            let mut connection = std::pin::pin!(connection);
            tokio::select! {
                result = connection.as_mut() => {
                    if let Err(e) = result {
                        tracing::debug!(error = %e, "connection closed");
                    }
                    return;
                }
                _ = signal.changed() => {}
            }
            connection.as_mut().graceful_shutdown();
            let _ = connection.await;
        });
    }
    drop(listener);
    drop(signal_rx);
    drop(signal_tx);
    drop(close_rx);
    close_tx.closed().await;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connections_are_counted_in_all_and_per_address_and_given_back() {
        let limits = ConnectionLimits {
            header_read_timeout: Duration::from_secs(1),
            max_connections: 3,
            max_connections_per_address: 2,
        };
        let counts = Arc::new(Mutex::new(Counts::default()));
        let (a, b) = (IpAddr::from([10, 0, 0, 1]), IpAddr::from([10, 0, 0, 2]));
        let a1 = admit(&counts, a, &limits).unwrap();
        let _a2 = admit(&counts, a, &limits).unwrap();
        assert_eq!(admit(&counts, a, &limits).err(), Some(Refusal::Address(2)));
        let _b1 = admit(&counts, b, &limits).unwrap();
        assert_eq!(admit(&counts, b, &limits).err(), Some(Refusal::Total(3)));
        drop(a1);
        let _a3 = admit(&counts, a, &limits).unwrap();
        assert_eq!(counts.lock().unwrap().total, 3);
    }
}

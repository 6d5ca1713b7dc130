//! The vision protocol over TCP on 127.0.0.1, against the real `twin serve` binary serving
//! the example frames of assets/ (`--frames`): good requests against the frames' drawn
//! truth, bad checksums, the client's resends through a fault-injecting proxy, RESEND byte
//! for byte, malformed, oversized, binary and half-written lines, silent and vanishing
//! clients, 50 concurrent clients of 100 requests each, SIGTERM and SIGINT; and two
//! consumers written elsewhere: OpenBSD `nc` and python3's socket module.

use crate::util::serve::{
    Conn, Served, assert_parts_match_truth, example_frames, framed, truth, well_framed,
};
use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use twin::cell::client::{Client, TcpTransport};
use twin::cell::protocol::{ErrorCode, PartInfo, Reply};

/// The short limits the tests run the service with.
const IDLE_MS: u64 = 1000;
const DEADLINE_MS: u64 = 800;

/// A service over one zone-1 frame and the zone-2 frame, so that every good reply of a
/// zone is the same bytes.
fn start(name: &str) -> Served {
    let dir = example_frames(name, &["zone1_nominal.png", "zone2_blocks.png"]);
    Served::start(
        name,
        &[
            "--frames",
            dir.to_str().unwrap(),
            "--idle-timeout-ms",
            &IDLE_MS.to_string(),
            "--line-deadline-ms",
            &DEADLINE_MS.to_string(),
        ],
    )
}

fn parts(reply: &[u8]) -> Vec<PartInfo> {
    match Reply::parse(reply) {
        Ok(Reply::Inf { parts, .. }) => parts,
        other => panic!("{other:?}: {:?}", String::from_utf8_lossy(reply)),
    }
}

fn code(reply: &[u8]) -> (Option<u8>, ErrorCode) {
    assert!(well_framed(reply), "{:?}", String::from_utf8_lossy(reply));
    match Reply::parse(reply) {
        Ok(Reply::Err { zone, code, .. }) => (zone, code),
        other => panic!("{other:?}: {:?}", String::from_utf8_lossy(reply)),
    }
}

/// The good replies of the service: zone 1 and zone 2, checked against the drawn truth.
struct Good {
    zone1: Vec<u8>,
    zone2: Vec<u8>,
}

fn good_requests(s: &Served) -> Good {
    let zone1 = s.ask(b"$SENDINF#1*4F\r\n");
    assert!(well_framed(&zone1));
    assert_parts_match_truth(&parts(&zone1), &truth("zone1_nominal"), 0.0, "zone 1");
    let zone2 = s.ask(b"$SENDINF#2*4C\n");
    assert!(well_framed(&zone2));
    assert_parts_match_truth(&parts(&zone2), &truth("zone2_blocks"), 0.0, "zone 2");
    // Several requests on one connection, one reply each, in order.
    let mut c = s.connect();
    for _ in 0..3 {
        assert_eq!(c.ask(b"$SENDINF#2*4C\r\n"), zone2);
        assert_eq!(c.ask(b"$SENDINF#1*4F\r\n"), zone1);
    }
    Good { zone1, zone2 }
}

fn resend_gives_the_same_bytes(s: &Served, good: &Good) {
    let mut c = s.connect();
    assert_eq!(c.ask(b"$RESEND#1*19\r\n"), good.zone1);
    assert_eq!(
        s.ask(b"$RESEND#1*19\r\n"),
        good.zone1,
        "from another connection"
    );
    assert_eq!(c.ask(b"$RESEND#2*1A\r\n"), good.zone2);
    assert_eq!(c.ask(b"$RESEND#2*1A\r\n"), good.zone2);
}

fn bad_checksums(s: &Served) {
    let mut c = s.connect();
    for line in [
        &b"$SENDINF#1*00\r\n"[..],
        b"$SENDINF#1*4E\r\n",
        b"$RESEND#2*1B\r\n",
        b"$SENDINF#2*4F\r\n",
    ] {
        assert_eq!(code(&c.ask(line)), (None, ErrorCode::Checksum));
    }
    let text = String::from_utf8(c.ask(b"$SENDINF#1*00\r\n")).unwrap();
    assert!(
        text.starts_with("$ERR#-,CHECKSUM,") && text.contains("4F"),
        "{text}"
    );
}

fn malformed_lines(s: &Served) {
    let mut c = s.connect();
    let cases: Vec<(Vec<u8>, ErrorCode)> = vec![
        (b"hello\r\n".to_vec(), ErrorCode::Syntax),
        (b"\r\n".to_vec(), ErrorCode::Syntax),
        (b"\n".to_vec(), ErrorCode::Syntax),
        (b"$SENDINF#1\r\n".to_vec(), ErrorCode::Syntax),
        (b"SENDINF#1*4F\r\n".to_vec(), ErrorCode::Syntax),
        (b"$SENDINF#1*4f\r\n".to_vec(), ErrorCode::Syntax),
        (b"$SENDINF#1*4F*4F\r\n".to_vec(), ErrorCode::Syntax),
        (b" $SENDINF#1*4F\r\n".to_vec(), ErrorCode::Syntax),
        (b"$SENDINF#1*4F\t\r\n".to_vec(), ErrorCode::Syntax),
        (b"$SENDINF#1*4F\r\r\n".to_vec(), ErrorCode::Syntax),
        (framed("SENDINF"), ErrorCode::Syntax),
        (framed("PING#1"), ErrorCode::Syntax),
        (framed("sendinf#1"), ErrorCode::Syntax),
        (framed("INF#1,0"), ErrorCode::Syntax),
        (framed("SENDINF#3"), ErrorCode::Zone),
        (framed("SENDINF#0"), ErrorCode::Zone),
        (framed("RESEND#12"), ErrorCode::Zone),
        (framed("SENDINF# 1"), ErrorCode::Zone),
    ];
    for (line, expected) in &cases {
        let reply = c.ask(line);
        assert_eq!(
            code(&reply),
            (None, *expected),
            "{:?}",
            String::from_utf8_lossy(line)
        );
    }
    // Two requests in one write, and one split over three writes: one reply each.
    c.send(b"$SENDINF#2*4C\r\n$RESEND#2*1A\r\n");
    let (a, b) = (c.line(), c.line());
    assert_eq!(a, b);
    c.send(b"$SEN");
    std::thread::sleep(Duration::from_millis(30));
    c.send(b"DINF#2*4");
    std::thread::sleep(Duration::from_millis(30));
    assert_eq!(c.ask(b"C\r\n"), a);
}

fn oversized_and_binary_lines(s: &Served, good: &Good) {
    let mut c = s.connect();
    // A long line gets one TOOLONG, whatever its length; the connection goes on.
    for len in [257usize, 1000, 100_000] {
        let mut long = vec![b'A'; len - 2];
        long.extend_from_slice(b"\r\n");
        c.send(&long);
        assert_eq!(code(&c.line()), (None, ErrorCode::TooLong), "{len} bytes");
        assert_eq!(c.ask(b"$SENDINF#2*4C\r\n"), good.zone2, "after {len} bytes");
    }
    // 256 bytes with the line end is still read as a line.
    let mut at_limit = b"$SENDINF#1*4F".to_vec();
    at_limit.resize(254, b' ');
    at_limit.extend_from_slice(b"\r\n");
    assert_eq!(code(&c.ask(&at_limit)), (None, ErrorCode::Syntax));
    // Binary: every byte value but \n, in a fixed shuffled order, cut into lines.
    let mut x: u32 = 12345;
    let noise: Vec<u8> = (0..5000)
        .map(|_| {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let b = (x >> 16) as u8;
            if b == b'\n' { 0 } else { b }
        })
        .collect();
    let mut lines = 0;
    for chunk in noise
        .chunks(97)
        .chain([&noise[..600], &[0u8, 0xff, 0x1b][..]])
    {
        let mut l = chunk.to_vec();
        l.push(b'\n');
        c.send(&l);
        let (_, got) = code(&c.line());
        let expected = if l.len() > 256 {
            ErrorCode::TooLong
        } else {
            ErrorCode::Syntax
        };
        assert_eq!(got, expected);
        lines += 1;
    }
    assert!(lines > 50);
    // Binary with line ends inside: as many replies as lines, all framed.
    let mut blob = noise[..3000].to_vec();
    for k in (0..blob.len()).step_by(150) {
        blob[k] = b'\n';
    }
    blob.push(b'\n');
    let n = blob.iter().filter(|&&b| b == b'\n').count();
    c.send(&blob);
    for _ in 0..n {
        let reply = c.line();
        assert!(well_framed(&reply), "{reply:?}");
    }
    assert_eq!(c.ask(b"$SENDINF#1*4F\r\n"), good.zone1);
}

/// A client that sends half a line and stalls: refused after the line deadline and
/// closed, while another client is served meanwhile.
fn half_written_line(s: &Served, good: &Good) -> Conn {
    let mut c = s.connect();
    c.send(b"$SENDINF#1");
    let start = Instant::now();
    assert_eq!(s.ask(b"$SENDINF#2*4C\r\n"), good.zone2);
    assert!(
        start.elapsed() < Duration::from_millis(DEADLINE_MS),
        "served meanwhile"
    );
    c
}

fn assert_refused_mid_line(mut c: Conn) {
    let (rest, _) = c.until_closed(Duration::from_millis(DEADLINE_MS + 10_000));
    assert_eq!(code(&rest), (None, ErrorCode::Syntax));
    assert!(String::from_utf8_lossy(&rest).contains("not finished"));
}

/// A client that connects and says nothing.
fn silent_client(s: &Served, good: &Good) -> (Conn, Instant) {
    let c = s.connect();
    let opened = Instant::now();
    assert_eq!(s.ask(b"$SENDINF#1*4F\r\n"), good.zone1, "others unaffected");
    (c, opened)
}

fn assert_closed_silently((mut c, opened): (Conn, Instant)) {
    let (rest, _) = c.until_closed(Duration::from_millis(IDLE_MS + 10_000));
    assert!(rest.is_empty(), "{rest:?}");
    assert!(
        opened.elapsed() >= Duration::from_millis(IDLE_MS * 9 / 10),
        "not before the timeout"
    );
}

fn vanishing_clients(s: &Served, good: &Good) {
    for bytes in [
        &b"$SEND"[..],
        b"$SENDINF#1*4F",
        b"$SENDINF#1*4F\r\n",
        b"\xff\xfe\x00",
    ] {
        let mut c = s.connect();
        c.send(bytes);
        drop(c);
    }
    // Gone after a request, before its reply was read; gone with an unread reply queued.
    let mut c = s.connect();
    c.send(b"$SENDINF#2*4C\r\n$SENDINF#2*4C\r\n$SENDINF#2*4C\r\n");
    c.stream().shutdown(std::net::Shutdown::Both).unwrap();
    drop(c);
    assert_eq!(s.ask(b"$SENDINF#1*4F\r\n"), good.zone1);
}

/// `clients` connections at once, `requests` each, every reply checked byte for byte;
/// the odd clients write all their requests at once before reading.
fn many_clients(s: &Served, good: &Good, clients: usize, requests: usize) {
    let checksum = s.ask(b"$SENDINF#1*00\r\n");
    let zone = s.ask(&framed("SENDINF#3"));
    let syntax = s.ask(b"hello\r\n");
    let expected: Vec<(Vec<u8>, Vec<u8>)> = vec![
        (b"$SENDINF#1*4F\r\n".to_vec(), good.zone1.clone()),
        (b"$SENDINF#2*4C\r\n".to_vec(), good.zone2.clone()),
        (b"$RESEND#1*19\r\n".to_vec(), good.zone1.clone()),
        (b"$RESEND#2*1A\r\n".to_vec(), good.zone2.clone()),
        (b"$SENDINF#1*00\r\n".to_vec(), checksum),
        (framed("SENDINF#3"), zone),
        (b"hello\r\n".to_vec(), syntax),
        (b"$RESEND#1*19\n".to_vec(), good.zone1.clone()),
    ];
    let expected = Arc::new(expected);
    let correct = Arc::new(AtomicUsize::new(0));
    let start = Instant::now();
    let workers: Vec<_> = (0..clients)
        .map(|i| {
            let (addr, expected, correct) = (s.addr, expected.clone(), correct.clone());
            std::thread::spawn(move || {
                let mut c = Conn::open(addr);
                let pick = |j: usize| &expected[(i * 7 + j * 3) % expected.len()];
                if i % 2 == 1 {
                    let all: Vec<u8> = (0..requests).flat_map(|j| pick(j).0.clone()).collect();
                    c.send(&all);
                    for j in 0..requests {
                        assert_eq!(c.line(), pick(j).1, "client {i} request {j}");
                        correct.fetch_add(1, Ordering::Relaxed);
                    }
                } else {
                    for j in 0..requests {
                        let (line, reply) = pick(j);
                        assert_eq!(&c.ask(line), reply, "client {i} request {j}");
                        correct.fetch_add(1, Ordering::Relaxed);
                    }
                }
            })
        })
        .collect();
    for w in workers {
        w.join().expect("a client thread");
    }
    assert_eq!(correct.load(Ordering::Relaxed), clients * requests);
    eprintln!(
        "{clients} clients x {requests} requests: {:.2} s",
        start.elapsed().as_secs_f64()
    );
}

#[test]
fn one_service_survives_all_of_it_and_stops_on_sigterm() {
    let mut s = start("protocol_tcp_all");
    assert_eq!(
        code(&s.ask(b"$RESEND#1*19\r\n")),
        (Some(1), ErrorCode::NoData)
    );
    assert_eq!(
        code(&s.ask(b"$RESEND#2*1A\r\n")),
        (Some(2), ErrorCode::NoData)
    );
    let good = good_requests(&s);
    resend_gives_the_same_bytes(&s, &good);
    bad_checksums(&s);
    malformed_lines(&s);
    oversized_and_binary_lines(&s, &good);
    vanishing_clients(&s, &good);
    // A staller and a silent client stay around while 50 clients work.
    let staller = half_written_line(&s, &good);
    let silent = silent_client(&s, &good);
    many_clients(&s, &good, 50, 100);
    assert_refused_mid_line(staller);
    assert_closed_silently(silent);
    // Still up, and still the same answers.
    assert!(s.running());
    good_requests(&s);
    resend_gives_the_same_bytes(&s, &good);
    // SIGTERM with a connection open stops it cleanly.
    let _open = s.connect();
    let status = s.stop_with("TERM");
    assert_eq!(status.code(), Some(0), "stderr: {}", s.stderr());
    assert!(s.stderr().contains("stopped after"), "{}", s.stderr());
}

#[test]
fn good_requests_cycle_through_the_frames_in_name_order() {
    let dir = example_frames(
        "protocol_tcp_cycle",
        &[
            "zone1_nominal.png",
            "zone1_dim_turned.png",
            "zone1_bright_cut.png",
            "zone2_blocks.png",
        ],
    );
    let s = Served::start("protocol_tcp_cycle", &["--frames", dir.to_str().unwrap()]);
    let mut c = s.connect();
    let mut replies = Vec::new();
    for stem in [
        "zone1_bright_cut",
        "zone1_dim_turned",
        "zone1_nominal",
        "zone1_bright_cut",
    ] {
        let reply = c.ask(b"$SENDINF#1*4F\r\n");
        assert_parts_match_truth(&parts(&reply), &truth(stem), 0.0, stem);
        assert_eq!(c.ask(b"$RESEND#1*19\r\n"), reply, "RESEND of {stem}");
        replies.push(reply);
    }
    assert_eq!(
        replies[3], replies[0],
        "the first frame again, the same bytes"
    );
    assert_ne!(replies[1], replies[0]);
}

#[test]
fn bad_checksums_and_malformed_lines_over_tcp() {
    let s = start("protocol_tcp_malformed");
    bad_checksums(&s);
    malformed_lines(&s);
}

#[test]
fn stalled_silent_and_vanishing_clients() {
    let s = start("protocol_tcp_slow");
    let good = good_requests(&s);
    let staller = half_written_line(&s, &good);
    let silent = silent_client(&s, &good);
    vanishing_clients(&s, &good);
    assert_refused_mid_line(staller);
    assert_closed_silently(silent);
    // A client that keeps sending, slower than the deadline allows for one line.
    let mut slow = s.connect();
    let start = Instant::now();
    for b in b"$SENDINF#1*4F\r\n" {
        // The service hangs up at the deadline; writing after that may fail.
        if slow.stream().write_all(&[*b]).is_err() {
            break;
        }
        std::thread::sleep(Duration::from_millis(DEADLINE_MS / 5));
        if start.elapsed() > Duration::from_millis(DEADLINE_MS + 400) {
            break;
        }
    }
    let (rest, _) = slow.until_closed(Duration::from_secs(10));
    assert_eq!(code(&rest).1, ErrorCode::Syntax);
    assert_eq!(s.ask(b"$SENDINF#1*4F\r\n"), good.zone1);
}

/// What the proxy does to the traffic.
#[derive(Clone, Copy, Debug)]
enum ProxyFault {
    /// The first reply arrives with a digit changed.
    CorruptFirstReply,
    /// The first request arrives with a byte changed.
    CorruptFirstRequest,
    /// The first reply never arrives.
    SwallowFirstReply,
}

/// A line-by-line TCP proxy in front of `upstream` that damages the first exchange
/// through it (over all connections); it records the requests it relayed.
fn proxy(upstream: SocketAddr, fault: ProxyFault) -> (SocketAddr, Arc<Mutex<Vec<String>>>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let log = Arc::new(Mutex::new(Vec::new()));
    let exchanges = Arc::new(AtomicUsize::new(0));
    let log2 = log.clone();
    std::thread::spawn(move || {
        for client in listener.incoming() {
            let Ok(mut client) = client else { return };
            let (log, exchanges) = (log2.clone(), exchanges.clone());
            std::thread::spawn(move || {
                let mut up = BufReader::new(TcpStream::connect(upstream).unwrap());
                let mut from = BufReader::new(client.try_clone().unwrap());
                loop {
                    let mut line = Vec::new();
                    if from.read_until(b'\n', &mut line).unwrap_or(0) == 0 {
                        return;
                    }
                    let n = exchanges.fetch_add(1, Ordering::SeqCst);
                    log.lock()
                        .unwrap()
                        .push(String::from_utf8_lossy(&line).trim_end().to_string());
                    if n == 0 && matches!(fault, ProxyFault::CorruptFirstRequest) {
                        line[3] ^= 0x01;
                    }
                    up.get_mut().write_all(&line).unwrap();
                    let mut reply = Vec::new();
                    if up.read_until(b'\n', &mut reply).unwrap_or(0) == 0 {
                        return;
                    }
                    if n == 0 {
                        match fault {
                            ProxyFault::CorruptFirstReply => {
                                // A digit of the first number becomes another digit: the
                                // line still looks right, only the checksum tells.
                                let k = reply
                                    .iter()
                                    .position(|b| b.is_ascii_digit() && *b != b'1')
                                    .unwrap();
                                reply[k] = if reply[k] == b'9' { b'8' } else { reply[k] + 1 };
                            }
                            ProxyFault::SwallowFirstReply => continue,
                            ProxyFault::CorruptFirstRequest => {}
                        }
                    }
                    if client.write_all(&reply).is_err() {
                        return;
                    }
                }
            });
        }
    });
    (addr, log)
}

#[test]
fn the_client_resends_through_a_faulty_proxy() {
    let s = start("protocol_tcp_proxy");
    let good = good_requests(&s);
    let clean = parts(&good.zone1);
    for (fault, expected) in [
        (
            ProxyFault::CorruptFirstReply,
            ["$SENDINF#1*4F", "$RESEND#1*19"],
        ),
        (
            ProxyFault::CorruptFirstRequest,
            ["$SENDINF#1*4F", "$SENDINF#1*4F"],
        ),
        (
            ProxyFault::SwallowFirstReply,
            ["$SENDINF#1*4F", "$RESEND#1*19"],
        ),
    ] {
        let (addr, log) = proxy(s.addr, fault);
        let transport = TcpTransport::connect(addr, Duration::from_millis(700)).unwrap();
        let mut client = Client::new(transport);
        let got = client
            .send_inf(1)
            .unwrap_or_else(|e| panic!("{fault:?}: {e}"));
        assert_eq!(got, clean, "{fault:?}");
        assert_eq!(client.resends(), 1, "{fault:?}");
        assert_eq!(*log.lock().unwrap(), expected, "{fault:?}");
        // And the next request goes through at once.
        assert_eq!(client.send_inf(2).unwrap(), parts(&good.zone2));
        assert_eq!(client.resends(), 1, "{fault:?}");
    }
    // Straight to the service, no resend.
    let mut direct = Client::new(TcpTransport::connect(s.addr, Duration::from_secs(10)).unwrap());
    assert_eq!(direct.send_inf(1).unwrap(), clean);
    assert_eq!(direct.resends(), 0);
}

/// At the connection limit a new client takes the place of the one idle longest, which
/// is told `ERR BUSY` before it is closed; the one that talked last keeps its place.
#[test]
fn at_the_connection_limit_the_one_idle_longest_makes_room() {
    let dir = example_frames(
        "protocol_tcp_limit",
        &["zone1_nominal.png", "zone2_blocks.png"],
    );
    let s = Served::start(
        "protocol_tcp_limit",
        &["--frames", dir.to_str().unwrap(), "--max-connections", "2"],
    );
    let mut a = s.connect();
    let mut b = s.connect();
    let reply = a.ask(b"$SENDINF#2*4C\r\n");
    std::thread::sleep(Duration::from_millis(20));
    assert_eq!(b.ask(b"$RESEND#2*1A\r\n"), reply);
    let mut extra = s.connect();
    assert_eq!(
        extra.ask(b"$RESEND#2*1A\r\n"),
        reply,
        "the newcomer is served"
    );
    let (rest, took) = a.until_closed(Duration::from_secs(5));
    let rest = String::from_utf8_lossy(&rest);
    assert!(rest.starts_with("$ERR#-,BUSY,"), "{rest}");
    assert!(took < Duration::from_secs(1), "{took:?}");
    assert_eq!(
        b.ask(b"$RESEND#2*1A\r\n"),
        reply,
        "the one that talked last stays"
    );
    assert!(s.stderr().contains("closed to make room"), "{}", s.stderr());
}

/// The cause: a connection beyond the limit used to be closed at once, so 64 idle
/// sockets (a port scanner, a leak in another client) locked the controller out for
/// their 60 s of idle time. A thousand idle sockets opened first must not keep twenty
/// real clients from a single reply, and the service's memory stays bounded.
/// `TWIN_IDLE_SOCKETS=N` sets the idle crowd.
#[test]
fn regression_idle_connections_locked_the_controller_out() {
    let dir = example_frames(
        "protocol_tcp_flood",
        &["zone1_nominal.png", "zone2_blocks.png"],
    );
    let s = Served::start("protocol_tcp_flood", &["--frames", dir.to_str().unwrap()]);
    let expected = parts(&s.ask(b"$SENDINF#1*4F\r\n"));
    let idle_count: usize = std::env::var("TWIN_IDLE_SOCKETS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let idle: Vec<TcpStream> = (0..idle_count)
        .filter_map(|_| TcpStream::connect(s.addr).ok())
        .collect();
    assert_eq!(idle.len(), idle_count, "the idle sockets connect");
    let started = Instant::now();
    let clients: Vec<_> = (0..20)
        .map(|_| {
            let addr = s.addr;
            std::thread::spawn(move || {
                let mut client =
                    Client::new(TcpTransport::connect(addr, Duration::from_secs(10)).unwrap());
                (0..50).map(|_| client.send_inf(1)).collect::<Vec<_>>()
            })
        })
        .collect();
    for c in clients {
        for got in c.join().unwrap() {
            assert_eq!(got.as_ref().ok(), Some(&expected), "{got:?}");
        }
    }
    let (rss, peak) = s.rss_kb();
    eprintln!(
        "{idle_count} idle sockets, then 20 clients x 50 requests: all right in {:.2} s; \
         service RSS {rss} kB, peak {peak} kB",
        started.elapsed().as_secs_f64()
    );
    assert!(peak < 50 * 1024, "peak RSS {peak} kB");
    drop(idle);
}

/// Twenty clients that mix good requests with random bytes, torn lines, lines too long
/// and lines never finished: every good line is answered right, the service never stops,
/// and its memory does not grow. `TWIN_SOAK_S=N` runs it N seconds (3 by default).
#[test]
fn hostile_clients_get_no_wrong_reply_and_no_memory() {
    let dir = example_frames(
        "protocol_tcp_soak",
        &["zone1_nominal.png", "zone2_blocks.png"],
    );
    let mut s = Served::start(
        "protocol_tcp_soak",
        &[
            "--frames",
            dir.to_str().unwrap(),
            "--line-deadline-ms",
            "300",
        ],
    );
    let good = good_requests(&s);
    let seconds: f64 = std::env::var("TWIN_SOAK_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3.0);
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    let warm = s.rss_kb().0;
    let good = Arc::new(good);
    let answered = Arc::new(AtomicUsize::new(0));
    let workers: Vec<_> = (0..20u64)
        .map(|i| {
            let (addr, good, answered) = (s.addr, good.clone(), answered.clone());
            std::thread::spawn(move || {
                use rand::{RngExt, SeedableRng};
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(i);
                let mut c = Conn::open(addr);
                while Instant::now() < until {
                    match rng.random_range(0..10u8) {
                        // A good request: its reply must be the right one.
                        0..=3 => {
                            let (line, want) = if rng.random_bool(0.5) {
                                (&b"$RESEND#1*19\r\n"[..], &good.zone1)
                            } else {
                                (&b"$RESEND#2*1A\r\n"[..], &good.zone2)
                            };
                            assert_eq!(&c.ask(line), want, "client {i}");
                            answered.fetch_add(1, Ordering::Relaxed);
                        }
                        // Random bytes ending in a newline: some ERR line comes back.
                        4..=6 => {
                            let n = rng.random_range(0..600usize);
                            let mut junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                            junk.retain(|&b| b != b'\n');
                            junk.push(b'\n');
                            c.send(&junk);
                            let reply = c.line();
                            assert!(reply.starts_with(b"$ERR#"), "client {i}: {reply:?}");
                        }
                        // A line left unfinished: refused at the deadline and closed.
                        7 => {
                            c.send(b"$SENDINF#1");
                            let (rest, _) = c.until_closed(Duration::from_secs(5));
                            assert!(rest.starts_with(b"$ERR#-,SYNTAX,"), "client {i}: {rest:?}");
                            c = Conn::open(addr);
                        }
                        // A client that vanishes mid-line.
                        _ => {
                            c.send(b"$RESEND#");
                            c = Conn::open(addr);
                        }
                    }
                }
            })
        })
        .collect();
    for w in workers {
        w.join().expect("a client thread");
    }
    assert!(s.running(), "the service still runs");
    let (end, peak) = s.rss_kb();
    eprintln!(
        "{seconds} s of hostile clients: {} good replies right; service RSS {warm} kB \
         warm, {end} kB at the end, peak {peak} kB",
        answered.load(Ordering::Relaxed)
    );
    assert!(
        end < warm + 16 * 1024,
        "RSS grew from {warm} kB to {end} kB"
    );
}

#[test]
fn sigint_stops_the_service_cleanly() {
    let mut s = start("protocol_tcp_sigint");
    let mut c = s.connect();
    c.send(b"$SENDINF#1*4F\r\n");
    c.line();
    let status = s.stop_with("INT");
    assert_eq!(status.code(), Some(0), "stderr: {}", s.stderr());
    // The open connection was closed by the stop.
    let (rest, _) = c.until_closed(Duration::from_secs(5));
    assert!(rest.is_empty());
}

#[test]
fn nc_is_a_client() {
    let nc = std::process::Command::new("sh")
        .args(["-c", "command -v nc"])
        .output()
        .unwrap();
    assert!(
        nc.status.success(),
        "nc (netcat-openbsd) is not installed: run scripts/install-test-tools.sh (make deps)"
    );
    let s = start("protocol_tcp_nc");
    let run = |script: String| {
        let out = std::process::Command::new("sh")
            .args(["-c", &script])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{script}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let port = s.addr.port();
    // The lines of docs/protocol.md, as a person types them.
    let zone1 = run(format!(
        "printf '$SENDINF#1*4F\\r\\n' | nc -N 127.0.0.1 {port}"
    ));
    assert!(well_framed(&zone1));
    assert_parts_match_truth(&parts(&zone1), &truth("zone1_nominal"), 0.0, "nc zone 1");
    let three = run(format!(
        "printf '$SENDINF#2*4C\\r\\n$RESEND#2*1A\\r\\n$SENDINF#1*00\\r\\n' | nc -N 127.0.0.1 {port}"
    ));
    let lines: Vec<&[u8]> = three.split_inclusive(|&b| b == b'\n').collect();
    assert_eq!(lines.len(), 3, "{:?}", String::from_utf8_lossy(&three));
    assert_parts_match_truth(&parts(lines[0]), &truth("zone2_blocks"), 0.0, "nc zone 2");
    assert_eq!(lines[0], lines[1]);
    assert_eq!(code(lines[2]), (None, ErrorCode::Checksum));
    // A person typing with a bare \n.
    let typed = run(format!("printf '$RESEND#1*19\\n' | nc -N 127.0.0.1 {port}"));
    assert_eq!(typed, zone1);
}

/// The Python clients' own framing: `$body*CS\r\n`, the checksum computed in Python.
const PY_FRAME: &str = r#"
import json, socket, sys
def frame(body):
    cs = 0
    for ch in body.encode():
        cs ^= ch
    return ("$%s*%02X\r\n" % (body, cs)).encode()
"#;

#[test]
fn python_is_a_client() {
    let s = start("protocol_tcp_python");
    // A consumer written in another language: its own checksum and its own parser.
    let script = PY_FRAME.to_string()
        + r#"
def check(line):
    assert line.endswith(b"\r\n"), line
    inner = line[1:-2].decode()
    body, cs = inner.rsplit("*", 1)
    x = 0
    for ch in body.encode():
        x ^= ch
    assert line[:1] == b"$" and cs == "%02X" % x, line
    return body
sock = socket.create_connection(("127.0.0.1", int(sys.argv[1])), timeout=20)
f = sock.makefile("rb")
out = []
for body in ["SENDINF#2", "RESEND#2", "SENDINF#5"]:
    sock.sendall(frame(body))
    out.append(check(f.readline()))
fields = out[0].split(",")
n = int(fields[1])
parts = [dict(type=fields[2 + 6*k], x=float(fields[3 + 6*k]), y=float(fields[4 + 6*k]),
              phi=fields[5 + 6*k], z=float(fields[6 + 6*k]), id=int(fields[7 + 6*k]))
         for k in range(n)]
print(json.dumps(dict(head=fields[0], n=n, parts=parts, same=out[0] == out[1], err=out[2])))
"#;
    let port = s.addr.port().to_string();
    let v: serde_json::Value = crate::util::python_json(&script, &[port.as_ref()]);
    assert_eq!(v["head"], "INF#2");
    assert_eq!(v["same"], true);
    assert!(v["err"].as_str().unwrap().starts_with("ERR#-,ZONE,"), "{v}");
    let truth = truth("zone2_blocks");
    let pieces = truth["pieces"].as_array().unwrap();
    assert_eq!(v["n"].as_u64().unwrap() as usize, pieces.len());
    for t in pieces {
        let letter = match t["class"].as_str().unwrap() {
            "square" => "S",
            "radiused_square" => "R",
            _ => "C",
        };
        let (tx, ty) = (
            t["centroid_mm"][0].as_f64().unwrap(),
            t["centroid_mm"][1].as_f64().unwrap(),
        );
        let found = v["parts"].as_array().unwrap().iter().any(|p| {
            p["type"] == letter
                && (p["x"].as_f64().unwrap() - tx).abs() < 0.5
                && (p["y"].as_f64().unwrap() - ty).abs() < 0.5
                && (p["phi"] == "") == t["orientation_deg"].is_null()
        });
        assert!(found, "python saw no {letter} at ({tx}, {ty}): {v}");
    }
}

#[test]
fn the_rendered_cell_is_served_by_default() {
    let s = Served::start("protocol_tcp_rendered", &["--seed", "3"]);
    let scene = twin::scene::Scene::default();
    let mut client = Client::new(TcpTransport::connect(s.addr, Duration::from_secs(120)).unwrap());
    let pegs = client.send_inf(1).unwrap();
    assert!(!pegs.is_empty() && pegs.len() <= scene.pegs.items.len());
    assert!(pegs.iter().all(|p| p.z_mm == scene.pegs.length_mm.0));
    let holes = client.send_inf(2).unwrap();
    assert_eq!(holes.len(), scene.blocks.len());
    assert!(
        holes
            .iter()
            .all(|p| p.z_mm == scene.block_geometry.height_mm.0)
    );
    assert_eq!(client.resends(), 0);
}

#[test]
fn bad_inputs_of_serve_are_named() {
    let out = crate::util::run(&[
        "serve",
        "--listen",
        "127.0.0.1:0",
        "--frames",
        "/nonexistent/frames",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/frames"), "{err}");
    let dir = crate::util::scratch("protocol_tcp_bad_model");
    std::fs::write(dir.join("model.json"), "{ not json").unwrap();
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/zone1_nominal.png"),
        dir.join("zone1.png"),
    )
    .unwrap();
    let model = dir.join("model.json");
    let out = crate::util::run(&[
        "serve",
        "--listen",
        "127.0.0.1:0",
        "--frames",
        dir.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("model.json"));
    // An address taken already.
    let taken = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let out = crate::util::run(&[
        "serve",
        "--listen",
        &addr,
        "--frames",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains(&addr));
    let out = crate::util::run(&[
        "serve",
        "--listen",
        "nowhere:x",
        "--frames",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
}

/// Regression: `twin serve` on the default cell answered `$ERR#2,VISION,no part found in
/// the zone` to 3 of 100 `SENDINF#2`. Each request is a new frame under the scene's own
/// light ranges, and zone 2's threshold took a bump of the block sides for the tops'
/// lower mode in about one frame in fifteen. A Python client (its own framing and
/// checksum) asks for zone 2 100 times and for zone 1 10 times; `TWIN_SERVE_REQUESTS=N`
/// asks N times for each (the full measurement is 1,000). Every reply must be `INF` with
/// all six holes, or with at least one peg.
#[test]
fn regression_every_rendered_request_is_answered_with_parts() {
    let asked: Option<usize> = std::env::var("TWIN_SERVE_REQUESTS")
        .ok()
        .and_then(|s| s.parse().ok());
    let (n, n_zone1) = asked.map_or((100, 10), |n| (n, n));
    let s = Served::start("protocol_tcp_many_rendered", &["--seed", "5"]);
    let script = PY_FRAME.to_string()
        + r#"
sock = socket.create_connection(("127.0.0.1", int(sys.argv[1])), timeout=60)
f = sock.makefile("rb")
counts = {}
bad = []
for zone, times in ((2, int(sys.argv[2])), (1, int(sys.argv[3]))):
    for k in range(times):
        sock.sendall(frame("SENDINF#%d" % zone))
        line = f.readline().decode()
        fields = line[1:].split("*")[0].split(",")
        key = "%s:%s" % (fields[0], fields[1] if fields[0].startswith("INF") else "-")
        counts[key] = counts.get(key, 0) + 1
        if not fields[0].startswith("INF") and len(bad) < 10:
            bad.append(line.strip())
print(json.dumps(dict(counts=counts, bad=bad)))
"#;
    let (port, n2, n1) = (
        s.addr.port().to_string(),
        n.to_string(),
        n_zone1.to_string(),
    );
    let v: serde_json::Value =
        crate::util::python_json(&script, &[port.as_ref(), n2.as_ref(), n1.as_ref()]);
    eprintln!("replies: {}", v["counts"]);
    let counts = v["counts"].as_object().unwrap();
    assert_eq!(
        counts.get("INF#2:6").and_then(|c| c.as_u64()),
        Some(n as u64),
        "{v}"
    );
    let zone1: u64 = counts
        .iter()
        .filter(|(k, _)| k.starts_with("INF#1:") && !k.ends_with(":0"))
        .map(|(_, c)| c.as_u64().unwrap())
        .sum();
    assert_eq!(zone1, n_zone1 as u64, "{v}");
}

//! `spark-viewer --server`: a fake monitor port that sends good, bad and cut-off messages and
//! goes away; the viewer keeps the scene, asks for a full state, says what happened and
//! reconnects.

mod common;

use std::io::Read;
use std::net::TcpListener;
use std::time::Duration;

use common::*;
use sexp::FrameWriter;

#[test]
fn follows_the_stream_survives_bad_messages_and_reconnects() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let server = listener.local_addr().unwrap().to_string();
    let viewer = ViewerProcess::start(&["--server", &server, "--retry-seconds", "0.1"]);
    let addr = viewer.addr;

    let (stream, _) = listener.accept().unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut requests = stream.try_clone().unwrap();
    let mut monitor = FrameWriter::new(stream);
    // An update before any full state, then the full state and an update.
    monitor.write_frame(update(0.0, 7.0).as_bytes()).unwrap();
    monitor
        .write_frame(full_state(0.0, 1.0).as_bytes())
        .unwrap();
    monitor.write_frame(update(0.04, 2.0).as_bytes()).unwrap();
    let frame = wait_state(addr, Duration::from_secs(5), "the update", |f| {
        ball_x(f) == Some(2.0)
    });
    assert_eq!(frame["status"]["connected"], true);
    assert_eq!(frame["status"]["rejected"], 1);
    assert_eq!(frame["scene"]["play_mode"], "PlayOn");

    // Malformed messages: the scene stays and the viewer asks for a full state.
    for bad in [
        &b"((time 1))(RDS 0 1)((nd (SLT 1 2 3"[..],
        b"\x00\x01\xff",
        b"((time 1))(RDS 0 1)((nd)(nd)(nd))",
        b"((time 1))(RDS 0 1)((nd (SLT 1 0 0 0 0 1 0 0 0 0 1 0 nan 0 0 1)(nd)))",
        b"",
    ] {
        monitor.write_frame(bad).unwrap();
    }
    let frame = wait_state(addr, Duration::from_secs(5), "the rejections", |f| {
        f["status"]["rejected"].as_u64() >= Some(4)
    });
    assert_eq!(ball_x(&frame), Some(2.0));
    assert!(
        frame["status"]["message"]
            .as_str()
            .unwrap()
            .contains("rejected"),
        "{frame}"
    );
    let mut asked = Vec::new();
    let mut buf = [0u8; 256];
    while !String::from_utf8_lossy(&asked).contains("(reqfullstate)") {
        let n = requests.read(&mut buf).expect("no (reqfullstate) came");
        assert!(n > 0, "the viewer closed the connection");
        asked.extend_from_slice(&buf[..n]);
    }
    // A full state puts it right again.
    monitor
        .write_frame(full_state(0.08, 3.0).as_bytes())
        .unwrap();
    let frame = wait_state(addr, Duration::from_secs(5), "the full state", |f| {
        ball_x(f) == Some(3.0)
    });
    assert_eq!(frame["status"]["message"], "");

    // The server goes away in the middle of a message: the page is told, the scene kept.
    let mut raw = monitor.into_inner();
    std::io::Write::write_all(&mut raw, &[0, 0, 1, 0, b'(']).unwrap();
    drop(raw);
    drop(requests);
    let frame = wait_state(addr, Duration::from_secs(5), "the loss", |f| {
        f["status"]["connected"] == false
    });
    assert!(
        frame["status"]["message"]
            .as_str()
            .unwrap()
            .contains("went away"),
        "{frame}"
    );
    assert_eq!(ball_x(&frame), Some(3.0));

    // It comes back: the viewer reconnects by itself.
    let (stream, _) = listener.accept().unwrap();
    let mut monitor = FrameWriter::new(stream);
    monitor
        .write_frame(full_state(0.0, 4.0).as_bytes())
        .unwrap();
    wait_state(addr, Duration::from_secs(5), "the reconnection", |f| {
        f["status"]["connected"] == true && ball_x(f) == Some(4.0)
    });
}

#[test]
fn an_absent_server_is_reported_on_the_page() {
    // Port 1 (tcpmux): nothing listens there. A free port found by binding and closing it
    // could be handed out again at once, even to the viewer's own page.
    let server = "127.0.0.1:1".to_string();
    let viewer = ViewerProcess::start(&["--server", &server, "--retry-seconds", "0.1"]);
    let frame = wait_state(viewer.addr, Duration::from_secs(5), "the message", |f| {
        f["status"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("cannot reach"))
    });
    assert_eq!(frame["status"]["connected"], false);
    assert!(frame["scene"].is_null());
}

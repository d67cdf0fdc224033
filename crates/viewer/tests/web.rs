//! The web front: the page and its files, the frames over WebSocket, a tab that never reads,
//! and bad requests.

mod common;

use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use common::*;
use tungstenite::Utf8Bytes;
use viewer::feed::frame_slot;

/// `--page-dir`: the page's files come from the directory where it has them, the built-in ones
/// otherwise, and nothing else in the directory is served.
#[test]
fn a_page_dir_overrides_the_files_it_has_and_only_those() {
    let dir = temp_dir("page-dir");
    std::fs::write(dir.join("viewer.js"), "// another page").unwrap();
    std::fs::write(dir.join("secret.txt"), "not for the web").unwrap();
    let web = viewer::web::WebServer::bind("127.0.0.1:0".parse().unwrap(), frame_slot(), None)
        .unwrap()
        .with_page_dir(dir.clone());
    let addr = web.addr().unwrap();
    std::thread::spawn(move || web.serve());
    assert_eq!(get(addr, "/viewer.js"), (200, b"// another page".to_vec()));
    let (status, page) = get(addr, "/");
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&page).contains("importmap"));
    assert_eq!(get(addr, "/secret.txt").0, 404);
    assert_eq!(get(addr, "/../secret.txt").0, 404);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn serves_the_page_its_scripts_and_three_js_from_the_binary() {
    let addr = start_web(frame_slot(), None);
    let (status, page) = get(addr, "/");
    assert_eq!(status, 200);
    let page = String::from_utf8(page).unwrap();
    assert!(
        page.contains("/viewer.js") && page.contains("importmap"),
        "{page}"
    );
    assert_eq!(get(addr, "/index.html"), (200, page.clone().into_bytes()));
    let (status, script) = get(addr, "/viewer.js");
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&script).contains("new WebSocket"));
    for file in [
        "/vendor/three/three.module.min.js",
        "/vendor/three/three.core.min.js",
        "/vendor/three/OrbitControls.js",
    ] {
        let (status, body) = get(addr, file);
        assert_eq!(status, 200, "{file}");
        assert!(body.len() > 10_000, "{file} is {} bytes", body.len());
    }
    let (status, licence) = get(addr, "/vendor/three/LICENSE");
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&licence).contains("MIT License"));
    assert_eq!(get(addr, "/no-such-file").0, 404);
    assert_eq!(get(addr, "/../Cargo.toml").0, 404);
}

#[test]
fn a_tab_gets_the_current_frame_then_each_newer_one() {
    let slot = frame_slot();
    slot.publish(Utf8Bytes::from(r#"{"n":1}"#));
    let addr = start_web(slot.clone(), None);
    let mut tab = ws_connect(addr);
    assert_eq!(next_json(&mut tab)["n"], 1);
    slot.publish(Utf8Bytes::from(r#"{"n":2}"#));
    assert_eq!(next_json(&mut tab)["n"], 2);
    // A second tab starts from the newest frame.
    let mut other = ws_connect(addr);
    assert_eq!(next_json(&mut other)["n"], 2);
    slot.publish(Utf8Bytes::from(r#"{"n":3}"#));
    assert_eq!(next_json(&mut tab)["n"], 3);
    assert_eq!(next_json(&mut other)["n"], 3);
    assert_eq!(state(addr)["n"], 3);
}

#[test]
fn a_tab_that_never_reads_slows_neither_the_feed_nor_other_tabs() {
    let slot = frame_slot();
    let addr = start_web(slot.clone(), None);
    // This tab completes the handshake and then never reads a byte.
    let _stuck = ws_connect(addr);
    let mut reader = ws_connect(addr);
    next_json(&mut reader);
    // 64 kB frames: the stuck tab's socket buffers fill within a few dozen of them.
    let padding = "x".repeat(64 * 1024);
    let start = Instant::now();
    let frames = 2000;
    let mut reader_seen = 0;
    for n in 1..=frames {
        slot.publish(Utf8Bytes::from(format!(r#"{{"n":{n},"pad":"{padding}"}}"#)));
        if n % 200 == 0 {
            // The reading tab keeps up with the newest frames while the other is stuck.
            let seen = next_json(&mut reader)["n"].as_u64().unwrap();
            assert!(seen > reader_seen, "the reading tab is stuck at {seen}");
            reader_seen = seen;
        }
    }
    let publishing = start.elapsed();
    assert!(
        publishing < Duration::from_secs(3),
        "publishing {frames} frames took {publishing:?}"
    );
    // The reading tab catches up with the very last frame.
    let deadline = Instant::now() + Duration::from_secs(5);
    while reader_seen < frames {
        reader_seen = next_json(&mut reader)["n"].as_u64().unwrap();
        assert!(Instant::now() < deadline, "never saw the last frame");
    }
}

#[test]
fn bad_requests_get_an_error_and_the_server_keeps_serving() {
    let addr = start_web(frame_slot(), None);
    // Not a WebSocket handshake.
    assert_eq!(get(addr, "/ws").0, 400);
    // Controls only exist for a log.
    assert_eq!(post(addr, "/control", "play").0, 409);
    // Other methods.
    let (status, _) = raw_request(
        addr,
        b"DELETE / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
    );
    assert_eq!(status, 405);
    // Garbage, a request line cut off, a huge header, binary bytes, and a connection that
    // goes away in the middle of a request.
    for junk in [
        &b"\x00\x01\x02\xff\r\n\r\n"[..],
        b"GET",
        b"GET / HTTP/1.1\r\nHost: x\r\nX-Long: ",
        b"POST /control HTTP/1.1\r\nContent-Length: 999999\r\n\r\nplay",
    ] {
        let mut stream = TcpStream::connect(addr).unwrap();
        stream.write_all(junk).unwrap();
        if junk.ends_with(b"X-Long: ") {
            let long = vec![b'a'; 1 << 20];
            stream.write_all(&long).ok();
        }
        drop(stream);
    }
    // A WebSocket that sends garbage frames and closes.
    let mut tab = ws_connect(addr);
    tab.get_mut()
        .write_all(b"\xff\xff\xff\xff garbage")
        .unwrap();
    drop(tab);
    // Still serving.
    assert_eq!(get(addr, "/").0, 200);
    let mut tab = ws_connect(addr);
    assert_eq!(next_json(&mut tab), serde_json::json!({}));
}

#[test]
fn the_page_report_is_kept_read_back_and_bad_reports_are_refused() {
    let addr = start_web(frame_slot(), None);
    assert_eq!(get(addr, "/report").0, 404);
    let (status, _) = post(addr, "/report", r#"{"frames": 7, "ball": [1, 2, 0.04]}"#);
    assert_eq!(status, 200);
    let (status, body) = get(addr, "/report");
    assert_eq!(status, 200);
    let report: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(report["frames"], 7);
    assert_eq!(report["ball"], serde_json::json!([1, 2, 0.04]));
    assert_eq!(report["received"], 1);
    // Not JSON, cut off, not an object, binary, empty: 400; too long: 413. None replaces it.
    for bad in ["not json", r#"{"frames": "#, "[1, 2, 3]", "\u{1}\u{2}", ""] {
        assert_eq!(post(addr, "/report", bad).0, 400, "{bad:?}");
    }
    let long = format!(r#"{{"pad": "{}"}}"#, "x".repeat(70_000));
    assert_eq!(post(addr, "/report", &long).0, 413);
    // A body that says it is longer than it is, and goes away.
    let mut stream = TcpStream::connect(addr).unwrap();
    stream
        .write_all(b"POST /report HTTP/1.1\r\nContent-Length: 5000\r\n\r\n{\"frames\": 1")
        .unwrap();
    drop(stream);
    let (_, body) = get(addr, "/report");
    let report: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(report["frames"], 7);
    assert_eq!(report["received"], 1);
    assert_eq!(get(addr, "/").0, 200);
}

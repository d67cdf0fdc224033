//! A real Firefox: spark-server (in this process) with robots, spark-viewer, and headless
//! Firefox on the page with `?report=1`. The page's report (read off its three.js objects and
//! posted to `/report`) must put the ball and every robot where the monitor stream does, with
//! WebGL working (the colours it drew, read back, include the field's green). With 22 robots the
//! page's frame rate is measured and printed (an ignored test). Skips without Firefox (fails with `CI=true`).

mod common;
#[path = "common/firefox.rs"]
mod firefox;
#[path = "common/game.rs"]
mod game;

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use common::*;
use firefox::{Firefox, firefox};
use game::{assert_box_corner, close, twenty_two_robots_watched, two_robots_watched};

/// Polls `/report` until `done` holds for a report (or panics after `timeout`, or when Firefox
/// exits or the page reports an error).
fn wait_report(
    viewer: SocketAddr,
    browser: &mut Firefox,
    timeout: Duration,
    what: &str,
    done: impl Fn(&serde_json::Value) -> bool,
) -> serde_json::Value {
    let start = Instant::now();
    loop {
        let (status, body) = get(viewer, "/report");
        let report: serde_json::Value = if status == 200 {
            serde_json::from_slice(&body).unwrap()
        } else {
            serde_json::Value::Null
        };
        assert!(report["error"].is_null(), "the page failed: {report}");
        if done(&report) {
            return report;
        }
        assert!(browser.running(), "firefox exited; last report {report}");
        assert!(
            start.elapsed() < timeout,
            "timed out waiting for {what}; last report {report}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn firefox_draws_the_ball_and_robots_where_the_monitor_stream_puts_them() {
    let Some(firefox) = firefox() else {
        return;
    };
    let (_game, viewer, stream) = two_robots_watched();
    let url = format!("http://{}/?report=1", viewer.addr);
    let mut browser = Firefox::open(&firefox, &url);
    // Firefox's first start in a fresh profile takes a few seconds (longer on a busy machine).
    let report = wait_report(
        viewer.addr,
        &mut browser,
        Duration::from_secs(90),
        "two robots drawn",
        |r| r["robots"].as_array().is_some_and(|r| r.len() == 2) && r["frames"].as_u64() > Some(2),
    );
    println!(
        "firefox: {}; WebGL renderer {}; {} frames/s",
        report["userAgent"], report["gpu"], report["fps"]
    );
    assert!(
        report["userAgent"]
            .as_str()
            .is_some_and(|a| a.contains("Firefox")),
        "{report}"
    );
    // WebGL 2 works: the renderer has a name and draw calls were made.
    assert_eq!(report["webgl2"], true, "{report}");
    assert!(
        report["gpu"]
            .as_str()
            .is_some_and(|g| !g.is_empty() && g != "unknown"),
        "{report}"
    );
    // Seven: the field's four meshes, the ball, all robots' parts, all their labels.
    assert!(report["drawCalls"].as_u64() >= Some(7), "{report}");
    // And it drew: the overview shows the grass (green well above red and blue) where the page
    // read the canvas back; the page's background is grey-blue, a canvas that failed is black.
    assert!(
        report["pixels"]
            .as_array()
            .is_some_and(
                |pixels| pixels.iter().any(|p| p[1].as_i64().is_some_and(|g| g > p[0]
                    .as_i64()
                    .unwrap_or(255)
                    + 30
                    && g > p[2].as_i64().unwrap_or(255) + 30))
            ),
        "no green in the pixels read back: {report}"
    );
    assert_eq!(report["socketOpen"], true);
    assert!(
        close(&report["ball"], &stream["scene"]["ball"]["pos"]),
        "page {report}, stream {}",
        stream["scene"]["ball"]
    );
    for robot in stream["scene"]["robots"].as_array().unwrap() {
        let drawn = report["robots"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["team"] == robot["team"] && r["unum"] == robot["unum"])
            .unwrap_or_else(|| panic!("robot {} not drawn: {report}", robot["unum"]));
        assert!(
            close(&drawn["torso"], &robot["torso"]),
            "page {drawn}, stream {}",
            robot["torso"]
        );
        assert_eq!(
            drawn["parts"].as_u64().unwrap() as usize,
            robot["parts"].as_array().unwrap().len()
        );
        assert_box_corner(drawn, robot);
    }
    // The page keeps drawing: a later report has more frames.
    let frames = report["frames"].as_u64().unwrap();
    wait_report(
        viewer.addr,
        &mut browser,
        Duration::from_secs(20),
        "more frames",
        |r| r["frames"].as_u64() > Some(frames),
    );
}

/// Extra Firefox preferences for measurements from `$FIREFOX_PREFS`: `name=value` pairs
/// separated by spaces (the value as `user.js` writes it: `0`, `true`, `"text"`).
fn prefs_from_env() -> String {
    std::env::var("FIREFOX_PREFS")
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|pair| pair.split_once('='))
        .map(|(name, value)| format!("user_pref(\"{name}\", {value});\n"))
        .collect()
}

/// Slow (a minute or more): `cargo test -p viewer --release --test firefox -- --ignored --nocapture`;
/// `$FIREFOX_PREFS` adds preferences (`layout.frame_rate=0`), `$VIEWER_PAGE_DIR` serves another
/// version of the page (`spark-viewer --page-dir`). The window is headless Firefox's
/// own, 1366x768 (its `--window-size` only applies to `--screenshot`).
#[test]
#[ignore = "measures Firefox's frame rate with 22 robots (a minute or more); run with --ignored"]
fn firefox_frame_rate_with_22_robots() {
    let Some(firefox) = firefox() else {
        return;
    };
    let (_game, viewer) = twenty_two_robots_watched();
    let url = format!("http://{}/?report=1", viewer.addr);
    let mut browser = Firefox::open_with(&firefox, &url, &prefs_from_env());
    let first = wait_report(
        viewer.addr,
        &mut browser,
        Duration::from_secs(120),
        "22 robots drawn",
        |r| r["robots"].as_array().is_some_and(|r| r.len() == 22),
    );
    // Reports of the page's running totals, at least 3 s of the page's clock apart.
    let t0 = first["t"].as_f64().unwrap();
    let last = wait_report(
        viewer.addr,
        &mut browser,
        Duration::from_secs(60),
        "3 s of frames",
        |r| r["t"].as_f64().is_some_and(|t| t - t0 >= 3000.0),
    );
    let seconds = (last["t"].as_f64().unwrap() - t0) / 1000.0;
    let frames = last["frames"].as_f64().unwrap() - first["frames"].as_f64().unwrap();
    let work =
        (last["drawMs"].as_f64().unwrap() - first["drawMs"].as_f64().unwrap()) / frames.max(1.0);
    let render = (last["renderMs"].as_f64().unwrap() - first["renderMs"].as_f64().unwrap())
        / frames.max(1.0);
    println!(
        "renderer {}; {} draw calls a frame; canvas {}; the page's work per frame {work:.1} ms (rendering {render:.1} ms)",
        last["gpu"], last["drawCalls"], last["size"]
    );
    let fps = frames / seconds;
    println!("firefox page frame rate with 22 robots: {fps:.1} frames/s over {seconds:.1} s");
    assert!(fps > 1.0, "{fps:.1} frames/s");
}

//! A real browser: spark-server (in this process) with robots, spark-viewer, and headless
//! Chromium loading the page. The page's probe (read off its three.js objects) must put the
//! ball and every robot where the monitor stream does; a screenshot is saved; with 22 robots the
//! page's frame rate is measured and printed. Skips without Chromium (fails with `CI=true`).

#[path = "common/browser.rs"]
mod browser;
mod common;
#[path = "common/game.rs"]
mod game;

use std::time::{Duration, Instant};

use browser::{Browser, chromium};
use common::*;
use game::{assert_box_corner, close, twenty_two_robots_watched, two_robots_watched};

/// Polls the page's probe until `done` holds (or panics after `timeout`).
fn wait_probe(
    browser: &mut Browser,
    timeout: Duration,
    what: &str,
    done: impl Fn(&serde_json::Value) -> bool,
) -> serde_json::Value {
    let start = Instant::now();
    loop {
        let probe = browser.probe();
        if done(&probe) {
            return probe;
        }
        assert!(
            start.elapsed() < timeout,
            "timed out waiting for {what}: {probe}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn the_page_draws_the_ball_and_robots_where_the_monitor_stream_puts_them() {
    let Some(chromium) = chromium() else {
        return;
    };
    let (game, viewer, stream) = two_robots_watched();
    let mut browser = Browser::open(
        &chromium,
        &format!("http://{}/?report=1", viewer.addr),
        1280,
        720,
    );
    let probe = wait_probe(
        &mut browser,
        Duration::from_secs(30),
        "two robots drawn",
        |p| p["robots"].as_array().is_some_and(|r| r.len() == 2) && p["frames"].as_u64() > Some(2),
    );
    assert_eq!(probe["socketOpen"], true);
    assert!(
        close(&probe["ball"], &stream["scene"]["ball"]["pos"]),
        "page {probe}, stream {}",
        stream["scene"]["ball"]
    );
    for robot in stream["scene"]["robots"].as_array().unwrap() {
        let drawn = probe["robots"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["team"] == robot["team"] && r["unum"] == robot["unum"])
            .unwrap_or_else(|| panic!("robot {} not drawn: {probe}", robot["unum"]));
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
    // The page's report (`?report=1`, what the Firefox test reads) says the same as its probe.
    wait_state_report(viewer.addr, &probe);
    let hud = browser.eval("document.getElementById('team-left').textContent + ' ' + document.getElementById('play-mode').textContent");
    assert_eq!(hud, "Blue BeforeKickOff");

    // The camera presets: following the ball or a robot puts the orbit's centre on it.
    browser.eval("document.querySelector('[data-camera=ball]').click()");
    let probe = wait_probe(
        &mut browser,
        Duration::from_secs(10),
        "following the ball",
        |p| p["follow"] == "ball",
    );
    assert!(
        close(&probe["target"], &stream["scene"]["ball"]["pos"]),
        "{probe}"
    );
    browser.eval("const pick = document.getElementById('robot-pick'); pick.value = 'right5'; pick.dispatchEvent(new Event('change'))");
    let probe = wait_probe(
        &mut browser,
        Duration::from_secs(10),
        "following robot 5",
        |p| p["follow"] == "right5",
    );
    let right = stream["scene"]["robots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["team"] == "right")
        .unwrap();
    assert!(close(&probe["target"], &right["torso"]), "{probe}");
    browser.eval("document.querySelector('[data-camera=overview]').click()");
    let probe = wait_probe(&mut browser, Duration::from_secs(10), "the overview", |p| {
        p["follow"].is_null()
    });
    assert!(
        close(&probe["target"], &serde_json::json!([0.0, 0.0, 0.0])),
        "{probe}"
    );

    let png = browser.screenshot();
    assert!(png.starts_with(b"\x89PNG"));
    let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer-two-robots.png");
    std::fs::write(&shot, &png).unwrap();
    println!("screenshot: {}", shot.display());

    // The server goes away: the page says so.
    drop(game);
    wait_probe(&mut browser, Duration::from_secs(10), "the notice", |_| {
        true
    });
    let notice = wait_text(&mut browser, "went away");
    assert!(notice.contains("went away"), "{notice}");
}

/// Waits up to 10 s for `/report` to hold the robots and ball of `probe`.
fn wait_state_report(viewer: std::net::SocketAddr, probe: &serde_json::Value) {
    let start = Instant::now();
    loop {
        let (status, body) = get(viewer, "/report");
        let report: serde_json::Value = serde_json::from_slice(&body).unwrap_or_default();
        let same_robots = report["robots"].as_array().is_some_and(|drawn| {
            let probed = probe["robots"].as_array().unwrap();
            drawn.len() == probed.len()
                && drawn.iter().zip(probed).all(|(a, b)| {
                    a["team"] == b["team"]
                        && a["unum"] == b["unum"]
                        && close(&a["torso"], &b["torso"])
                })
        });
        if status == 200 && same_robots && close(&report["ball"], &probe["ball"]) {
            assert_eq!(report["gpu"], probe["gpu"]);
            // The colours read back from the canvas include the field's green.
            let green = |p: &serde_json::Value| {
                let c = |i: usize| p[i].as_i64().unwrap_or(0);
                c(1) > c(0) + 30 && c(1) > c(2) + 30
            };
            assert!(
                report["pixels"]
                    .as_array()
                    .is_some_and(|p| p.iter().any(green)),
                "no green in the pixels read back: {report}"
            );
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no report like the probe {probe}: {status} {report}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Waits up to 10 s for the status line to contain `needle`; returns it.
fn wait_text(browser: &mut Browser, needle: &str) -> String {
    let start = Instant::now();
    loop {
        let text = browser
            .eval("document.getElementById('status').textContent")
            .as_str()
            .unwrap_or_default()
            .to_string();
        if text.contains(needle) || start.elapsed() > Duration::from_secs(10) {
            return text;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Slow (about 15 s): `cargo test -p viewer --release --test browser -- --ignored --nocapture`;
/// `$CHROMIUM_FLAGS` adds flags (another GL backend), `$FPS_WINDOW` (`640x360`) sets the window.
#[test]
#[ignore = "measures the frame rate with 22 robots (about 15 s); run with --ignored"]
fn frame_rate_with_22_robots() {
    let Some(chromium) = chromium() else {
        return;
    };
    let (_game, viewer) = twenty_two_robots_watched();
    let (width, height) = fps_window();
    let mut browser = Browser::open(
        &chromium,
        &format!("http://{}/", viewer.addr),
        width,
        height,
    );
    wait_probe(
        &mut browser,
        Duration::from_secs(30),
        "22 robots drawn",
        |p| p["robots"].as_array().is_some_and(|r| r.len() == 22),
    );
    // Frames drawn over three seconds, while the stream goes on.
    let first = browser.probe();
    let before = first["frames"].as_u64().unwrap();
    let cpu_before = viewer.cpu_seconds();
    let chromium_before = browser.cpu_seconds();
    let start = Instant::now();
    std::thread::sleep(Duration::from_secs(3));
    let probe = browser.probe();
    let chromium_after = browser.cpu_seconds();
    if let (Some(a), Some(b)) = (cpu_before, viewer.cpu_seconds()) {
        println!(
            "spark-viewer used {:.1}% of a core (22 robots, real-time server, one tab)",
            100.0 * (b - a) / start.elapsed().as_secs_f64()
        );
    }
    let after = probe["frames"].as_u64().unwrap();
    let fps = (after - before) as f64 / start.elapsed().as_secs_f64();
    // Milliseconds per frame over the window, from the page's running totals.
    let per_frame = |key: &str| {
        (probe[key].as_f64().unwrap_or(f64::NAN) - first[key].as_f64().unwrap_or(f64::NAN))
            / (after - before).max(1) as f64
    };
    println!(
        "renderer {}; canvas {}; {} draw calls and {} triangles a frame; the page's work per frame {:.1} ms (rendering {:.1} ms, reading JSON {:.1} ms); one frame of JSON {} bytes",
        probe["gpu"],
        probe["size"],
        probe["drawCalls"],
        probe["triangles"],
        per_frame("drawMs"),
        per_frame("renderMs"),
        per_frame("parseMs"),
        get(viewer.addr, "/state").1.len()
    );
    // CPU time per frame, all of Chromium's processes together: unlike the rate, this hardly
    // depends on how busy the machine is, so it compares two pages on a shared machine.
    if let (Some(a), Some(b)) = (chromium_before, chromium_after) {
        println!(
            "Chromium's CPU time per frame (all its processes): {:.1} ms",
            1000.0 * (b - a) / (after - before).max(1) as f64
        );
    }
    println!(
        "page frame rate with 22 robots: {fps:.1} frames/s (headless Chromium, software WebGL)"
    );
    // `FPS_SCREENSHOT=0` leaves it out: without vsync pacing (`CHROMIUM_FLAGS=
    // "--disable-gpu-vsync --disable-frame-rate-limit"`) the page may draw too often for a
    // screenshot to be taken in time.
    if std::env::var("FPS_SCREENSHOT").as_deref() != Ok("0") {
        let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer-22-robots.png");
        std::fs::write(&shot, browser.screenshot()).unwrap();
        println!("screenshot {}", shot.display());
    }
    // Software rendering on a loaded build machine is far from a desktop GPU: this only
    // guards against a page that stalls; the measured rate is what the docs report.
    assert!(fps > 1.0, "{fps:.1} frames/s");
}

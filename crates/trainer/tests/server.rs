//! The trainer's TCP server against real sockets: `RemoteSource` round trips, raw clients that break the
//! protocol (malformed payloads, a huge length prefix, a disconnect in the middle of a frame, out-of-order
//! messages), and proof that the other runners and everything already reported survive each fault.

use sexp::{FrameReader, FrameWriter};
use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};
use trainer::protocol::{ErrorCode, ToRunner};
use trainer::{
    RemoteSource, RewardKind, ServerHandle, ServerOptions, SharedTrainer, StrategyConfig, TaskGrid,
    TaskSource, Trainer, TrainerConfig, TrainerServer,
};

fn serve(strategy: &str) -> ServerHandle {
    let config = TrainerConfig::new(
        StrategyConfig::from_name(strategy).unwrap(),
        RewardKind::Adversarial,
        1000,
        7,
    );
    let trainer = Trainer::new(TaskGrid::distance_direction(), config).unwrap();
    TrainerServer::bind(
        "127.0.0.1:0",
        SharedTrainer::new(trainer),
        ServerOptions::default(),
    )
    .unwrap()
    .spawn()
    .unwrap()
}

/// A client that speaks raw frames, to send what `RemoteSource` never would.
struct Raw {
    reader: FrameReader<TcpStream>,
    writer: FrameWriter<TcpStream>,
}

impl Raw {
    fn connect(server: &ServerHandle) -> Raw {
        let stream = TcpStream::connect(server.address()).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        Raw {
            reader: FrameReader::new(stream.try_clone().unwrap()),
            writer: FrameWriter::new(stream),
        }
    }

    fn send(&mut self, text: &str) {
        self.writer.write_frame(text.as_bytes()).unwrap();
    }

    fn receive(&mut self) -> ToRunner {
        let payload = self.reader.read_frame().unwrap().expect("an answer");
        ToRunner::decode(payload).unwrap()
    }

    fn hello(&mut self) {
        self.send("(hello (protocol sparkrl-trainer 1) (runner raw))");
        assert!(matches!(
            self.receive(),
            ToRunner::Welcome { cells: 252, .. }
        ));
    }

    /// Expects an error with `code`, then the connection closed by the trainer.
    fn expect_error_and_close(&mut self, code: ErrorCode) {
        match self.receive() {
            ToRunner::Error { code: got, detail } => {
                assert_eq!(got, code, "{detail}");
                assert!(!detail.is_empty());
            }
            other => panic!("expected an error, got {other:?}"),
        }
        assert!(
            matches!(self.reader.read_frame(), Ok(None) | Err(_)),
            "the trainer closes the connection after an error"
        );
    }
}

/// Waits until the server has no open connection (the handler threads finished).
fn wait_idle(server: &ServerHandle) {
    let start = Instant::now();
    while server.connections() > 0 {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "connections stay open"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_remote_source_asks_and_reports() {
    let server = serve("scl");
    let mut source = RemoteSource::connect(server.address(), "kick-0").unwrap();
    assert_eq!(source.grid_name(), "distance-direction");
    assert_eq!(source.cells(), 252);
    for k in 0..20 {
        let task = source.next_task().unwrap();
        assert!(task.cell < 252);
        assert_eq!(task, TaskGrid::distance_direction().task(task.cell));
        source.report(&task, k as f64).unwrap();
    }
    // A report without a task is refused locally, without bothering the trainer.
    let task = TaskGrid::distance_direction().task(0);
    assert!(source.report(&task, 1.0).is_err());
    let trainer = server.trainer().lock();
    assert_eq!(trainer.counters().reported, 20);
    assert_eq!(trainer.table().reports().iter().sum::<u64>(), 20);
}

#[test]
fn two_runners_at_once_share_one_trainer() {
    let server = serve("alp");
    let address = server.address();
    let threads: Vec<_> = (0..2)
        .map(|r| {
            std::thread::spawn(move || {
                let mut source = RemoteSource::connect(address, &format!("kick-{r}")).unwrap();
                for k in 0..100 {
                    let task = source.next_task().unwrap();
                    source.report(&task, (k % 10) as f64).unwrap();
                }
                source.runner_id()
            })
        })
        .collect();
    let ids: Vec<u64> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    assert_ne!(ids[0], ids[1]);
    let counters = server.trainer().lock().counters();
    assert_eq!(
        (counters.issued, counters.reported, counters.abandoned),
        (200, 200, 0)
    );
}

#[test]
fn malformed_payloads_close_only_their_connection() {
    let server = serve("random");
    let mut good = RemoteSource::connect(server.address(), "good").unwrap();
    let task = good.next_task().unwrap();
    for bad in [
        "(next",
        "(fly away)",
        "next",
        "(next)(next)",
        "(report (task 1) (cell 2))",
        "(report (task x) (cell 2) (reward 1))",
        "(hello (protocol sparkrl-trainer))",
    ] {
        let mut raw = Raw::connect(&server);
        if bad.starts_with("(report") || bad.starts_with("(next)") {
            raw.hello();
        }
        raw.send(bad);
        raw.expect_error_and_close(ErrorCode::Malformed);
    }
    // Not UTF-8 at all.
    let mut raw = Raw::connect(&server);
    raw.writer.write_frame(&[0xff, 0xfe, 0x28, 0x29]).unwrap();
    raw.expect_error_and_close(ErrorCode::Malformed);
    wait_idle_but(&server, 1);
    // The good runner never noticed.
    good.report(&task, 42.0).unwrap();
    let next = good.next_task().unwrap();
    good.report(&next, 1.0).unwrap();
    assert_eq!(server.trainer().lock().counters().reported, 2);
}

/// Waits until exactly `open` connections remain.
fn wait_idle_but(server: &ServerHandle, open: usize) {
    let start = Instant::now();
    while server.connections() > open {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "connections stay open"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_huge_length_prefix_is_refused_before_allocating() {
    let server = serve("random");
    let mut raw = Raw::connect(&server);
    raw.hello();
    // 4 GiB announced: refused from the prefix alone, no payload needed.
    raw.writer
        .get_mut()
        .write_all(&[0xff, 0xff, 0xff, 0xff])
        .unwrap();
    raw.expect_error_and_close(ErrorCode::Malformed);
    // Just over the 64 KiB maximum: refused too.
    let mut raw = Raw::connect(&server);
    raw.writer
        .get_mut()
        .write_all(&(64 * 1024 + 1u32).to_be_bytes())
        .unwrap();
    raw.expect_error_and_close(ErrorCode::Malformed);
    wait_idle(&server);
    let mut source = RemoteSource::connect(server.address(), "after").unwrap();
    let task = source.next_task().unwrap();
    source.report(&task, 3.0).unwrap();
}

#[test]
fn a_runner_dropping_mid_message_loses_nothing_it_reported() {
    let server = serve("scl");
    let mut other = RemoteSource::connect(server.address(), "other").unwrap();
    let other_task = other.next_task().unwrap();

    let mut raw = Raw::connect(&server);
    raw.hello();
    let mut reported_cells = Vec::new();
    for reward in [80.0, 60.0, 40.0] {
        raw.send("(next)");
        let ToRunner::Task { id, task } = raw.receive() else {
            panic!("expected a task")
        };
        raw.send(&format!(
            "(report (task {id}) (cell {}) (reward {reward}))",
            task.cell
        ));
        assert!(matches!(raw.receive(), ToRunner::Ok { task, .. } if task == id));
        reported_cells.push((task.cell, reward));
    }
    raw.send("(next)");
    let ToRunner::Task { id, task } = raw.receive() else {
        panic!("expected a task")
    };
    // Half a report frame, then the connection drops: the prefix promises more than arrives.
    let payload = format!("(report (task {id}) (cell {}) (reward 99))", task.cell);
    let stream = raw.writer.get_mut();
    stream
        .write_all(&(payload.len() as u32).to_be_bytes())
        .unwrap();
    stream.write_all(&payload.as_bytes()[..10]).unwrap();
    drop(raw);
    wait_idle_but(&server, 1);

    {
        let trainer = server.trainer().lock();
        let counters = trainer.counters();
        assert_eq!(
            counters.reported, 3,
            "the three whole reports stay recorded"
        );
        assert_eq!(counters.abandoned, 1, "the half-reported task is abandoned");
        for (cell, reward) in &reported_cells {
            assert!(trainer.table().reports()[*cell] >= 1);
            // Eq. 1 with a window of 1: the cell observes its last reward (cells may repeat).
            let last = reported_cells
                .iter()
                .rev()
                .find(|(c, _)| c == cell)
                .unwrap()
                .1;
            assert_eq!(trainer.table().observation(*cell), last, "{reward}");
        }
    }
    // The other runner carries on.
    other.report(&other_task, 10.0).unwrap();
    assert_eq!(server.trainer().lock().counters().reported, 4);
}

#[test]
fn out_of_order_messages_are_refused() {
    let server = serve("random");
    let cases: [(&[&str], ErrorCode); 6] = [
        (&["(next)"], ErrorCode::OutOfOrder),
        (
            &["(report (task 1) (cell 0) (reward 1))"],
            ErrorCode::OutOfOrder,
        ),
        (
            &[
                "(hello (protocol sparkrl-trainer 1))",
                "(hello (protocol sparkrl-trainer 1))",
            ],
            ErrorCode::OutOfOrder,
        ),
        (
            &["(hello (protocol sparkrl-trainer 1))", "(next)", "(next)"],
            ErrorCode::OutOfOrder,
        ),
        (
            &[
                "(hello (protocol sparkrl-trainer 1))",
                "(report (task 1) (cell 0) (reward 1))",
            ],
            ErrorCode::OutOfOrder,
        ),
        (
            &["(hello (protocol sparkrl-trainer 2))"],
            ErrorCode::Version,
        ),
    ];
    for (messages, code) in cases {
        let mut raw = Raw::connect(&server);
        for (k, message) in messages.iter().enumerate() {
            raw.send(message);
            if k + 1 < messages.len() {
                assert!(
                    !matches!(raw.receive(), ToRunner::Error { .. }),
                    "{message}"
                );
            }
        }
        raw.expect_error_and_close(code);
    }
    // A report of the held task under another cell, and a reward that is not a number.
    for (report, code) in [
        (
            "(report (task {id}) (cell {wrong}) (reward 1))",
            ErrorCode::OutOfOrder,
        ),
        (
            "(report (task {id}) (cell {cell}) (reward nan))",
            ErrorCode::BadValue,
        ),
        (
            "(report (task {other}) (cell {cell}) (reward 1))",
            ErrorCode::OutOfOrder,
        ),
    ] {
        let mut raw = Raw::connect(&server);
        raw.hello();
        raw.send("(next)");
        let ToRunner::Task { id, task } = raw.receive() else {
            panic!("expected a task")
        };
        let text = report
            .replace("{id}", &id.to_string())
            .replace("{other}", &(id + 1000).to_string())
            .replace("{cell}", &task.cell.to_string())
            .replace("{wrong}", &((task.cell + 1) % 252).to_string());
        raw.send(&text);
        raw.expect_error_and_close(code);
    }
    wait_idle(&server);
    let trainer = server.trainer().lock();
    assert_eq!(
        trainer.counters().reported,
        0,
        "no faulty message changed the trainer"
    );
    assert_eq!(trainer.counters().abandoned, 4);
}

#[test]
fn ddrl_serves_two_runners_in_lockstep_without_waiting() {
    // Two runners that each take a task and only report after both hold one (as a student stepping its
    // environments in lockstep does): a trainer that made the second wait for the first's report would
    // deadlock here.
    let grid = TaskGrid::distance_direction();
    let strategy = StrategyConfig::Ddrl(trainer::strategy::ddrl::DdrlConfig {
        share: 2,
        ..Default::default()
    });
    let config = TrainerConfig::new(strategy, RewardKind::Friendly, 200, 3);
    let learner = trainer::learner::factory().fresh(18, 14, 3).unwrap();
    let trainer = Trainer::with_learner(grid, config, learner).unwrap();
    let server = TrainerServer::bind(
        "127.0.0.1:0",
        SharedTrainer::new(trainer),
        ServerOptions::default(),
    )
    .unwrap()
    .spawn()
    .unwrap();
    let mut a = RemoteSource::connect(server.address(), "a").unwrap();
    let mut b = RemoteSource::connect(server.address(), "b").unwrap();
    for k in 0..100 {
        let ta = a.next_task().unwrap();
        let tb = b.next_task().unwrap();
        b.report(&tb, k as f64).unwrap();
        a.report(&ta, 50.0).unwrap();
    }
    let trainer = server.trainer().lock();
    assert_eq!(trainer.counters().reported, 200);
    let borders = trainer.border_counts().unwrap();
    // Two tasks per decision (99 of the 100 asks per runner are DDRL's; the 100th and 200th are random).
    assert!(
        borders.actions >= 98 && borders.actions <= 101,
        "{borders:?}"
    );
}

#[test]
fn a_silent_connection_is_closed_after_the_hello_timeout_and_a_runner_may_be_silent() {
    let config = TrainerConfig::new(StrategyConfig::Random, RewardKind::Friendly, 10, 1);
    let trainer = Trainer::new(TaskGrid::distance_direction(), config).unwrap();
    let options = ServerOptions {
        hello_timeout: Duration::from_millis(100),
        ..ServerOptions::default()
    };
    let server = TrainerServer::bind("127.0.0.1:0", SharedTrainer::new(trainer), options)
        .unwrap()
        .spawn()
        .unwrap();
    let mut runner = RemoteSource::connect(server.address(), "slow").unwrap();
    let task = runner.next_task().unwrap();
    let mut silent = Raw::connect(&server);
    silent.expect_error_and_close(ErrorCode::OutOfOrder);
    // The runner that said hello may take longer than the timeout for its episode.
    std::thread::sleep(Duration::from_millis(250));
    runner.report(&task, 1.0).unwrap();
    wait_idle_but(&server, 1);
}

//! The kick student's two doors agree: a robot standing in spark-server (TCP: agent port plus the
//! monitor port's trainer commands) and one standing in-process (snapshot reset, typed trainer
//! calls) give the same first observation for the same task, and the TCP door runs whole
//! episodes (stand phase, rest prediction from the monitor stream, a fall and a re-stand).

mod common;

use std::sync::Arc;
use std::time::Duration;

use agent::kick::in_process::InProcessTransport;
use agent::kick::tcp::{TcpOptions, TcpTransport};
use agent::kick::{KickCounters, KickEnv, KickSettings, LAYOUT, OBS_SIZE};
use trainer::{Task, TaskGrid, UniformSource};

/// spark-server in sync mode on free ports with the kick's game settings, in a thread.
fn start_server(settings: &KickSettings) -> common::TestServer {
    common::TestServer::start_with(
        common::sync_config(Duration::from_secs(5)),
        settings.game.sim_config(42),
    )
}

fn env(transport: Box<dyn agent::kick::KickTransport>, settings: &KickSettings) -> KickEnv {
    KickEnv::new(
        settings.clone(),
        transport,
        Box::new(UniformSource::new(TaskGrid::distance_direction(), 1)),
        Arc::new(KickCounters::default()),
    )
}

#[test]
fn both_doors_give_the_same_observation_and_the_tcp_door_runs_episodes() {
    let mut settings = KickSettings::default();
    // Vision noise is random per door; the comparison is of the state, not of the noise.
    settings.game.vision_noise = false;
    let server = start_server(&settings);
    let (agents, monitors) = (server.agents, server.monitors);
    let options = TcpOptions {
        host: agents.ip().to_string(),
        agent_port: agents.port(),
        monitor_port: monitors.port(),
        team: "Kick1".into(),
    };
    let tcp = TcpTransport::connect(&options, &settings).expect("a robot standing over TCP");
    let local = InProcessTransport::new(&settings, 42).expect("a robot standing in-process");
    let mut tcp_env = env(Box::new(tcp), &settings);
    let mut local_env = env(Box::new(local), &settings);
    let task = Task {
        cell: 0,
        distance: 4.0,
        direction_deg: 10.0,
        rel_x: -0.18,
        rel_y: 0.05,
    };
    let (mut a, mut b) = (vec![0.0f32; OBS_SIZE], vec![0.0f32; OBS_SIZE]);
    tcp_env.begin(task, 1, &mut a).expect("TCP begin");
    local_env.begin(task, 1, &mut b).expect("in-process begin");
    let largest = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    println!("largest difference between the doors' first observations: {largest}");
    let mut at = 0;
    for block in LAYOUT {
        for k in at..at + block.len {
            assert!(
                (a[k] - b[k]).abs() < 0.02,
                "{} [{}]: TCP {} in-process {}\nTCP {a:?}\nin-process {b:?}",
                block.name,
                k - at,
                a[k],
                b[k]
            );
        }
        at += block.len;
    }

    // The same scripted kick through both doors sends the ball ahead, about as far.
    let scripted = |env: &mut KickEnv| {
        let mut k = 0;
        env.run_episode(task, 5, |_| {
            let v = agent::kick::scripted::scripted_kick(k, 18);
            k += 1;
            v.iter().map(|x| x / 6.1395).collect()
        })
        .expect("a scripted kick")
    };
    let (over_tcp, local) = (scripted(&mut tcp_env), scripted(&mut local_env));
    println!("scripted kick: TCP {over_tcp:?}\nin-process {local:?}");
    for o in [&over_tcp, &local] {
        assert!(o.rest[0] > 0.5 && o.rest[1].abs() < o.rest[0], "{o:?}");
    }
    let apart = (over_tcp.rest[0] - local.rest[0]).hypot(over_tcp.rest[1] - local.rest[1]);
    assert!(apart < 0.2, "TCP {over_tcp:?} in-process {local:?}");

    // A whole still episode over TCP: it stands, the ball stays.
    let still = tcp_env
        .run_episode(task, 2, |_| vec![0.0; 14])
        .expect("a still episode over TCP");
    assert!(!still.fell && still.survived == 88, "{still:?}");
    assert!(still.rest[0].hypot(still.rest[1]) < 0.1, "{still:?}");
    // A fall, then the next episode stands the robot up again.
    let fall = tcp_env
        .run_episode(task, 3, |_| {
            let mut v = vec![0.0; 14];
            for k in [2, 3, 9, 10] {
                v[k] = 1.0;
            }
            v
        })
        .expect("a falling episode over TCP");
    assert!(fall.fell, "{fall:?}");
    let again = tcp_env
        .run_episode(task, 4, |_| vec![0.0; 14])
        .expect("an episode after the fall");
    assert!(!again.fell, "re-stood after the fall: {again:?}");
    drop(tcp_env);
    server.stop();
}

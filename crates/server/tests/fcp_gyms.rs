//! End to end against FCPCodebase itself (issue 15), where it is installed: with our binaries on
//! PATH as `rcssserver3d` and `simspark` and our configuration files installed and edited as
//! FCPCodebase's `scripts/utils/Server.py` edits them (sync mode on, real time off, cheats on),
//! FCPCodebase's Basic_Run gym trains with Stable-Baselines3's PPO over two servers and its
//! episodes last more than one step, and its Fall gym starts (it asserts that cheats are on).
//!
//! Needs `FCP_DIR` (an FCPCodebase checkout whose C++ modules are built) and `FCP_PYTHON` (a
//! Python with numpy<2, pybind11, psutil, stable-baselines3, gym and shimmy); without them it
//! skips with a message. `FCP_STEPS` sets the training steps (default 2048); the speed it prints
//! is the figure docs/dropin.md reports. See docs/dropin.md for the set-up.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The driver, run with FCPCodebase's folder as the working directory.
const DRIVER: &str = r#"
import json, os, sys, time


def main():
    sys.argv = [sys.argv[0], "-D", "0"]
    steps = int(os.environ.get("FCP_STEPS", "2048"))
    agent_port = int(os.environ["FCP_AGENT_PORT"])
    monitor_port = int(os.environ["FCP_MONITOR_PORT"])
    from scripts.commons.Script import Script
    Script()
    from scripts.commons.Server import Server
    from scripts.gyms.Basic_Run import Basic_Run
    from scripts.gyms.Fall import Fall
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecMonitor

    n_envs = 2
    servers = Server(agent_port, monitor_port, n_envs)  # `rcssserver3d` twice
    single = Server(agent_port + n_envs, monitor_port + n_envs, 1)  # `simspark`
    result = {}
    try:
        def init_env(i):
            return lambda: Basic_Run("localhost", agent_port + i, monitor_port + i, 1, False)
        began = time.time()
        env = VecMonitor(SubprocVecEnv([init_env(i) for i in range(n_envs)]))
        result.update(env_start_seconds=time.time() - began)
        model = PPO("MlpPolicy", env=env, n_steps=1024, batch_size=64, learning_rate=3e-4,
                    device="cpu", verbose=0)
        start = time.time()
        model.learn(total_timesteps=steps)
        elapsed = time.time() - start
        lengths = [int(e["l"]) for e in model.ep_info_buffer]
        # What the two training servers cost: CPU seconds (user + system) per env step.
        import psutil
        cpu = sum(sum(psutil.Process(p.pid).cpu_times()[:2]) for p in servers.rcss_processes)
        result.update(server_cpu_ms_per_step=1000 * cpu / model.num_timesteps,
                      load_average=os.getloadavg()[0])
        env.close()
        result.update(steps=int(model.num_timesteps), seconds=elapsed,
                      steps_per_s=model.num_timesteps / elapsed, episodes=len(lengths),
                      mean_episode_steps=sum(lengths) / max(len(lengths), 1),
                      max_episode_steps=max(lengths, default=0))
        fall = Fall("localhost", agent_port + n_envs, monitor_port + n_envs, 1, False)
        fall.reset()
        fall_steps = 0
        for _ in range(20):
            _, _, done, _ = fall.step(fall.action_space.sample() * 0)
            fall_steps += 1
            if done:
                break
        result.update(fall_steps=fall_steps,
                      fall_head_z=float(fall.player.world.robot.cheat_abs_pos[2]))
        fall.close()
    finally:
        servers.kill()
        single.kill()
    print("RESULT " + json.dumps(result), flush=True)


# The environments' processes import this file again: only the parent runs it.
if __name__ == "__main__":
    main()
"#;

fn replace(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} lacks `{from}`", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

fn number(json: &str, key: &str) -> f64 {
    let start = json
        .find(&format!("\"{key}\": "))
        .unwrap_or_else(|| panic!("{key} missing: {json}"))
        + key.len()
        + 4;
    let end = start + json[start..].find([',', '}']).unwrap();
    json[start..end].trim().parse().unwrap()
}

#[test]
fn fcp_basic_run_trains_and_fall_starts_on_our_servers() {
    let (Some(fcp), Some(python)) = (
        std::env::var_os("FCP_DIR").map(PathBuf::from),
        std::env::var_os("FCP_PYTHON").map(PathBuf::from),
    ) else {
        eprintln!(
            "skipped: set FCP_DIR (an FCPCodebase checkout, C++ modules built) and FCP_PYTHON (a Python with stable-baselines3, gym, shimmy, psutil, numpy<2) to run FCPCodebase's gyms on our server (docs/dropin.md)"
        );
        return;
    };
    let root = std::env::temp_dir().join(format!("spark-fcp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (home, prefix, bin) = (root.join("home"), root.join("prefix"), root.join("bin"));
    for dir in [&home, &bin] {
        std::fs::create_dir_all(dir).unwrap();
    }
    // Our server under the names FCPCodebase launches.
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_rcssserver3d"), bin.join("rcssserver3d"))
        .unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_simspark"), bin.join("simspark")).unwrap();
    let installed = Command::new(env!("CARGO_BIN_EXE_spark-server"))
        .args(["install-config", "--prefix", prefix.to_str().unwrap()])
        .env("HOME", &home)
        .status()
        .unwrap();
    assert!(installed.success());
    // What FCPCodebase's Server.py does for its gyms: sync on, real time off, cheats on.
    let share = prefix.join("share");
    replace(
        &home.join(".simspark/spark.rb"),
        "agentSyncMode = false",
        "agentSyncMode = true",
    );
    replace(
        &share.join("rcssserver3d/rcssserver3d.rb"),
        "enableRealTimeMode = true",
        "enableRealTimeMode = false",
    );
    let neck = share.join("rcssserver3d/rsg/agent/nao/naoneckhead.rsg");
    for what in ["MyPos", "MyOrien", "BallPos"] {
        replace(
            &neck,
            &format!("setSense{what} false"),
            &format!("setSense{what} true"),
        );
    }
    let driver = root.join("driver.py");
    std::fs::write(&driver, DRIVER).unwrap();
    let path = format!(
        "{}:{}:{}",
        bin.display(),
        python.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // Ports of their own, clear of a running server's 3100/3200.
    let base = 20000 + (std::process::id() % 500) as u16 * 10;
    let out = Command::new(&python)
        .arg(&driver)
        .current_dir(&fcp)
        .env("PYTHONPATH", &fcp)
        .env("PATH", path)
        .env("HOME", &home)
        .env("SPARK_SHARE_DIR", &share)
        .env("FCP_AGENT_PORT", base.to_string())
        .env("FCP_MONITOR_PORT", (base + 5).to_string())
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let Some(result) = stdout.lines().find_map(|l| l.strip_prefix("RESULT ")) else {
        panic!("FCPCodebase's run failed:\n{stdout}\n{stderr}");
    };
    eprintln!("FCPCodebase on spark-server: {result}");
    assert!(number(result, "steps") >= 2048.0, "{result}");
    assert!(
        number(result, "mean_episode_steps") > 1.0 && number(result, "max_episode_steps") > 10.0,
        "episodes end at once: are the cheats read? {result}"
    );
    assert!(number(result, "fall_steps") >= 1.0, "{result}");
    assert!(number(result, "fall_head_z") > 0.0, "{result}");
    let _ = std::fs::remove_dir_all(&root);
}

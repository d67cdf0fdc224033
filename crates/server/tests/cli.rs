//! The command line: `--print-config`, `--config FILE`, `--seed`, and the drop-in names.

use std::process::Command;

/// Runs with an empty home and share folder: no configuration files of the machine's.
fn run(binary: &str, args: &[&str]) -> (bool, String, String) {
    let empty = std::env::temp_dir().join(format!("spark-cli-empty-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let out = Command::new(binary)
        .args(args)
        .env("HOME", &empty)
        .env("SPARK_SHARE_DIR", &empty)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn print_config_shows_the_defaults_and_applies_a_file_and_the_seed() {
    let server = env!("CARGO_BIN_EXE_spark-server");
    let (ok, defaults, _) = run(server, &["--print-config"]);
    assert!(ok);
    assert!(defaults.contains("rule_half_time = 300.0"), "{defaults}");
    assert!(defaults.contains("beam_noise_angle = 10.0"));

    let dir = std::env::temp_dir().join(format!("spark-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("game.toml");
    std::fs::write(&file, "rule_half_time = 60.0\nseed = 3\n").unwrap();
    let path = file.to_str().unwrap();
    let (ok, text, _) = run(server, &["--config", path, "--print-config"]);
    assert!(ok);
    assert!(
        text.contains(&format!("rule_half_time = 60.0  # {path}"))
            && text.contains(&format!("seed = 3  # {path}")),
        "{text}"
    );
    let (_, text, _) = run(server, &["--config", path, "--seed", "9", "--print-config"]);
    assert!(
        text.contains("seed = 9  # --seed"),
        "--seed overrides the file"
    );

    std::fs::write(&file, "rule_halftime = 60.0\n").unwrap();
    let (ok, _, errors) = run(server, &["--config", path, "--print-config"]);
    assert!(!ok, "an unknown key is an error");
    assert!(
        errors.contains("rule_halftime") && errors.contains("--print-config"),
        "{errors}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rcssserver3d_and_simspark_are_the_same_program() {
    let (_, original, _) = run(env!("CARGO_BIN_EXE_spark-server"), &["--print-config"]);
    for binary in [
        env!("CARGO_BIN_EXE_rcssserver3d"),
        env!("CARGO_BIN_EXE_simspark"),
    ] {
        let (ok, text, _) = run(binary, &["--print-config"]);
        assert!(ok);
        assert_eq!(text, original);
        let (ok, help, _) = run(binary, &["--help"]);
        assert!(ok && help.contains("--agent-port") && help.contains("--server-port"));
        // The original's flags are accepted.
        let (ok, text, errors) = run(
            binary,
            &[
                "--agent-port",
                "3999",
                "--server-port",
                "3998",
                "--print-config",
            ],
        );
        assert!(ok, "{errors}");
        assert!(
            text.contains("# agent_port = 3999  # --agent-port")
                && text.contains("# monitor_port = 3998  # --server-port"),
            "{text}"
        );
    }
}

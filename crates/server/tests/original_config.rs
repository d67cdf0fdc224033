//! The original's configuration files through the binary: `install-config` writes files in the
//! original's syntax, the edits FCPCodebase's `scripts/utils/Server.py` makes to them (plain
//! text replacements) change every setting it offers, `--print-config` names each value's
//! file and line, `--config` and flags go over the files, and a bad value is an error that
//! names its file and line.

use std::path::{Path, PathBuf};
use std::process::Command;

use soccer::SimConfig;

/// A home and a prefix of its own for each test.
struct Place {
    root: PathBuf,
}

impl Place {
    fn new(name: &str) -> Place {
        let root = std::env::temp_dir().join(format!("spark-orig-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("home")).unwrap();
        Place { root }
    }
    fn home(&self) -> PathBuf {
        self.root.join("home")
    }
    fn prefix(&self) -> PathBuf {
        self.root.join("prefix")
    }
    fn share(&self) -> PathBuf {
        self.prefix().join("share")
    }
    fn rcss(&self, file: &str) -> PathBuf {
        self.share().join("rcssserver3d").join(file)
    }
    fn spark_rb(&self) -> PathBuf {
        self.home().join(".simspark/spark.rb")
    }
    fn run(&self, args: &[&str]) -> (bool, String, String) {
        let out = Command::new(env!("CARGO_BIN_EXE_spark-server"))
            .args(args)
            .env("HOME", self.home())
            .env("SPARK_SHARE_DIR", self.share())
            .output()
            .expect("the binary runs");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }
    fn install(&self) {
        let prefix = self.prefix();
        let (ok, out, err) = self.run(&["install-config", "--prefix", prefix.to_str().unwrap()]);
        assert!(ok, "{err}");
        assert_eq!(out.lines().count(), 4, "{out}");
    }
}

impl Drop for Place {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

/// FCPCodebase's `change_config`: the first occurrence of `from` replaced by `to`.
fn replace(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} lacks `{from}`", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

/// The line of `path` that contains `needle` (1-based).
fn line_of(path: &Path, needle: &str) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn game(printed: &str) -> SimConfig {
    SimConfig::from_toml_str(printed).unwrap()
}

#[test]
fn installed_files_read_back_as_the_defaults_and_are_not_overwritten() {
    let place = Place::new("install");
    place.install();
    let (ok, printed, err) = place.run(&["--print-config"]);
    assert!(ok, "{err}");
    for file in [
        place.spark_rb(),
        place.rcss("rcssserver3d.rb"),
        place.rcss("naosoccersim.rb"),
        place.rcss("rsg/agent/nao/naoneckhead.rsg"),
    ] {
        assert!(
            printed.contains(&format!("# read: {}", file.display())),
            "{printed}"
        );
    }
    assert_eq!(game(&printed), SimConfig::default());
    let soccer = place.rcss("naosoccersim.rb");
    let line = line_of(&soccer, "'RuleHalfTime'");
    assert!(
        printed.contains(&format!(
            "rule_half_time = 300.0  # {}:{line}",
            soccer.display()
        )),
        "{printed}"
    );
    assert!(printed.contains("# sync = false  # "), "{printed}");
    // A second install does not overwrite them; --force does.
    let prefix = place.prefix();
    let (ok, _, err) = place.run(&["install-config", "--prefix", prefix.to_str().unwrap()]);
    assert!(!ok && err.contains("exists"), "{err}");
    let (ok, _, err) = place.run(&[
        "install-config",
        "--prefix",
        prefix.to_str().unwrap(),
        "--force",
    ]);
    assert!(ok, "{err}");
}

#[test]
fn fcp_style_edits_change_every_setting_they_name() {
    let place = Place::new("fcp");
    place.install();
    let (spark, rcss, soccer, neck) = (
        place.spark_rb(),
        place.rcss("rcssserver3d.rb"),
        place.rcss("naosoccersim.rb"),
        place.rcss("rsg/agent/nao/naoneckhead.rsg"),
    );
    // The strings FCPCodebase's Server.py reads and flips, exactly.
    replace(&spark, "agentSyncMode = false", "agentSyncMode = true");
    replace(&spark, "monitorStep = 0.04", "monitorStep = 0.02");
    replace(
        &rcss,
        "enableRealTimeMode = true",
        "enableRealTimeMode = false",
    );
    replace(
        &soccer,
        "addSoccerVar('PenaltyShootout', false)",
        "addSoccerVar('PenaltyShootout', true)",
    );
    replace(
        &soccer,
        " gameControlServer.initControlAspect('SoccerRuleAspect')",
        "#gameControlServer.initControlAspect('SoccerRuleAspect')",
    );
    for (from, to) in [
        ("setSenseMyPos false", "setSenseMyPos true"),
        ("setSenseMyOrien false", "setSenseMyOrien true"),
        ("setSenseBallPos false", "setSenseBallPos true"),
        ("setViewCones 120 120", "setViewCones 360 360"),
        ("addNoise true", "addNoise false"),
    ] {
        replace(&neck, from, to);
    }
    let (ok, printed, err) = place.run(&["--print-config"]);
    assert!(ok, "{err}");
    let config = game(&printed);
    assert_eq!(config.monitor_step, 0.02);
    assert_eq!(config.monitor_interval(), 1);
    assert!(config.penalty_shootout && !config.soccer_rules && !config.vision_noise);
    assert!(config.sense_my_pos && config.sense_my_orien && config.sense_ball_pos);
    assert_eq!(
        (config.view_cone_horizontal, config.view_cone_vertical),
        (360, 360)
    );
    let sync_line = line_of(&spark, "agentSyncMode");
    assert!(
        printed.contains(&format!("# sync = true  # {}:{sync_line}", spark.display())),
        "{printed}"
    );
    let rt_line = line_of(&rcss, "enableRealTimeMode");
    assert!(
        printed.contains(&format!(
            "# real_time = false  # {}:{rt_line}",
            rcss.display()
        )),
        "{printed}"
    );
    let cheat_line = line_of(&neck, "setSenseMyPos");
    assert!(
        printed.contains(&format!(
            "sense_my_pos = true  # {}:{cheat_line}",
            neck.display()
        )),
        "{printed}"
    );
    assert!(printed.contains("soccer_rules = false  # "), "{printed}");
    // --config goes over the files, flags over both.
    let toml = place.root.join("game.toml");
    std::fs::write(&toml, "monitor_step = 0.06\nsense_ball_pos = false\n").unwrap();
    let toml = toml.to_str().unwrap();
    let (ok, printed, err) = place.run(&["--config", toml, "--sync", "false", "--print-config"]);
    assert!(ok, "{err}");
    let config = game(&printed);
    assert_eq!(config.monitor_step, 0.06);
    assert!(!config.sense_ball_pos && config.sense_my_pos);
    assert!(
        printed.contains(&format!("monitor_step = 0.06  # {toml}")),
        "{printed}"
    );
    assert!(printed.contains("# sync = false  # --sync"), "{printed}");
}

#[test]
fn bad_values_are_errors_that_name_the_file_and_line() {
    let place = Place::new("bad");
    let cases: Vec<(PathBuf, &str, &str)> = vec![
        (
            place.spark_rb(),
            "# mine\n$agentSyncMode = maybe\n",
            "spark.rb:2",
        ),
        (place.spark_rb(), "$monitorStep = 0.03\n", "spark.rb:1"),
        (place.spark_rb(), "$agentPort = 70000\n", "spark.rb:1"),
        (
            place.rcss("rcssserver3d.rb"),
            "\n\n$enableRealTimeMode = 1\n",
            "rcssserver3d.rb:3",
        ),
        (
            place.rcss("naosoccersim.rb"),
            "addSoccerVar('RuleHalfTime', true)\n",
            "naosoccersim.rb:1",
        ),
        (
            place.rcss("naosoccersim.rb"),
            "addSoccerVar('FieldLength', $length)\n",
            "naosoccersim.rb:1",
        ),
        (
            place.rcss("rsg/agent/nao/naoneckhead.rsg"),
            "(RSG 0 1)\n(\n (nd RestrictedVisionPerceptor\n  (setViewCones 120)\n ))\n",
            "naoneckhead.rsg:4",
        ),
        (
            place.rcss("rsg/agent/nao/naoneckhead.rsg"),
            "(RSG 0 1)\n(\n (nd RestrictedVisionPerceptor\n  (setSenseMyPos yes)\n ))\n",
            "naoneckhead.rsg:4",
        ),
        (
            place.rcss("rsg/agent/nao/naoneckhead.rsg"),
            "(RSG 0 1)\n(\n (nd RestrictedVisionPerceptor\n  (setViewCones 0 120)\n ))\n",
            "naoneckhead.rsg:4",
        ),
    ];
    for (path, text, expected) in cases {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        let (ok, _, err) = place.run(&["--print-config"]);
        assert!(!ok, "{text:?} was accepted");
        assert!(err.contains(expected), "{text:?}: {err}");
        std::fs::remove_file(&path).unwrap();
    }
    // With the bad files gone, the defaults.
    let (ok, printed, _) = place.run(&["--print-config"]);
    assert!(ok && printed.contains("# the original's files read: none found"));
}

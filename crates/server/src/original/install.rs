//! `spark-server install-config`: writes our own configuration files in the original's syntax
//! and places, with our defaults, so that tools which edit rcssserver3d's files in place (by
//! replacing `agentSyncMode = false` with `agentSyncMode = true` and the like) find the lines
//! they look for. Written from the format, for this server: only the settings it reads.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use soccer::SimConfig;

use super::soccer_vars;

/// A file that could not be written, or one already there.
#[derive(Debug, thiserror::Error)]
pub enum InstallError {
    /// The file exists (another installation's, perhaps); `--force` overwrites it.
    #[error("{0} exists: not overwritten (--force replaces it)")]
    Exists(PathBuf),
    /// Writing failed.
    #[error("writing {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        error: std::io::Error,
    },
}

/// The files `install` writes and their contents: under `<prefix>/share/rcssserver3d/` and
/// `<home>/.simspark/spark.rb`.
pub fn files(prefix: &Path, home: &Path) -> Vec<(PathBuf, String)> {
    let share = prefix.join("share").join("rcssserver3d");
    vec![
        (home.join(".simspark").join("spark.rb"), spark_rb()),
        (share.join("rcssserver3d.rb"), rcssserver3d_rb()),
        (share.join("naosoccersim.rb"), naosoccersim_rb()),
        (
            share
                .join("rsg")
                .join("agent")
                .join("nao")
                .join("naoneckhead.rsg"),
            naoneckhead_rsg(),
        ),
    ]
}

/// Writes the files; existing ones only with `force`. Returns the paths written.
pub fn install(prefix: &Path, home: &Path, force: bool) -> Result<Vec<PathBuf>, InstallError> {
    let files = files(prefix, home);
    if !force && let Some((path, _)) = files.iter().find(|(p, _)| p.exists()) {
        return Err(InstallError::Exists(path.clone()));
    }
    let mut written = Vec::new();
    for (path, text) in files {
        let io = |error| InstallError::Io {
            path: path.clone(),
            error,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        std::fs::write(&path, text).map_err(io)?;
        written.push(path);
    }
    Ok(written)
}

fn spark_rb() -> String {
    let config = SimConfig::default();
    format!(
        "# spark-server's per-user settings, in the syntax of SimSpark's spark.rb.\n\
         # spark-server reads these assignments as data (it runs no Ruby).\n\
         \n\
         # true: step when every agent has sent (syn); false: real time.\n\
         $agentSyncMode = false\n\
         # Seconds between monitor messages (a multiple of the 0.02 s cycle).\n\
         $monitorStep = {}\n\
         $agentPort = 3100\n\
         $serverPort = 3200\n",
        ruby_float(config.monitor_step)
    )
}

fn rcssserver3d_rb() -> String {
    "# spark-server's simulation settings, in the syntax of rcssserver3d.rb.\n\
     \n\
     # true: a cycle takes at least 20 ms; false: as fast as the agents go (with sync mode).\n\
     $enableRealTimeMode = true\n"
        .to_string()
}

fn naosoccersim_rb() -> String {
    let table = toml::Table::try_from(SimConfig::default()).unwrap_or_default();
    let mut text = String::from(
        "# spark-server's game settings, in the syntax of rcssserver3d's naosoccersim.rb.\n\
         # Each addSoccerVar line is read as data; a commented-out line keeps the default.\n\
         \n",
    );
    for (key, name) in soccer_vars() {
        if let Some(value) = table.get(&key) {
            let _ = writeln!(text, "addSoccerVar('{name}', {})", ruby_literal(value));
        }
    }
    text.push_str(
        "\n# The referee: play modes, fouls, goals; comment the call out to switch it off.\n\
         def initSoccerAspects\n  \
           gameControlServer.initControlAspect('SoccerRuleAspect')\n\
         end\n",
    );
    text
}

fn naoneckhead_rsg() -> String {
    let config = SimConfig::default();
    let b = |v: bool| if v { "true" } else { "false" };
    format!(
        "; spark-server's NAO camera settings, in the syntax of rcssserver3d's naoneckhead.rsg.\n\
         ; Only the vision perceptor's calls are read; the robot itself is built in.\n\
         (RSG 0 1)\n\
         (\n    \
             (nd Transform\n        \
                 (setName head)\n        \
                 (nd RestrictedVisionPerceptor\n            \
                     (setViewCones {} {})\n            \
                     (setSenseMyPos {})\n            \
                     (setSenseMyOrien {})\n            \
                     (setSenseBallPos {})\n            \
                     (setStaticSenseAxis false)\n            \
                     (addNoise {})\n            \
                     (setInterval 3)\n            \
                     (setSenseLine true)\n        \
                 )\n    \
             )\n\
         )\n",
        config.view_cone_horizontal,
        config.view_cone_vertical,
        b(config.sense_my_pos),
        b(config.sense_my_orien),
        b(config.sense_ball_pos),
        b(config.vision_noise),
    )
}

fn ruby_float(f: f64) -> String {
    if f.fract() == 0.0 && f.abs() < 1e15 {
        format!("{f:.1}")
    } else {
        format!("{f}")
    }
}

fn ruby_literal(value: &toml::Value) -> String {
    match value {
        toml::Value::Float(f) => ruby_float(*f),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::String(s) => format!("'{s}'"),
        other => other.to_string(),
    }
}

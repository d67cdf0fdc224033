//! The original's configuration files, read as rcssserver3d reads them, so that tools which
//! configure the original by editing its files (FCPCodebase's `scripts/utils/Server.py`) configure
//! this server the same way. Read as data, never run:
//!
//! - `spark.rb`: `$agentSyncMode`, `$monitorStep`, `$agentPort`, `$serverPort`;
//! - `rcssserver3d.rb`: `$enableRealTimeMode`;
//! - `naosoccersim.rb`: every `addSoccerVar('Name', value)` of a variable our game configuration
//!   has, and whether `gameControlServer.initControlAspect('SoccerRuleAspect')` is there (not
//!   commented out): the referee;
//! - `rsg/agent/nao/naoneckhead.rsg`: the `RestrictedVisionPerceptor`'s `setViewCones`,
//!   `setSenseMyPos`, `setSenseMyOrien`, `setSenseBallPos` and `addNoise`.
//!
//! [`lookup`] says where they are looked for; [`install`] writes our own.

pub mod install;
pub mod lookup;
pub mod rsg;
pub mod ruby;

use std::fmt;
use std::path::{Path, PathBuf};

use soccer::{ConfigError, ConfigLayers};

pub use lookup::{Found, Lookup};
use ruby::{RubyValue, StatementKind};

/// A value and where it came from (`file:line`).
#[derive(Clone, Debug, PartialEq)]
pub struct Sourced<T> {
    /// The value.
    pub value: T,
    /// Where it came from.
    pub source: String,
}

/// What the original's files say.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OriginalConfig {
    /// The files read, in order.
    pub read: Vec<PathBuf>,
    /// `$agentSyncMode`.
    pub sync: Option<Sourced<bool>>,
    /// `$enableRealTimeMode`.
    pub real_time: Option<Sourced<bool>>,
    /// `$agentPort`.
    pub agent_port: Option<Sourced<u16>>,
    /// `$serverPort`.
    pub monitor_port: Option<Sourced<u16>>,
    /// Game settings: a [`soccer::SimConfig`] key, its value and its source.
    pub game: Vec<(String, toml::Value, String)>,
    /// Settings read but not acted on, to be logged.
    pub warnings: Vec<String>,
}

/// A file that could not be read, or a value in it that is wrong.
#[derive(Debug, thiserror::Error)]
pub struct OriginalConfigError {
    /// The file.
    pub file: PathBuf,
    /// The line, if the problem is on one.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for OriginalConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}: {}", self.file.display(), self.message),
            None => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

/// `naosoccersim.rb` variables are matched to our keys ignoring case and underscores
/// (`Min2PlDistance` is `min_2pl_distance`); these keys are not script variables.
const NOT_SOCCER_VARS: &[&str] = &[
    "seed",
    "max_players_per_team",
    "vision_noise",
    "sense_my_pos",
    "sense_my_orien",
    "sense_ball_pos",
    "view_cone_horizontal",
    "view_cone_vertical",
    "soccer_rules",
    "monitor_step",
];

/// The `naosoccersim.rb` variables our configuration has: (key, the original's spelling).
pub fn soccer_vars() -> Vec<(String, String)> {
    let table = toml::Table::try_from(soccer::SimConfig::default()).unwrap_or_default();
    table
        .keys()
        .filter(|k| !NOT_SOCCER_VARS.contains(&k.as_str()))
        .map(|k| (k.clone(), original_spelling(k)))
        .collect()
}

/// `rule_half_time` as the original spells it: `RuleHalfTime`.
fn original_spelling(key: &str) -> String {
    match key {
        "min_2pl_distance" => "Min2PlDistance".into(),
        "min_3pl_distance" => "Min3PlDistance".into(),
        "beam_noise_xy" => "BeamNoiseXY".into(),
        _ => key
            .split('_')
            .map(|part| {
                let mut chars = part.chars();
                chars.next().map_or_else(String::new, |c| {
                    c.to_ascii_uppercase().to_string() + chars.as_str()
                })
            })
            .collect(),
    }
}

fn squash(name: &str) -> String {
    name.chars()
        .filter(|c| *c != '_')
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

impl OriginalConfig {
    /// Finds and reads the files `lookup` names.
    pub fn load(lookup: &Lookup) -> Result<OriginalConfig, OriginalConfigError> {
        Self::read_found(&lookup.find())
    }

    /// Reads the files found.
    pub fn read_found(found: &Found) -> Result<OriginalConfig, OriginalConfigError> {
        let mut config = OriginalConfig::default();
        if let Some(path) = &found.spark_rb {
            config.read_spark_rb(path)?;
        }
        if let Some(path) = &found.rcssserver3d_rb {
            config.read_rcssserver3d_rb(path)?;
        }
        if let Some(path) = &found.naosoccersim_rb {
            config.read_naosoccersim_rb(path)?;
        }
        if let Some(path) = &found.naoneckhead_rsg {
            config.read_naoneckhead_rsg(path)?;
        }
        Ok(config)
    }

    /// Lays the game settings over `layers`.
    pub fn apply_game(&self, layers: &mut ConfigLayers) -> Result<(), ConfigError> {
        for (key, value, source) in &self.game {
            layers.set(key, value.clone(), source)?;
        }
        Ok(())
    }

    fn read(&mut self, path: &Path) -> Result<String, OriginalConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| OriginalConfigError {
            file: path.to_path_buf(),
            line: None,
            message: format!("cannot be read: {e}"),
        })?;
        self.read.push(path.to_path_buf());
        Ok(text)
    }

    fn read_spark_rb(&mut self, path: &Path) -> Result<(), OriginalConfigError> {
        let text = self.read(path)?;
        for statement in ruby::statements(&text) {
            let StatementKind::Assign { name, value } = statement.kind else {
                continue;
            };
            let at = Place::new(path, statement.line);
            match name {
                "agentSyncMode" => self.sync = Some(at.sourced(at.bool(name, value)?)),
                "agentPort" => self.agent_port = Some(at.sourced(at.port(name, value)?)),
                "serverPort" => self.monitor_port = Some(at.sourced(at.port(name, value)?)),
                "monitorStep" => {
                    let step = at.value(name, value)?.to_toml();
                    self.game.push(("monitor_step".into(), step, at.source()));
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn read_rcssserver3d_rb(&mut self, path: &Path) -> Result<(), OriginalConfigError> {
        let text = self.read(path)?;
        for statement in ruby::statements(&text) {
            if let StatementKind::Assign {
                name: name @ "enableRealTimeMode",
                value,
            } = statement.kind
            {
                let at = Place::new(path, statement.line);
                self.real_time = Some(at.sourced(at.bool(name, value)?));
            }
        }
        Ok(())
    }

    fn read_naosoccersim_rb(&mut self, path: &Path) -> Result<(), OriginalConfigError> {
        let text = self.read(path)?;
        let vars = soccer_vars();
        let mut rules_at = None;
        for statement in ruby::statements(&text) {
            let StatementKind::Call { callee, args } = statement.kind else {
                continue;
            };
            let at = Place::new(path, statement.line);
            match (callee, args.as_slice()) {
                ("addSoccerVar", [name, value]) => {
                    let RubyValue::Str(name) = at.value("addSoccerVar's name", name)? else {
                        return Err(at.error(format!(
                            "addSoccerVar's name must be a quoted string, not {name}"
                        )));
                    };
                    let Some((key, _)) = vars.iter().find(|(key, _)| squash(key) == squash(&name))
                    else {
                        tracing::debug!(file = %path.display(), name, "soccer variable we do not use: passed over");
                        continue;
                    };
                    let value = at.value(&name, value)?.to_toml();
                    self.game.push((key.clone(), value, at.source()));
                }
                ("addSoccerVar", _) => {
                    return Err(at.error("addSoccerVar takes a name and a value".into()));
                }
                ("gameControlServer.initControlAspect", [aspect])
                    if at.value("initControlAspect's aspect", aspect)?
                        == RubyValue::Str("SoccerRuleAspect".into()) =>
                {
                    rules_at = Some(at.source());
                }
                _ => {}
            }
        }
        let (on, source) = match rules_at {
            Some(source) => (true, source),
            None => (
                false,
                format!(
                    "{}: no gameControlServer.initControlAspect('SoccerRuleAspect')",
                    path.display()
                ),
            ),
        };
        self.game
            .push(("soccer_rules".into(), toml::Value::Boolean(on), source));
        Ok(())
    }

    fn read_naoneckhead_rsg(&mut self, path: &Path) -> Result<(), OriginalConfigError> {
        let text = self.read(path)?;
        let calls = rsg::node_calls(&text, "RestrictedVisionPerceptor").map_err(|message| {
            OriginalConfigError {
                file: path.to_path_buf(),
                line: None,
                message: format!("is not a readable scene description: {message}"),
            }
        })?;
        for call in calls {
            let at = Place::new(path, call.line);
            let method = call.method.as_str();
            let flag = |key: &str| -> Result<(String, toml::Value, String), OriginalConfigError> {
                match call.args.as_slice() {
                    [rsg::RsgArg::Symbol(s)] if s == "true" || s == "false" => {
                        Ok((key.into(), toml::Value::Boolean(s == "true"), at.source()))
                    }
                    _ => Err(at.error(format!("({method} ...) takes true or false"))),
                }
            };
            match method {
                "setSenseMyPos" => self.game.push(flag("sense_my_pos")?),
                "setSenseMyOrien" => self.game.push(flag("sense_my_orien")?),
                "setSenseBallPos" => self.game.push(flag("sense_ball_pos")?),
                "addNoise" => self.game.push(flag("vision_noise")?),
                "setViewCones" => {
                    let [rsg::RsgArg::Number(h), rsg::RsgArg::Number(v)] = call.args.as_slice()
                    else {
                        return Err(
                            at.error("(setViewCones H V) takes two numbers of degrees".into())
                        );
                    };
                    for (key, degrees) in [("view_cone_horizontal", h), ("view_cone_vertical", v)] {
                        if degrees.fract() != 0.0 || *degrees < 0.0 {
                            return Err(at.error(format!(
                                "setViewCones takes whole degrees, not {degrees}"
                            )));
                        }
                        self.game.push((
                            key.into(),
                            toml::Value::Integer(*degrees as i64),
                            at.source(),
                        ));
                    }
                }
                "setInterval" if call.args != [rsg::RsgArg::Number(3.0)] => {
                    self.warnings.push(format!(
                        "{}: (setInterval {}) is not supported: vision is sent every third cycle",
                        at.source(),
                        join(&call.args)
                    ))
                }
                "setStaticSenseAxis" | "setSenseLine" => {
                    let supported = if method == "setSenseLine" {
                        "true"
                    } else {
                        "false"
                    };
                    if join(&call.args) != supported {
                        self.warnings.push(format!(
                            "{}: ({method} {}) is not supported: only {supported}",
                            at.source(),
                            join(&call.args)
                        ));
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}

fn join(args: &[rsg::RsgArg]) -> String {
    args.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

/// A line of a file, for values and errors.
struct Place<'a> {
    file: &'a Path,
    line: usize,
}

impl<'a> Place<'a> {
    fn new(file: &'a Path, line: usize) -> Self {
        Place { file, line }
    }

    fn source(&self) -> String {
        format!("{}:{}", self.file.display(), self.line)
    }

    fn sourced<T>(&self, value: T) -> Sourced<T> {
        Sourced {
            value,
            source: self.source(),
        }
    }

    fn error(&self, message: String) -> OriginalConfigError {
        OriginalConfigError {
            file: self.file.to_path_buf(),
            line: Some(self.line),
            message,
        }
    }

    fn value(&self, name: &str, text: &str) -> Result<RubyValue, OriginalConfigError> {
        ruby::value(text).map_err(|e| self.error(format!("{name}: {e}")))
    }

    fn bool(&self, name: &str, text: &str) -> Result<bool, OriginalConfigError> {
        match self.value(name, text)? {
            RubyValue::Bool(b) => Ok(b),
            _ => Err(self.error(format!("{name} must be true or false, not {text}"))),
        }
    }

    fn port(&self, name: &str, text: &str) -> Result<u16, OriginalConfigError> {
        match self.value(name, text)? {
            RubyValue::Integer(p) if (0..=65535).contains(&p) => Ok(p as u16),
            _ => Err(self.error(format!(
                "{name} must be a port number, 0 to 65535, not {text}"
            ))),
        }
    }
}

//! Where the original's configuration files are, searched in rcssserver3d's order:
//!
//! 1. `spark.rb`: `--init-script-prefix DIR` first, then the per-user copy
//!    `~/.simspark/spark.rb` (rcssserver3d copies it there on its first run and reads that copy
//!    from then on), then `<share>/simspark/spark.rb`.
//! 2. `rcssserver3d.rb`: `--script-path FILE`, else `<share>/rcssserver3d/rcssserver3d.rb`.
//! 3. `naosoccersim.rb` beside the `rcssserver3d.rb` that was found, else in
//!    `<share>/rcssserver3d/`.
//! 4. `naoneckhead.rsg`: `<share>/rcssserver3d/rsg/agent/nao/naoneckhead.rsg`.
//!
//! `<share>` is `--share-dir DIR` or `SPARK_SHARE_DIR` when given, else the first of
//! `/usr/local/share` and `/usr/share` that has an `rcssserver3d` folder (as FCPCodebase looks).

use std::path::{Path, PathBuf};

/// The environment variable that names the share directory (like `--share-dir`).
pub const SHARE_DIR_ENV: &str = "SPARK_SHARE_DIR";

/// Where to look.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lookup {
    /// The home directory (its `.simspark` folder holds the per-user `spark.rb`).
    pub home: Option<PathBuf>,
    /// The share directories to try, in order (the first with an `rcssserver3d` folder wins).
    pub share_dirs: Vec<PathBuf>,
    /// `--init-script-prefix`: a folder searched first for `spark.rb`.
    pub init_script_prefix: Option<PathBuf>,
    /// `--script-path`: the `rcssserver3d.rb` to read.
    pub script_path: Option<PathBuf>,
}

/// The files found (`None`: not there, the built-in defaults stand).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Found {
    /// `spark.rb`.
    pub spark_rb: Option<PathBuf>,
    /// `rcssserver3d.rb`.
    pub rcssserver3d_rb: Option<PathBuf>,
    /// `naosoccersim.rb`.
    pub naosoccersim_rb: Option<PathBuf>,
    /// `naoneckhead.rsg`.
    pub naoneckhead_rsg: Option<PathBuf>,
}

impl Lookup {
    /// The lookup of this process: `$HOME`, and `share_dir` (the flag), else
    /// `SPARK_SHARE_DIR`, else the installed places.
    pub fn from_env(share_dir: Option<PathBuf>) -> Lookup {
        let share_dirs =
            match share_dir.or_else(|| std::env::var_os(SHARE_DIR_ENV).map(PathBuf::from)) {
                Some(dir) => vec![dir],
                None => vec!["/usr/local/share".into(), "/usr/share".into()],
            };
        Lookup {
            home: std::env::var_os("HOME").map(PathBuf::from),
            share_dirs,
            init_script_prefix: None,
            script_path: None,
        }
    }

    /// The `rcssserver3d` folder of the first share directory that has one.
    pub fn rcssserver3d_dir(&self) -> Option<PathBuf> {
        self.share_dirs
            .iter()
            .map(|d| d.join("rcssserver3d"))
            .find(|d| d.is_dir())
    }

    /// Finds the files.
    pub fn find(&self) -> Found {
        let file = |p: PathBuf| p.is_file().then_some(p);
        let spark_rb = self
            .init_script_prefix
            .iter()
            .map(|d| d.join("spark.rb"))
            .chain(
                self.home
                    .iter()
                    .map(|h| h.join(".simspark").join("spark.rb")),
            )
            .chain(
                self.share_dirs
                    .iter()
                    .map(|d| d.join("simspark").join("spark.rb")),
            )
            .find_map(file);
        let share = self.rcssserver3d_dir();
        let rcssserver3d_rb = match &self.script_path {
            Some(path) => file(path.clone()),
            None => share.as_ref().and_then(|d| file(d.join("rcssserver3d.rb"))),
        };
        let beside = rcssserver3d_rb
            .as_deref()
            .and_then(Path::parent)
            .map(|d| d.join("naosoccersim.rb"));
        let naosoccersim_rb = beside
            .into_iter()
            .chain(share.iter().map(|d| d.join("naosoccersim.rb")))
            .find_map(file);
        let naoneckhead_rsg = share
            .as_ref()
            .and_then(|d| file(d.join("rsg/agent/nao/naoneckhead.rsg")));
        Found {
            spark_rb,
            rcssserver3d_rb,
            naosoccersim_rb,
            naoneckhead_rsg,
        }
    }
}

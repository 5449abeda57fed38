//! Why a command failed, as the user reads it.

use sil::config::ConfigError;
use sil::engine::HarnessError;
use sil::report::plot::PlotError;
use sil::studies::shard::MergeError;
use std::error::Error;
use std::fmt;
use std::path::{Path, PathBuf};

/// Why a command failed.
#[derive(Debug)]
pub enum CliError {
    /// The configuration could not be used.
    Config(ConfigError),
    /// A harness could not be made or a case not be run.
    Harness(HarnessError),
    /// `--scenario` names no scenario of the configuration.
    NoScenario(u32),
    /// Arguments that do not go together (the message names them and says why).
    Usage(&'static str),
    /// An output file could not be written.
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The JSON of a run could not be made.
    Json(serde_json::Error),
    /// The CSV of a sweep could not be written.
    Csv {
        /// The file.
        path: PathBuf,
        /// Why.
        source: csv::Error,
    },
    /// An input file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A shard's manifest is not one.
    Manifest {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// A shard's CSV could not be read.
    CsvRead {
        /// The file.
        path: PathBuf,
        /// Why.
        source: csv::Error,
    },
    /// Shards do not fit together.
    Merge(MergeError),
    /// A V2X profile could not be loaded.
    Profile(sil::link::v2x_feed::ProfileLoadError),
    /// A sweep's V2X axes cannot be run.
    SweepV2x(sil::studies::sweep::SweepV2xError),
    /// An input of `sil report` is not what its study writes (the message says why).
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
    /// An OpenSCENARIO file is outside the subset the SIL reads.
    OpenScenario {
        /// The file.
        path: PathBuf,
        /// Why (naming the element).
        source: sil::model::openscenario::import::ImportError,
    },
    /// A drawing could not be made.
    Plot {
        /// The file.
        path: PathBuf,
        /// Why.
        source: PlotError,
    },
}

impl CliError {
    /// Writing `path` failed.
    pub fn write(path: &Path, source: std::io::Error) -> CliError {
        CliError::Write {
            path: path.to_owned(),
            source,
        }
    }

    /// Drawing `path` failed.
    pub fn plot(path: &Path, source: PlotError) -> CliError {
        CliError::Plot {
            path: path.to_owned(),
            source,
        }
    }

    /// Reading `path` failed.
    pub fn read(path: &Path, source: std::io::Error) -> CliError {
        CliError::Read {
            path: path.to_owned(),
            source,
        }
    }

    /// The manifest `path` does not parse.
    pub fn manifest(path: &Path, source: serde_json::Error) -> CliError {
        CliError::Manifest {
            path: path.to_owned(),
            source,
        }
    }

    /// Reading the CSV `path` failed.
    pub fn csv_read(path: &Path, source: csv::Error) -> CliError {
        CliError::CsvRead {
            path: path.to_owned(),
            source,
        }
    }

    /// Writing the CSV `path` failed.
    pub fn csv(path: &Path, source: csv::Error) -> CliError {
        CliError::Csv {
            path: path.to_owned(),
            source,
        }
    }

    /// The message and its causes, as one line: `what: why: why`. A cause whose text the
    /// message already holds is left out.
    pub fn report(&self) -> String {
        let mut line = self.to_string().trim_end().to_owned();
        let mut cause = self.source();
        while let Some(c) = cause {
            let text = c.to_string().trim_end().to_owned();
            if !line.contains(&text) {
                line.push_str(": ");
                line.push_str(&text);
            }
            cause = c.source();
        }
        line
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Config(e) => e.fmt(f),
            CliError::Harness(e) => e.fmt(f),
            CliError::NoScenario(id) => write!(
                f,
                "--scenario {id}: no such scenario in the configuration (the paper's are 1…35)"
            ),
            CliError::Usage(why) => f.write_str(why),
            CliError::Write { path, .. } => write!(f, "cannot write {}", path.display()),
            CliError::Json(_) => f.write_str("cannot make the JSON"),
            CliError::Csv { path, .. } => write!(f, "cannot write {}", path.display()),
            CliError::Read { path, .. } => write!(f, "cannot read {}", path.display()),
            CliError::Manifest { path, .. } => {
                write!(f, "{} is not a shard manifest", path.display())
            }
            CliError::CsvRead { path, .. } => write!(f, "cannot read {}", path.display()),
            CliError::Merge(e) => e.fmt(f),
            CliError::Profile(e) => e.fmt(f),
            CliError::SweepV2x(e) => e.fmt(f),
            CliError::Plot { path, .. } => write!(f, "cannot draw {}", path.display()),
            CliError::Input { path, why } => write!(f, "{}: {why}", path.display()),
            CliError::OpenScenario { path, .. } => {
                write!(f, "cannot read {} as a case", path.display())
            }
        }
    }
}

impl Error for CliError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        match self {
            CliError::Config(e) => e.source(),
            CliError::Harness(e) => e.source(),
            CliError::NoScenario(_) | CliError::Usage(_) | CliError::Input { .. } => None,
            CliError::Write { source, .. } => Some(source),
            CliError::Json(e) => Some(e),
            CliError::Csv { source, .. } => Some(source),
            CliError::Read { source, .. } => Some(source),
            CliError::Manifest { source, .. } => Some(source),
            CliError::CsvRead { source, .. } => Some(source),
            CliError::Merge(_) | CliError::Profile(_) | CliError::SweepV2x(_) => None,
            CliError::Plot { source, .. } => Some(source),
            CliError::OpenScenario { source, .. } => Some(source),
        }
    }
}

impl From<ConfigError> for CliError {
    fn from(e: ConfigError) -> CliError {
        CliError::Config(e)
    }
}

impl From<HarnessError> for CliError {
    fn from(e: HarnessError) -> CliError {
        CliError::Harness(e)
    }
}

impl From<sil::link::v2x_feed::ProfileLoadError> for CliError {
    fn from(e: sil::link::v2x_feed::ProfileLoadError) -> CliError {
        CliError::Profile(e)
    }
}

impl From<MergeError> for CliError {
    fn from(e: MergeError) -> CliError {
        CliError::Merge(e)
    }
}

impl From<serde_json::Error> for CliError {
    fn from(e: serde_json::Error) -> CliError {
        CliError::Json(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sil::config::Config;

    #[test]
    fn the_user_reads_the_message_and_its_causes_on_one_line() {
        let missing = Path::new("no/such/dir/sil.toml");
        let e = CliError::from(Config::load(missing).unwrap_err());
        let line = e.report();
        assert!(
            line.starts_with("cannot read no/such/dir/sil.toml: "),
            "{line}"
        );
        assert!(!line.contains("Read {"), "no Debug text: {line}");
        assert_eq!(
            CliError::NoScenario(36).report(),
            "--scenario 36: no such scenario in the configuration (the paper's are 1…35)"
        );
        let e = CliError::plot(Path::new("f.svg"), PlotError::NoMediumRows);
        assert_eq!(
            e.report(),
            "cannot draw f.svg: the report has no medium-set rows to plot"
        );
    }
}

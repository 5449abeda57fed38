//! What can go wrong on the host side of the PIL.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Why a `pil-host` command failed.
#[derive(Debug)]
pub enum Error {
    /// The command line is not one of the commands.
    Usage(&'static str),
    /// A file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: io::Error,
    },
    /// A JSON file (the SIL's recording) did not parse, or JSON could not be written.
    Json {
        /// The file.
        path: PathBuf,
        /// What serde_json said.
        source: serde_json::Error,
    },
    /// The budgets file did not parse.
    Toml {
        /// The file.
        path: PathBuf,
        /// What the TOML parser said.
        source: toml::de::Error,
    },
    /// A PIL file's framing is broken (magic, length prefix, truncation).
    Frame {
        /// The file (`traces.bin`, `outputs.bin`, …).
        file: &'static str,
        /// What is wrong.
        source: pil_trace::Error,
    },
    /// A frame of a PIL file is not a postcard value of the expected type.
    Postcard {
        /// The file.
        file: &'static str,
        /// What postcard said.
        source: postcard::Error,
    },
    /// A line of a SIL candump log.
    Log {
        /// The log.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// What is wrong with it.
        kind: LogError,
    },
    /// A case's parameters do not validate.
    Params {
        /// The case.
        case: u32,
        /// Which parameter.
        source: controller::params::ParamError,
    },
    /// The full-load cycle cannot be encoded as frames.
    FullLoad(brake_can_bridge::RangeError),
    /// The firmware image is not an ELF this reads.
    Elf(ElfError),
    /// The trace has a cycle before its first case.
    CycleBeforeCase,
    /// `report.bin` holds no report.
    EmptyReport,
    /// An output line of the host's run of the task failed (its lines cannot: a bug).
    HostLine(fw_app::Line),
    /// The target image's name has no table in the budgets file or no scalar part
    /// (`-f32`, `-fixed`).
    Target(String),
    /// The SIL's cases do not cover what the PIL must: each missing part.
    CaseMix(Vec<String>),
    /// The PIL failed: each check that did.
    Checks(Vec<String>),
}

/// What is wrong with a line of a candump log.
#[derive(Debug)]
pub enum LogError {
    /// Not a candump line.
    Parse(brake_can_bridge::candump::ParseError),
    /// Not a standard-id data frame.
    NotStandardData,
    /// Its time is before the previous line's.
    TimeBackwards,
    /// More input frames in one slot than a trace cycle holds.
    TooManyFrames,
}

/// Why an ELF file cannot be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElfError {
    /// Not a little-endian ELF32 file.
    NotElf32Le,
    /// The section headers run past the end of the file.
    Truncated,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Usage(usage) => write!(f, "usage: {usage}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Json { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Toml { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Frame { file, source } => write!(f, "{file}: {source}"),
            Error::Postcard { file, source } => write!(f, "{file}: {source}"),
            Error::Log { path, line, kind } => write!(f, "{}:{line}: {kind}", path.display()),
            Error::Params { case, source } => write!(f, "case {case}: {source}"),
            Error::FullLoad(e) => write!(f, "full-load cycle: {e}"),
            Error::Elf(e) => write!(f, "ELF: {e}"),
            Error::CycleBeforeCase => f.write_str("traces.bin: a cycle before any case"),
            Error::EmptyReport => f.write_str("report.bin is empty"),
            Error::HostLine(line) => write!(f, "the host run's {line:?} line failed"),
            Error::Target(t) => write!(
                f,
                "target image '{t}': no table of that name in the budgets, or no scalar (-f32, -fixed) in the name"
            ),
            Error::CaseMix(missing) => write!(f, "case mix: {}", missing.join("; ")),
            Error::Checks(failed) => write!(f, "{}", failed.join("\n  ")),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            Error::Json { source, .. } => Some(source),
            Error::Toml { source, .. } => Some(source),
            Error::Frame { source, .. } => Some(source),
            Error::Postcard { source, .. } => Some(source),
            Error::Log { kind, .. } => Some(kind),
            Error::Params { source, .. } => Some(source),
            Error::FullLoad(e) => Some(e),
            Error::Elf(e) => Some(e),
            Error::Usage(_)
            | Error::CycleBeforeCase
            | Error::EmptyReport
            | Error::HostLine(_)
            | Error::Target(_)
            | Error::CaseMix(_)
            | Error::Checks(_) => None,
        }
    }
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Parse(e) => write!(f, "{e}"),
            LogError::NotStandardData => f.write_str("not a standard data frame"),
            LogError::TimeBackwards => f.write_str("time goes backwards"),
            LogError::TooManyFrames => {
                write!(f, "more than {} frames in a slot", pil_trace::MAX_RX_FRAMES)
            }
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Parse(e) => Some(e),
            _ => None,
        }
    }
}

impl fmt::Display for ElfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ElfError::NotElf32Le => "not a little-endian ELF32 file",
            ElfError::Truncated => "ELF truncated",
        })
    }
}

impl std::error::Error for ElfError {}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(io::Error) -> Error {
        let path = path.into();
        move |source| Error::Io { path, source }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn wrapped_errors_are_sources_and_the_path_is_in_the_message() {
        let e = Error::io("x/traces.bin")(io::Error::new(io::ErrorKind::NotFound, "gone"));
        assert_eq!(e.to_string(), "x/traces.bin: gone");
        assert_eq!(e.source().unwrap().to_string(), "gone");
        let e = Error::Postcard {
            file: "outputs.bin",
            source: postcard::Error::DeserializeUnexpectedEnd,
        };
        assert!(e.to_string().starts_with("outputs.bin: "));
        assert!(e.source().is_some());
        let e = Error::Log {
            path: "case-001.log".into(),
            line: 3,
            kind: LogError::TimeBackwards,
        };
        assert_eq!(e.to_string(), "case-001.log:3: time goes backwards");
        assert!(e.source().unwrap().source().is_none());
        assert!(Error::CaseMix(vec!["a".into()]).source().is_none());
    }
}

//! `sil run` (one case with its timeline) and `sil sweep` (cases to CSV).

use crate::cli::{CliResult, RunArgs};
use std::path::Path;

/// `sil run`.
pub fn run(_args: &RunArgs) -> CliResult {
    Err("not yet".into())
}

/// `sil sweep`.
pub fn sweep(_config: &Path, _out: &Path) -> CliResult {
    Err("not yet".into())
}

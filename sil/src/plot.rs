//! SVG drawings (plotters): the per-scenario comparison and the crossing seen from above.

use crate::report::Report;
use std::path::Path;

/// Grouped bars per scenario (medium set): avoided crashes, sev. ego, sev. opp.
pub fn scenario_bars(_report: &Report, _path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    Ok(())
}

/// The crossing from above with the vehicles at each snapshot.
pub fn crossing(
    _cfg: &crate::config::Config,
    _h: &crate::runner::Harness,
    _case: &crate::scenarios::Case,
    _snaps: &[crate::cli_run::Snapshot],
    _path: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    Ok(())
}

//! SVG drawings (plotters): the per-scenario comparison and the crossing seen from above.

use crate::report::Report;
use std::path::Path;

/// Grouped bars per scenario (medium set): avoided crashes, sev. ego, sev. opp.
pub fn scenario_bars(_report: &Report, _path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    Ok(())
}

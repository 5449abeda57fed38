//! The Euro NCAP Car-to-Car Crossing straight crossing path grid (CCCscp, `sil ncap`): the
//! protocol's cells, the cases that test them in an unobstructed and an obstructed layout, the
//! rows of their results and the protocol's points.
//!
//! Source: Euro NCAP, *Crash Avoidance – Frontal Collisions, Test and Assessment Protocol*,
//! v1.2 (2026 rating), as the `euroncap-rating-2026` 5.4.9 calculator implements it
//! (`crash_avoidance/data_model.py`, `matrix_processing.py`, `test_info.py`; its template
//! `data/ca_template.xlsx`, sheet "FC - Car & PTW pred.", block "CCCscp"):
//!
//! - **Grid**: VUT and target 20–80 km/h in 10 km/h steps, VUT speed the row, target speed
//!   the column; the AEB function.
//! - **Ranges**: the standard range is VUT 20–60 × target 20–60 km/h (25 cells); the extended
//!   range VUT 20–30 × target 70–80 and VUT 70–80 × target 20–30 (8 cells); the other 16
//!   cells (VUT 40–60 × target 70–80, VUT 70–80 × target 40–80) are not in the grid
//!   ("excluded"). Target speeds above 60 km/h are corner cases (§4.1.3: evidence by the
//!   manufacturer instead of verification tests), which changes who tests them, not their
//!   points.
//! - **Colour of a cell**: CCCscp is scored on avoidance (criterion `v_impact`): green when the
//!   VUT's impact speed is 0, red otherwise (§5.2); there is no partial credit for a speed
//!   reduction in this scenario.
//! - **Points**: standard range 6.0 × (green cells / 25); extended range 0.75 × (non-red cells
//!   / 8), snapped down to 0, 50 %, 75 % or 100 % of 0.75; robustness layer 0.75 (not modelled
//!   here: it needs tests under darkness and crossing scenery). The calculator rounds scores
//!   half up to 3 decimals.
//!
//! The test's geometry is Euro NCAP *AEB Car-to-Car Test Protocol* v4.3.1 (February 2024)
//! §8.2.4, whose CCCscp definitions the 2026 frontal-collisions protocol carries on (its text
//! was not at hand; the calculator encodes only its grid and scoring):
//!
//! - **Paths** (§8.2.4.1–2): both on the centre line of their lane, perpendicular, straight
//!   across the junction; lateral deviation 0 ± 0.05 m (§8.4.2): no lateral offset.
//! - **Approach** (§8.2.4.2): the target comes from the nearside or the farside, selected at
//!   random by the laboratory for each test, so a prediction must hold from both. A cell here
//!   is avoided only when it is avoided from both sides; nearside is from the right
//!   (right-hand traffic), farside from the left. (Start from stop, farside only, is not run.)
//! - **Impact point** (§8.2.4.4): the paths are synchronised so that, with no system
//!   reaction, the centre front of the VUT hits the side of the target 25 % along its length,
//!   counted from its front (our reading of the protocol's Figure 8-8), at the SIL's contact
//!   time.
//! - **Target** (*assumption*): the SIL's car (`vehicles.car`) stands in for the Global Vehicle
//!   Target; the GVT's own dimensions are not modelled.

pub mod plot;

use crate::engine::{run_all, CaseResult, ConfigRun, HarnessError};
use crate::model::config::{
    ConfigError, ObstructionKind, OpponentKind, SensorSet, SimConfig, System, SystemConfig, UseCase,
};
use crate::model::scenarios::{scenarios, Case, Encounter, Scenario, Variation};
use serde::{Deserialize, Serialize};

/// The protocol the grid and its points follow.
pub const PROTOCOL: &str =
    "Euro NCAP Crash Avoidance - Frontal Collisions Test and Assessment Protocol v1.2 (2026), CCCscp";

/// The grid's speeds, for the VUT (rows) and the target (columns), km/h.
pub const SPEEDS_KPH: [f64; 7] = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0];

/// Where the unbraked VUT's front centre meets the target's side (% of its length from its
/// front): 25 % (AEB C2C test protocol v4.3.1 §8.2.4.4).
pub const IMPACT_PCT: f64 = 25.0;

/// The standard range's points (the calculator's `TOTAL_SCORES["CCCscp"]["Standard"]`).
pub const STANDARD_POINTS: f64 = 6.0;
/// The extended range's points (`TOTAL_SCORES["CCCscp"]["Extended"]`).
pub const EXTENDED_POINTS: f64 = 0.75;
/// The robustness layer's points (`TOTAL_SCORES["CCCscp"]["Robustness"]`): not modelled.
pub const ROBUSTNESS_POINTS: f64 = 0.75;

/// The paper's building scenario of each approach side used for the obstructed layout: the
/// middle of the building blocks of Table II (nearside: scenario 6, d_ego 3.75 m, d_opp
/// 7.25 m, from the right; farside: scenario 16, d_ego 7.25 m, d_opp 3.75 m, from the left).
pub const OBSTRUCTED_SCENARIOS: [(Approach, u32); 2] =
    [(Approach::Nearside, 6), (Approach::Farside, 16)];

/// Scenario numbers of the unobstructed layout (not among the paper's 35).
pub const UNOBSTRUCTED_IDS: [(Approach, u32); 2] =
    [(Approach::Nearside, 101), (Approach::Farside, 102)];

/// The layouts the grid is run in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// The open test ground the protocol tests on.
    Unobstructed,
    /// A building at the corner of the approach side, as in the paper's scenarios.
    Obstructed,
}

impl Layout {
    /// Both, in report order.
    pub const ALL: [Layout; 2] = [Layout::Unobstructed, Layout::Obstructed];

    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Unobstructed => "unobstructed",
            Layout::Obstructed => "obstructed",
        }
    }
}

/// The side the target comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Approach {
    /// From the right (right-hand traffic).
    Nearside,
    /// From the left.
    Farside,
}

impl Approach {
    /// Both, in report order.
    pub const ALL: [Approach; 2] = [Approach::Nearside, Approach::Farside];

    /// The SIL's use case of the side.
    pub fn use_case(self) -> UseCase {
        match self {
            Approach::Nearside => UseCase::ScpRd,
            Approach::Farside => UseCase::ScpLd,
        }
    }
}

/// Which part of the grid a cell is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Range {
    /// Standard range: VUT and target 20–60 km/h.
    Standard,
    /// Extended range: VUT 20–30 × target 70–80, VUT 70–80 × target 20–30 km/h.
    Extended,
    /// Not a cell of the protocol's grid.
    Excluded,
}

/// The range of the cell (VUT, target speed in km/h), by the calculator's
/// `EXTENDED_RANGE_CELLS` and `CELL_REMOVAL_MAP` for CCCscp.
pub fn range_of(vut_kph: f64, target_kph: f64) -> Range {
    let low = |v: f64| v <= 30.0;
    let high = |v: f64| v >= 70.0;
    match (high(vut_kph), high(target_kph)) {
        (false, false) => Range::Standard,
        (false, true) if low(vut_kph) => Range::Extended,
        (true, false) if low(target_kph) => Range::Extended,
        _ => Range::Excluded,
    }
}

/// Number of cells of a range.
pub fn cells_in(range: Range) -> usize {
    grid().filter(|&(v, t)| range_of(v, t) == range).count()
}

/// Every cell (VUT, target km/h), VUT outermost.
pub fn grid() -> impl Iterator<Item = (f64, f64)> {
    SPEEDS_KPH
        .into_iter()
        .flat_map(|v| SPEEDS_KPH.into_iter().map(move |t| (v, t)))
}

/// Why the grid cannot be run on a configuration.
#[derive(Debug)]
pub enum NcapError {
    /// The configuration lacks what the grid needs: a scenario of the obstructed layout, or
    /// a configuration of the medium set (the message names the key).
    Config(ConfigError),
    /// A configuration could not be prepared or a case not be run.
    Harness(HarnessError),
}

impl std::fmt::Display for NcapError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NcapError::Config(e) => write!(f, "ncap: {e}"),
            NcapError::Harness(e) => write!(f, "ncap: {e}"),
        }
    }
}

impl std::error::Error for NcapError {}

impl From<HarnessError> for NcapError {
    fn from(e: HarnessError) -> NcapError {
        NcapError::Harness(e)
    }
}

/// A configuration error of the grid: `key` and what is wrong with it.
fn config_error(key: &str, why: String) -> NcapError {
    NcapError::Config(ConfigError::Value {
        key: key.to_string(),
        why,
    })
}

/// The scenario of a layout and side: an unobstructed crossing, or the paper's building
/// scenario of [`OBSTRUCTED_SCENARIOS`] (which must be a car from that side behind a building).
pub fn scenario(
    cfg: &SimConfig,
    layout: Layout,
    approach: Approach,
) -> Result<Scenario, NcapError> {
    match layout {
        Layout::Unobstructed => Ok(unobstructed(approach)),
        Layout::Obstructed => obstructed(cfg, approach),
    }
}

/// The open crossing: a car from `approach`, nothing in the way.
fn unobstructed(approach: Approach) -> Scenario {
    let id = UNOBSTRUCTED_IDS
        .iter()
        .find(|(a, _)| *a == approach)
        .map_or(0, |(_, id)| *id);
    Scenario {
        id,
        use_case: approach.use_case(),
        opponent: OpponentKind::Car,
        obstruction: ObstructionKind::None,
        d_ego: 0.0,
        d_opp: 0.0,
    }
}

/// The paper's building scenario of `approach`.
fn obstructed(cfg: &SimConfig, approach: Approach) -> Result<Scenario, NcapError> {
    let id = OBSTRUCTED_SCENARIOS
        .iter()
        .find(|(a, _)| *a == approach)
        .map_or(0, |(_, id)| *id);
    let s = scenarios(cfg)
        .into_iter()
        .find(|s| s.id == id)
        .ok_or_else(|| {
            config_error(
                "scenarios",
                format!("the obstructed layout needs scenario {id}, which the configuration lacks"),
            )
        })?;
    let fits = s.obstruction == ObstructionKind::Building
        && s.opponent == OpponentKind::Car
        && s.use_case == approach.use_case();
    if fits {
        Ok(s)
    } else {
        Err(config_error(
            "scenarios",
            format!(
            "scenario {id} must be a car from the {} behind a building (use case {:?}), it is {:?}",
            match approach {
                Approach::Nearside => "right",
                Approach::Farside => "left",
            },
                approach.use_case(),
                s
            ),
        ))
    }
}

/// One case of the grid: which layout, side and cell it tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridCase {
    /// Layout.
    pub layout: Layout,
    /// Side the target comes from.
    pub approach: Approach,
    /// The SIL's case.
    pub case: Case,
}

/// Every case: per layout, per side, per cell (VUT outermost), excluded cells included (their
/// results are drawn greyed, they score nothing).
pub fn cases(cfg: &SimConfig) -> Result<Vec<GridCase>, NcapError> {
    let mut out = Vec::new();
    for layout in Layout::ALL {
        for approach in Approach::ALL {
            let sc = scenario(cfg, layout, approach)?;
            for (vut, target) in grid() {
                out.push(GridCase {
                    layout,
                    approach,
                    case: Case {
                        scenario: sc,
                        variation: Variation {
                            ego_kph: vut,
                            opp_kph: target,
                            impact_pct: IMPACT_PCT,
                        },
                        encounter: Encounter::Paper,
                    },
                });
            }
        }
    }
    Ok(out)
}

/// The configurations run: every one of the medium sensor set in the configuration (by
/// default the AEB and the 2-stage brake at the paper's TTC thresholds 2, 1.5 and 1.25 s).
pub fn systems(cfg: &SimConfig) -> Result<Vec<SystemConfig>, NcapError> {
    let mid: Vec<SystemConfig> = cfg
        .configurations
        .iter()
        .copied()
        .filter(|s| s.sensor_set == SensorSet::Mid)
        .collect();
    if mid.is_empty() {
        Err(config_error(
            "configurations",
            "the grid needs at least one configuration of sensor_set \"mid\"".to_string(),
        ))
    } else {
        Ok(mid)
    }
}

/// What one side of a cell gave.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SideResult {
    /// The side the target came from.
    pub approach: Approach,
    /// No contact.
    pub avoided: bool,
    /// The VUT's speed at contact (km/h; 0 when avoided).
    pub impact_speed_kph: f64,
}

impl SideResult {
    /// From a case's result.
    pub fn of(approach: Approach, r: &CaseResult) -> SideResult {
        let impact_speed_kph = r.outcome.contact.map_or(0.0, |c| c.ego_speed * 3.6);
        SideResult {
            approach,
            avoided: !r.outcome.crashed(),
            impact_speed_kph,
        }
    }
}

/// One cell of one configuration in one layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Layout.
    pub layout: Layout,
    /// System (`aeb`, `two_stage`).
    pub system: System,
    /// Sensor set.
    pub sensor_set: SensorSet,
    /// Stage 1's TTC threshold (s; 2-stage only).
    pub ttc_threshold_s: Option<f64>,
    /// VUT speed (km/h).
    pub vut_kph: f64,
    /// Target speed (km/h).
    pub target_kph: f64,
    /// Range of the cell.
    pub range: Range,
    /// Not a cell of the protocol's grid (scores nothing).
    pub excluded: bool,
    /// Avoided from both sides.
    pub avoided: bool,
    /// The higher impact speed of the two sides (km/h).
    pub impact_speed_kph: f64,
    /// VUT speed less that impact speed (km/h).
    pub speed_reduction_kph: f64,
    /// The cell's points: its share of its range's points when green, 0 when red. Extended
    /// cells before the range's band (see [`Score::extended_points`]).
    pub points: f64,
    /// Its share of its range's points (standard 6/25, extended 0.75/8, excluded 0).
    pub max_points: f64,
    /// Each side's result.
    pub approaches: Vec<SideResult>,
}

impl Row {
    /// The configuration it is of.
    pub fn config(&self) -> SystemConfig {
        SystemConfig {
            sensor_set: self.sensor_set,
            system: self.system,
            ttc_threshold_s: self.ttc_threshold_s,
        }
    }
}

/// The CCCscp score of one configuration in one layout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Layout.
    pub layout: Layout,
    /// System.
    pub system: System,
    /// Sensor set.
    pub sensor_set: SensorSet,
    /// Stage 1's TTC threshold (s; 2-stage only).
    pub ttc_threshold_s: Option<f64>,
    /// Standard and extended points, rounded half up to 3 decimals as the calculator does.
    pub points: f64,
    /// Standard and extended points available (6.75; the robustness layer is not modelled).
    pub max_points: f64,
    /// Standard range points: 6 × green / 25.
    pub standard_points: f64,
    /// Extended range points: 0.75 × non-red / 8, banded.
    pub extended_points: f64,
    /// Green standard cells.
    pub standard_green: usize,
    /// Non-red extended cells.
    pub extended_green: usize,
    /// The robustness layer's points, not modelled and not in `points`.
    pub robustness_points_not_modelled: f64,
}

impl Score {
    /// The configuration it is of.
    pub fn config(&self) -> SystemConfig {
        SystemConfig {
            sensor_set: self.sensor_set,
            system: self.system,
            ttc_threshold_s: self.ttc_threshold_s,
        }
    }
}

/// What `sil ncap` writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NcapReport {
    /// Protocol, version and scenario.
    pub protocol: String,
    /// Every cell of every configuration in every layout.
    pub rows: Vec<Row>,
    /// Per configuration and layout.
    pub scores: Vec<Score>,
    /// Wall time of the runs (s).
    pub wall_s: f64,
}

/// A cell's share of its range's points.
pub fn cell_max_points(range: Range) -> f64 {
    match range {
        Range::Standard => STANDARD_POINTS / cells_in(Range::Standard) as f64,
        Range::Extended => EXTENDED_POINTS / cells_in(Range::Extended) as f64,
        Range::Excluded => 0.0,
    }
}

/// The cell's points: all of its share when avoided (green), none otherwise (red): CCCscp is
/// scored on avoidance (§5.2, criterion `v_impact`).
pub fn cell_points(range: Range, avoided: bool) -> f64 {
    if avoided {
        cell_max_points(range)
    } else {
        0.0
    }
}

/// Rounds half up to `digits` decimals (0…9), as the calculator's `round_half_up`: first to 9
/// decimals (which absorbs binary noise), then half up on that decimal value.
pub fn round_half_up(x: f64, digits: u32) -> f64 {
    const GUARD: u32 = 9;
    let digits = digits.min(GUARD);
    let guarded = (x * 10f64.powi(GUARD as i32)).round() as i128;
    let unit = 10i128.pow(GUARD - digits);
    let q = (guarded + unit / 2).div_euclid(unit);
    q as f64 / 10f64.powi(digits as i32)
}

/// The extended range's band: below 50 % of `total` → 0, then 50 %, 75 %, 100 % (the
/// calculator's `apply_extended_range_bands`, compared at 6 decimals).
pub fn extended_band(score: f64, total: f64) -> f64 {
    let s = round_half_up(score, 6);
    let (half, three_q) = (
        round_half_up(0.5 * total, 6),
        round_half_up(0.75 * total, 6),
    );
    if s < half {
        0.0
    } else if s < three_q {
        0.5 * total
    } else if s < total {
        0.75 * total
    } else {
        total
    }
}

/// The score of rows of one configuration in one layout: standard 6 × green/25, extended
/// 0.75 × non-red/8 banded.
pub fn score(rows: &[&Row]) -> (f64, f64, usize, usize) {
    let green = |range: Range| {
        rows.iter()
            .filter(|r| r.range == range && r.avoided)
            .count()
    };
    let (sg, eg) = (green(Range::Standard), green(Range::Extended));
    let standard = STANDARD_POINTS * sg as f64 / cells_in(Range::Standard) as f64;
    let extended = extended_band(
        EXTENDED_POINTS * eg as f64 / cells_in(Range::Extended) as f64,
        EXTENDED_POINTS,
    );
    (standard, extended, sg, eg)
}

/// The row of one cell from its two sides.
fn row(layout: Layout, sys: &SystemConfig, vut: f64, target: f64, sides: Vec<SideResult>) -> Row {
    let range = range_of(vut, target);
    let avoided = sides.iter().all(|s| s.avoided);
    let impact = sides
        .iter()
        .map(|s| s.impact_speed_kph)
        .fold(0.0_f64, f64::max);
    Row {
        layout,
        system: sys.system,
        sensor_set: sys.sensor_set,
        ttc_threshold_s: sys.ttc_threshold_s,
        vut_kph: vut,
        target_kph: target,
        range,
        excluded: range == Range::Excluded,
        avoided,
        impact_speed_kph: impact,
        speed_reduction_kph: (vut - impact).max(0.0),
        points: cell_points(range, avoided),
        max_points: cell_max_points(range),
        approaches: sides,
    }
}

/// The rows of the runs: per configuration, per layout, per cell (VUT outermost).
pub fn rows(grid_cases: &[GridCase], runs: &[ConfigRun]) -> Vec<Row> {
    let mut out = Vec::new();
    for run in runs {
        for layout in Layout::ALL {
            for (vut, target) in grid() {
                let sides: Vec<SideResult> = grid_cases
                    .iter()
                    .zip(&run.results)
                    .filter(|(g, _)| {
                        g.layout == layout
                            && g.case.variation.ego_kph == vut
                            && g.case.variation.opp_kph == target
                    })
                    .map(|(g, r)| SideResult::of(g.approach, r))
                    .collect();
                out.push(row(layout, &run.sys, vut, target, sides));
            }
        }
    }
    out
}

/// The scores of the rows: per configuration and layout, in the rows' order.
pub fn scores(rows: &[Row]) -> Vec<Score> {
    let mut keys: Vec<(Layout, SystemConfig)> = Vec::new();
    for r in rows {
        let sys = SystemConfig {
            sensor_set: r.sensor_set,
            system: r.system,
            ttc_threshold_s: r.ttc_threshold_s,
        };
        if !keys.contains(&(r.layout, sys)) {
            keys.push((r.layout, sys));
        }
    }
    keys.into_iter()
        .map(|(layout, sys)| {
            let mine: Vec<&Row> = rows
                .iter()
                .filter(|r| {
                    r.layout == layout
                        && r.system == sys.system
                        && r.sensor_set == sys.sensor_set
                        && r.ttc_threshold_s == sys.ttc_threshold_s
                })
                .collect();
            let (standard, extended, sg, eg) = score(&mine);
            Score {
                layout,
                system: sys.system,
                sensor_set: sys.sensor_set,
                ttc_threshold_s: sys.ttc_threshold_s,
                points: round_half_up(standard + extended, 3),
                max_points: STANDARD_POINTS + EXTENDED_POINTS,
                standard_points: round_half_up(standard, 3),
                extended_points: round_half_up(extended, 3),
                standard_green: sg,
                extended_green: eg,
                robustness_points_not_modelled: ROBUSTNESS_POINTS,
            }
        })
        .collect()
}

/// Runs the grid for the medium set's configurations through the engine and scores it.
/// `progress` is called with the number of cases of each finished unit of work.
pub fn run(cfg: &SimConfig, progress: &(dyn Fn(u64) + Sync)) -> Result<NcapReport, NcapError> {
    let grid_cases = cases(cfg)?;
    let systems = systems(cfg)?;
    let sil_cases: Vec<Case> = grid_cases.iter().map(|g| g.case).collect();
    let start = std::time::Instant::now();
    let runs = run_all(cfg, &systems, &sil_cases, progress)?;
    let wall_s = start.elapsed().as_secs_f64();
    let rows = rows(&grid_cases, &runs);
    let scores = scores(&rows);
    Ok(NcapReport {
        protocol: PROTOCOL.to_string(),
        rows,
        scores,
        wall_s,
    })
}

/// The scores as a table.
pub fn table(report: &NcapReport) -> String {
    let mut s = format!("{}\n", report.protocol);
    s +=
        "layout        configuration   standard (green/25)   extended (non-red/8)   points / max\n";
    for sc in &report.scores {
        let sys = SystemConfig {
            sensor_set: sc.sensor_set,
            system: sc.system,
            ttc_threshold_s: sc.ttc_threshold_s,
        };
        s += &format!(
            "{:<13} {:<15} {:>6.3} ({:>2})           {:>6.3} ({})             {:>6.3} / {:.2}\n",
            sc.layout.name(),
            sys.label(),
            sc.standard_points,
            sc.standard_green,
            sc.extended_points,
            sc.extended_green,
            sc.points,
            sc.max_points
        );
    }
    s
}

#[cfg(test)]
mod tests;

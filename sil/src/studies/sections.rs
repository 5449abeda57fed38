//! The sections of `sil report`'s page, each rendered from the JSON its study writes (read
//! back through the small structs below, which name only the members a section shows):
//! Table V (`sil reproduce --json`), V2X as it arrives (`sil reproduce --v2x P --json`, the
//! benefit curves of `sil sweep --plot`), the encounters that must not brake (`sil
//! false-activations --json`), the fault sweep (`sil faults --json`) and the NCAP grid (`sil
//! ncap --json`). A section never runs anything: the cases it links are named by their `sil
//! run` command, and a [`Linker`] turns each into the relative address of its page.

use crate::engine::ConfigRun;
use crate::report::html::{self, Html};
use crate::studies::families::report::replay_command;
use serde::{Deserialize, Serialize};

/// Turns a `sil run` command into the address of its case page (and remembers it, so the
/// page gets written); `None`: no page for it.
pub type Linker<'a> = dyn FnMut(&str) -> Option<String> + 'a;

/// Why an input could not be read.
#[derive(Debug)]
pub struct InputError {
    /// The input's name (`reproduce.json`).
    pub name: String,
    /// What is wrong with it.
    pub source: serde_json::Error,
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: not the JSON its study writes ({})",
            self.name, self.source
        )
    }
}

impl std::error::Error for InputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// Reads input `name` of type `T` from its text.
pub fn parse<T: for<'de> Deserialize<'de>>(name: &str, text: &str) -> Result<T, InputError> {
    serde_json::from_str(text).map_err(|source| InputError {
        name: name.to_owned(),
        source,
    })
}

/// The paper's figures of a row.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub struct PaperView {
    /// Avoided crashes (%).
    pub avoided_pct: f64,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
}

/// A row of `sil reproduce --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct ReproRow {
    /// `min`, `mid`, `prem`.
    pub sensor_set: String,
    /// `aeb`, `two_stage`.
    pub system: String,
    /// Stage 1's threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Avoided crashes (%).
    pub avoided_pct: f64,
    /// Sev. ego, mean of scenario means (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
    /// Crashes.
    pub crashes: u64,
    /// The paper's figures.
    pub paper: Option<PaperView>,
}

impl ReproRow {
    /// Table V's label (`mid - 1.5 s`, `min - AEB`).
    pub fn label(&self) -> String {
        label(&self.sensor_set, &self.system, self.ttc_threshold_s)
    }
}

/// A configuration's label as Table V writes it.
fn label(sensor_set: &str, system: &str, ttc: Option<f64>) -> String {
    match (system, ttc) {
        ("two_stage", Some(t)) => format!("{sensor_set} - {t} s"),
        _ => format!("{sensor_set} - AEB"),
    }
}

/// Attribution counts of one configuration.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
pub struct CountsView {
    /// Avoided only with V2X.
    pub avoided_only_with_v2x: u64,
    /// Avoided with and without.
    pub avoided_either_way: u64,
    /// Crashed with and without.
    pub crashed_either_way: u64,
    /// Crashed only with V2X.
    pub crashed_only_with_v2x: u64,
}

/// A case that crashed only with V2X.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub struct HarmedView {
    /// Scenario.
    pub scenario: u32,
    /// Ego speed (km/h).
    pub ego_kph: f64,
    /// Opponent speed (km/h).
    pub opp_kph: f64,
    /// Impact location (%).
    pub impact_pct: f64,
}

/// An attribution row.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct AttributionRowView {
    /// `mid - 1.5 s`.
    pub configuration: String,
    /// Sensor set.
    pub sensor_set: String,
    /// Threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Counts over all cases.
    pub total: CountsView,
    /// Listed cases that crashed only with V2X.
    #[serde(default)]
    pub crashed_only_with_v2x: Vec<HarmedView>,
}

/// The attribution of `sil reproduce --v2x P`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct AttributionView {
    /// Profile.
    pub profile: String,
    /// Rows.
    pub rows: Vec<AttributionRowView>,
}

/// `sil reproduce --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct ReproView {
    /// Cases per configuration.
    pub cases_per_configuration: u64,
    /// Rows.
    pub rows: Vec<ReproRow>,
    /// The 2-stage rows' V2X profile (absent: ideal).
    #[serde(default)]
    pub v2x: Option<String>,
    /// Attribution.
    #[serde(default)]
    pub attribution: Option<AttributionView>,
}

fn pct(v: f64) -> Html {
    html::num(Some(v), 2)
}

/// A signed difference with two decimals; one that rounds to zero is `0.00`, unsigned.
fn signed(d: f64) -> Html {
    if d.abs() < 0.005 {
        Html::markup("0.00")
    } else {
        Html::markup(format!("{d:+.2}"))
    }
}

fn diff(ours: f64, paper: Option<f64>) -> Html {
    match paper {
        Some(p) => signed(ours - p),
        None => Html::markup("–"),
    }
}

/// Whether a row is within the acceptance target (2 points avoided, 0.5 each severity).
fn within(r: &ReproRow) -> bool {
    r.paper.is_none_or(|p| {
        (r.avoided_pct - p.avoided_pct).abs() <= crate::report::AVOIDED_TOLERANCE
            && (r.sev_ego_pct - p.sev_ego_pct).abs() <= crate::report::SEVERITY_TOLERANCE
            && (r.sev_opp_pct - p.sev_opp_pct).abs() <= crate::report::SEVERITY_TOLERANCE
    })
}

/// The worst crash of one configuration of Table V: the highest ego severity (the first such
/// case in case order), to replay (`table_v_worst.json`, written by `sil report`).
#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
pub struct WorstCrash {
    /// Table V's label (`mid - 1.25 s`).
    pub configuration: String,
    /// Ego impact speed (km/h).
    pub impact_kph: f64,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
    /// The `sil run` command that replays it.
    pub command: String,
}

/// The worst crash of every configuration that has one, in the runs' order.
pub fn worst_crashes(runs: &[ConfigRun]) -> Vec<WorstCrash> {
    runs.iter()
        .filter_map(|run| {
            let worst = run.results.iter().filter(|r| r.outcome.crashed()).fold(
                None,
                |best: Option<&crate::engine::CaseResult>, r| match best {
                    Some(b) if b.outcome.end.sev_ego >= r.outcome.end.sev_ego => Some(b),
                    _ => Some(r),
                },
            )?;
            let o = &worst.outcome.end;
            Some(WorstCrash {
                configuration: run.sys.label(),
                impact_kph: o.contact.map_or(0.0, |c| c.ego_speed * 3.6),
                sev_ego_pct: o.sev_ego * 100.0,
                sev_opp_pct: o.sev_opp * 100.0,
                command: replay_command(&worst.case, &run.sys),
            })
        })
        .collect()
}

/// Table V beside the paper's (table `table-v`), each configuration's worst crash linked to
/// its page (when `worst` is given), then the per-scenario figure if given.
pub fn table_v(
    r: &ReproView,
    figure: Option<Html>,
    worst: Option<&[WorstCrash]>,
    link: &mut Linker<'_>,
) -> Html {
    let rows: Vec<Vec<Html>> = r
        .rows
        .iter()
        .map(|row| {
            let p = row.paper;
            let ok = within(row);
            let crash = worst
                .and_then(|w| w.iter().find(|w| w.configuration == row.label()))
                .map_or_else(Html::default, |w| {
                    let text = format!("{:.1} km/h, sev. ego {:.1} %", w.impact_kph, w.sev_ego_pct);
                    match link(&w.command) {
                        Some(href) => html::link(&href, &text),
                        None => Html::text(&text),
                    }
                });
            vec![
                Html::text(&row.label()),
                pct(row.avoided_pct),
                html::num(p.map(|p| p.avoided_pct), 2),
                diff(row.avoided_pct, p.map(|p| p.avoided_pct)),
                pct(row.sev_ego_pct),
                html::num(p.map(|p| p.sev_ego_pct), 2),
                diff(row.sev_ego_pct, p.map(|p| p.sev_ego_pct)),
                pct(row.sev_opp_pct),
                html::num(p.map(|p| p.sev_opp_pct), 2),
                diff(row.sev_opp_pct, p.map(|p| p.sev_opp_pct)),
                Html::markup(row.crashes.to_string()),
                Html::markup(if ok {
                    "<span class=\"ok\">ok</span>"
                } else {
                    "<span class=\"out\">OUT</span>"
                }),
                crash,
            ]
        })
        .collect();
    let mut h = html::table(
        "table-v",
        &format!(
            "Table V: ours / the paper's / difference, {} cases per configuration (%; severities: mean of the 35 scenario means)",
            r.cases_per_configuration
        ),
        &[
            "configuration",
            "avoided",
            "paper",
            "Δ",
            "sev. ego",
            "paper",
            "Δ",
            "sev. opp",
            "paper",
            "Δ",
            "crashes",
            "±2 / ±0.5",
            "worst crash",
        ],
        &rows,
    );
    match figure {
        Some(f) => h.push(&f),
        None => h.push(&html::not_run(
            "The per-scenario figure",
            "sil reproduce --plot reproduce.svg",
        )),
    }
    h
}

/// The 2-stage rows under each V2X profile beside the ideal V2X (table `v2x-profiles`).
pub fn v2x_profiles(ideal: &ReproView, profiles: &[(&str, Option<&ReproView>)]) -> Html {
    let mut header = vec!["configuration", "ideal: avoided", "sev. ego", "sev. opp"];
    let names: Vec<String> = profiles
        .iter()
        .map(|(p, _)| format!("{p}: avoided"))
        .collect();
    for n in &names {
        header.push(n);
        header.push("Δ");
    }
    let rows: Vec<Vec<Html>> = ideal
        .rows
        .iter()
        .filter(|r| r.system == "two_stage")
        .map(|r| {
            let mut cells = vec![
                Html::text(&r.label()),
                pct(r.avoided_pct),
                pct(r.sev_ego_pct),
                pct(r.sev_opp_pct),
            ];
            for (_, view) in profiles {
                let other = view.and_then(|v| v.rows.iter().find(|o| o.label() == r.label()));
                cells.push(html::num(other.map(|o| o.avoided_pct), 2));
                cells.push(match other {
                    Some(o) => signed(o.avoided_pct - r.avoided_pct),
                    None => Html::markup("–"),
                });
            }
            cells
        })
        .collect();
    let mut h = html::table(
        "v2x-profiles",
        "The 2-stage rows of Table V under each V2X profile (avoided crashes %, Δ against the ideal V2X)",
        &header,
        &rows,
    );
    for (p, view) in profiles {
        if view.is_none() {
            h.push(&html::not_run(
                &format!("Table V under the {p} profile"),
                &format!("sil reproduce --v2x {p} --json reproduce_{p}.json"),
            ));
        }
    }
    h
}

/// The `sil run` command of a case that crashed only with V2X.
fn harmed_command(row: &AttributionRowView, c: &HarmedView, profile: &str) -> String {
    let mut s = format!(
        "sil run --scenario {} --ego-kph {} --opp-kph {} --impact-pct {} --sensor {} --system two_stage",
        c.scenario, c.ego_kph, c.opp_kph, c.impact_pct, row.sensor_set
    );
    if let Some(t) = row.ttc_threshold_s {
        s.push_str(&format!(" --ttc {t}"));
    }
    s.push_str(&format!(" --v2x {profile}"));
    s
}

/// Every 2-stage case with and without V2X (table `attribution`), the cases that crashed
/// only with V2X linked to their pages, and the figure if given.
pub fn attribution(a: &AttributionView, figure: Option<Html>, link: &mut Linker<'_>) -> Html {
    let mut harmed = Vec::new();
    let rows: Vec<Vec<Html>> = a
        .rows
        .iter()
        .map(|r| {
            let t = r.total;
            let mut cases = Html::default();
            for c in &r.crashed_only_with_v2x {
                let cmd = harmed_command(r, c, &a.profile);
                let text = format!("scenario {} {}/{} km/h", c.scenario, c.ego_kph, c.opp_kph);
                match link(&cmd) {
                    Some(href) => cases.push(&html::link(&href, &text)),
                    None => cases.push(&Html::text(&text)),
                }
                cases.push(&Html::markup(" "));
                harmed.push(cmd);
            }
            vec![
                Html::text(&r.configuration),
                Html::markup(t.avoided_only_with_v2x.to_string()),
                Html::markup(t.avoided_either_way.to_string()),
                Html::markup(t.crashed_either_way.to_string()),
                Html::markup(t.crashed_only_with_v2x.to_string()),
                cases,
            ]
        })
        .collect();
    let mut h = html::table(
        "attribution",
        &format!(
            "Attribution under the {} profile: every 2-stage case run with and without V2X",
            a.profile
        ),
        &[
            "configuration",
            "avoided only with V2X",
            "avoided either way",
            "crashed either way",
            "crashed only with V2X",
            "those cases",
        ],
        &rows,
    );
    if harmed.is_empty() {
        h.push(&html::para("No case crashed only with V2X."));
    }
    if let Some(f) = figure {
        h.push(&f);
    }
    h
}

/// A point of a benefit curve (`sil sweep --plot F`'s `F.json`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct CurvePointView {
    /// Axis value.
    pub value: f64,
    /// Seeds.
    pub seeds: u64,
    /// Mean: avoided %, sev. ego %, sev. opp %.
    pub mean: [f64; 3],
    /// 95 % half widths.
    pub ci95: [f64; 3],
}

/// A benefit curve.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct CurveView {
    /// Configuration.
    pub configuration: String,
    /// Axis.
    pub axis: String,
    /// Points.
    pub points: Vec<CurvePointView>,
}

/// The benefit curves' values (table `curves`) and their figure if given.
pub fn curves(cs: &[CurveView], figure: Option<Html>) -> Html {
    let rows: Vec<Vec<Html>> = cs
        .iter()
        .flat_map(|c| {
            c.points.iter().map(move |p| {
                let pm = |k: usize| Html::markup(format!("{:.2} ± {:.2}", p.mean[k], p.ci95[k]));
                vec![
                    Html::text(&c.configuration),
                    Html::text(&c.axis),
                    html::num(Some(p.value), 3),
                    Html::markup(p.seeds.to_string()),
                    pm(0),
                    pm(1),
                    pm(2),
                ]
            })
        })
        .collect();
    let mut h = Html::default();
    if let Some(f) = figure {
        h.push(&f);
    }
    h.push(&html::table(
        "curves",
        "Benefit curves: mean over the seeds ± the half width of its 95 % interval",
        &[
            "configuration",
            "axis",
            "value",
            "seeds",
            "avoided %",
            "sev. ego %",
            "sev. opp %",
        ],
        &rows,
    ));
    h
}

/// A worst encounter of a false-activation row.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct WorstView {
    /// Ego speed lost (km/h).
    pub speed_lost_kph: f64,
    /// Time braked (s).
    pub brake_s: f64,
    /// Its `sil run` command.
    pub command: String,
}

/// A row of `sil false-activations --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct FamilyRowView {
    /// `paper` or `improved`.
    pub mode: String,
    /// Family.
    pub family: String,
    /// V2X profile.
    pub v2x: String,
    /// Sensor set.
    pub sensor_set: String,
    /// System.
    pub system: String,
    /// Threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Encounters.
    pub encounters: u64,
    /// Stage 1 per 1,000.
    pub partial_per_1000: f64,
    /// AEB per 1,000.
    pub aeb_per_1000: f64,
    /// Contacts.
    pub contacts: u64,
    /// Mean braked (s).
    pub mean_brake_s: Option<f64>,
    /// Mean speed lost (km/h).
    pub mean_speed_lost_kph: Option<f64>,
    /// Worst cases.
    #[serde(default)]
    pub worst: Vec<WorstView>,
}

/// A trade row of `sil false-activations --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct TradeView {
    /// Mode.
    pub mode: String,
    /// Configuration.
    pub configuration: String,
    /// Encounters.
    pub encounters: u64,
    /// Stage 1 per 1,000.
    pub partial_per_1000: f64,
    /// AEB per 1,000.
    pub aeb_per_1000: f64,
    /// Table V avoided (%).
    pub avoided_pct: f64,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
}

/// `sil false-activations --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct FamiliesView {
    /// Rows.
    pub rows: Vec<FamilyRowView>,
    /// Trade.
    #[serde(default)]
    pub trade: Vec<TradeView>,
}

/// The config file a case of the improved mode replays with (`--config`).
pub const STOP_AWARE_CONFIG: &str = "stop_aware.toml";

/// The `sil run` command of a worst encounter as the page links it: in the improved mode
/// with `--config stop_aware.toml` (`[controller] stop_aware = true`).
pub fn worst_command(row: &FamilyRowView, w: &WorstView) -> String {
    if row.mode == "improved" {
        format!("{} --config {STOP_AWARE_CONFIG}", w.command)
    } else {
        w.command.clone()
    }
}

/// The false activations per family, mode and configuration (table `false-activations`),
/// each row's worst encounter linked to its page, the trade (table `trade`) and the figure.
pub fn false_activations(f: &FamiliesView, figure: Option<Html>, link: &mut Linker<'_>) -> Html {
    let rows: Vec<Vec<Html>> = f
        .rows
        .iter()
        .map(|r| {
            let worst = match r.worst.first() {
                Some(w) => {
                    let text = format!("−{:.1} km/h, {:.2} s", w.speed_lost_kph, w.brake_s);
                    match link(&worst_command(r, w)) {
                        Some(href) => html::link(&href, &text),
                        None => Html::text(&text),
                    }
                }
                None => Html::default(),
            };
            vec![
                Html::text(&r.mode),
                Html::text(&r.family),
                Html::text(&r.v2x),
                Html::text(&label(&r.sensor_set, &r.system, r.ttc_threshold_s)),
                Html::markup(r.encounters.to_string()),
                html::num(Some(r.partial_per_1000), 1),
                html::num(Some(r.aeb_per_1000), 1),
                Html::markup(r.contacts.to_string()),
                html::num(r.mean_brake_s, 2),
                html::num(r.mean_speed_lost_kph, 1),
                worst,
            ]
        })
        .collect();
    let mut h = Html::default();
    if let Some(fig) = figure {
        h.push(&fig);
    }
    h.push(&html::table(
        "false-activations",
        "Encounters that must not brake: activations per 1,000 encounters",
        &[
            "mode",
            "family",
            "V2X",
            "configuration",
            "encounters",
            "stage 1 /1000",
            "AEB /1000",
            "contacts",
            "mean braked (s)",
            "mean speed lost (km/h)",
            "worst case",
        ],
        &rows,
    ));
    let trade: Vec<Vec<Html>> = f
        .trade
        .iter()
        .map(|t| {
            vec![
                Html::text(&t.mode),
                Html::text(&t.configuration),
                Html::markup(t.encounters.to_string()),
                html::num(Some(t.partial_per_1000), 1),
                html::num(Some(t.aeb_per_1000), 1),
                pct(t.avoided_pct),
                pct(t.sev_ego_pct),
                pct(t.sev_opp_pct),
            ]
        })
        .collect();
    h.push(&html::table(
        "trade",
        "The trade: false activations over all families beside Table V, per mode",
        &[
            "mode",
            "configuration",
            "encounters",
            "stage 1 /1000",
            "AEB /1000",
            "avoided %",
            "sev. ego %",
            "sev. opp %",
        ],
        &trade,
    ));
    h
}

/// A row of `sil faults --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct FaultRowView {
    /// Setting's label.
    pub fault: String,
    /// Sensor set.
    pub sensor_set: String,
    /// System.
    pub system: String,
    /// Threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Table V cases.
    pub cases: u64,
    /// Avoided (%).
    pub avoided_pct: f64,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
    /// Encounters.
    pub encounters: u64,
    /// Stage 1 per 1,000.
    pub partial_per_1000: f64,
    /// AEB per 1,000.
    pub aeb_per_1000: f64,
    /// Frames sent.
    pub frames: u64,
    /// Frames corrupted.
    pub corrupted: u64,
    /// CRC rejections.
    pub crc_rejected: u64,
    /// All rejections.
    pub rejected: u64,
    /// Cases with `Fault`.
    pub cases_with_fault_state: u64,
    /// AEB without a sensor object.
    pub aeb_without_sensor: u64,
}

/// `sil faults --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct FaultsView {
    /// Rows.
    pub rows: Vec<FaultRowView>,
    /// Every corrupted frame rejected.
    pub every_corrupted_frame_rejected: bool,
    /// No AEB without a sensor object.
    pub no_aeb_without_sensor: bool,
}

/// The fault sweep's table (`faults`), Δ avoided against the fault-free row of the same
/// configuration.
pub fn faults(f: &FaultsView) -> Html {
    let base = |r: &FaultRowView| {
        f.rows
            .iter()
            .find(|b| {
                b.fault == "none"
                    && b.sensor_set == r.sensor_set
                    && b.system == r.system
                    && b.ttc_threshold_s == r.ttc_threshold_s
            })
            .map(|b| b.avoided_pct)
    };
    let rows: Vec<Vec<Html>> = f
        .rows
        .iter()
        .map(|r| {
            vec![
                Html::text(&r.fault),
                Html::text(&label(&r.sensor_set, &r.system, r.ttc_threshold_s)),
                Html::markup(r.cases.to_string()),
                pct(r.avoided_pct),
                diff(r.avoided_pct, base(r)),
                pct(r.sev_ego_pct),
                pct(r.sev_opp_pct),
                Html::markup(r.encounters.to_string()),
                html::num(Some(r.partial_per_1000), 1),
                html::num(Some(r.aeb_per_1000), 1),
                Html::markup(r.frames.to_string()),
                Html::markup(r.corrupted.to_string()),
                Html::markup(r.crc_rejected.to_string()),
                Html::markup(r.rejected.to_string()),
                Html::markup(r.cases_with_fault_state.to_string()),
                Html::markup(r.aeb_without_sensor.to_string()),
            ]
        })
        .collect();
    let mut h = html::para(&format!(
        "Every corrupted frame rejected by the CRC: {}; no AEB without a sensor object: {}.",
        yes_no(f.every_corrupted_frame_rejected),
        yes_no(f.no_aeb_without_sensor)
    ));
    h.push(&html::table(
        "faults",
        "The fault sweep over CAN: Table V and the encounters that must not brake under each fault",
        &[
            "fault",
            "configuration",
            "cases",
            "avoided %",
            "Δ",
            "sev. ego %",
            "sev. opp %",
            "encounters",
            "stage 1 /1000",
            "AEB /1000",
            "frames",
            "corrupted",
            "CRC rejected",
            "rejected",
            "cases with Fault",
            "AEB without sensor",
        ],
        &rows,
    ));
    h
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "NO"
    }
}

/// A row of `sil ncap --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct NcapRowView {
    /// Layout.
    pub layout: String,
    /// System.
    pub system: String,
    /// Sensor set.
    pub sensor_set: String,
    /// Threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// VUT speed (km/h).
    pub vut_kph: f64,
    /// Target speed (km/h).
    pub target_kph: f64,
    /// Excluded by the protocol.
    pub excluded: bool,
    /// Avoided.
    pub avoided: bool,
    /// Impact speed (km/h).
    pub impact_speed_kph: Option<f64>,
    /// Speed reduction (km/h).
    pub speed_reduction_kph: Option<f64>,
    /// Points.
    pub points: f64,
    /// Maximum points.
    pub max_points: f64,
}

/// A score of `sil ncap --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct NcapScoreView {
    /// Layout.
    pub layout: String,
    /// System.
    pub system: String,
    /// Sensor set.
    pub sensor_set: String,
    /// Threshold (s).
    pub ttc_threshold_s: Option<f64>,
    /// Points.
    pub points: f64,
    /// Maximum points.
    pub max_points: f64,
}

/// `sil ncap --json`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct NcapView {
    /// The protocol.
    pub protocol: String,
    /// Rows.
    pub rows: Vec<NcapRowView>,
    /// Scores.
    pub scores: Vec<NcapScoreView>,
}

/// The NCAP scores (table `ncap-scores`), the grid (table `ncap`) and its figure.
pub fn ncap(n: &NcapView, figure: Option<Html>) -> Html {
    let scores: Vec<Vec<Html>> = n
        .scores
        .iter()
        .map(|s| {
            vec![
                Html::text(&s.layout),
                Html::text(&label(&s.sensor_set, &s.system, s.ttc_threshold_s)),
                html::num(Some(s.points), 2),
                html::num(Some(s.max_points), 2),
            ]
        })
        .collect();
    let grid: Vec<Vec<Html>> = n
        .rows
        .iter()
        .map(|r| {
            vec![
                Html::text(&r.layout),
                Html::text(&label(&r.sensor_set, &r.system, r.ttc_threshold_s)),
                html::num(Some(r.vut_kph), 0),
                html::num(Some(r.target_kph), 0),
                Html::markup(if r.excluded {
                    "excluded"
                } else if r.avoided {
                    "avoided"
                } else {
                    "impact"
                }),
                html::num(r.impact_speed_kph, 1),
                html::num(r.speed_reduction_kph, 1),
                html::num(Some(r.points), 2),
                html::num(Some(r.max_points), 2),
            ]
        })
        .collect();
    let mut h = html::para(&format!("Protocol: {}.", n.protocol));
    h.push(&html::table(
        "ncap-scores",
        "NCAP scores per layout and configuration",
        &["layout", "configuration", "points", "of"],
        &scores,
    ));
    if let Some(f) = figure {
        h.push(&f);
    }
    h.push(&html::table(
        "ncap",
        "The NCAP grid",
        &[
            "layout",
            "configuration",
            "VUT km/h",
            "target km/h",
            "result",
            "impact km/h",
            "reduction km/h",
            "points",
            "of",
        ],
        &grid,
    ));
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    const REPRO: &str = r#"{"cases_per_configuration": 4175, "rows": [
      {"sensor_set":"min","system":"aeb","ttc_threshold_s":null,"avoided_pct":38.49,"sev_ego_pct":5.73,
       "sev_opp_pct":7.91,"sev_ego_pooled_pct":1,"sev_opp_pooled_pct":1,"crashes":2568,"capped":0,
       "paper":{"avoided_pct":38.97,"sev_ego_pct":5.74,"sev_opp_pct":7.84},"per_scenario":[]},
      {"sensor_set":"mid","system":"two_stage","ttc_threshold_s":1.25,"avoided_pct":80.0,"sev_ego_pct":0.46,
       "sev_opp_pct":0.79,"crashes":3,"paper":{"avoided_pct":92.41,"sev_ego_pct":0.46,"sev_opp_pct":0.78}}]}"#;

    #[test]
    fn table_v_has_a_row_per_configuration_and_marks_the_one_out_of_tolerance() {
        let r: ReproView = parse("reproduce.json", REPRO).unwrap();
        let worst = [WorstCrash {
            configuration: "min - AEB".into(),
            impact_kph: 50.0,
            sev_ego_pct: 30.0,
            sev_opp_pct: 40.0,
            command: "sil run --scenario 3".into(),
        }];
        let h = table_v(&r, None, Some(&worst), &mut |_: &str| {
            Some("cases/x.html".into())
        })
        .into_string();
        assert!(
            h.contains("<a href=\"cases/x.html\">50.0 km/h, sev. ego 30.0 %</a></td></tr>"),
            "{h}"
        );
        let body = h.split("<tbody>").nth(1).unwrap();
        assert_eq!(body.matches("<tr>").count(), 2);
        assert!(
            h.contains("<td>min - AEB</td><td class=\"n\">38.49</td><td class=\"n\">38.97</td><td class=\"n\">-0.48</td>"),
            "{h}"
        );
        assert_eq!(
            h.matches("class=\"out\"").count(),
            1,
            "80 against 92.41 is out"
        );
        assert!(h.contains("not run: make it with <code>sil reproduce --plot"));
    }

    #[test]
    fn a_bad_input_names_itself() {
        let e = parse::<ReproView>("reproduce.json", "{\"rows\": 3}").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("reproduce.json: not the JSON its study writes"),
            "{e}"
        );
    }

    #[test]
    fn worst_cases_are_linked_and_the_improved_mode_replays_stop_aware() {
        let f: FamiliesView = parse(
            "false_activations.json",
            r#"{"rows":[{"mode":"improved","family":"gap","v2x":"ideal","sensor_set":"mid","system":"aeb",
              "ttc_threshold_s":null,"encounters":100,"partial_per_1000":0,"aeb_per_1000":10,"contacts":0,
              "mean_brake_s":0.5,"mean_speed_lost_kph":3.0,
              "worst":[{"speed_lost_kph":5,"brake_s":0.7,"command":"sil run --scenario 1"}]}]}"#,
        )
        .unwrap();
        let mut asked = Vec::new();
        let h = false_activations(&f, None, &mut |c: &str| {
            asked.push(c.to_owned());
            Some("cases/1.html".to_owned())
        })
        .into_string();
        assert_eq!(asked, ["sil run --scenario 1 --config stop_aware.toml"]);
        assert!(
            h.contains("<a href=\"cases/1.html\">−5.0 km/h, 0.70 s</a>"),
            "{h}"
        );
    }

    #[test]
    fn the_ncap_grid_reads_the_shape_of_sil_ncap() {
        let n: NcapView = parse(
            "ncap.json",
            r#"{"protocol":"Euro NCAP AEB C2C 4.3","rows":[{"layout":"CCFtap","system":"two_stage","sensor_set":"mid",
              "ttc_threshold_s":1.5,"vut_kph":30,"target_kph":20,"excluded":false,"avoided":true,
              "impact_speed_kph":null,"speed_reduction_kph":30,"points":1,"max_points":1}],
              "scores":[{"layout":"CCFtap","system":"two_stage","sensor_set":"mid","ttc_threshold_s":1.5,"points":1,"max_points":1}]}"#,
        )
        .unwrap();
        let h = ncap(&n, None).into_string();
        assert!(h.contains("<td>CCFtap</td><td>mid - 1.5 s</td><td class=\"n\">30</td><td class=\"n\">20</td><td>avoided</td><td class=\"n\">–</td>"), "{h}");
        assert_eq!(h.matches("<table").count(), 2);
    }
}

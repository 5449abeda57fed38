//! The sections of `sil report`'s page, each rendered from the JSON its study writes, read
//! back into the study's own types:
//! Table V (`sil reproduce --json`), V2X as it arrives (`sil reproduce --v2x P --json`, the
//! benefit curves of `sil sweep --plot`), the encounters that must not brake (`sil
//! false-activations --json`), the fault sweep (`sil faults --json`) and the NCAP grid (`sil
//! ncap --json`). A section never runs anything: the cases it links are named by their `sil
//! run` command, and a [`Linker`] turns each into the relative address of its page.

use crate::engine::ConfigRun;
use crate::report::attribution::{Attribution, AttributionRow, Harmed};
use crate::report::html::{self, Html};
use crate::report::Report;
use crate::studies::curves::Curve;
use crate::studies::families::report::{replay_command, FamilyReport, FamilyRow, Worst};
use crate::studies::faults::report::{FaultReport, FaultRow};
use crate::studies::ncap::NcapReport;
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
    r: &Report,
    figure: Option<Html>,
    worst: Option<&[WorstCrash]>,
    link: &mut Linker<'_>,
) -> Html {
    let rows: Vec<Vec<Html>> = r
        .rows
        .iter()
        .map(|row| {
            let p = row.paper;
            let ok = row.within_tolerance();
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
pub fn v2x_profiles(ideal: &Report, profiles: &[(&str, Option<&Report>)]) -> Html {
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
fn harmed_command(row: &AttributionRow, c: &Harmed, profile: &str) -> String {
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
pub fn attribution(a: &Attribution, figure: Option<Html>, link: &mut Linker<'_>) -> Html {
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

/// The benefit curves' values (table `curves`) and their figure if given.
pub fn curves(cs: &[Curve], figure: Option<Html>) -> Html {
    let rows: Vec<Vec<Html>> = cs
        .iter()
        .flat_map(|c| {
            c.points.iter().map(move |p| {
                let pm = |k: usize| Html::markup(format!("{:.2} ± {:.2}", p.mean[k], p.ci95[k]));
                vec![
                    Html::text(&c.configuration),
                    Html::text(c.axis),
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

/// The config file a case of the improved mode replays with (`--config`).
pub const STOP_AWARE_CONFIG: &str = "stop_aware.toml";

/// The `sil run` command of a worst encounter as the page links it: in the improved mode
/// with `--config stop_aware.toml` (`[controller] stop_aware = true`).
pub fn worst_command(row: &FamilyRow, w: &Worst) -> String {
    if row.mode == "improved" {
        format!("{} --config {STOP_AWARE_CONFIG}", w.command)
    } else {
        w.command.clone()
    }
}

/// The false activations per family, mode and configuration (table `false-activations`),
/// each row's worst encounter linked to its page, the trade (table `trade`) and the figure.
pub fn false_activations(f: &FamilyReport, figure: Option<Html>, link: &mut Linker<'_>) -> Html {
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
                Html::text(r.mode),
                Html::text(r.family),
                Html::text(&r.v2x),
                Html::text(&r.config().label()),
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
                Html::text(t.mode),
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

/// The fault sweep's table (`faults`), Δ avoided against the fault-free row of the same
/// configuration.
pub fn faults(f: &FaultReport) -> Html {
    let base = |r: &FaultRow| {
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
                Html::text(&r.config().label()),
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

/// The NCAP scores (table `ncap-scores`), the grid (table `ncap`) and its figure.
pub fn ncap(n: &NcapReport, figure: Option<Html>) -> Html {
    let scores: Vec<Vec<Html>> = n
        .scores
        .iter()
        .map(|s| {
            vec![
                Html::text(s.layout.name()),
                Html::text(&s.config().label()),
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
                Html::text(r.layout.name()),
                Html::text(&r.config().label()),
                html::num(Some(r.vut_kph), 0),
                html::num(Some(r.target_kph), 0),
                Html::markup(if r.excluded {
                    "excluded"
                } else if r.avoided {
                    "avoided"
                } else {
                    "impact"
                }),
                html::num(Some(r.impact_speed_kph), 1),
                html::num(Some(r.speed_reduction_kph), 1),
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

    /// Two rows of `sil reproduce --json` (its whole shape, the per-scenario lists cut).
    const REPRO: &str = r#"{"cases_per_configuration": 4175, "rows": [
      {"sensor_set":"min","system":"aeb","ttc_threshold_s":null,"avoided_pct":38.49,"sev_ego_pct":5.73,
       "sev_opp_pct":7.91,"sev_ego_pooled_pct":1,"sev_opp_pooled_pct":1,"crashes":2568,"capped":0,
       "paper":{"avoided_pct":38.97,"sev_ego_pct":5.74,"sev_opp_pct":7.84},"per_scenario":[]},
      {"sensor_set":"mid","system":"two_stage","ttc_threshold_s":1.25,"avoided_pct":80.0,"sev_ego_pct":0.46,
       "sev_opp_pct":0.79,"sev_ego_pooled_pct":0.5,"sev_opp_pooled_pct":0.8,"crashes":3,"capped":0,
       "paper":{"avoided_pct":92.41,"sev_ego_pct":0.46,"sev_opp_pct":0.78},
       "per_scenario":[{"scenario":1,"cases":75,"avoided_pct":80.0,"sev_ego_pct":0.46,"sev_opp_pct":0.79}]}]}"#;

    #[test]
    fn table_v_has_a_row_per_configuration_and_marks_the_one_out_of_tolerance() {
        let r: Report = parse("reproduce.json", REPRO).unwrap();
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
    fn the_golden_report_reads_back_into_a_report_that_writes_the_same_bytes() {
        let golden = include_str!("../../../tests/golden/reproduce.json");
        let r: Report = parse("reproduce.json", golden).unwrap();
        assert_eq!(r.rows.len(), 12);
        assert_eq!(r.golden_json(), golden);
    }

    #[test]
    fn a_bad_input_names_itself() {
        let e = parse::<Report>("reproduce.json", "{\"rows\": 3}").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("reproduce.json: not the JSON its study writes"),
            "{e}"
        );
        let unknown = REPRO
            .replace("\"prem\"", "\"max\"")
            .replace("\"min\"", "\"max\"");
        let e = parse::<Report>("reproduce.json", &unknown).unwrap_err();
        assert!(e.to_string().contains("unknown variant `max`"), "{e}");
    }

    /// A row of `sil false-activations --json` in the improved mode and its worst case.
    const FAMILIES: &str = r#"{"rows":[{"mode":"improved","family":"gap","v2x":"ideal","sensor_set":"mid",
      "system":"aeb","ttc_threshold_s":null,"encounters":100,"partial_activations":0,"aeb_activations":1,
      "partial_per_1000":0,"aeb_per_1000":10,"partial_by_source":{"v2x":0,"sensor":0,"fused":0},"contacts":0,
      "mean_brake_s":0.5,"mean_speed_lost_kph":3.0,
      "worst":[{"speed_lost_kph":5,"brake_s":0.7,"command":"sil run --scenario 1"}]}],
      "trade":[{"mode":"improved","configuration":"mid - AEB","encounters":100,"partial_per_1000":0,
      "aeb_per_1000":10,"avoided_pct":60.79,"sev_ego_pct":3.52,"sev_opp_pct":4.97}]}"#;

    #[test]
    fn worst_cases_are_linked_and_the_improved_mode_replays_stop_aware() {
        let f: FamilyReport = parse("false_activations.json", FAMILIES).unwrap();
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
        assert!(
            h.contains("<td>improved</td><td>mid - AEB</td><td class=\"n\">100</td>"),
            "the trade: {h}"
        );
    }

    #[test]
    fn a_mode_or_family_the_program_does_not_know_is_refused() {
        for (from, to, why) in [
            ("\"gap\"", "\"gaps\"", "`gaps` is not a family"),
            ("\"improved\"", "\"better\"", "`better` is not a mode"),
        ] {
            let e = parse::<FamilyReport>("false_activations.json", &FAMILIES.replace(from, to))
                .unwrap_err();
            assert!(e.to_string().contains(why), "{e}");
        }
    }

    #[test]
    fn the_ncap_grid_reads_the_shape_of_sil_ncap() {
        let n: NcapReport = parse(
            "ncap.json",
            r#"{"protocol":"Euro NCAP CCCscp","rows":[{"layout":"obstructed","system":"two_stage",
              "sensor_set":"mid","ttc_threshold_s":1.5,"vut_kph":30,"target_kph":20,"range":"standard",
              "excluded":false,"avoided":true,"impact_speed_kph":0,"speed_reduction_kph":30,"points":0.24,
              "max_points":0.24,"approaches":[{"approach":"nearside","avoided":true,"impact_speed_kph":0},
              {"approach":"farside","avoided":true,"impact_speed_kph":0}]}],
              "scores":[{"layout":"obstructed","system":"two_stage","sensor_set":"mid","ttc_threshold_s":1.5,
              "points":6.75,"max_points":6.75,"standard_points":6,"extended_points":0.75,"standard_green":25,
              "extended_green":8,"robustness_points_not_modelled":0.75}],"wall_s":0.1}"#,
        )
        .unwrap();
        let h = ncap(&n, None).into_string();
        assert!(h.contains("<td>obstructed</td><td>mid - 1.5 s</td><td class=\"n\">30</td><td class=\"n\">20</td><td>avoided</td><td class=\"n\">0.0</td><td class=\"n\">30.0</td>"), "{h}");
        assert!(
            h.contains("<td>obstructed</td><td>mid - 1.5 s</td><td class=\"n\">6.75</td>"),
            "{h}"
        );
        assert_eq!(h.matches("<table").count(), 2);
    }

    #[test]
    fn the_fault_table_gives_each_row_its_change_against_the_fault_free_run() {
        let row = |fault: &str, kind: &str, avoided: f64| {
            format!(
                r#"{{"fault":"{fault}","kind":"{kind}","message":null,"value":null,"sensor_set":"mid",
                "system":"aeb","ttc_threshold_s":null,"cases":10,"avoided_pct":{avoided},"sev_ego_pct":1,
                "sev_opp_pct":2,"encounters":5,"partial_activations":0,"aeb_activations":0,
                "partial_per_1000":0,"aeb_per_1000":0,"frames":100,"corrupted":0,"crc_rejected":0,
                "rejected":0,"cases_with_fault_state":0,"aeb_without_sensor":0}}"#
            )
        };
        let text = format!(
            r#"{{"rows":[{},{}],"every_corrupted_frame_rejected":true,"no_aeb_without_sensor":true}}"#,
            row("none", "none", 60.0),
            row("actuator_dead", "actuator_dead", 0.0)
        );
        let f: FaultReport = parse("faults.json", &text).unwrap();
        let h = faults(&f).into_string();
        assert!(
            h.contains("<td>actuator_dead</td><td>mid - AEB</td><td class=\"n\">10</td><td class=\"n\">0.00</td><td class=\"n\">-60.00</td>"),
            "{h}"
        );
        assert!(h.contains("rejected by the CRC: yes; no AEB without a sensor object: yes."));
    }
}

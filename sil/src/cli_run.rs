//! `sil run` (one case with its timeline) and `sil sweep` (cases to CSV).

use crate::cli::{load_config, progress_bar, CliResult, RunArgs};
use crate::config::{Config, SystemConfig};
use crate::geometry::V2;
use crate::runner::{
    run_all, run_case, system_config, CaseResult, Harness, Observer, SlotView, Transport,
};
use crate::scenarios::{self, lists, Case, Variation};
use crate::world::World;
use brake_can_bridge::{candump, CanFrame};
use controller::io::BrakeLevel;
use controller::time::Instant;
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;

/// One event of a case's timeline.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Time since the start (s).
    pub time_s: f64,
    /// What happened.
    pub what: String,
}

/// Both vehicles at a moment worth drawing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Snapshot {
    /// Time (s).
    pub time_s: f64,
    /// Label on the drawing.
    pub label: &'static str,
    /// Ego centre.
    pub ego: V2,
    /// Opponent centre.
    pub opp: V2,
    /// Ego speed (m/s).
    pub ego_speed: f64,
}

/// Records the timeline of one case.
#[derive(Debug, Default)]
pub struct Timeline {
    /// Events in time order.
    pub events: Vec<Event>,
    /// Moments to draw.
    pub snapshots: Vec<Snapshot>,
    seen_v2x: bool,
    seen_sensor: bool,
    reported_v2x: bool,
    reported_sensor: bool,
    partial_fired: bool,
    emergency_fired: bool,
    level: BrakeLevel,
    command: Option<(f64, f64)>,
    plateau: bool,
    last_decel: f64,
    closest: Option<(f64, Snapshot)>,
}

fn snapshot(view: &SlotView<'_>, label: &'static str) -> Snapshot {
    Snapshot {
        time_s: view.time,
        label,
        ego: view.world.ego.center,
        opp: view.world.opp.center,
        ego_speed: view.world.ego.speed,
    }
}

/// Gap between the two footprints along the separating axes (0 when touching).
fn gap(w: &World) -> f64 {
    let d = w.opp.center - w.ego.center;
    let dx = d.x.abs() - 0.5 * (w.ego.shape.width_m + w.opp.shape.length_m);
    let dy = d.y.abs() - 0.5 * (w.ego.shape.length_m + w.opp.shape.width_m);
    dx.max(dy).max(0.0)
}

impl Timeline {
    fn note(&mut self, t: f64, what: String) {
        self.events.push(Event { time_s: t, what });
    }

    fn sights(&mut self, v: &SlotView<'_>) {
        if v.seen_v2x && !self.seen_v2x {
            self.seen_v2x = true;
            self.note(v.time, "first sight: V2X".into());
            self.snapshots.push(snapshot(v, "V2X sight"));
        }
        if v.seen_sensor && !self.seen_sensor {
            self.seen_sensor = true;
            self.note(v.time, "first sight: onboard sensors".into());
            self.snapshots.push(snapshot(v, "sensor sight"));
        }
        if !v.inputs.v2x.is_empty() && !self.reported_v2x {
            self.reported_v2x = true;
            self.note(v.time, "object reported to the controller: V2X".into());
        }
        if !v.inputs.sensor.is_empty() && !self.reported_sensor {
            self.reported_sensor = true;
            self.note(
                v.time,
                "object reported to the controller: onboard sensors".into(),
            );
        }
    }

    fn triggers(&mut self, v: &SlotView<'_>) {
        let d = &v.outputs.diagnostics;
        let crit = d
            .critical
            .map_or((f32::NAN, f32::NAN), |c| (c.ttc, c.x_crash));
        if d.partial.triggered && !self.partial_fired {
            self.partial_fired = true;
            self.note(
                v.time,
                format!(
                    "stage 1 (partial) triggers: TTC {:.3} s, x_crash {:.2} m, x_stop {:.2} m",
                    crit.0, crit.1, d.partial.x_stop
                ),
            );
            self.snapshots.push(snapshot(v, "partial trigger"));
        }
        if d.emergency.triggered && !self.emergency_fired {
            self.emergency_fired = true;
            self.note(
                v.time,
                format!(
                    "stage 2 (AEB) triggers: TTC {:.3} s, x_crash {:.2} m, x_stop {:.2} m",
                    crit.0, crit.1, d.emergency.x_stop
                ),
            );
            self.snapshots.push(snapshot(v, "AEB trigger"));
        }
    }

    fn brake(&mut self, v: &SlotView<'_>) {
        let level = v.outputs.request.level;
        if level != self.level {
            self.level = level;
            self.note(v.time, format!("brake request: {level:?}"));
        }
        let cmd = (v.in_force.decel, v.in_force.jerk);
        if self.command != Some(cmd) {
            if self.command.is_some() {
                self.note(
                    v.time - v.slot_s,
                    format!(
                        "brake: dead time over, decel {:.2} m/s² → {:.1} m/s² at {:.0} m/s³",
                        self.last_decel, cmd.0, cmd.1
                    ),
                );
            }
            self.command = Some(cmd);
            self.plateau = false;
        }
        if !self.plateau && cmd.0 > 0.0 && (v.decel - cmd.0).abs() < 1e-9 {
            self.plateau = true;
            self.note(v.time, format!("brake: {:.1} m/s² reached", cmd.0));
        }
        if cmd.0 == 0.0 && self.last_decel > 0.0 && v.decel == 0.0 {
            self.note(v.time, "brake: released".into());
        }
        self.last_decel = v.decel;
    }
}

impl Observer for Timeline {
    fn slot(&mut self, v: &SlotView<'_>) {
        self.sights(v);
        self.triggers(v);
        self.brake(v);
        let g = gap(v.world);
        if self.closest.is_none_or(|(best, _)| g < best) {
            self.closest = Some((g, snapshot(v, "closest approach")));
        }
    }
}

/// The timeline, and the bus traffic as a candump log when one is asked for.
struct Recorder<'a> {
    timeline: &'a mut Timeline,
    dump: Option<candump::Writer<BufWriter<File>>>,
    written: u64,
    /// The first write error: the run goes on, the command fails at the end.
    error: Option<std::io::Error>,
}

impl<'a> Recorder<'a> {
    fn new(timeline: &'a mut Timeline, candump: Option<&Path>) -> std::io::Result<Self> {
        let dump = match candump {
            Some(p) => Some(candump::Writer::new(
                BufWriter::new(File::create(p)?),
                "can0",
            )),
            None => None,
        };
        Ok(Recorder {
            timeline,
            dump,
            written: 0,
            error: None,
        })
    }

    /// Flushes the log; the number of frames written.
    fn finish(self) -> std::io::Result<u64> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if let Some(d) = self.dump {
            d.into_inner().flush()?;
        }
        Ok(self.written)
    }
}

impl Observer for Recorder<'_> {
    fn slot(&mut self, view: &SlotView<'_>) {
        self.timeline.slot(view);
    }

    fn frame(&mut self, now: Instant, frame: &CanFrame) {
        let (Some(d), None) = (self.dump.as_mut(), self.error.as_ref()) else {
            return;
        };
        match d.write(now, frame) {
            Ok(()) => self.written += 1,
            Err(e) => self.error = Some(e),
        }
    }
}

/// The JSON of `sil run`.
#[derive(Debug, Serialize)]
struct RunReport<'a> {
    case: &'a Case,
    configuration: SystemConfig,
    events: &'a [Event],
    outcome: &'a crate::runner::Outcome,
    impact_kph: Option<f64>,
    snapshots: &'a [Snapshot],
}

/// Finds a scenario by number.
fn scenario(cfg: &Config, id: u32) -> Result<scenarios::Scenario, String> {
    scenarios::scenarios(cfg)
        .into_iter()
        .find(|s| s.id == id)
        .ok_or_else(|| format!("no scenario {id}"))
}

/// `sil run`.
pub fn run(args: &RunArgs) -> CliResult {
    let cfg = load_config(args.config.as_deref())?;
    let case = Case {
        scenario: scenario(&cfg, args.scenario)?,
        variation: Variation {
            ego_kph: args.ego_kph,
            opp_kph: args.opp_kph,
            impact_pct: args.impact_pct,
        },
    };
    let sys = system_config(args.sensor.into(), args.system.into(), args.ttc);
    let transport = if args.over_can() {
        Transport::Can
    } else {
        Transport::Direct
    };
    let harness = Harness::new(&cfg, sys)?.over(transport);
    let mut tl = Timeline::default();
    let mut rec = Recorder::new(&mut tl, args.candump.as_deref())?;
    let outcome = run_case(&harness, &case, None, &mut rec)?;
    let written = rec.finish()?;
    let end = match &outcome.contact {
        Some(c) => {
            tl.note(
                c.time,
                format!(
                    "CONTACT at {:.1} km/h, impact location {:.1} % (zone {:?}); sev. ego {:.2} %, sev. opp {:.2} %",
                    c.ego_speed * 3.6,
                    c.location * 100.0,
                    c.zone,
                    outcome.sev_ego * 100.0,
                    outcome.sev_opp * 100.0
                ),
            );
            let w = World::place(&case, &cfg);
            let _ = w;
            tl.closest.map(|(_, s)| Snapshot {
                label: "contact",
                ..s
            })
        }
        None => {
            let (g, s) = tl.closest.unwrap_or((
                f64::NAN,
                Snapshot {
                    time_s: 0.0,
                    label: "",
                    ego: V2::default(),
                    opp: V2::default(),
                    ego_speed: 0.0,
                },
            ));
            tl.note(
                outcome.end_s,
                format!(
                    "MISS: closest approach {:.2} m at {:.2} s; ego ends at {:.1} km/h",
                    g,
                    s.time_s,
                    outcome.end_speed * 3.6
                ),
            );
            tl.closest.map(|(_, s)| s)
        }
    };
    tl.events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    if let Some(s) = end {
        tl.snapshots.push(s);
    }
    println!(
        "scenario {} ({:?}, {:?} opponent, {:?}, d_ego {} m, d_opp {} m), ego {} km/h, opponent {} km/h, impact {} %, {}",
        case.scenario.id,
        case.scenario.use_case,
        case.scenario.opponent,
        case.scenario.obstruction,
        case.scenario.d_ego,
        case.scenario.d_opp,
        args.ego_kph,
        args.opp_kph,
        args.impact_pct,
        sys.label()
    );
    for e in &tl.events {
        println!("{:>8.3} s  {}", e.time_s, e.what);
    }
    if let Some(b) = &outcome.bus {
        println!(
            "over CAN: {} frames, {} rejected, {} lost (timeouts, incomplete lists, invalid objects)",
            b.frames, b.rejected_frames, b.lost
        );
    }
    if let Some(p) = &args.candump {
        println!("candump: {written} frames written to {}", p.display());
    }
    if let Some(p) = &args.json {
        let report = RunReport {
            case: &case,
            configuration: sys,
            events: &tl.events,
            outcome: &outcome,
            impact_kph: outcome.contact.map(|c| c.ego_speed * 3.6),
            snapshots: &tl.snapshots,
        };
        std::fs::write(p, serde_json::to_string_pretty(&report)?)?;
    }
    if let Some(p) = &args.svg {
        crate::plot::crossing(&cfg, &harness, &case, &tl.snapshots, p)?;
    }
    Ok(())
}

/// The cases a sweep selects, in the order of SPEC §2.
pub fn sweep_cases(cfg: &Config) -> Vec<Case> {
    let sel = cfg.sweep.clone().unwrap_or_default();
    let keep = |list: &Option<Vec<f64>>, v: f64| list.as_ref().is_none_or(|l| l.contains(&v));
    scenarios::scenarios(cfg)
        .into_iter()
        .filter(|s| sel.scenarios.as_ref().is_none_or(|l| l.contains(&s.id)))
        .flat_map(|s| {
            scenarios::variations(lists(cfg, s.opponent))
                .into_iter()
                .map(move |variation| Case {
                    scenario: s,
                    variation,
                })
        })
        .filter(|c| {
            keep(&sel.ego_kph, c.variation.ego_kph)
                && keep(&sel.opp_kph, c.variation.opp_kph)
                && keep(&sel.impact_pct, c.variation.impact_pct)
        })
        .collect()
}

/// One CSV row of `sil sweep`.
#[derive(Debug, Serialize)]
pub struct SweepRow {
    /// Scenario number.
    pub scenario: u32,
    /// Opponent kind.
    pub opponent: &'static str,
    /// Ego speed (km/h).
    pub ego_kph: f64,
    /// Opponent speed (km/h).
    pub opp_kph: f64,
    /// Unbraked impact location (%).
    pub impact_pct: f64,
    /// System.
    pub system: &'static str,
    /// Stage 1's threshold (s), empty for AEB.
    pub ttc_threshold_s: Option<f64>,
    /// Sensor set.
    pub sensor_set: &'static str,
    /// Crashed.
    pub crashed: bool,
    /// Impact speed (km/h), empty when avoided.
    pub impact_kph: Option<f64>,
    /// Impact location along the opponent (%), empty when avoided.
    pub impact_location_pct: Option<f64>,
    /// Zone A/B/C, empty when avoided.
    pub zone: Option<String>,
    /// Sev. ego (%).
    pub sev_ego_pct: f64,
    /// Sev. opp (%).
    pub sev_opp_pct: f64,
    /// Stage 1's first trigger (s).
    pub partial_trigger_s: Option<f64>,
    /// Stage 2's first trigger (s).
    pub emergency_trigger_s: Option<f64>,
    /// End of the case (s).
    pub end_s: f64,
}

/// The CSV row of one result.
pub fn sweep_row(sys: &SystemConfig, r: &CaseResult) -> SweepRow {
    let o = &r.outcome;
    SweepRow {
        scenario: r.case.scenario.id,
        opponent: match r.case.scenario.opponent {
            crate::config::OpponentKind::Car => "car",
            crate::config::OpponentKind::Bicycle => "bicycle",
        },
        ego_kph: r.case.variation.ego_kph,
        opp_kph: r.case.variation.opp_kph,
        impact_pct: r.case.variation.impact_pct,
        system: sys.system.name(),
        ttc_threshold_s: sys.ttc_threshold_s,
        sensor_set: sys.sensor_set.name(),
        crashed: o.crashed(),
        impact_kph: o.contact.map(|c| c.ego_speed * 3.6),
        impact_location_pct: o.contact.map(|c| c.location * 100.0),
        zone: o.contact.map(|c| format!("{:?}", c.zone)),
        sev_ego_pct: o.sev_ego * 100.0,
        sev_opp_pct: o.sev_opp * 100.0,
        partial_trigger_s: o.partial_trigger_s,
        emergency_trigger_s: o.emergency_trigger_s,
        end_s: o.end_s,
    }
}

/// `sil sweep`.
pub fn sweep(config: &Path, out: &Path) -> CliResult {
    let cfg = Config::load(config)?;
    let systems = cfg
        .sweep
        .as_ref()
        .and_then(|s| s.configurations.clone())
        .unwrap_or_else(|| cfg.configurations.clone());
    let cases = sweep_cases(&cfg);
    let bar = progress_bar((cases.len() * systems.len()) as u64);
    let runs = run_all(&cfg, &systems, &cases, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    let mut w = csv::Writer::from_path(out)?;
    for run in &runs {
        for r in &run.results {
            w.serialize(sweep_row(&run.sys, r))?;
        }
    }
    w.flush()?;
    println!(
        "{} cases × {} configurations written to {}",
        cases.len(),
        systems.len(),
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{SensorSet, System};

    #[test]
    fn sweep_selects_subsets_in_spec_order() {
        let text = "[sweep]\nscenarios = [2, 31]\nego_kph = [60.0]\nimpact_pct = [50.0]\n";
        let cfg = Config::from_toml(text).unwrap();
        let c = sweep_cases(&cfg);
        // Scenario 2: 5 opponent speeds; scenario 31: 5 bicycle speeds.
        assert_eq!(c.len(), 10);
        assert!(c[..5].iter().all(|c| c.scenario.id == 2));
        assert_eq!(c[5].scenario.id, 31);
        assert!(c
            .iter()
            .all(|c| c.variation.ego_kph == 60.0 && c.variation.impact_pct == 50.0));
        assert_eq!(sweep_cases(&Config::default()).len(), 4175);
    }

    #[test]
    fn the_shipped_sweep_example_parses_and_selects() {
        let cfg = Config::from_toml(include_str!("../config/sweep_example.toml")).unwrap();
        // Three car scenarios × 5 × 3 × 5 and one bicycle scenario × 5 × 3 × 3.
        assert_eq!(sweep_cases(&cfg).len(), 3 * 75 + 45);
        let systems = cfg.sweep.unwrap().configurations.unwrap();
        assert_eq!(systems.len(), 2);
        assert_eq!(systems[1].ttc_threshold_s, Some(1.25));
    }

    #[test]
    fn timeline_orders_sight_report_trigger_and_brake() {
        let cfg = Config::default();
        let case = Case {
            scenario: scenario(&cfg, 2).unwrap(),
            variation: Variation {
                ego_kph: 50.0,
                opp_kph: 30.0,
                impact_pct: 50.0,
            },
        };
        let sys = system_config(SensorSet::Mid, System::TwoStage, Some(1.5));
        let h = Harness::new(&cfg, sys).unwrap();
        let mut tl = Timeline::default();
        let out = run_case(&h, &case, None, &mut tl).unwrap();
        assert!(out.contact.is_none());
        let when = |prefix: &str| {
            tl.events
                .iter()
                .find(|e| e.what.starts_with(prefix))
                .map(|e| e.time_s)
                .unwrap_or_else(|| panic!("no event {prefix}"))
        };
        let sight = when("first sight: V2X");
        assert!((when("object reported to the controller: V2X") - sight - 0.3).abs() < 1e-9);
        let trigger = when("stage 1 (partial) triggers");
        assert!((trigger - 8.5).abs() < 1e-9);
        assert!((when("brake: dead time over") - trigger - 0.12).abs() < 1e-9);
        assert!(tl.snapshots.iter().any(|s| s.label == "partial trigger"));
    }

    #[test]
    fn candump_holds_every_frame_of_the_case_in_time_order() {
        let cfg = Config::default();
        let case = Case {
            scenario: scenario(&cfg, 21).unwrap(),
            variation: Variation {
                ego_kph: 60.0,
                opp_kph: 40.0,
                impact_pct: 25.0,
            },
        };
        let sys = system_config(SensorSet::Min, System::TwoStage, Some(1.25));
        let h = Harness::new(&cfg, sys).unwrap().over(Transport::Can);
        let path = std::env::temp_dir().join(format!("sil-candump-{}.log", std::process::id()));
        let mut tl = Timeline::default();
        let mut rec = Recorder::new(&mut tl, Some(&path)).unwrap();
        let out = run_case(&h, &case, None, &mut rec).unwrap();
        let written = rec.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let records: Vec<_> = text
            .lines()
            .map(|l| candump::parse_line(l).unwrap())
            .collect();
        assert_eq!(records.len() as u64, written);
        assert_eq!(Some(written), out.bus.map(|b| b.frames));
        assert!(text.starts_with("(1700000000.000000) can0 110#"));
        assert!(records.windows(2).all(|w| w[0].unix_us <= w[1].unix_us));
        let last = records.last().unwrap();
        assert_eq!(last.frame.raw_id(), 0x400, "ControllerStatus closes a slot");
        let last_slot_us = i64::from(out.steps - 1) * 10_000;
        assert_eq!(last.unix_us, 1_700_000_000_000_000 + last_slot_us);
        assert!(out.contact.is_some() && out.emergency_trigger_s.is_some());
    }
}

//! The timeline of one case (what `sil run` prints and writes): first sights, reports to
//! the controller, triggers, the brake's phases, and the end (contact or closest approach),
//! with snapshots of both vehicles at the moments worth drawing.

use crate::engine::{Harness, Observer, Outcome, SlotView};
use crate::model::geometry::{point, Point2};
use crate::model::scenarios::Case;
use crate::model::World;
use controller::io::BrakeLevel;
pub use sil_schema::Event;
use sil_schema::RunRecord;

pub use sil_schema::Snapshot;

/// No moment (the end of a case that never ran a slot).
fn no_snapshot() -> Snapshot {
    Snapshot {
        time_s: 0.0,
        label: String::new(),
        ego: sil_schema::Point::default(),
        opp: sil_schema::Point::default(),
        ego_speed: 0.0,
    }
}

/// Records the timeline of one case; [`Timeline::finish`] closes it.
#[derive(Debug, Default)]
pub struct Timeline {
    /// Events so far, in the order they were noted.
    pub events: Vec<Event>,
    /// Moments to draw so far.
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
    /// The CAM events (CAM-chain profiles), as the recording holds them.
    pub cams: Vec<sil_schema::CamEvent>,
    /// Every CPM event of the roadside unit, for `--cpm-log` and the recording.
    pub cpms: Vec<sil_schema::CpmEvent>,
    /// Where each CAM event happened (for the drawing), once its slot is shown.
    pub cam_marks: Vec<CamMark>,
    pending_marks: Vec<v2x::radio::EventKind>,
}

/// A CAM event on the drawing: `sent` and `lost` at the opponent's antenna, `received` at
/// the ego's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CamMark {
    /// What happened.
    pub kind: v2x::radio::EventKind,
    /// Where (m).
    pub at: Point2<f64>,
}

fn snapshot(view: &SlotView<'_>, label: &'static str) -> Snapshot {
    Snapshot {
        time_s: view.time,
        label: label.to_owned(),
        ego: point(&view.world.ego.center),
        opp: point(&view.world.opp.center),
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
        let on = d.critical.map_or(String::new(), |c| {
            let from = match (c.sources.v2x, c.sources.sensor) {
                (true, true) => "V2X + sensors",
                (true, false) => "V2X",
                _ => "sensors",
            };
            format!(" on object {} ({from})", c.id)
        });
        if d.partial.triggered && !self.partial_fired {
            self.partial_fired = true;
            self.note(
                v.time,
                format!(
                    "stage 1 (partial) triggers{on}: TTC {:.3} s, x_crash {:.2} m, x_stop {:.2} m",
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
                    "stage 2 (AEB) triggers{on}: TTC {:.3} s, x_crash {:.2} m, x_stop {:.2} m",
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
    fn cam(&mut self, e: &v2x::radio::Event) {
        let t_s = e.t_us as f64 * 1e-6;
        let age_s = e.age_us.map(|a| a as f64 * 1e-6);
        let what = match age_s {
            Some(age) => format!(
                "CAM {} from {}: age {:.0} ms",
                e.label(),
                e.station_id,
                age * 1e3
            ),
            None => format!(
                "CAM {} from {} ({} bytes)",
                e.label(),
                e.station_id,
                e.bytes.len()
            ),
        };
        self.note(t_s, what);
        self.pending_marks.push(e.kind);
        self.cams.push(sil_schema::CamEvent {
            t_s,
            station_id: e.station_id,
            event: e.label(),
            age_s,
            uper_hex: hex(&e.bytes),
            fields: e.fields.as_ref().map(|f| f.flatten()),
            secured: e.secured.as_ref().map(|s| sil_schema::SecuredHex {
                secured_hex: hex(&s.bytes),
                tbs_hex: hex(&s.tbs),
                signer_cert_hex: hex(&s.signer_cert),
                signature_hex: hex(&s.signature),
                public_key_hex: hex(&s.public_key),
            }),
        });
    }

    fn cpm(&mut self, e: &v2x::radio::Event) {
        let t_s = e.t_us as f64 * 1e-6;
        let age_s = e.age_us.map(|a| a as f64 * 1e-6);
        let what = match (&e.cpm, age_s) {
            (_, Some(age)) => format!(
                "CPM {} from RSU {}: age {:.0} ms",
                e.label(),
                e.station_id,
                age * 1e3
            ),
            (Some(f), None) => format!(
                "CPM {} from RSU {}: {} objects ({} bytes)",
                e.label(),
                e.station_id,
                f.objects.len(),
                e.bytes.len()
            ),
            (None, None) => format!(
                "CPM {} from RSU {} ({} bytes)",
                e.label(),
                e.station_id,
                e.bytes.len()
            ),
        };
        self.note(t_s, what);
        self.cpms.push(sil_schema::CpmEvent {
            t_s,
            station_id: e.station_id,
            event: e.label(),
            age_s,
            uper_hex: hex(&e.bytes),
            fields: e.cpm.as_ref().map(|f| f.flatten()),
        });
    }

    fn wants_cams(&self) -> bool {
        true
    }

    fn slot(&mut self, v: &SlotView<'_>) {
        for kind in std::mem::take(&mut self.pending_marks) {
            let vehicle = match kind {
                v2x::radio::EventKind::Received
                | v2x::radio::EventKind::Injected
                | v2x::radio::EventKind::Stale
                | v2x::radio::EventKind::Full => &v.world.ego,
                _ => &v.world.opp,
            };
            self.cam_marks.push(CamMark {
                kind,
                at: vehicle.behind_front(vehicle.shape.antenna_behind_front_m),
            });
        }
        self.sights(v);
        self.triggers(v);
        self.brake(v);
        let g = gap(v.world);
        if self.closest.as_ref().is_none_or(|(best, _)| g < *best) {
            self.closest = Some((g, snapshot(v, "closest approach")));
        }
    }
}

impl Timeline {
    /// Closes the timeline with the case's end: the contact, or the closest approach of a
    /// miss; events in time order, and the last snapshot the contact or closest approach.
    pub fn finish(mut self, outcome: &Outcome) -> (Vec<Event>, Vec<Snapshot>) {
        let end = match &outcome.contact {
            Some(c) => {
                self.note(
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
                self.closest.map(|(_, s)| Snapshot {
                    label: "contact".to_owned(),
                    ..s
                })
            }
            None => {
                let (g, s) = self.closest.clone().unwrap_or((f64::NAN, no_snapshot()));
                self.note(
                    outcome.end_s,
                    format!(
                        "MISS: closest approach {:.2} m at {:.2} s; ego ends at {:.1} km/h",
                        g,
                        s.time_s,
                        outcome.end_speed * 3.6
                    ),
                );
                self.closest.map(|(_, s)| s)
            }
        };
        self.events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        self.snapshots.extend(end);
        (self.events, self.snapshots)
    }
}

/// Bytes as lowercase hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The recording of one finished case, as `sil run --json` writes it: the case, the
/// harness's configuration and controller parameters in force, the timeline closed by
/// [`Timeline::finish`], and the outcome.
pub fn run_record(
    h: &Harness,
    case: &Case,
    outcome: &Outcome,
    events: &[Event],
    snapshots: &[Snapshot],
) -> RunRecord {
    RunRecord {
        case: *case,
        configuration: *h.sys(),
        params: *h.params().params(),
        events: events.to_vec(),
        outcome: outcome.end,
        impact_kph: outcome.contact.map(|c| c.ego_speed * 3.6),
        snapshots: snapshots.to_vec(),
        v2x: None,
        cams: Vec::new(),
        cpms: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{system_config, Config, SensorSet, System};
    use crate::engine::{run_case, Harness};
    use crate::model::scenarios::{scenarios, Case, Variation};

    #[test]
    fn timeline_orders_sight_report_trigger_and_brake() {
        let cfg = Config::default();
        let case = Case {
            scenario: scenarios(&cfg)[1],
            variation: Variation {
                ego_kph: 50.0,
                opp_kph: 30.0,
                impact_pct: 50.0,
            },
            encounter: crate::model::scenarios::Encounter::Paper,
        };
        assert_eq!(case.scenario.id, 2);
        let sys = system_config(SensorSet::Mid, System::TwoStage, Some(1.5));
        let h = Harness::new(&cfg, sys).unwrap();
        let mut tl = Timeline::default();
        let out = run_case(&h, &case, None, &mut tl).unwrap();
        assert!(out.contact.is_none());
        let (events, snapshots) = tl.finish(&out);
        let when = |prefix: &str| {
            events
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
        assert!(when("MISS: closest approach") >= trigger);
        assert!(events.windows(2).all(|w| w[0].time_s <= w[1].time_s));
        assert!(snapshots.iter().any(|s| s.label == "partial trigger"));
        assert_eq!(
            snapshots.last().map(|s| s.label.as_str()),
            Some("closest approach")
        );
    }
}

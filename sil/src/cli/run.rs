//! `sil run`: one case with its timeline, its bus traffic as a candump log, its JSON and
//! its drawing.

use crate::cli::{load_config, CliError, CliResult, RunArgs};
use brake_can_bridge::{candump, CanFrame};
use controller::scalar::saturation;
use controller::time::Instant;
use sil::config::{system_config, Config, Scalar, SystemConfig};
use sil::engine::{run_case, Harness, Observer, SlotView, Transport};
use sil::model::limits::{self, TtcError};
use sil::model::scenarios::{self, Case, Variation};
use sil::report::case_page::{self, CaseTrace};
use sil::report::plot;
use sil::report::timeline::{run_record, Event, Timeline};
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;

/// The timeline, and the bus traffic as a candump log when one is asked for.
struct Recorder<'a> {
    timeline: &'a mut Timeline,
    /// Every slot, for the case page (`--html`).
    trace: Option<CaseTrace>,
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
            trace: None,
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
        if let Some(t) = self.trace.as_mut() {
            t.slot(view);
        }
    }

    fn cam(&mut self, event: &v2x::radio::Event) {
        self.timeline.cam(event);
    }

    fn cpm(&mut self, event: &v2x::radio::Event) {
        self.timeline.cpm(event);
    }

    fn wants_cams(&self) -> bool {
        true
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

/// The case of the command line.
/// With `--xosc`, the file's case (and the contact time it implies, set in `cfg`).
fn case_of(cfg: &mut Config, args: &RunArgs) -> Result<Case, CliError> {
    if let Some(p) = &args.xosc {
        return crate::cli::export::import_case(cfg, p, &[]);
    }
    let (Some(id), Some(ego_kph), Some(opp_kph), Some(impact_pct)) =
        (args.scenario, args.ego_kph, args.opp_kph, args.impact_pct)
    else {
        return Err(CliError::Usage(
            "sil run needs --scenario, --ego-kph, --opp-kph and --impact-pct, or --xosc F",
        ));
    };
    let variation = Variation {
        ego_kph,
        opp_kph,
        impact_pct,
    };
    let case = scenarios::paper_case(cfg, id, variation).ok_or(CliError::NoScenario(id))?;
    let encounter = match args.attack {
        Some(kind) => sil::model::scenarios::Encounter::Attack {
            kind,
            pet_s: limits::ATTACK_PET_S,
        },
        None => args.encounter,
    };
    Ok(Case { encounter, ..case })
}

/// `sil run`.
/// What the injected fault did and what the controller made of it.
fn print_fault(label: &str, f: &sil::link::ecu::FaultOutcome) {
    let s = &f.injected;
    println!(
        "fault {label}: {} frames sent; dropped {}, delayed {}, duplicated {}, bit-flipped {}, \
         silenced {}, counter frozen {}; speed frozen {} cycles; requests ignored {}",
        s.frames,
        s.dropped,
        s.delayed,
        s.duplicated,
        s.flipped,
        s.silenced,
        s.counter_frozen,
        s.speed_frozen,
        s.requests_ignored
    );
    println!(
        "  the adapter rejected {} frames ({} for their CRC); the controller reported Fault in \
         {} cycles, Degraded in {}; AEB triggers without a sensor object: {}",
        f.rejected, f.crc_rejected, f.fault_cycles, f.degraded_cycles, f.aeb_without_sensor
    );
}

/// What a case of the command line runs with: its configuration, the case, its harness, and
/// its V2X profile when one is given.
struct Setup {
    cfg: Config,
    case: Case,
    harness: Harness,
    profile: Option<v2x::profile::Profile>,
    chain: bool,
}

/// Checks the arguments and prepares the case.
fn setup(args: &RunArgs) -> Result<Setup, CliError> {
    if let Err(TtcError::WithoutStage1(_)) = limits::ttc_threshold(args.system, args.ttc) {
        return Err(CliError::Usage(
            "--ttc is stage 1's TTC threshold: it needs --system two_stage (--system aeb has no stage 1)",
        ));
    }
    let mut cfg = load_config(args.config.as_deref())?;
    cfg.scalar = args.scalar;
    let case = case_of(&mut cfg, args)?;
    let sys = system_config(args.sensor, args.system, args.ttc);
    let transport = if args.over_can() {
        Transport::Can
    } else {
        Transport::Direct
    };
    let profile = match args.v2x.as_deref() {
        Some(p) => Some(sil::link::v2x_feed::load_profile(p)?),
        None => None,
    };
    let profile = match (profile, args.defence) {
        (Some(p), Some(d)) => Some(sil::link::v2x_feed::with_defence(p, d)?),
        (None, Some(_)) => {
            return Err(CliError::Usage(
                "--defence needs a CAM-chain --v2x profile (etsi, urban or a file)",
            ))
        }
        (p, None) => p,
    };
    let chain = profile.as_ref().is_some_and(|p| p.chain().is_some());
    if args.attack.is_some() && !chain {
        return Err(CliError::Usage(
            "--attack needs a CAM-chain --v2x profile (etsi, urban or a file): the ideal V2X has no on-board unit",
        ));
    }
    if args.cam_log.is_some() && !chain {
        return Err(CliError::Usage(
            "--cam-log needs a CAM-chain --v2x profile (etsi, urban or a file)",
        ));
    }
    let rsu = profile
        .as_ref()
        .and_then(|p| p.chain())
        .is_some_and(|c| c.rsu.enabled);
    if args.cpm_log.is_some() && !rsu {
        return Err(CliError::Usage(
            "--cpm-log needs a --v2x profile with a roadside unit (urban-rsu, rsu-only or a file)",
        ));
    }
    if args.inject.is_some() && !chain {
        return Err(CliError::Usage(
            "--inject needs a CAM-chain --v2x profile (etsi, urban or a file): the ideal V2X has no on-board unit",
        ));
    }
    let (source, _) = crate::cli::false_activations::source_of(
        profile
            .clone()
            .unwrap_or(sil::link::v2x_feed::load_profile("ideal")?),
        args.gnss_sigma_m,
    )?;
    let mut harness = Harness::new(&cfg, sys)?.over(transport).with_v2x(source);
    if let Some(path) = &args.inject {
        harness = harness.with_injection(std::sync::Arc::new(read_injection(path)?));
    }
    if let Some(f) = &args.fault {
        harness = harness.with_fault(f.fault, args.fault_seed);
    }
    Ok(Setup {
        cfg,
        case,
        harness,
        profile,
        chain,
    })
}

/// The page of the case of `args` (what `sil run --html` writes), run quietly; `command` is
/// shown on it as the way to replay it.
pub fn case_html(args: &RunArgs, command: Option<&str>) -> Result<String, CliError> {
    let Setup {
        cfg, case, harness, ..
    } = setup(args)?;
    let mut tl = Timeline::default();
    let mut rec = Recorder::new(&mut tl, None).map_err(|e| CliError::write(Path::new("-"), e))?;
    rec.trace = Some(CaseTrace::default());
    let outcome = run_case(&harness, &case, None, &mut rec)?;
    let trace = rec.trace.take().unwrap_or_default();
    let (events, _) = tl.finish(&outcome);
    Ok(page_of(
        &cfg, &harness, &case, &outcome, &events, &trace, command,
    ))
}

/// The case page from a finished run.
fn page_of(
    cfg: &Config,
    harness: &Harness,
    case: &Case,
    outcome: &sil::engine::Outcome,
    events: &[Event],
    trace: &CaseTrace,
    command: Option<&str>,
) -> String {
    case_page::page(&case_page::CaseInput {
        cfg,
        harness,
        case,
        outcome,
        events,
        trace,
        command,
    })
}

pub fn run(args: &RunArgs) -> CliResult {
    let Setup {
        cfg,
        case,
        harness,
        profile,
        chain,
    } = setup(args)?;
    let sys = *harness.sys();
    let mut tl = Timeline::default();
    let candump = args.candump.as_deref();
    let dump_error = |e| CliError::write(candump.unwrap_or(Path::new("candump")), e);
    let mut rec = Recorder::new(&mut tl, candump).map_err(dump_error)?;
    if args.html.is_some() {
        rec.trace = Some(CaseTrace::default());
    }
    // The case runs on this thread: its saturations are this thread's.
    saturation::take();
    let outcome = run_case(&harness, &case, None, &mut rec)?;
    let saturations = saturation::take();
    let trace = rec.trace.take();
    let written = rec.finish().map_err(dump_error)?;
    let cams = std::mem::take(&mut tl.cams);
    let cpms = std::mem::take(&mut tl.cpms);
    let marks = std::mem::take(&mut tl.cam_marks);
    let (events, snapshots) = tl.finish(&outcome);
    print_timeline(&case, &sys, &events);
    if let (Some(setting), Some(f)) = (&args.fault, outcome.faults) {
        print_fault(&setting.label(), &f);
    }
    if cfg.scalar == Scalar::Fixed {
        println!(
            "controller in fixed point (Q32.32): {} saturations {saturations:?}",
            saturations.total()
        );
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
    if chain {
        print_cam_counts(&cams);
    }
    if let Some(p) = &args.cam_log {
        write_cam_log(p, &cams)?;
    }
    if !cpms.is_empty() {
        print_cpm_counts(&cpms);
    }
    if let Some(p) = &args.cpm_log {
        write_cpm_log(p, &cpms)?;
    }
    if let Some(p) = &args.json {
        let mut record = run_record(&harness, &case, &outcome, &events, &snapshots);
        if chain {
            record.v2x = profile.as_ref().map(|p| p.name.clone());
            record.cams = cams;
            record.cpms = cpms;
        }
        let json = serde_json::to_string_pretty(&record)?;
        std::fs::write(p, json).map_err(|e| CliError::write(p, e))?;
    }
    if let (Some(p), Some(trace)) = (&args.html, &trace) {
        let page = page_of(&cfg, &harness, &case, &outcome, &events, trace, None);
        std::fs::write(p, page).map_err(|e| CliError::write(p, e))?;
    }
    if let Some(p) = &args.svg {
        plot::crossing(&cfg, &harness, &case, &snapshots, &marks, p)
            .map_err(|e| CliError::plot(p, e))?;
    }
    Ok(())
}

/// The CAM counts of the case.
fn print_cam_counts(cams: &[sil::schema::CamEvent]) {
    let count = |what: &str| cams.iter().filter(|c| c.event == what).count();
    println!(
        "CAMs: {} sent, {} lost, {} received",
        count("sent"),
        count("lost"),
        count("received")
    );
}

/// The CPM counts of the case.
fn print_cpm_counts(cpms: &[sil::schema::CpmEvent]) {
    let count = |what: &str| cpms.iter().filter(|c| c.event == what).count();
    println!(
        "CPMs: {} sent, {} lost, {} received",
        count("sent"),
        count("lost"),
        count("received")
    );
}

/// The CPM log's columns.
pub const CPM_LOG_HEADER: [&str; 4] = ["t_s", "station_id", "event", "uper_hex"];

/// `--cpm-log`: one row per CPM event.
fn write_cpm_log(path: &Path, cpms: &[sil::schema::CpmEvent]) -> Result<(), CliError> {
    let csv_error = |e| CliError::Csv {
        path: path.to_owned(),
        source: e,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_error)?;
    w.write_record(CPM_LOG_HEADER).map_err(csv_error)?;
    for c in cpms {
        w.write_record([
            format!("{:.3}", c.t_s),
            c.station_id.to_string(),
            c.event.clone(),
            c.uper_hex.clone(),
        ])
        .map_err(csv_error)?;
    }
    w.flush().map_err(|e| CliError::write(path, e))
}

/// The CAM log's columns: today's four, then the secured message's parts.
pub const CAM_LOG_HEADER: [&str; 9] = [
    "t_s",
    "station_id",
    "event",
    "uper_hex",
    "secured_hex",
    "tbs_hex",
    "signer_cert_hex",
    "signature_hex",
    "public_key_hex",
];

/// `--inject F`: the messages of a `t_s,hex` file.
fn read_injection(path: &Path) -> Result<v2x::inject::Injection, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Read {
        path: path.to_owned(),
        source,
    })?;
    v2x::inject::Injection::from_csv(&text).map_err(|e| CliError::Input {
        path: path.to_owned(),
        why: format!("not a `t_s,hex` injection: {e}"),
    })
}

/// `--cam-log`: one row per CAM event, `t_s,station_id,event,uper_hex` and the secured
/// message's parts (empty for a bare CAM).
fn write_cam_log(path: &Path, cams: &[sil::schema::CamEvent]) -> Result<(), CliError> {
    let csv_error = |e| CliError::Csv {
        path: path.to_owned(),
        source: e,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_error)?;
    w.write_record(CAM_LOG_HEADER).map_err(csv_error)?;
    for c in cams {
        let s = c.secured.as_ref();
        let part =
            |f: fn(&sil::schema::SecuredHex) -> &String| s.map(f).cloned().unwrap_or_default();
        w.write_record([
            format!("{:.3}", c.t_s),
            c.station_id.to_string(),
            c.event.clone(),
            c.uper_hex.clone(),
            part(|s| &s.secured_hex),
            part(|s| &s.tbs_hex),
            part(|s| &s.signer_cert_hex),
            part(|s| &s.signature_hex),
            part(|s| &s.public_key_hex),
        ])
        .map_err(csv_error)?;
    }
    w.flush().map_err(|e| CliError::write(path, e))
}

/// The case's line, then one line per event.
fn print_timeline(case: &Case, sys: &SystemConfig, events: &[Event]) {
    let (s, v) = (&case.scenario, &case.variation);
    println!(
        "scenario {} ({:?}, {:?} opponent, {:?}, d_ego {} m, d_opp {} m), ego {} km/h, opponent {} km/h, impact {} %, {}",
        s.id,
        s.use_case,
        s.opponent,
        s.obstruction,
        s.d_ego,
        s.d_opp,
        v.ego_kph,
        v.opp_kph,
        v.impact_pct,
        sys.label()
    );
    for e in events {
        println!("{:>8.3} s  {}", e.time_s, e.what);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sil::config::{system_config, SensorSet, System};
    use sil::engine::{run_case, Transport};
    use sil::model::scenarios::Variation;

    #[test]
    fn candump_holds_every_frame_of_the_case_in_time_order() {
        let cfg = Config::default();
        let v = Variation {
            ego_kph: 60.0,
            opp_kph: 40.0,
            impact_pct: 25.0,
        };
        let case = scenarios::paper_case(&cfg, 21, v).unwrap();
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

#[cfg(test)]
mod v2x_tests {
    use crate::cli::{main_with, Cli, CliError};
    use clap::Parser;
    use std::path::PathBuf;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sil-v2x-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn sil(args: &[&str]) -> Result<(), CliError> {
        main_with(Cli::try_parse_from(std::iter::once("sil").chain(args.iter().copied())).unwrap())
    }

    const CASE: [&str; 14] = [
        "run",
        "--scenario",
        "2",
        "--ego-kph",
        "50",
        "--opp-kph",
        "30",
        "--impact-pct",
        "50",
        "--sensor",
        "mid",
        "--system",
        "two_stage",
        "--ttc=1.25",
    ];

    #[test]
    fn injected_messages_reach_the_unit_at_their_times_with_its_verdict() {
        // A station of our own made elsewhere (100 km/h east, in scenario 2's frame) and a
        // message that is no CAM: each is logged as injected, then as what the unit did.
        let d = dir("inject");
        let (inj, log) = (d.join("in.csv"), d.join("cams.csv"));
        let cam = v2x::cam::CamFields {
            generation_delta_time: 0,
            latitude: 487_758_000,
            longitude: 91_829_000,
            heading_value: 900,
            speed_value: 2778,
            ..v2x::cam::CamFields::unavailable(4242, v2x::cam::station_type::PASSENGER_CAR)
        };
        let hex: String = v2x::cam::encode(&cam)
            .unwrap()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        std::fs::write(&inj, format!("t_s,hex\n0.205,{hex}\n0.5,00ff\n")).unwrap();
        let mut args = CASE.to_vec();
        let (i, c) = (inj.to_str().unwrap(), log.to_str().unwrap());
        args.extend(["--v2x", "urban", "--inject", i, "--cam-log", c]);
        sil(&args).unwrap();
        let text = std::fs::read_to_string(&log).unwrap();
        let _ = std::fs::remove_dir_all(&d);
        let ours: Vec<(&str, &str, &str)> = text
            .lines()
            .filter_map(|l| {
                let r: Vec<&str> = l.split(',').collect();
                (r[1] != "100" && r[1] != "station_id").then(|| (r[0], r[1], r[2]))
            })
            .collect();
        // Each is received in the first slot at or after its time.
        assert_eq!(
            ours,
            [
                ("0.210", "4242", "injected"),
                ("0.210", "4242", "received"),
                ("0.500", "0", "injected"),
                ("0.500", "0", "malformed"),
            ],
            "{text}"
        );
        let mut args = CASE.to_vec();
        args.extend(["--inject", i]);
        let e = sil(&args).unwrap_err().to_string();
        assert!(e.contains("--inject needs a CAM-chain"), "{e}");
    }

    #[test]
    fn the_cam_log_has_a_row_per_cam_event_and_the_same_bytes_sent_and_received() {
        let d = dir("camlog");
        let (csv, json) = (d.join("cams.csv"), d.join("case.json"));
        let mut args = CASE.to_vec();
        let (c, j) = (csv.to_str().unwrap(), json.to_str().unwrap());
        args.extend(["--v2x", "urban", "--cam-log", c, "--json", j]);
        sil(&args).unwrap();
        let text = std::fs::read_to_string(&csv).unwrap();
        let record: sil::schema::RunRecord =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let _ = std::fs::remove_dir_all(&d);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(super::CAM_LOG_HEADER.join(",").as_str()));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), record.cams.len());
        assert_eq!(record.v2x.as_deref(), Some("urban"));
        let sent: Vec<&str> = rows
            .iter()
            .filter(|r| r[2] == "sent")
            .map(|r| r[3])
            .collect();
        let received: Vec<&Vec<&str>> = rows.iter().filter(|r| r[2] == "received").collect();
        let lost = rows.iter().filter(|r| r[2] == "lost").count();
        // Scenario 2 is behind a building: the urban channel loses some CAMs there.
        assert!(
            sent.len() > 15 && lost > 0 && !received.is_empty(),
            "{text}"
        );
        assert_eq!(sent.len(), lost + received.len() + in_flight(&record));
        for r in &received {
            assert!(
                sent.contains(&r[3]),
                "a received CAM is one that was sent: {r:?}"
            );
        }
        assert!(rows.iter().all(|r| r[1] == "100"
            && !r[3].is_empty()
            && r[3]
                .bytes()
                .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())));
        for (row, cam) in rows.iter().zip(&record.cams) {
            assert_eq!(
                (row[2], row[3]),
                (cam.event.as_str(), cam.uper_hex.as_str())
            );
            assert_eq!(cam.fields.is_some(), cam.event == "sent");
            assert_eq!(cam.age_s.is_some(), cam.event == "received");
        }
        let timeline = record
            .events
            .iter()
            .filter(|e| e.what.starts_with("CAM "))
            .count();
        assert_eq!(timeline, rows.len(), "every CAM event on the timeline");
    }

    /// CAMs sent but neither lost nor received when the case ended.
    fn in_flight(record: &sil::schema::RunRecord) -> usize {
        let end = record.outcome.end_s;
        record
            .cams
            .iter()
            .filter(|c| c.event == "sent" && c.t_s > end - 0.4)
            .filter(|c| {
                !record
                    .cams
                    .iter()
                    .any(|o| o.event != "sent" && o.uper_hex == c.uper_hex)
            })
            .count()
    }

    #[test]
    fn a_fault_replays_over_can_and_a_dead_actuator_crashes_with_the_fault_reported() {
        let d = dir("fault");
        let json = d.join("case.json");
        let clean = d.join("clean.json");
        let outcome = |extra: &[&str], path: &std::path::Path| {
            let mut args = CASE.to_vec();
            args.extend(extra);
            args.extend(["--json", path.to_str().unwrap()]);
            sil(&args).unwrap();
            let r: sil::schema::RunRecord =
                serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
            r.outcome
        };
        let dead = outcome(&["--fault", "actuator_dead"], &json);
        let fine = outcome(&["--can"], &clean);
        let _ = std::fs::remove_dir_all(&d);
        assert!(
            fine.contact.is_none() && dead.contact.is_some(),
            "{fine:?} {dead:?}"
        );
        assert!(dead.bus.is_some(), "over CAN");
        let args = [&["sil"], &CASE[..], &["--fault", "drop:2"]].concat();
        let e = Cli::try_parse_from(args).unwrap_err().to_string();
        assert!(e.contains("`2` is not a probability in 0…1"), "{e}");
    }

    #[test]
    fn the_html_page_holds_every_event_of_the_json_and_a_slot_per_step() {
        let d = dir("html");
        let (html, json) = (d.join("case.html"), d.join("case.json"));
        let mut args = CASE.to_vec();
        args.extend([
            "--html",
            html.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ]);
        sil(&args).unwrap();
        let page = std::fs::read_to_string(&html).unwrap();
        let record: sil::schema::RunRecord =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let _ = std::fs::remove_dir_all(&d);
        let events = page.split("<table id=\"events\"").nth(1).unwrap();
        let body = events.split("<tbody>").nth(1).unwrap();
        assert_eq!(body.matches("<tr>").count(), record.events.len());
        let times = page.split("const D={t:[").nth(1).unwrap();
        let slots = times.split(']').next().unwrap().split(',').count();
        assert_eq!(slots, record.outcome.steps as usize, "one sample per slot");
        assert!(page.contains("id=\"slider\"") && !page.contains("http"));
    }

    #[test]
    fn a_cam_log_needs_a_chain_profile_and_profiles_must_exist() {
        let mut args = CASE.to_vec();
        args.extend(["--cam-log", "never.csv"]);
        let e = sil(&args).unwrap_err().report();
        assert!(
            e.starts_with("--cam-log needs a CAM-chain --v2x profile"),
            "{e}"
        );
        let mut args = CASE.to_vec();
        args.extend(["--v2x", "rural"]);
        let e = sil(&args).unwrap_err().report();
        assert!(
            e.starts_with("V2X profile rural: neither a shipped profile (ideal, etsi, urban, urban-rsu, rsu-only)"),
            "{e}"
        );
        assert!(!std::path::Path::new("never.csv").exists());
    }
}

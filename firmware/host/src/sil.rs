//! The SIL's recordings: one `sil run … --candump LOG --json JSON` per case of the committed
//! case list, turned into trace cases (input frames per slot) and the reference (the SIL
//! controller's output frames per slot).

use crate::error::{Error, LogError};
use brake_can_bridge::candump;
use brake_can_bridge::codec::messages::{BrakeRequest, ControllerStatus};
use controller::params::{Params, StopAware};
use controller::time::Instant;
use embedded_can::{Frame, Id};
use pil_trace::{Cycle, RawFrame};
use serde::Serialize;
use sil_schema::RunRecord;
use std::collections::BTreeSet;
use std::fs;
use std::path::Path;

/// Ids of the controller's own frames (`BrakeRequest`, `ControllerStatus`), from the database.
pub const OUTPUT_IDS: [u16; 2] = [BrakeRequest::ID, ControllerStatus::ID];

/// One slot of a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Slot {
    /// Frames the world sent (the controller's inputs).
    pub cycle: Cycle,
    /// Frames the SIL's controller sent, in order.
    pub outputs: Vec<RawFrame>,
}

/// One recorded case.
#[derive(Clone, Debug, PartialEq)]
pub struct SilCase {
    /// Case number: its line in the case list, from 1.
    pub id: u32,
    /// The `sil run` arguments.
    pub args: String,
    /// What the SIL recorded about it (`sil run --json`), the controller parameters in force
    /// (`record.params`) included.
    pub record: RunRecord,
    /// Its slots in order.
    pub slots: Vec<Slot>,
}

/// A configuration enum's name as the SIL writes it (its serde name: `scp_rd`, `car`, `min`…).
pub fn name<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        other => format!("{other:?}"),
    }
}

/// `aeb` or `two_stage@T`.
pub fn system_label(r: &RunRecord) -> String {
    let c = &r.configuration;
    match c.ttc_threshold_s {
        Some(t) => format!("{}@{t}", c.system.name()),
        None => c.system.name().to_owned(),
    }
}

/// The `sil run` argument lines of a case list (`#` comments and blank lines skipped).
pub fn case_lines(list: &str) -> Vec<String> {
    list.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .map(str::to_owned)
        .collect()
}

/// Loads case `id` (`DIR/case-NNN.log` and `.json`).
pub fn load(dir: &Path, id: u32, args: &str) -> Result<SilCase, Error> {
    let read = |ext: &str| {
        let p = dir.join(format!("case-{id:03}.{ext}"));
        fs::read_to_string(&p)
            .map(|text| (text, p.clone()))
            .map_err(Error::io(p))
    };
    let (json, path) = read("json")?;
    let record: RunRecord =
        serde_json::from_str(&json).map_err(|source| Error::Json { path, source })?;
    let (log, path) = read("log")?;
    let slots = slots(&log).map_err(|(line, kind)| Error::Log { path, line, kind })?;
    Ok(SilCase {
        id,
        args: args.into(),
        record,
        slots,
    })
}

/// Groups a candump log into slots by timestamp: every frame of a slot carries its time. An
/// error names the line (from 1).
pub fn slots(log: &str) -> Result<Vec<Slot>, (usize, LogError)> {
    let mut out: Vec<Slot> = Vec::new();
    for (n, line) in log
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let at = |kind| (n + 1, kind);
        let rec = candump::parse_line(line).map_err(|e| at(LogError::Parse(e)))?;
        let now = Instant::from_micros(rec.unix_us - candump::DEFAULT_EPOCH_S * 1_000_000);
        let frame = raw(&rec.frame).ok_or(at(LogError::NotStandardData))?;
        if out.last().is_none_or(|s| s.cycle.now != now) {
            if out.last().is_some_and(|s| s.cycle.now > now) {
                return Err(at(LogError::TimeBackwards));
            }
            out.push(Slot {
                cycle: Cycle {
                    now,
                    frames: heapless::Vec::new(),
                },
                outputs: Vec::new(),
            });
        }
        let Some(slot) = out.last_mut() else {
            continue; // there is one: pushed above
        };
        if OUTPUT_IDS.contains(&frame.id) {
            slot.outputs.push(frame);
        } else if slot.cycle.frames.push(frame).is_err() {
            return Err(at(LogError::TooManyFrames));
        }
    }
    Ok(out)
}

fn raw(f: &brake_can_bridge::CanFrame) -> Option<RawFrame> {
    match (f.id(), f.is_remote_frame()) {
        (Id::Standard(id), false) => RawFrame::new(id.as_raw(), f.data()),
        _ => None,
    }
}

/// What the case set covers, from the SIL's own outcomes and output frames.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Mix {
    /// Cases.
    pub cases: usize,
    /// Cases that crashed.
    pub crashes: usize,
    /// Use cases seen.
    pub use_cases: BTreeSet<String>,
    /// Opponent kinds seen.
    pub opponents: BTreeSet<String>,
    /// Sensor sets seen.
    pub sensor_sets: BTreeSet<String>,
    /// Systems (with threshold) seen.
    pub systems: BTreeSet<String>,
    /// Cases whose `BrakeRequest` frames carried stage 1 / stage 2 at least once.
    pub partial_cases: usize,
    /// See `partial_cases`.
    pub emergency_cases: usize,
}

/// The `Stage` signal of a `BrakeRequest` frame (`None` when invalid or not decodable).
pub fn stage(f: &RawFrame) -> Option<u8> {
    BrakeRequest::from_bytes(f.bytes())
        .ok()?
        .stage()
        .map(u8::from)
}

/// The mix of `cases`.
pub fn mix(cases: &[SilCase]) -> Mix {
    let mut m = Mix {
        cases: cases.len(),
        ..Mix::default()
    };
    for c in cases {
        let s = &c.record.case.scenario;
        m.crashes += usize::from(c.record.crashed());
        m.use_cases.insert(name(&s.use_case));
        m.opponents.insert(name(&s.opponent));
        m.sensor_sets
            .insert(c.record.configuration.sensor_set.name().to_owned());
        m.systems.insert(system_label(&c.record));
        let stages: BTreeSet<u8> = c
            .slots
            .iter()
            .flat_map(|s| {
                s.outputs
                    .iter()
                    .filter(|f| f.id == BrakeRequest::ID)
                    .filter_map(stage)
            })
            .collect();
        m.partial_cases += usize::from(stages.contains(&1));
        m.emergency_cases += usize::from(stages.contains(&2));
    }
    m
}

/// The cases the issue asks the PIL's case set for (`pil-host record --min-cases` lowers it
/// for a smaller list beside it, such as the improved image's).
pub const MIN_CASES: usize = 50;

/// The parameters of the trace's full-load cases: the paper's defaults with the recording's
/// improved-mode table (`stop_aware`), which every case must share: `Params::default()` for
/// the paper's list, the improved mode on for the improved image's (the board's full-load
/// steps use the same, `board::default_params`). Fails, naming the cases, when they differ.
pub fn full_load_params(cases: &[SilCase]) -> Result<Params, Vec<String>> {
    with_common_stop_aware(cases.iter().map(|c| (c.id, c.record.params.stop_aware)))
}

/// `Params::default()` with the `stop_aware` table every `(case, table)` shares (the
/// default's when there is none); each case whose table differs from the first's, as failures.
fn with_common_stop_aware(
    tables: impl IntoIterator<Item = (u32, StopAware)>,
) -> Result<Params, Vec<String>> {
    let mut p = Params::default();
    let mut tables = tables.into_iter();
    let Some((first, table)) = tables.next() else {
        return Ok(p);
    };
    let odd: Vec<String> = tables
        .filter(|(_, t)| *t != table)
        .map(|(id, _)| format!("case {id}: its stop_aware table differs from case {first}'s"))
        .collect();
    if !odd.is_empty() {
        return Err(odd);
    }
    p.stop_aware = table;
    Ok(p)
}

/// What the issue asks the case set to cover, as failures; at least `min_cases` cases.
pub fn mix_failures(m: &Mix, min_cases: usize) -> Vec<String> {
    let want = |names: &[&str]| names.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    let mut f = Vec::new();
    if m.cases < min_cases {
        f.push(format!("{} cases, at least {min_cases} wanted", m.cases));
    }
    if m.crashes == 0 || m.crashes == m.cases {
        f.push(format!(
            "{} of {} cases crash: both outcomes wanted",
            m.crashes, m.cases
        ));
    }
    let sets = [
        (
            "use cases",
            &m.use_cases,
            want(&["scp_rd", "scp_ld", "scp_ld_one_way"]),
        ),
        ("opponents", &m.opponents, want(&["car", "bicycle"])),
        ("sensor sets", &m.sensor_sets, want(&["min", "mid", "prem"])),
        (
            "systems",
            &m.systems,
            want(&["aeb", "two_stage@2", "two_stage@1.5", "two_stage@1.25"]),
        ),
    ];
    for (what, seen, wanted) in sets {
        let missing: Vec<_> = wanted.difference(seen).collect();
        if !missing.is_empty() {
            f.push(format!("{what} missing: {missing:?}"));
        }
    }
    if m.partial_cases == 0 || m.emergency_cases == 0 {
        f.push("no case sends both a partial and an emergency request".into());
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_splits_into_slots_with_the_outputs_apart() {
        let log = "(1700000000.000000) can0 110#0011223344556677\n\
                   (1700000000.000000) can0 100#0010000000000000\n\
                   (1700000000.010000) can0 111#00\n";
        let s = slots(log).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(
            (s[0].cycle.now, s[1].cycle.now),
            (Instant::from_millis(0), Instant::from_millis(10))
        );
        assert_eq!(s[0].cycle.frames[0].id, 0x110);
        assert_eq!(s[0].outputs[0].id, BrakeRequest::ID);
        assert_eq!(stage(&s[0].outputs[0]), Some(1));
        assert!(s[1].outputs.is_empty());
        assert!(slots("(1700000000.010000) can0 110#00\n(1700000000.000000) can0 110#00").is_err());
    }

    #[test]
    fn a_bad_line_is_named() {
        let (line, kind) = slots("(1700000000.000000) can0 110#00\nnot a frame\n").unwrap_err();
        assert_eq!(line, 2);
        assert!(matches!(kind, LogError::Parse(_)), "{kind:?}");
    }

    #[test]
    fn names_are_the_sils() {
        use sil_schema::{OpponentKind, UseCase};
        assert_eq!(name(&UseCase::ScpLdOneWay), "scp_ld_one_way");
        assert_eq!(name(&OpponentKind::Bicycle), "bicycle");
    }

    #[test]
    fn the_full_load_cases_take_the_recordings_mode() {
        let paper = StopAware::default();
        let improved = StopAware {
            enabled: true,
            ..paper
        };
        assert_eq!(with_common_stop_aware([]), Ok(Params::default()));
        assert_eq!(
            with_common_stop_aware([(1, paper), (2, paper)]),
            Ok(Params::default())
        );
        let p = with_common_stop_aware([(1, improved), (2, improved)]).unwrap();
        assert_eq!(
            p,
            Params {
                stop_aware: improved,
                ..Params::default()
            }
        );
        assert_eq!(
            with_common_stop_aware([(1, improved), (2, paper), (3, improved)]),
            Err(vec![
                "case 2: its stop_aware table differs from case 1's".to_string()
            ])
        );
    }

    #[test]
    fn an_incomplete_mix_is_reported() {
        let m = Mix {
            cases: 60,
            crashes: 0,
            ..Mix::default()
        };
        let f = mix_failures(&m, MIN_CASES);
        assert_eq!(f.len(), 6, "{f:?}");
        // A smaller list (the improved image's) wants fewer cases, the rest of the mix alike.
        let small = Mix { cases: 24, ..m };
        assert_eq!(mix_failures(&small, 20).len(), 6);
        let too_few = mix_failures(&small, MIN_CASES);
        assert_eq!(too_few.len(), 7, "{too_few:?}");
        assert_eq!(too_few[0], "24 cases, at least 50 wanted");
        assert_eq!(case_lines("# x\n\n--scenario 1 # y\n"), ["--scenario 1"]);
    }
}

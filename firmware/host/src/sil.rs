//! The SIL's recordings: one `sil run … --candump LOG --json JSON` per case of the committed
//! case list, turned into trace cases (input frames per slot) and the reference (the SIL
//! controller's output frames per slot).

use brake_can_bridge::candump;
use controller::params::Params;
use controller::time::Instant;
use embedded_can::{Frame, Id};
use pil_trace::{Cycle, RawFrame};
use serde::Deserialize;
use std::collections::BTreeSet;
use std::fs;
use std::path::Path;

/// Ids of the controller's own frames (`BrakeRequest`, `ControllerStatus`).
pub const OUTPUT_IDS: [u16; 2] = [0x100, 0x400];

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
    /// Controller parameters of its configuration.
    pub params: Params,
    /// What the SIL's JSON says about it.
    pub meta: Meta,
    /// Its slots in order.
    pub slots: Vec<Slot>,
}

/// The parts of `sil run --json` the PIL uses.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct Meta {
    /// Scenario and variation.
    pub case: MetaCase,
    /// Sensor set, system, threshold.
    pub configuration: MetaConfig,
    /// How it ended.
    pub outcome: MetaOutcome,
}

/// `case` of the SIL's JSON.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct MetaCase {
    /// The scenario.
    pub scenario: MetaScenario,
}

/// `case.scenario` of the SIL's JSON.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct MetaScenario {
    /// Number (1…35).
    pub id: u32,
    /// `scp_rd`, `scp_ld`, `scp_ld_one_way`.
    pub use_case: String,
    /// `car`, `bicycle`.
    pub opponent: String,
}

/// `configuration` of the SIL's JSON.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct MetaConfig {
    /// `min`, `mid`, `prem`.
    pub sensor_set: String,
    /// `aeb`, `two_stage`.
    pub system: String,
    /// Stage 1's threshold (two_stage only).
    pub ttc_threshold_s: Option<f64>,
}

/// `outcome` of the SIL's JSON.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct MetaOutcome {
    /// First contact, `null` when avoided.
    pub contact: Option<serde_json::Value>,
}

impl Meta {
    /// Whether the case ended in a crash.
    pub fn crashed(&self) -> bool {
        self.outcome.contact.is_some()
    }

    /// `aeb` or `two_stage@T`.
    pub fn system_label(&self) -> String {
        let c = &self.configuration;
        match c.ttc_threshold_s {
            Some(t) => format!("{}@{t}", c.system),
            None => c.system.clone(),
        }
    }
}

/// The controller parameters the SIL derives from a configuration (`runner::controller_params`):
/// the defaults, stage 1 off for `aeb`, stage 1's threshold for `two_stage`.
pub fn params(c: &MetaConfig) -> Result<Params, String> {
    let mut p = Params::default();
    match (c.system.as_str(), c.ttc_threshold_s) {
        ("aeb", None) => p.partial.enabled = false,
        ("two_stage", Some(t)) => p.partial.ttc_threshold = t as f32,
        (s, t) => return Err(format!("unknown configuration {s} / {t:?}")),
    }
    Ok(p)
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
pub fn load(dir: &Path, id: u32, args: &str) -> Result<SilCase, String> {
    let read = |ext: &str| {
        let p = dir.join(format!("case-{id:03}.{ext}"));
        fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))
    };
    let meta: Meta =
        serde_json::from_str(&read("json")?).map_err(|e| format!("case {id} json: {e}"))?;
    let slots = slots(&read("log")?).map_err(|e| format!("case {id} log: {e}"))?;
    Ok(SilCase {
        id,
        args: args.into(),
        params: params(&meta.configuration)?,
        meta,
        slots,
    })
}

/// Groups a candump log into slots by timestamp: every frame of a slot carries its time.
pub fn slots(log: &str) -> Result<Vec<Slot>, String> {
    let mut out: Vec<Slot> = Vec::new();
    for (n, line) in log
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let rec = candump::parse_line(line).map_err(|e| format!("line {}: {}", n + 1, e.what))?;
        let now = Instant::from_micros(rec.unix_us - candump::DEFAULT_EPOCH_S * 1_000_000);
        let frame = raw(&rec.frame).ok_or(format!("line {}: not a standard data frame", n + 1))?;
        if out.last().is_none_or(|s| s.cycle.now != now) {
            if out.last().is_some_and(|s| s.cycle.now > now) {
                return Err(format!("line {}: time goes backwards", n + 1));
            }
            out.push(Slot {
                cycle: Cycle {
                    now,
                    frames: heapless::Vec::new(),
                },
                outputs: Vec::new(),
            });
        }
        let slot = out.last_mut().ok_or("no slot")?;
        if OUTPUT_IDS.contains(&frame.id) {
            slot.outputs.push(frame);
        } else if slot.cycle.frames.push(frame).is_err() {
            return Err(format!(
                "line {}: more than {} frames in a slot",
                n + 1,
                pil_trace::MAX_RX_FRAMES
            ));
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

/// Stage (bits 12..14 of the frame, see the DBC) of a `BrakeRequest` frame.
fn stage(f: &RawFrame) -> u8 {
    (f.data[1] >> 4) & 0x3
}

/// The mix of `cases`.
pub fn mix(cases: &[SilCase]) -> Mix {
    let mut m = Mix {
        cases: cases.len(),
        ..Mix::default()
    };
    for c in cases {
        let s = &c.meta.case.scenario;
        m.crashes += usize::from(c.meta.crashed());
        m.use_cases.insert(s.use_case.clone());
        m.opponents.insert(s.opponent.clone());
        m.sensor_sets
            .insert(c.meta.configuration.sensor_set.clone());
        m.systems.insert(c.meta.system_label());
        let stages: BTreeSet<u8> = c
            .slots
            .iter()
            .flat_map(|s| {
                s.outputs
                    .iter()
                    .filter(|f| f.id == OUTPUT_IDS[0])
                    .map(stage)
            })
            .collect();
        m.partial_cases += usize::from(stages.contains(&1));
        m.emergency_cases += usize::from(stages.contains(&2));
    }
    m
}

/// What the issue asks the case set to cover, as failures.
pub fn mix_failures(m: &Mix) -> Vec<String> {
    let want = |names: &[&str]| names.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    let mut f = Vec::new();
    if m.cases < 50 {
        f.push(format!("{} cases, at least 50 wanted", m.cases));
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
        assert_eq!((s[0].outputs[0].id, stage(&s[0].outputs[0])), (0x100, 1));
        assert!(s[1].outputs.is_empty());
        assert!(slots("(1700000000.010000) can0 110#00\n(1700000000.000000) can0 110#00").is_err());
    }

    #[test]
    fn parameters_follow_the_configuration() {
        let c = |s: &str, t| MetaConfig {
            sensor_set: "min".into(),
            system: s.into(),
            ttc_threshold_s: t,
        };
        assert!(!params(&c("aeb", None)).unwrap().partial.enabled);
        assert_eq!(
            params(&c("two_stage", Some(1.25)))
                .unwrap()
                .partial
                .ttc_threshold,
            1.25
        );
        assert!(params(&c("two_stage", None)).is_err());
    }

    #[test]
    fn an_incomplete_mix_is_reported() {
        let m = Mix {
            cases: 60,
            crashes: 0,
            ..Mix::default()
        };
        let f = mix_failures(&m);
        assert_eq!(f.len(), 6, "{f:?}");
        assert_eq!(case_lines("# x\n\n--scenario 1 # y\n"), ["--scenario 1"]);
    }
}

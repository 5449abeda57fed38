//! The fault sweep (`sil faults`): every fault of `brake_can_bridge::fault` at each of its
//! rates or durations, injected on the CAN link of the paper's cases and of the encounters
//! that must not brake, and what it costs: the avoided share of Table V and the false
//! activations, beside the same run without a fault. Each case draws its own faults from the
//! sweep's seed and the case, so two configurations meet the same broken frames.
//!
//! The message faults (silence, frozen counter, frozen speed, dead actuator) begin at the
//! brake system's first brake request: mid-intervention, where a fail-safe decision matters;
//! a case without a request never meets them.

pub mod report;

use crate::model::config::{ConfigError, SensorSet};
use brake_can_bridge::fault::{Fault, Message, Start};
use serde::{Deserialize, Serialize};

/// The shipped sweep (`config/faults.toml`), a file on top of the defaults.
pub const FAULTS_TOML: &str = include_str!("../../../config/faults.toml");

/// `[faults]`: which faults at which rates, on which sensor sets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultsConfig {
    /// The seed every case's faults are drawn from.
    pub seed: u64,
    /// Sensor sets whose configurations of Table V are run (`min`, `mid`, `prem`; another
    /// name fails to parse).
    pub sensor_sets: Vec<SensorSet>,
    /// Frame loss probabilities.
    #[serde(default)]
    pub drop_p: Vec<f64>,
    /// Delay probabilities, each frame held back 1…`delay_max_cycles` cycles.
    #[serde(default)]
    pub delay_p: Vec<f64>,
    /// Longest delay (cycles).
    #[serde(default = "one")]
    pub delay_max_cycles: u8,
    /// Duplication probabilities.
    #[serde(default)]
    pub duplicate_p: Vec<f64>,
    /// Single-bit-flip probabilities.
    #[serde(default)]
    pub bit_flip_p: Vec<f64>,
    /// Silences (ms) of each of `silence_messages`.
    #[serde(default)]
    pub silence_ms: Vec<u32>,
    /// Messages that fall silent (`ego_motion`, `ego_pose`, `driver_inputs`, `sensor_list`,
    /// `v2x_list`).
    #[serde(default)]
    pub silence_messages: Vec<String>,
    /// Messages whose alive counter freezes.
    #[serde(default)]
    pub frozen_counter: Vec<String>,
    /// Whether the ego speed freezes.
    #[serde(default)]
    pub frozen_speed: bool,
    /// Whether the brake actuator stops answering.
    #[serde(default)]
    pub actuator_dead: bool,
}

fn one() -> u8 {
    1
}

/// One fault of the sweep and its label (`drop 10 %`, `silence sensor_list 500 ms`, …).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// The fault's kind (`none`, `drop`, `delay`, `duplicate`, `bit_flip`, `silence`,
    /// `frozen_counter`, `frozen_speed`, `actuator_dead`).
    pub kind: &'static str,
    /// Its message, if it has one.
    pub message: Option<Message>,
    /// Its probability (frame faults) or duration in ms (silences).
    pub value: Option<f64>,
    /// The fault itself.
    pub fault: Fault,
}

impl Setting {
    /// Its label in tables.
    pub fn label(&self) -> String {
        let msg = self
            .message
            .map(|m| format!(" {}", m.name()))
            .unwrap_or_default();
        match (self.kind, self.value) {
            ("silence", Some(ms)) => format!("silence{msg} {ms} ms"),
            (k, Some(p)) => format!("{k}{msg} {} %", p * 100.0),
            (k, None) => format!("{k}{msg}"),
        }
    }
}

/// The forms `sil run --fault` takes.
pub const FAULT_FORMS: &str = "none, drop:P, delay:P:MAX_CYCLES, duplicate:P, bit_flip:P, \
    silence:MESSAGE:MS, frozen_counter:MESSAGE, frozen_speed or actuator_dead (P a probability \
    in 0…1, MS in 10…60000; MESSAGE ego_motion, ego_pose, driver_inputs, sensor_list or \
    v2x_list; message faults begin at the first brake request, as in `sil faults`)";

/// One fault setting from its command-line form (`drop:0.1`, `silence:sensor_list:500`, …),
/// as `sil faults` runs it.
///
/// ```
/// use sil::studies::faults::parse_fault;
/// assert_eq!(parse_fault("silence:sensor_list:500").unwrap().label(), "silence sensor_list 500 ms");
/// assert!(parse_fault("drop:1.5").unwrap_err().contains("0…1"));
/// ```
pub fn parse_fault(s: &str) -> Result<Setting, String> {
    let parts: Vec<&str> = s.trim().split(':').map(str::trim).collect();
    let bad = |why: String| format!("{why}; a fault is {FAULT_FORMS}");
    let prob = |t: &str| match t.parse::<f64>() {
        Ok(p) if (0.0..=1.0).contains(&p) => Ok(p),
        _ => Err(bad(format!("`{t}` is not a probability in 0…1"))),
    };
    let msg = |t: &str| message(t).ok_or_else(|| bad(format!("`{t}` is not a message")));
    let mut f = FaultsConfig {
        seed: 0,
        sensor_sets: Vec::new(),
        drop_p: Vec::new(),
        delay_p: Vec::new(),
        delay_max_cycles: 1,
        duplicate_p: Vec::new(),
        bit_flip_p: Vec::new(),
        silence_ms: Vec::new(),
        silence_messages: Vec::new(),
        frozen_counter: Vec::new(),
        frozen_speed: false,
        actuator_dead: false,
    };
    match parts.as_slice() {
        ["none"] => {}
        ["drop", p] => f.drop_p.push(prob(p)?),
        ["duplicate", p] => f.duplicate_p.push(prob(p)?),
        ["bit_flip", p] => f.bit_flip_p.push(prob(p)?),
        ["delay", p, n] => {
            f.delay_p.push(prob(p)?);
            f.delay_max_cycles = match n.parse::<u8>() {
                Ok(n) if n >= 1 => n,
                _ => return Err(bad(format!("`{n}` is not a number of cycles in 1…255"))),
            };
        }
        ["silence", m, ms] => {
            f.silence_messages.push(msg(m)?.name().into());
            f.silence_ms.push(match ms.parse::<u32>() {
                Ok(v) if (10..=60_000).contains(&v) => v,
                _ => return Err(bad(format!("`{ms}` is not a silence in 10…60000 ms"))),
            });
        }
        ["frozen_counter", m] => f.frozen_counter.push(msg(m)?.name().into()),
        ["frozen_speed"] => f.frozen_speed = true,
        ["actuator_dead"] => f.actuator_dead = true,
        _ => return Err(bad(format!("`{s}` is not a fault"))),
    }
    // The fault-free setting comes first, then the one asked for (if any).
    let all = f.settings();
    Ok(all.last().copied().unwrap_or(all[0]))
}

/// The message of a configuration name.
pub fn message(name: &str) -> Option<Message> {
    Message::ALL.into_iter().find(|m| m.name() == name)
}

const FIRST_REQUEST: Start = Start::AfterFirstRequest { ms: 0 };

impl FaultsConfig {
    /// Every setting, the fault-free run first.
    pub fn settings(&self) -> Vec<Setting> {
        let mut out = vec![Setting {
            kind: "none",
            message: None,
            value: None,
            fault: Fault::None,
        }];
        let p = |v: f64| v as f32;
        let mut rate = |kind, v: &[f64], f: &dyn Fn(f32) -> Fault| {
            for &x in v {
                out.push(Setting {
                    kind,
                    message: None,
                    value: Some(x),
                    fault: f(p(x)),
                });
            }
        };
        rate("drop", &self.drop_p, &|p| Fault::Drop { p });
        let max_cycles = self.delay_max_cycles;
        rate("delay", &self.delay_p, &|p| Fault::Delay { p, max_cycles });
        rate("duplicate", &self.duplicate_p, &|p| Fault::Duplicate { p });
        rate("bit_flip", &self.bit_flip_p, &|p| Fault::BitFlip { p });
        for m in self.silence_messages.iter().filter_map(|m| message(m)) {
            for &ms in &self.silence_ms {
                out.push(Setting {
                    kind: "silence",
                    message: Some(m),
                    value: Some(f64::from(ms)),
                    fault: Fault::Silence {
                        message: m,
                        from: FIRST_REQUEST,
                        duration_ms: ms,
                    },
                });
            }
        }
        for m in self.frozen_counter.iter().filter_map(|m| message(m)) {
            out.push(Setting {
                kind: "frozen_counter",
                message: Some(m),
                value: None,
                fault: Fault::FrozenCounter {
                    message: m,
                    from: FIRST_REQUEST,
                },
            });
        }
        let mut once = |on: bool, kind, fault| {
            if on {
                out.push(Setting {
                    kind,
                    message: None,
                    value: None,
                    fault,
                });
            }
        };
        once(
            self.frozen_speed,
            "frozen_speed",
            Fault::FrozenSpeed {
                from: FIRST_REQUEST,
            },
        );
        once(
            self.actuator_dead,
            "actuator_dead",
            Fault::ActuatorDead {
                from: FIRST_REQUEST,
            },
        );
        out
    }

    /// The first value the sweep cannot run, as `(key, message)`.
    pub fn check(&self) -> Result<(), ConfigError> {
        self.rule()
            .map_err(|(key, why)| ConfigError::Value { key, why })
    }

    /// The first rule it breaks: the key and entry, and why.
    fn rule(&self) -> Result<(), (String, String)> {
        let probs = [
            ("drop_p", &self.drop_p),
            ("delay_p", &self.delay_p),
            ("duplicate_p", &self.duplicate_p),
            ("bit_flip_p", &self.bit_flip_p),
        ];
        for (key, list) in probs {
            if let Some((i, v)) = list
                .iter()
                .enumerate()
                .find(|(_, v)| !(0.0..=1.0).contains(*v))
            {
                return Err((
                    format!("faults.{key}[{i}]"),
                    format!("{v} is not a probability in 0…1"),
                ));
            }
        }
        if self.delay_max_cycles == 0 {
            return Err((
                "faults.delay_max_cycles".into(),
                "must be at least 1 cycle".into(),
            ));
        }
        if let Some((i, v)) = self
            .silence_ms
            .iter()
            .enumerate()
            .find(|(_, v)| !(10..=60_000).contains(*v))
        {
            return Err((
                format!("faults.silence_ms[{i}]"),
                format!("{v} ms is not a silence in 10…60000 ms"),
            ));
        }
        let names = [
            ("silence_messages", &self.silence_messages),
            ("frozen_counter", &self.frozen_counter),
        ];
        for (key, list) in names {
            if let Some((i, v)) = list.iter().enumerate().find(|(_, v)| message(v).is_none()) {
                return Err((
                    format!("faults.{key}[{i}]"),
                    format!(
                        "{v:?} is not a message: ego_motion, ego_pose, driver_inputs, \
                         sensor_list or v2x_list"
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_sweep_has_every_fault_kind_once_or_per_rate() {
        let cfg = crate::config::Config::faults_default();
        let f = cfg.faults.unwrap();
        f.check().unwrap();
        let s = f.settings();
        let kinds: Vec<&str> = s.iter().map(|s| s.kind).collect();
        for k in super::report::KINDS {
            assert!(kinds.contains(&k), "{k}");
        }
        assert_eq!(s[0].fault, Fault::None);
        let labels: Vec<String> = s.iter().map(Setting::label).collect();
        assert!(labels.contains(&"drop 10 %".to_string()), "{labels:?}");
        assert!(labels.contains(&"silence sensor_list 500 ms".to_string()));
    }

    #[test]
    fn every_form_of_a_fault_parses_and_bad_ones_say_why() {
        for (s, label) in [
            ("none", "none"),
            ("drop:0.1", "drop 10 %"),
            ("delay:0.5:3", "delay 50 %"),
            ("duplicate:0.5", "duplicate 50 %"),
            ("bit_flip:0.01", "bit_flip 1 %"),
            ("silence:v2x_list:2000", "silence v2x_list 2000 ms"),
            ("frozen_counter:ego_motion", "frozen_counter ego_motion"),
            ("frozen_speed", "frozen_speed"),
            ("actuator_dead", "actuator_dead"),
        ] {
            assert_eq!(parse_fault(s).unwrap().label(), label, "{s}");
        }
        assert_eq!(
            parse_fault("delay:0.5:3").unwrap().fault,
            Fault::Delay {
                p: 0.5,
                max_cycles: 3
            }
        );
        for (s, why) in [
            ("drop:-0.1", "`-0.1` is not a probability"),
            ("delay:0.1:0", "`0` is not a number of cycles"),
            ("silence:brake:500", "`brake` is not a message"),
            ("silence:sensor_list:5", "`5` is not a silence"),
            ("melt", "`melt` is not a fault"),
        ] {
            let e = parse_fault(s).unwrap_err();
            assert!(
                e.starts_with(why) && e.contains("a fault is none, drop:P"),
                "{e}"
            );
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut f = crate::config::Config::faults_default().faults.unwrap();
        f.drop_p.push(1.5);
        assert_eq!(
            f.rule().unwrap_err().0,
            format!("faults.drop_p[{}]", f.drop_p.len() - 1)
        );
        let mut f = crate::config::Config::faults_default().faults.unwrap();
        f.frozen_counter = vec!["brake".into()];
        assert_eq!(f.rule().unwrap_err().0, "faults.frozen_counter[0]");
        let mut f = crate::config::Config::faults_default().faults.unwrap();
        f.silence_ms = vec![5];
        assert_eq!(f.rule().unwrap_err().0, "faults.silence_ms[0]");
    }
}

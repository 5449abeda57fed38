//! A synthetic crossing driven entirely over CAN, and our decoder's view of any candump log:
//! the material of the cantools cross-check (`ci/cantools.sh`).
//!
//! ```text
//! crossing --candump OUT.log                 simulate, write the bus traffic
//! crossing --decode IN.log --json OUT.json   decode every frame of a log (e.g. from `sil run --candump`)
//! crossing --encode-set OUT.json             messages encoded by us, with the values set
//! crossing --tables OUT.json                 every signal's value table (VAL_) as our code has it
//! ```
//!
//! The world: the ego drives north along x = 0 at 10 m/s towards a crossing at the origin; a
//! car comes from the east driving west at 8 m/s, timed to meet it 6 s in. The V2X unit
//! reports it 300 ms late, the sensors (50 m, ±60°) 200 ms late. The controller sees only
//! what the adapter decodes, and the ego brakes only as the decoded `BrakeRequest` says.

use brake_can_bridge::adapter::AdapterConfig;
use brake_can_bridge::candump::{self, Writer};
use brake_can_bridge::link::CanLink;
use brake_can_bridge::messages::{meta_by_id, MESSAGES};
use brake_can_bridge::signal::MessageMeta;
use brake_can_bridge::CanFrame;
use controller::geometry::Vec2;
use controller::io::{
    BrakeLevel, Confidence, EgoState, Ellipse, Inputs, ObjectClass, Outputs, ReportedMotion,
    SensorObject, StationType, V2xMessage, V2xObject, V2xOrigin,
};
use controller::time::Instant;
use controller::{params::Params, Controller};
use embedded_can::Frame;
use serde_json::{json, Map, Value};
use std::collections::VecDeque;
use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

const CYCLE_MS: i64 = 10;
const V2X_DELAY_CYCLES: usize = 30;
const SENSOR_DELAY_CYCLES: usize = 20;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["--candump", out] => simulate(out),
        ["--decode", log, "--json", out] => decode_log(log, out),
        ["--encode-set", out] => encode_set(out),
        ["--tables", out] => tables(out),
        _ => {
            Err("usage: crossing --candump OUT | --decode LOG --json OUT | --encode-set OUT | --tables OUT".into())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("crossing: {e}");
            ExitCode::FAILURE
        }
    }
}

type Res = Result<(), String>;

/// True state of the opponent (a car) at time `t` (s): from the east, driving west.
fn opponent(t: f32) -> (Vec2<f32>, Vec2<f32>) {
    let v = 8.0;
    (Vec2::new(v * (6.0 - t), 0.0), Vec2::new(-v, 0.0))
}

/// The ego: point mass on x = 0 with first-order brake build-up at the requested jerk.
struct Ego {
    y: f32,
    speed: f32,
    decel: f32,
}

impl Ego {
    fn state(&self) -> EgoState {
        EgoState {
            position: Vec2::new(0.0, self.y),
            heading: Vec2::new(0.0, 1.0),
            speed: self.speed,
            accel: -self.decel,
            ..EgoState::default()
        }
    }

    fn advance(&mut self, target: f32, jerk: f32, dt: f32) {
        let step = jerk * dt;
        self.decel = if self.decel < target {
            (self.decel + step).min(target)
        } else {
            (self.decel - step).max(target)
        };
        self.speed = (self.speed - self.decel * dt).max(0.0);
        self.y += self.speed * dt;
    }
}

/// The sensor's view of the opponent at one instant, relative to the ego (x forward, y left).
fn sensor_view(ego: &EgoState, pos: Vec2<f32>, vel: Vec2<f32>) -> Option<(Vec2<f32>, Vec2<f32>)> {
    let (dx, dy) = (pos.x - ego.position.x, pos.y - ego.position.y);
    let rel = Vec2::new(dy, -dx);
    let in_fov = rel.x > 0.0 && rel.y.abs() <= rel.x * 3.0f32.sqrt() && rel.x.hypot(rel.y) <= 50.0;
    let ev = ego.velocity();
    in_fov.then(|| (rel, Vec2::new(vel.y - ev.y, -(vel.x - ev.x))))
}

fn simulate(out: &str) -> Res {
    let file = std::fs::File::create(out).map_err(|e| format!("{out}: {e}"))?;
    let mut log = Writer::new(BufWriter::new(file), "can0");
    let params = Params::default().validate().map_err(|e| format!("{e:?}"))?;
    let mut ctl = Controller::new(params);
    let mut link = CanLink::new(AdapterConfig::default());
    let mut io_error = None;
    let mut ego = Ego {
        y: -60.0,
        speed: 10.0,
        decel: 0.0,
    };
    let mut v2x_queue = VecDeque::new();
    let mut sensor_queue = VecDeque::new();
    let mut max_level = BrakeLevel::None;
    for k in 0..=800i64 {
        let now = Instant::from_millis(k * CYCLE_MS);
        let t = (k * CYCLE_MS) as f32 / 1000.0;
        let (pos, vel) = opponent(t);
        let state = ego.state();
        let v2x = V2xObject {
            id: 7,
            timestamp: now,
            position: pos,
            velocity: vel,
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            // What the car's CAM says: heading west (180°), no turn, no acceleration, a GNSS
            // fix of 2.5 m × 1.2 m along the road, 0.1 m/s speed and 1.5° heading
            // confidence (illustrative values; the controller's paper mode reads none).
            motion: ReportedMotion {
                heading: Some(Vec2::new(-1.0, 0.0)),
                yaw_rate: Some(0.0),
                accel: Some(0.0),
            },
            confidence: Confidence {
                position: Some(Ellipse {
                    semi_major: 2.5,
                    semi_minor: 1.2,
                    major_axis: Vec2::new(1.0, 0.0),
                }),
                speed: Some(0.1),
                heading: Some(1.5_f32.to_radians()),
            },
            origin: V2xOrigin {
                message: V2xMessage::Cam,
                sender: StationType::PassengerCar,
            },
        };
        v2x_queue.push_back(Some(v2x));
        let seen = sensor_view(&state, pos, vel).map(|(p, v)| SensorObject {
            id: 3,
            timestamp: now,
            position: p,
            velocity: v,
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            accel: Some(0.0),
            existence: Some(0.97),
        });
        sensor_queue.push_back(seen);
        let mut world = Inputs {
            ego: state,
            ..Inputs::default()
        };
        if v2x_queue.len() > V2X_DELAY_CYCLES {
            if let Some(Some(o)) = v2x_queue.pop_front() {
                let _ = world.v2x.push(o);
            }
        }
        if sensor_queue.len() > SENSOR_DELAY_CYCLES {
            if let Some(Some(o)) = sensor_queue.pop_front() {
                let _ = world.sensor.push(o);
            }
        }
        let mut sink = |f: &CanFrame| {
            if let Err(e) = log.write(now, f) {
                io_error.get_or_insert(e.to_string());
            }
        };
        let inputs = link
            .inputs(now, &world, &mut sink)
            .map_err(|e| format!("t={t}: {e:?}"))?;
        let outputs: Outputs = ctl.step(now, &inputs);
        let request = link
            .request(now, &outputs, &mut sink)
            .map_err(|e| format!("{e:?}"))?;
        max_level = max_level.max(request.level);
        ego.advance(request.target_decel, request.jerk.max(1.0), 0.01);
    }
    if let Some(e) = io_error {
        return Err(e);
    }
    log.into_inner().flush().map_err(|e| e.to_string())?;
    eprintln!(
        "crossing: ego stopped at y = {:.2} m, speed {:.2} m/s, strongest request {max_level:?}, {} rejected",
        ego.y,
        ego.speed,
        link.counters().rejected_frames()
    );
    Ok(())
}

/// Physical values of every signal (invalid ones too, as raw · factor + offset).
fn signals(meta: &MessageMeta, data: &[u8; 8]) -> Map<String, Value> {
    meta.signals
        .iter()
        .map(|s| {
            (
                s.name.to_string(),
                json!(f64::from(s.to_phys(s.read_raw(data)))),
            )
        })
        .collect()
}

/// The payload our encoder makes from decoded physical values (the generic path of setters).
fn reencode(meta: &MessageMeta, data: &[u8; 8]) -> Result<[u8; 8], String> {
    let mut out = [0u8; 8];
    for s in meta.signals {
        let raw = s.read_raw(data);
        if s.in_range(raw) {
            let r = s.to_raw(s.to_phys(raw)).map_err(|e| format!("{e:?}"))?;
            s.write_raw(&mut out, r).map_err(|e| format!("{e:?}"))?;
        } else {
            // The invalid value or another special value of the signal's table.
            s.write_special(&mut out, raw)
                .map_err(|e| format!("{e:?}"))?;
        }
    }
    Ok(out)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02X}")).collect()
}

fn decode_frame(frame: &CanFrame) -> Value {
    let Some(meta) = frame.standard_data_id().and_then(meta_by_id) else {
        return json!({ "id": frame.raw_id(), "error": "UnknownId" });
    };
    let checked = meta.validate(frame.data());
    match checked {
        Err(e) => json!({ "id": frame.raw_id(), "name": meta.name, "error": format!("{e:?}") }),
        Ok(data) => json!({
            "id": frame.raw_id(),
            "name": meta.name,
            "data": hex(&data[..meta.dlc as usize]),
            "reencoded": reencode(meta, &data).map(|d| hex(&d[..meta.dlc as usize])).unwrap_or_else(|e| e),
            "crc_ok": !meta.e2e || brake_can_bridge::e2e::crc_ok(meta.id, &data),
            "signals": signals(meta, &data),
        }),
    }
}

fn decode_log(log: &str, out: &str) -> Res {
    let file = std::fs::File::open(log).map_err(|e| format!("{log}: {e}"))?;
    let mut frames = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| e.to_string())?;
        if line.trim().is_empty() {
            continue;
        }
        let rec = candump::parse_line(&line).map_err(|e| format!("{log}:{}: {}", n + 1, e.what))?;
        let mut v = decode_frame(&rec.frame);
        v["line"] = json!(n + 1);
        frames.push(v);
    }
    write_json(out, &Value::Array(frames))
}

fn write_json(out: &str, v: &Value) -> Res {
    let text = serde_json::to_string(v).map_err(|e| e.to_string())?;
    std::fs::write(out, text).map_err(|e| format!("{out}: {e}"))
}

/// Every value table of the generated code: message id, signal, (raw, name) pairs.
fn tables(out: &str) -> Res {
    let mut all = Vec::new();
    for meta in MESSAGES {
        for s in meta.signals.iter().filter(|s| !s.choices.is_empty()) {
            all.push(json!({ "id": meta.id, "signal": s.name, "choices": s.choices }));
        }
    }
    write_json(out, &Value::Array(all))
}

/// Deterministic pseudo-random numbers (xorshift), so the set is the same on every run.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// For every message: its extremes, its invalid values, its other special values (the
/// CAM's `OutOfRange`), and random in-range values.
fn encode_set(out: &str) -> Res {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut set = Vec::new();
    for meta in MESSAGES {
        for case in 0..12 {
            let mut data = [0u8; 8];
            let mut values = Map::new();
            for s in meta.signals {
                let raw = match case {
                    0 => s.raw_min,
                    1 => s.raw_max,
                    2 => s.invalid.unwrap_or(s.raw_min),
                    3 => s
                        .choices
                        .iter()
                        .map(|(v, _)| *v)
                        .find(|v| !s.in_range(*v) && !s.is_invalid(*v))
                        .unwrap_or(s.raw_max),
                    _ => s.raw_min + ((s.raw_max - s.raw_min) as f64 * rng.unit()).round() as i64,
                };
                if s.in_range(raw) {
                    let r = s.to_raw(s.to_phys(raw)).map_err(|e| format!("{e:?}"))?;
                    s.write_raw(&mut data, r).map_err(|e| format!("{e:?}"))?;
                } else {
                    s.write_special(&mut data, raw)
                        .map_err(|e| format!("{e:?}"))?;
                }
                values.insert(s.name.into(), json!(f64::from(s.to_phys(raw))));
            }
            set.push(json!({
                "id": meta.id, "name": meta.name, "values": values,
                "data": hex(&data[..meta.dlc as usize]),
            }));
        }
    }
    write_json(out, &Value::Array(set))
}

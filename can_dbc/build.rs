//! Generates the message types from `brake_controller.dbc` at build time, so the Rust code can
//! never drift from the database: the DBC is the single source of truth.
//!
//! The parser reads the subset of the DBC format this project uses (classic CAN, Intel byte
//! order, no multiplexing) and stops the build with a message on anything else, rather than
//! generating code for a database it does not understand.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::{env, fs, path::Path};

const DBC: &str = "brake_controller.dbc";

fn main() {
    println!("cargo:rerun-if-changed={DBC}");
    println!("cargo:rerun-if-changed=build.rs");
    let text = fs::read_to_string(DBC).unwrap_or_else(|e| fail(&format!("cannot read {DBC}: {e}")));
    let db = parse(&text);
    validate(&db);
    let code = generate(&db);
    let out = Path::new(&env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("messages.rs");
    fs::write(&out, code).unwrap_or_else(|e| fail(&format!("cannot write generated code: {e}")));
}

fn fail(msg: &str) -> ! {
    panic!("{DBC}: {msg}");
}

#[derive(Debug, Default)]
struct Db {
    messages: Vec<Message>,
    baudrate: Option<u64>,
}

#[derive(Debug)]
struct Message {
    id: u32,
    name: String,
    dlc: u8,
    sender: String,
    signals: Vec<Signal>,
    comment: String,
    cycle_ms: Option<u32>,
}

#[derive(Debug)]
struct Signal {
    name: String,
    start: u32,
    len: u32,
    signed: bool,
    factor: f64,
    offset: f64,
    min: f64,
    max: f64,
    unit: String,
    comment: String,
    invalid: Option<i64>,
    choices: Vec<(i64, String)>,
}

/// Splits a statement into words, keeping quoted strings (without quotes) as one token.
fn tokens(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for c in s.chars() {
        match c {
            '"' if quoted => {
                out.push(std::mem::take(&mut cur));
                quoted = false;
            }
            '"' => quoted = true,
            c if quoted => cur.push(c),
            c if c.is_whitespace() || c == ';' || c == ':' => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            c => cur.push(c),
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Joins the file into statements: one per line, except that a quoted string may span lines.
fn statements(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for line in text.lines() {
        if !cur.is_empty() {
            cur.push('\n');
        }
        cur.push_str(line);
        if cur.matches('"').count() % 2 == 0 {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.trim().is_empty() {
        fail("unterminated string");
    }
    out
}

fn num<T: std::str::FromStr>(s: &str, what: &str) -> T {
    s.parse()
        .unwrap_or_else(|_| fail(&format!("bad {what}: {s:?}")))
}

fn parse(text: &str) -> Db {
    let mut db = Db::default();
    let mut in_ns = false;
    for st in statements(text) {
        let trimmed = st.trim();
        if trimmed.is_empty() {
            continue;
        }
        let indented = st.starts_with(' ') || st.starts_with('\t');
        if in_ns && indented && !trimmed.starts_with("SG_") {
            continue; // the NS_ block lists symbol names
        }
        in_ns = false;
        let t = tokens(trimmed);
        match t[0].as_str() {
            "VERSION" | "BS_" | "BU_" | "BA_DEF_" | "BA_DEF_DEF_" => {}
            "NS_" => in_ns = true,
            "BO_" => db.messages.push(parse_message(&t)),
            "SG_" => {
                let msg = db
                    .messages
                    .last_mut()
                    .unwrap_or_else(|| fail("SG_ before any BO_"));
                msg.signals.push(parse_signal(trimmed));
            }
            "CM_" => parse_comment(&mut db, &t),
            "BA_" => parse_attribute(&mut db, &t),
            "VAL_" => parse_choices(&mut db, &t),
            other => fail(&format!("unsupported statement {other}")),
        }
    }
    db
}

fn parse_message(t: &[String]) -> Message {
    if t.len() != 5 {
        fail(&format!("bad BO_ line {t:?}"));
    }
    Message {
        id: num(&t[1], "message id"),
        name: t[2].clone(),
        dlc: num(&t[3], "DLC"),
        sender: t[4].clone(),
        signals: Vec::new(),
        comment: String::new(),
        cycle_ms: None,
    }
}

/// `SG_ Name : start|len@1+ (factor,offset) [min|max] "unit" Receivers`
fn parse_signal(line: &str) -> Signal {
    let t = tokens(line);
    if t.len() < 6 {
        fail(&format!("bad SG_ line {line:?}"));
    }
    let (name, layout) = (&t[1], &t[2]);
    if !layout.contains('|') {
        fail(&format!("multiplexed signals are not supported: {line:?}"));
    }
    let (pos, order) = layout
        .split_once('@')
        .unwrap_or_else(|| fail(&format!("bad layout {layout}")));
    let (start, len) = pos.split_once('|').unwrap_or_else(|| fail("bad layout"));
    let signed = match order {
        "1+" => false,
        "1-" => true,
        _ => fail(&format!("{name}: only Intel byte order (@1) is supported")),
    };
    let scale = t[3].trim_matches(|c| c == '(' || c == ')');
    let (factor, offset) = scale.split_once(',').unwrap_or_else(|| fail("bad scale"));
    let range = t[4].trim_matches(|c| c == '[' || c == ']');
    let (min, max) = range.split_once('|').unwrap_or_else(|| fail("bad range"));
    Signal {
        name: name.clone(),
        start: num(start, "start bit"),
        len: num(len, "length"),
        signed,
        factor: num(factor, "factor"),
        offset: num(offset, "offset"),
        min: num(min, "minimum"),
        max: num(max, "maximum"),
        unit: t[5].clone(),
        comment: String::new(),
        invalid: None,
        choices: Vec::new(),
    }
}

fn message_mut<'a>(db: &'a mut Db, id: &str) -> &'a mut Message {
    let id: u32 = num(id, "message id");
    db.messages
        .iter_mut()
        .find(|m| m.id == id)
        .unwrap_or_else(|| fail(&format!("reference to unknown message {id}")))
}

fn signal_mut<'a>(db: &'a mut Db, id: &str, name: &str) -> &'a mut Signal {
    message_mut(db, id)
        .signals
        .iter_mut()
        .find(|s| s.name == name)
        .unwrap_or_else(|| fail(&format!("reference to unknown signal {name}")))
}

fn parse_comment(db: &mut Db, t: &[String]) {
    match t.get(1).map(String::as_str) {
        Some("BO_") => message_mut(db, &t[2]).comment = t[3].clone(),
        Some("SG_") => signal_mut(db, &t[2], &t[3]).comment = t[4].clone(),
        _ => {} // the database comment
    }
}

fn parse_attribute(db: &mut Db, t: &[String]) {
    match (t[1].as_str(), t.get(2).map(String::as_str)) {
        ("Baudrate", _) => db.baudrate = Some(num(&t[2], "Baudrate")),
        ("BusType", _) => {}
        ("GenMsgCycleTime", Some("BO_")) => {
            message_mut(db, &t[3]).cycle_ms = Some(num(&t[4], "cycle time"))
        }
        ("GenSigInvalidValue", Some("SG_")) => {
            signal_mut(db, &t[3], &t[4]).invalid = Some(num(&t[5], "invalid value"))
        }
        (name, _) => fail(&format!("unsupported attribute {name}")),
    }
}

fn parse_choices(db: &mut Db, t: &[String]) {
    let sig = signal_mut(db, &t[1], &t[2]);
    for pair in t[3..].chunks(2) {
        if pair.len() != 2 {
            fail(&format!("bad VAL_ for {}", sig.name));
        }
        sig.choices.push((num(&pair[0], "value"), pair[1].clone()));
    }
}

impl Signal {
    /// Smallest and largest raw value the field can hold.
    fn field_bounds(&self) -> (i64, i64) {
        if self.signed {
            (-(1i64 << (self.len - 1)), (1i64 << (self.len - 1)) - 1)
        } else {
            (0, (1i64 << self.len) - 1)
        }
    }

    /// Raw values of `[min, max]`, the signal's valid range.
    fn raw_range(&self) -> (i64, i64) {
        let lo = ((self.min - self.offset) / self.factor - 1e-9).ceil() as i64;
        let hi = ((self.max - self.offset) / self.factor + 1e-9).floor() as i64;
        (lo, hi)
    }

    /// The `f32` scaling the codec computes with: a division by an integer step count where the
    /// factor is one (`0.01` → `/ 100`, correctly rounded, so raw 18 at 0.1 is exactly `1.8_f32`),
    /// else a multiplication. The Cortex-M4F has single-precision hardware only.
    fn scale_lit(&self) -> String {
        let steps = 1.0 / self.factor;
        let kind = if (steps - steps.round()).abs() < 1e-9 * steps {
            format!("ScaleKind::StepsPerUnit({})", f32_lit(steps.round()))
        } else {
            format!("ScaleKind::Factor({})", f32_lit(self.factor))
        };
        format!("Scale {{ kind: {kind}, offset: {} }}", f32_lit(self.offset))
    }

    /// Integer signals (factor 1, offset 0) get integer accessors; the rest `f32`.
    fn is_integer(&self) -> bool {
        self.factor == 1.0 && self.offset == 0.0
    }

    fn int_type(&self) -> &'static str {
        let (lo, hi) = self.raw_range();
        match (lo < 0, hi) {
            (false, h) if h <= u8::MAX as i64 => "u8",
            (false, h) if h <= u16::MAX as i64 => "u16",
            (false, _) => "u32",
            (true, _) => "i32",
        }
    }
}

fn validate(db: &Db) {
    let mut ids = BTreeMap::new();
    for m in &db.messages {
        if ids.insert(m.id, &m.name).is_some() || m.id > 0x7FF {
            fail(&format!("{}: duplicate or extended id {}", m.name, m.id));
        }
        if m.dlc == 0 || m.dlc > 8 {
            fail(&format!("{}: classic CAN needs DLC 1..8", m.name));
        }
        if m.cycle_ms.is_none() {
            fail(&format!("{}: no GenMsgCycleTime", m.name));
        }
        let mut used = 0u64;
        for s in &m.signals {
            validate_signal(m, s, &mut used);
        }
        let e2e = e2e(m);
        if e2e && m.signals.len() < 2 {
            fail(&format!("{}: E2E message without data", m.name));
        }
    }
}

fn validate_signal(m: &Message, s: &Signal, used: &mut u64) {
    let ctx = format!("{}.{}", m.name, s.name);
    if s.len == 0 || s.len > 32 || s.start + s.len > 8 * m.dlc as u32 {
        fail(&format!("{ctx}: does not fit the frame"));
    }
    if s.len > 24 && !s.is_integer() {
        fail(&format!(
            "{ctx}: a scaled signal wider than 24 bits is not exact in f32"
        ));
    }
    let mask = ((1u64 << s.len) - 1) << s.start;
    if *used & mask != 0 {
        fail(&format!("{ctx}: overlaps another signal"));
    }
    *used |= mask;
    let (flo, fhi) = s.field_bounds();
    let (lo, hi) = s.raw_range();
    if lo < flo || hi > fhi || lo > hi {
        fail(&format!(
            "{ctx}: range [{}, {}] exceeds the field",
            s.min, s.max
        ));
    }
    let exempt = matches!(s.name.as_str(), "Crc" | "AliveCounter" | "ObjIndex");
    match s.invalid {
        Some(v) if v < flo || v > fhi || (lo..=hi).contains(&v) => fail(&format!(
            "{ctx}: invalid value {v} is in range or outside the field"
        )),
        None if !exempt => fail(&format!("{ctx}: no GenSigInvalidValue")),
        _ => {}
    }
}

/// A message is protected when it has `Crc` at bits 0..8 and `AliveCounter` at bits 8..12.
fn e2e(m: &Message) -> bool {
    let at = |n: &str, start, len| {
        m.signals
            .iter()
            .any(|s| s.name == n && s.start == start && s.len == len)
    };
    at("Crc", 0, 8) && at("AliveCounter", 8, 4)
}

/// `PosX` → `pos_x`, `XStopPartial` → `x_stop_partial`, `V2xObjA` → `v2x_obj_a`.
fn snake(name: &str) -> String {
    let chars: Vec<char> = name.chars().collect();
    let mut out = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            let prev = chars[i - 1];
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_ascii_lowercase());
            if prev.is_ascii_lowercase() || prev.is_ascii_digit() || next_lower {
                out.push('_');
            }
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

fn f32_lit(v: f64) -> String {
    let s = format!("{:?}", v as f32);
    if s.contains('.') || s.contains('e') {
        format!("{s}_f32")
    } else {
        format!("{s}.0_f32")
    }
}

fn f64_lit(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') {
        format!("{s}_f64")
    } else {
        format!("{s}.0_f64")
    }
}

fn generate(db: &Db) -> String {
    let mut o = String::new();
    o.push_str("// Generated by build.rs from brake_controller.dbc. Do not edit.\n\n");
    let baud = db.baudrate.unwrap_or(500_000);
    let _ = writeln!(o, "/// Bus bit rate (bit/s), from the DBC's `Baudrate`.");
    let _ = writeln!(o, "pub const BAUDRATE: u32 = {baud};\n");
    for m in &db.messages {
        gen_message(&mut o, m);
    }
    gen_enum(&mut o, db);
    o
}

fn gen_meta(o: &mut String, m: &Message) {
    let _ = writeln!(
        o,
        "    /// The DBC's description of this message.\n    pub const META: &'static MessageMeta = &MessageMeta {{\n        name: {:?}, id: {}, dlc: {}, cycle_ms: {}, e2e: {}, sender: {:?}, comment: {:?},\n        signals: &[",
        m.name,
        m.id,
        m.dlc,
        m.cycle_ms.unwrap_or(0),
        e2e(m),
        m.sender,
        m.comment
    );
    for s in &m.signals {
        let (lo, hi) = s.raw_range();
        let choices: Vec<String> = s
            .choices
            .iter()
            .map(|(v, n)| format!("({v}, {n:?})"))
            .collect();
        let _ = writeln!(
            o,
            "            SignalMeta {{ name: {:?}, start: {}, len: {}, signed: {}, factor: {}, offset: {}, scale: {}, min: {}, max: {}, raw_min: {lo}, raw_max: {hi}, invalid: {:?}, unit: {:?}, choices: &[{}] }},",
            s.name,
            s.start,
            s.len,
            s.signed,
            f64_lit(s.factor),
            f64_lit(s.offset),
            s.scale_lit(),
            f32_lit(s.min),
            f32_lit(s.max),
            s.invalid,
            s.unit,
            choices.join(", ")
        );
    }
    o.push_str("        ],\n    };\n");
}

fn gen_message(o: &mut String, m: &Message) {
    let doc = if m.comment.is_empty() {
        &m.name
    } else {
        &m.comment
    };
    let _ = writeln!(
        o,
        "/// {doc}\n///\n/// `{}` (0x{:03X}), {} bytes, every {} ms{}. Used as in the [module example](self).",
        m.name,
        m.id,
        m.dlc,
        m.cycle_ms.unwrap_or(0),
        if e2e(m) { ", E2E protected" } else { "" },
    );
    let _ = writeln!(
        o,
        "#[derive(Clone, Copy, Debug, PartialEq, Eq)]\npub struct {} {{\n    data: [u8; 8],\n}}\n",
        m.name
    );
    let _ = writeln!(o, "impl {} {{", m.name);
    let _ = writeln!(
        o,
        "    /// CAN id (standard, 11 bit).\n    pub const ID: u16 = 0x{:03X};",
        m.id
    );
    let _ = writeln!(
        o,
        "    /// Data length.\n    pub const DLC: usize = {};",
        m.dlc
    );
    let _ = writeln!(
        o,
        "    /// Cycle time (ms), from `GenMsgCycleTime`.\n    pub const CYCLE_TIME_MS: u32 = {};",
        m.cycle_ms.unwrap_or(0)
    );
    gen_meta(o, m);
    let _ = writeln!(
        o,
        "    /// A message with every signal at its invalid value (counters and CRC at 0).\n    pub fn new() -> Self {{\n        {}{{ data: Self::META.initial_data() }}\n    }}\n",
        m.name
    );
    let _ = writeln!(
        o,
        "    /// Checks the length and that every signal is in range or at its invalid value.\n    pub fn from_bytes(data: &[u8]) -> Result<Self, DecodeError> {{\n        Self::META.validate(data).map(|data| {} {{ data }})\n    }}\n",
        m.name
    );
    o.push_str("    /// The payload (all 8 bytes; only `DLC` go on the bus).\n    pub fn data(&self) -> &[u8; 8] {\n        &self.data\n    }\n\n");
    o.push_str("    /// The frame that carries this message.\n    pub fn to_frame(&self) -> CanFrame {\n        CanFrame::from_parts(Self::ID, &self.data, Self::DLC)\n    }\n\n");
    if e2e(m) {
        o.push_str("    /// Sets `AliveCounter` (mod 16) and then `Crc` over the data id and payload.\n    pub fn seal(&mut self, counter: u8) -> &mut Self {\n        crate::e2e::seal(Self::ID, &mut self.data, counter);\n        self\n    }\n\n");
        o.push_str("    /// Whether `Crc` matches the data id and payload.\n    pub fn crc_ok(&self) -> bool {\n        crate::e2e::crc_ok(Self::ID, &self.data)\n    }\n\n");
    }
    for (i, s) in m.signals.iter().enumerate() {
        gen_accessors(o, s, i);
    }
    o.push_str("}\n\n");
    let _ = writeln!(
        o,
        "impl Default for {} {{\n    fn default() -> Self {{\n        Self::new()\n    }}\n}}\n",
        m.name
    );
}

fn signal_doc(s: &Signal) -> String {
    let mut d = if s.comment.is_empty() {
        s.name.clone()
    } else {
        s.comment.clone()
    };
    let unit = if s.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", s.unit)
    };
    let _ = write!(
        d,
        " `{}`: [{}, {}]{unit}, LSB {}",
        s.name, s.min, s.max, s.factor
    );
    if let Some(v) = s.invalid {
        let _ = write!(d, ", invalid raw {v}");
    }
    for (v, n) in &s.choices {
        let _ = write!(d, "; {v} = {n}");
    }
    d
}

fn gen_accessors(o: &mut String, s: &Signal, i: usize) {
    let name = snake(&s.name);
    let doc = signal_doc(s);
    let (ty, from_raw, to_raw) = if s.is_integer() {
        let t = s.int_type();
        (t, format!("raw as {t}"), "v as i64".to_string())
    } else {
        ("f32", "sig.to_phys(raw)".to_string(), String::new())
    };
    let sig = format!("Self::META.signals[{i}]");
    let ret = if s.invalid.is_some() {
        format!("Option<{ty}>")
    } else {
        ty.to_string()
    };
    let body = if s.invalid.is_some() {
        format!("let sig = &{sig};\n        let raw = sig.read_raw(&self.data);\n        if sig.is_invalid(raw) {{ None }} else {{ Some({from_raw}) }}")
    } else {
        format!(
            "let sig = &{sig};\n        let raw = sig.read_raw(&self.data);\n        {from_raw}"
        )
    };
    let none = if s.invalid.is_some() {
        "; `None` when invalid"
    } else {
        ""
    };
    let _ = writeln!(
        o,
        "    /// {doc}{none}.\n    #[allow(clippy::let_and_return, unused_variables)]\n    pub fn {name}(&self) -> {ret} {{\n        {body}\n    }}\n"
    );
    let _ = writeln!(
        o,
        "    /// Raw value of `{}`.\n    pub fn {name}_raw(&self) -> i64 {{\n        {sig}.read_raw(&self.data)\n    }}\n",
        s.name
    );
    let set_body = if s.is_integer() {
        format!("{sig}.write_raw(&mut self.data, {to_raw})?;")
    } else {
        format!("let sig = &{sig};\n        sig.write_raw(&mut self.data, sig.to_raw(v)?)?;")
    };
    let _ = writeln!(
        o,
        "    /// Sets `{}`; an error, and no change, when `v` is outside [{}, {}] or not finite.\n    pub fn set_{name}(&mut self, v: {ty}) -> Result<&mut Self, RangeError> {{\n        {set_body}\n        Ok(self)\n    }}\n",
        s.name, s.min, s.max
    );
    if s.invalid.is_some() {
        let _ = writeln!(
            o,
            "    /// Marks `{}` as not available.\n    pub fn set_{name}_invalid(&mut self) -> &mut Self {{\n        {sig}.write_invalid(&mut self.data);\n        self\n    }}\n",
            s.name
        );
    }
}

fn gen_enum(o: &mut String, db: &Db) {
    o.push_str("/// Any message of the database, decoded and range-checked.\n#[derive(Clone, Copy, Debug, PartialEq, Eq)]\npub enum Message {\n");
    for m in &db.messages {
        let _ = writeln!(o, "    /// `{}`.\n    {}({}),", m.name, m.name, m.name);
    }
    o.push_str("}\n\n");
    let _ = writeln!(
        o,
        "/// Every message of the database, in DBC order.\npub static MESSAGES: [&MessageMeta; {}] = [",
        db.messages.len()
    );
    for m in &db.messages {
        let _ = writeln!(o, "    {}::META,", m.name);
    }
    o.push_str("];\n\n");
    o.push_str("impl Message {\n    /// Decodes a payload by CAN id: unknown id, wrong length or a signal out of range are errors.\n    pub fn decode(id: u16, data: &[u8]) -> Result<Self, DecodeError> {\n        match id {\n");
    for m in &db.messages {
        let _ = writeln!(
            o,
            "            {}::ID => {}::from_bytes(data).map(Message::{}),",
            m.name, m.name, m.name
        );
    }
    o.push_str("            _ => Err(DecodeError::UnknownId),\n        }\n    }\n\n");
    o.push_str("    /// The message's description.\n    pub fn meta(&self) -> &'static MessageMeta {\n        match self {\n");
    for m in &db.messages {
        let _ = writeln!(o, "            Message::{}(_) => {}::META,", m.name, m.name);
    }
    o.push_str("        }\n    }\n\n    /// The payload.\n    pub fn data(&self) -> &[u8; 8] {\n        match self {\n");
    for m in &db.messages {
        let _ = writeln!(o, "            Message::{}(m) => m.data(),", m.name);
    }
    o.push_str("        }\n    }\n}\n");
}

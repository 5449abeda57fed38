//! The code generator of the brake controller's CAN codec: reads `brake_controller.dbc` and
//! writes one Rust type per message, so the codec can never drift from the database (the DBC
//! is the single source of truth).
//!
//! The parser reads the subset of the DBC format this project uses (classic CAN, Intel byte
//! order, no multiplexing) and rejects anything else with a [`CodegenError`], rather than
//! generating code for a database it does not understand. The codec's build script
//! (`brake-can-codec`) calls [`generate`]; its output is committed in the codec's source tree
//! and a test there fails when regeneration differs.
//!
//! ```
//! let dbc = "BO_ 256 Ping: 8 Node\n SG_ Level : 0|8@1+ (1,0) [0|200] \"\" Peer\n\
//!            BA_ \"GenMsgCycleTime\" BO_ 256 10;\nBA_ \"GenSigInvalidValue\" SG_ 256 Level 255;\n";
//! let code = brake_dbc_codegen::generate(dbc).unwrap();
//! assert!(code.contains("pub struct Ping"));
//! let motorola = dbc.replace("@1+", "@0+");
//! assert_eq!(
//!     brake_dbc_codegen::generate(&motorola).unwrap_err(),
//!     brake_dbc_codegen::CodegenError::MotorolaByteOrder { signal: "Level".into() }
//! );
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};

/// Why a database was rejected: something the parser or the generator does not support, or
/// a database that breaks one of the rules the codec relies on.
///
/// `signal` fields are `Message.Signal` once the message is known, else the signal name;
/// `message` fields are message names.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum CodegenError {
    /// A quoted string is not closed before the end of the file.
    UnterminatedString,
    /// A number did not parse.
    BadNumber {
        /// What the number is (e.g. "start bit").
        what: &'static str,
        /// The text found.
        text: String,
    },
    /// A statement keyword the parser does not know.
    UnsupportedStatement(String),
    /// A statement with missing or extra parts.
    Malformed {
        /// The statement keyword (`BO_`, `SG_`, `CM_`, `BA_`, `VAL_`).
        statement: &'static str,
        /// The statement as written.
        text: String,
    },
    /// An `SG_` line before any `BO_`.
    SignalBeforeMessage,
    /// A multiplexed signal (`SG_ Name M : …` or `m0`).
    Multiplexed {
        /// The signal.
        signal: String,
    },
    /// A Motorola (big-endian, `@0`) signal: the codec reads Intel byte order only.
    MotorolaByteOrder {
        /// The signal.
        signal: String,
    },
    /// A comment, attribute or value table names a message id that is not defined.
    UnknownMessage(u32),
    /// A comment, attribute or value table names a signal its message does not have.
    UnknownSignal {
        /// The message id.
        message: u32,
        /// The signal name.
        signal: String,
    },
    /// An attribute the generator does not know.
    UnsupportedAttribute(String),
    /// Two messages with one id, or an id above 0x7FF (extended ids are not supported).
    DuplicateOrExtendedId {
        /// The message.
        message: String,
        /// Its id.
        id: u32,
    },
    /// A DLC outside 1..=8 (classic CAN only).
    BadDlc {
        /// The message.
        message: String,
    },
    /// A message without `GenMsgCycleTime`.
    NoCycleTime {
        /// The message.
        message: String,
    },
    /// A message with `Crc` and `AliveCounter` but no data signal.
    E2eWithoutData {
        /// The message.
        message: String,
    },
    /// A signal of length 0, wider than 32 bits, or reaching beyond the message's DLC.
    DoesNotFit {
        /// The signal.
        signal: String,
    },
    /// A scaled signal wider than 24 bits: its raw values are not all exact in `f32`.
    TooWideForF32 {
        /// The signal.
        signal: String,
    },
    /// A signal sharing bits with an earlier one of the same message.
    Overlap {
        /// The signal.
        signal: String,
    },
    /// A `[min, max]` range that is empty or needs raw values the field cannot hold.
    RangeExceedsField {
        /// The signal.
        signal: String,
        /// The DBC minimum.
        min: String,
        /// The DBC maximum.
        max: String,
    },
    /// A `GenSigInvalidValue` inside the valid range or outside the field.
    BadInvalidValue {
        /// The signal.
        signal: String,
        /// The invalid raw value.
        value: i64,
    },
    /// A value signal without `GenSigInvalidValue` (only `Crc`, `AliveCounter` and
    /// `ObjIndex`, which use every code, may go without).
    NoInvalidValue {
        /// The signal.
        signal: String,
    },
    /// A value table (`VAL_`) the generator cannot make an enum of: it must belong to an
    /// unscaled, unsigned signal of at most 8 bits with an invalid value, name every valid
    /// raw value once (and may name the invalid value), nothing else, with distinct Rust
    /// identifiers as names; or name every code of such a signal's field (which then needs
    /// no invalid value); or name only special raw values outside the valid range that fit
    /// the field (any signal: `OutOfRange`, `Unavailable`, …).
    BadValueTable {
        /// The signal.
        signal: String,
        /// What is wrong, e.g. "does not name raw value 2".
        reason: String,
    },
}

impl fmt::Display for CodegenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use CodegenError as E;
        match self {
            E::UnterminatedString => write!(f, "unterminated string"),
            E::BadNumber { what, text } => write!(f, "bad {what}: {text:?}"),
            E::UnsupportedStatement(s) => write!(f, "unsupported statement {s}"),
            E::Malformed { statement, text } => write!(f, "bad {statement} line {text:?}"),
            E::SignalBeforeMessage => write!(f, "SG_ before any BO_"),
            E::Multiplexed { signal } => {
                write!(f, "{signal}: multiplexed signals are not supported")
            }
            E::MotorolaByteOrder { signal } => {
                write!(f, "{signal}: only Intel byte order (@1) is supported")
            }
            E::UnknownMessage(id) => write!(f, "reference to unknown message {id}"),
            E::UnknownSignal { message, signal } => {
                write!(
                    f,
                    "reference to unknown signal {signal} of message {message}"
                )
            }
            E::UnsupportedAttribute(a) => write!(f, "unsupported attribute {a}"),
            E::DuplicateOrExtendedId { message, id } => {
                write!(f, "{message}: duplicate or extended id {id}")
            }
            E::BadDlc { message } => write!(f, "{message}: classic CAN needs DLC 1..8"),
            E::NoCycleTime { message } => write!(f, "{message}: no GenMsgCycleTime"),
            E::E2eWithoutData { message } => write!(f, "{message}: E2E message without data"),
            E::DoesNotFit { signal } => write!(f, "{signal}: does not fit the frame"),
            E::TooWideForF32 { signal } => write!(
                f,
                "{signal}: a scaled signal wider than 24 bits is not exact in f32"
            ),
            E::Overlap { signal } => write!(f, "{signal}: overlaps another signal"),
            E::RangeExceedsField { signal, min, max } => {
                write!(f, "{signal}: range [{min}, {max}] exceeds the field")
            }
            E::BadInvalidValue { signal, value } => write!(
                f,
                "{signal}: invalid value {value} is in range or outside the field"
            ),
            E::NoInvalidValue { signal } => write!(f, "{signal}: no GenSigInvalidValue"),
            E::BadValueTable { signal, reason } => write!(f, "{signal}: value table {reason}"),
        }
    }
}

impl std::error::Error for CodegenError {}

type Result<T> = core::result::Result<T, CodegenError>;

/// Parses and checks `dbc` (the text of a DBC file) and returns the Rust code of its
/// message types, to be `include!`d by the codec next to its `signal` module.
pub fn generate(dbc: &str) -> Result<String> {
    let db = parse(dbc)?;
    validate(&db)?;
    Ok(generate_code(&db))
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
fn statements(text: &str) -> Result<Vec<String>> {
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
        return Err(CodegenError::UnterminatedString);
    }
    Ok(out)
}

fn num<T: std::str::FromStr>(s: &str, what: &'static str) -> Result<T> {
    s.parse().map_err(|_| CodegenError::BadNumber {
        what,
        text: s.to_string(),
    })
}

/// Token `i` of statement `t`, or a [`CodegenError::Malformed`] for `statement`.
fn arg<'a>(t: &'a [String], i: usize, statement: &'static str) -> Result<&'a str> {
    t.get(i)
        .map(String::as_str)
        .ok_or_else(|| CodegenError::Malformed {
            statement,
            text: t.join(" "),
        })
}

fn parse(text: &str) -> Result<Db> {
    let mut db = Db::default();
    let mut in_ns = false;
    for st in statements(text)? {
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
        match t.first().map(String::as_str).unwrap_or_default() {
            "" => {} // only separators
            "VERSION" | "BS_" | "BU_" | "BA_DEF_" | "BA_DEF_DEF_" => {}
            "NS_" => in_ns = true,
            "BO_" => db.messages.push(parse_message(&t)?),
            "SG_" => {
                let msg = db
                    .messages
                    .last_mut()
                    .ok_or(CodegenError::SignalBeforeMessage)?;
                msg.signals.push(parse_signal(trimmed)?);
            }
            "CM_" => parse_comment(&mut db, &t)?,
            "BA_" => parse_attribute(&mut db, &t)?,
            "VAL_" => parse_choices(&mut db, &t)?,
            other => return Err(CodegenError::UnsupportedStatement(other.to_string())),
        }
    }
    Ok(db)
}

fn parse_message(t: &[String]) -> Result<Message> {
    if t.len() != 5 {
        return Err(CodegenError::Malformed {
            statement: "BO_",
            text: t.join(" "),
        });
    }
    Ok(Message {
        id: num(arg(t, 1, "BO_")?, "message id")?,
        name: arg(t, 2, "BO_")?.to_string(),
        dlc: num(arg(t, 3, "BO_")?, "DLC")?,
        sender: arg(t, 4, "BO_")?.to_string(),
        signals: Vec::new(),
        comment: String::new(),
        cycle_ms: None,
    })
}

/// `SG_ Name : start|len@1+ (factor,offset) [min|max] "unit" Receivers`
fn parse_signal(line: &str) -> Result<Signal> {
    let t = tokens(line);
    let malformed = || CodegenError::Malformed {
        statement: "SG_",
        text: line.to_string(),
    };
    if t.len() < 6 {
        return Err(malformed());
    }
    let (name, layout) = (arg(&t, 1, "SG_")?, arg(&t, 2, "SG_")?);
    if !layout.contains('|') {
        return Err(CodegenError::Multiplexed {
            signal: name.to_string(),
        });
    }
    let (pos, order) = layout.split_once('@').ok_or_else(malformed)?;
    let (start, len) = pos.split_once('|').ok_or_else(malformed)?;
    let signed = match order {
        "1+" => false,
        "1-" => true,
        _ if order.starts_with('0') => {
            return Err(CodegenError::MotorolaByteOrder {
                signal: name.to_string(),
            })
        }
        _ => return Err(malformed()),
    };
    let scale = arg(&t, 3, "SG_")?.trim_matches(|c| c == '(' || c == ')');
    let (factor, offset) = scale.split_once(',').ok_or_else(malformed)?;
    let range = arg(&t, 4, "SG_")?.trim_matches(|c| c == '[' || c == ']');
    let (min, max) = range.split_once('|').ok_or_else(malformed)?;
    Ok(Signal {
        name: name.to_string(),
        start: num(start, "start bit")?,
        len: num(len, "length")?,
        signed,
        factor: num(factor, "factor")?,
        offset: num(offset, "offset")?,
        min: num(min, "minimum")?,
        max: num(max, "maximum")?,
        unit: arg(&t, 5, "SG_")?.to_string(),
        comment: String::new(),
        invalid: None,
        choices: Vec::new(),
    })
}

fn message_mut<'a>(db: &'a mut Db, id: &str) -> Result<&'a mut Message> {
    let id: u32 = num(id, "message id")?;
    db.messages
        .iter_mut()
        .find(|m| m.id == id)
        .ok_or(CodegenError::UnknownMessage(id))
}

fn signal_mut<'a>(db: &'a mut Db, id: &str, name: &str) -> Result<&'a mut Signal> {
    let msg = message_mut(db, id)?;
    let message = msg.id;
    msg.signals
        .iter_mut()
        .find(|s| s.name == name)
        .ok_or_else(|| CodegenError::UnknownSignal {
            message,
            signal: name.to_string(),
        })
}

fn parse_comment(db: &mut Db, t: &[String]) -> Result<()> {
    const CM: &str = "CM_";
    match t.get(1).map(String::as_str) {
        Some("BO_") => message_mut(db, arg(t, 2, CM)?)?.comment = arg(t, 3, CM)?.to_string(),
        Some("SG_") => {
            signal_mut(db, arg(t, 2, CM)?, arg(t, 3, CM)?)?.comment = arg(t, 4, CM)?.to_string()
        }
        _ => {} // the database comment
    }
    Ok(())
}

fn parse_attribute(db: &mut Db, t: &[String]) -> Result<()> {
    const BA: &str = "BA_";
    match (arg(t, 1, BA)?, t.get(2).map(String::as_str)) {
        ("Baudrate", _) => db.baudrate = Some(num(arg(t, 2, BA)?, "Baudrate")?),
        ("BusType", _) => {}
        ("GenMsgCycleTime", Some("BO_")) => {
            message_mut(db, arg(t, 3, BA)?)?.cycle_ms = Some(num(arg(t, 4, BA)?, "cycle time")?)
        }
        ("GenSigInvalidValue", Some("SG_")) => {
            signal_mut(db, arg(t, 3, BA)?, arg(t, 4, BA)?)?.invalid =
                Some(num(arg(t, 5, BA)?, "invalid value")?)
        }
        (name, _) => return Err(CodegenError::UnsupportedAttribute(name.to_string())),
    }
    Ok(())
}

fn parse_choices(db: &mut Db, t: &[String]) -> Result<()> {
    let sig = signal_mut(db, arg(t, 1, "VAL_")?, arg(t, 2, "VAL_")?)?;
    for pair in t.get(3..).unwrap_or_default().chunks(2) {
        let [value, name] = pair else {
            return Err(CodegenError::Malformed {
                statement: "VAL_",
                text: t.join(" "),
            });
        };
        sig.choices.push((num(value, "value")?, name.clone()));
    }
    Ok(())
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

    /// A table of special values (`VAL_` naming raw values outside the valid range only, such
    /// as the CAM's `outOfRange` and `unavailable`): it becomes an enum of those codes, not of
    /// the signal's values.
    fn has_special_table(&self) -> bool {
        let (lo, hi) = self.raw_range();
        !self.choices.is_empty() && self.choices.iter().all(|(v, _)| !(lo..=hi).contains(v))
    }

    /// A value table that names every code of the field (which leaves no code for an invalid
    /// value, so the signal needs none): an unscaled, unsigned signal of at most 8 bits whose
    /// range is the whole field.
    fn has_total_table(&self) -> bool {
        let (lo, hi) = self.raw_range();
        let (flo, fhi) = self.field_bounds();
        self.is_integer()
            && !self.signed
            && self.len <= 8
            && (lo, hi) == (flo, fhi)
            && (flo..=fhi).all(|raw| self.choices.iter().any(|(v, _)| *v == raw))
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

fn validate(db: &Db) -> Result<()> {
    let mut ids = BTreeMap::new();
    for m in &db.messages {
        if ids.insert(m.id, &m.name).is_some() || m.id > 0x7FF {
            return Err(CodegenError::DuplicateOrExtendedId {
                message: m.name.clone(),
                id: m.id,
            });
        }
        if m.dlc == 0 || m.dlc > 8 {
            return Err(CodegenError::BadDlc {
                message: m.name.clone(),
            });
        }
        if m.cycle_ms.is_none() {
            return Err(CodegenError::NoCycleTime {
                message: m.name.clone(),
            });
        }
        let mut used = 0u64;
        for s in &m.signals {
            validate_signal(m, s, &mut used)?;
        }
        // Crc and AliveCounter are two signals: a protected message needs a third.
        if e2e(m) && m.signals.len() <= 2 {
            return Err(CodegenError::E2eWithoutData {
                message: m.name.clone(),
            });
        }
    }
    validate_enum_names(db)
}

/// Every value-table enum name stands for one table and is no message's name.
fn validate_enum_names(db: &Db) -> Result<()> {
    let mut tables: BTreeMap<String, &Signal> = BTreeMap::new();
    for m in &db.messages {
        for s in &m.signals {
            let Some(name) = enum_name(db, m, s) else {
                continue;
            };
            let taken = name == "Message" || db.messages.iter().any(|o| o.name == name);
            let other = tables.insert(name.clone(), s);
            if taken || other.is_some_and(|o| !same_table(o, s)) {
                return Err(CodegenError::BadValueTable {
                    signal: format!("{}.{}", m.name, s.name),
                    reason: format!("gives the enum name {name}, which is already taken"),
                });
            }
        }
    }
    Ok(())
}

fn same_table(a: &Signal, b: &Signal) -> bool {
    a.choices == b.choices && a.invalid == b.invalid
}

/// The enum of a signal's value table: the signal's name, shared by every signal of that
/// name with the same table (`SensorObjA.Class` and `V2xObjA.Class` give one `Class`), or
/// `MessageSignal` when another signal of that name has a different table or a message has
/// that name.
fn enum_name(db: &Db, m: &Message, s: &Signal) -> Option<String> {
    if s.choices.is_empty() {
        return None;
    }
    let signals = || db.messages.iter().flat_map(|o| &o.signals);
    let clash = signals().any(|o| o.name == s.name && !o.choices.is_empty() && !same_table(o, s))
        || s.name == "Message"
        || db.messages.iter().any(|o| o.name == s.name);
    Some(if clash {
        format!("{}{}", m.name, s.name)
    } else {
        s.name.clone()
    })
}

fn validate_signal(m: &Message, s: &Signal, used: &mut u64) -> Result<()> {
    let signal = format!("{}.{}", m.name, s.name);
    if s.len == 0 || s.len > 32 || s.start + s.len > 8 * u32::from(m.dlc) {
        return Err(CodegenError::DoesNotFit { signal });
    }
    if s.len > 24 && !s.is_integer() {
        return Err(CodegenError::TooWideForF32 { signal });
    }
    let mask = ((1u64 << s.len) - 1) << s.start;
    if *used & mask != 0 {
        return Err(CodegenError::Overlap { signal });
    }
    *used |= mask;
    let (flo, fhi) = s.field_bounds();
    let (lo, hi) = s.raw_range();
    if lo < flo || hi > fhi || lo > hi {
        return Err(CodegenError::RangeExceedsField {
            signal,
            min: s.min.to_string(),
            max: s.max.to_string(),
        });
    }
    let exempt = matches!(s.name.as_str(), "Crc" | "AliveCounter" | "ObjIndex");
    match s.invalid {
        Some(value) if value < flo || value > fhi || (lo..=hi).contains(&value) => {
            return Err(CodegenError::BadInvalidValue { signal, value })
        }
        None if !exempt && !s.has_total_table() => {
            return Err(CodegenError::NoInvalidValue { signal })
        }
        _ => {}
    }
    validate_value_table(s).map_err(|reason| CodegenError::BadValueTable { signal, reason })
}

/// The rules a value table must follow to become an enum whose variants are exactly the
/// signal's valid raw values (the invalid value is the getter's `None`, not a variant), or,
/// naming only raw values outside the valid range, an enum of those special values (any
/// signal; they must fit the field).
fn validate_value_table(s: &Signal) -> core::result::Result<(), String> {
    if s.choices.is_empty() {
        return Ok(());
    }
    validate_table_names(s)?;
    if s.has_special_table() {
        let (flo, fhi) = s.field_bounds();
        return match s.choices.iter().find(|(v, _)| !(flo..=fhi).contains(v)) {
            Some((v, _)) => Err(format!("names raw value {v}, outside the field")),
            None => Ok(()),
        };
    }
    if !s.is_integer() || s.signed || s.len > 8 {
        return Err("needs an unscaled, unsigned signal of at most 8 bits".into());
    }
    if s.has_total_table() {
        return Ok(());
    }
    let Some(invalid) = s.invalid else {
        return Err("needs a signal with GenSigInvalidValue".into());
    };
    let (lo, hi) = s.raw_range();
    for (value, _) in &s.choices {
        if !(lo..=hi).contains(value) && *value != invalid {
            return Err(format!(
                "names raw value {value}, neither valid nor invalid"
            ));
        }
    }
    match (lo..=hi).find(|raw| !s.choices.iter().any(|(v, _)| v == raw)) {
        Some(raw) => Err(format!("does not name raw value {raw}")),
        None => Ok(()),
    }
}

/// Every name of a table is a Rust type identifier, and no raw value or name comes twice.
fn validate_table_names(s: &Signal) -> core::result::Result<(), String> {
    for (i, (value, name)) in s.choices.iter().enumerate() {
        if !is_type_ident(name) {
            return Err(format!(
                "name {name:?} is not an UpperCamelCase Rust identifier"
            ));
        }
        let earlier = s.choices.get(..i).unwrap_or_default();
        if earlier.iter().any(|(v, n)| v == value || n == name) {
            return Err(format!("names raw value {value} or {name:?} twice"));
        }
    }
    Ok(())
}

/// An ASCII identifier starting with an upper-case letter, other than `Self`.
fn is_type_ident(name: &str) -> bool {
    name.starts_with(|c: char| c.is_ascii_uppercase())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && name != "Self"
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

fn generate_code(db: &Db) -> String {
    let mut o = String::new();
    o.push_str("// Generated by brake-dbc-codegen from brake_controller.dbc. Do not edit: change the\n// DBC and bless (see the codec's README).\n\n");
    let baud = db.baudrate.unwrap_or(500_000);
    let _ = writeln!(o, "/// Bus bit rate (bit/s), from the DBC's `Baudrate`.");
    let _ = writeln!(o, "pub const BAUDRATE: u32 = {baud};\n");
    gen_value_enums(&mut o, db);
    for m in &db.messages {
        gen_message(&mut o, db, m);
    }
    gen_enum(&mut o, db);
    o
}

/// `PosX` → `SIG_POS_X`: the private constant holding a signal's description.
fn sig_const(s: &Signal) -> String {
    format!("SIG_{}", snake(&s.name).to_ascii_uppercase())
}

fn gen_meta(o: &mut String, m: &Message) {
    for s in &m.signals {
        let (lo, hi) = s.raw_range();
        let choices: Vec<String> = s
            .choices
            .iter()
            .map(|(v, n)| format!("({v}, {n:?})"))
            .collect();
        let _ = writeln!(
            o,
            "    const {}: SignalMeta = SignalMeta {{ name: {:?}, start: {}, len: {}, signed: {}, factor: {}, offset: {}, scale: {}, min: {}, max: {}, raw_min: {lo}, raw_max: {hi}, invalid: {:?}, unit: {:?}, choices: &[{}] }};",
            sig_const(s),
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
        let _ = writeln!(o, "            Self::{},", sig_const(s));
    }
    o.push_str("        ],\n    };\n");
}

/// One enum per value table, in DBC order of first use.
fn gen_value_enums(o: &mut String, db: &Db) {
    let mut done: Vec<String> = Vec::new();
    for m in &db.messages {
        for s in &m.signals {
            let Some(name) = enum_name(db, m, s) else {
                continue;
            };
            if done.contains(&name) {
                continue;
            }
            let users: Vec<String> = db
                .messages
                .iter()
                .flat_map(|o| o.signals.iter().map(move |t| (o, t)))
                .filter(|(o, t)| enum_name(db, o, t).as_ref() == Some(&name))
                .map(|(o, t)| format!("`{}.{}`", o.name, t.name))
                .collect();
            if s.has_special_table() {
                gen_special_enum(o, &name, s, &users);
            } else {
                gen_value_enum(o, &name, s, &users);
            }
            done.push(name);
        }
    }
}

fn gen_value_enum(o: &mut String, name: &str, s: &Signal, users: &[String]) {
    let variants: Vec<&(i64, String)> = s
        .choices
        .iter()
        .filter(|(v, _)| Some(*v) != s.invalid)
        .collect();
    let mut variants = variants;
    variants.sort_by_key(|(v, _)| *v);
    let doc = if s.comment.is_empty() {
        format!("The values of `{}`.", s.name)
    } else {
        s.comment.clone()
    };
    let table: Vec<String> = variants.iter().map(|(v, n)| format!("{v} `{n}`")).collect();
    let (invalid_doc, from_raw_doc) = match s.invalid {
        Some(invalid) => {
            let invalid_name = s
                .choices
                .iter()
                .find(|(v, _)| *v == invalid)
                .map(|(_, n)| format!(" (`{n}`)"))
                .unwrap_or_default();
            (
                format!(
                    "Raw {invalid}{invalid_name} is the signal's invalid value (`GenSigInvalidValue`), not a variant:\n/// the getter's `None`, written by `set_{}_invalid`.",
                    snake(&s.name)
                ),
                format!("(the invalid value {invalid} included)"),
            )
        }
        None => (
            "The table names every code of the field, so the signal has no invalid value:\n/// the getter returns a variant.".to_string(),
            "(every code of the field is one)".to_string(),
        ),
    };
    let _ = writeln!(
        o,
        "/// {doc}\n///\n/// The value table (`VAL_`) of {}: raw {}.\n/// {invalid_doc}",
        users.join(", "),
        table.join(", "),
    );
    let _ = writeln!(
        o,
        "#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]\n#[repr(u8)]\npub enum {name} {{"
    );
    for (v, n) in &variants {
        let _ = writeln!(o, "    /// `{n}`, raw {v}.\n    {n} = {v},");
    }
    o.push_str("}\n\n");
    let _ = writeln!(o, "impl {name} {{");
    let all: Vec<String> = variants
        .iter()
        .map(|(_, n)| format!("{name}::{n}"))
        .collect();
    let _ = writeln!(
        o,
        "    /// Every variant, by raw value.\n    pub const ALL: [{name}; {}] = [{}];\n",
        all.len(),
        all.join(", ")
    );
    o.push_str(
        "    /// The raw value.\n    pub const fn raw(self) -> u8 {\n        self as u8\n    }\n\n",
    );
    let _ = writeln!(
        o,
        "    /// The variant of `raw`; `None` for a value the table does not name as valid\n    /// {from_raw_doc}.\n    pub const fn from_raw(raw: u8) -> Option<Self> {{\n        match raw {{"
    );
    for (v, n) in &variants {
        let _ = writeln!(o, "            {v} => Some({name}::{n}),");
    }
    o.push_str("            _ => None,\n        }\n    }\n\n");
    o.push_str("    /// The value's name in the DBC.\n    pub const fn name(self) -> &'static str {\n        match self {\n");
    for (_, n) in &variants {
        let _ = writeln!(o, "            {name}::{n} => {n:?},");
    }
    o.push_str("        }\n    }\n}\n\n");
    let _ = writeln!(
        o,
        "impl From<{name}> for u8 {{\n    fn from(v: {name}) -> u8 {{\n        v.raw()\n    }}\n}}\n"
    );
    let _ = writeln!(
        o,
        "/// Fails with [`RangeError::OutOfRange`] for a raw value that is no variant.\nimpl TryFrom<u8> for {name} {{\n    type Error = RangeError;\n\n    fn try_from(raw: u8) -> Result<Self, RangeError> {{\n        Self::from_raw(raw).ok_or(RangeError::OutOfRange {{ signal: {:?} }})\n    }}\n}}\n",
        s.name
    );
}

/// The enum of a table of special values: its variants are the named raw values outside the
/// signal's range (`OutOfRange`, `Unavailable`, …), which the value getter returns as `None`.
fn gen_special_enum(o: &mut String, name: &str, s: &Signal, users: &[String]) {
    let mut variants: Vec<&(i64, String)> = s.choices.iter().collect();
    variants.sort_by_key(|(v, _)| *v);
    let table: Vec<String> = variants
        .iter()
        .map(|(v, n)| {
            let inv = if Some(*v) == s.invalid {
                " (the invalid value, `GenSigInvalidValue`)"
            } else {
                ""
            };
            format!("{v} `{n}`{inv}")
        })
        .collect();
    let sn = snake(&s.name);
    let _ = writeln!(
        o,
        "/// Special values of `{}`, outside its range [{}, {}].\n///\n/// The value table (`VAL_`) of {}: raw {}.\n/// The value getter (`{sn}()`) returns `None` for them; `{sn}_special()` returns the\n/// variant and `set_{sn}_special` writes it.",
        s.name,
        s.min,
        s.max,
        users.join(", "),
        table.join(", "),
    );
    let _ = writeln!(
        o,
        "#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]\npub enum {name} {{"
    );
    for (v, n) in &variants {
        let _ = writeln!(o, "    /// `{n}`, raw {v}.\n    {n},");
    }
    o.push_str("}\n\n");
    let _ = writeln!(o, "impl {name} {{");
    let all: Vec<String> = variants
        .iter()
        .map(|(_, n)| format!("{name}::{n}"))
        .collect();
    let _ = writeln!(
        o,
        "    /// Every variant, by raw value.\n    pub const ALL: [{name}; {}] = [{}];\n",
        all.len(),
        all.join(", ")
    );
    o.push_str(
        "    /// The raw value.\n    pub const fn raw(self) -> i64 {\n        match self {\n",
    );
    for (v, n) in &variants {
        let _ = writeln!(o, "            {name}::{n} => {v},");
    }
    o.push_str("        }\n    }\n\n");
    o.push_str("    /// The variant of `raw`; `None` for a raw value the table does not name.\n    pub const fn from_raw(raw: i64) -> Option<Self> {\n        match raw {\n");
    for (v, n) in &variants {
        let _ = writeln!(o, "            {v} => Some({name}::{n}),");
    }
    o.push_str("            _ => None,\n        }\n    }\n\n");
    o.push_str("    /// The value's name in the DBC.\n    pub const fn name(self) -> &'static str {\n        match self {\n");
    for (_, n) in &variants {
        let _ = writeln!(o, "            {name}::{n} => {n:?},");
    }
    o.push_str("        }\n    }\n}\n\n");
}

fn gen_message(o: &mut String, db: &Db, m: &Message) {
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
    gen_from_bytes(o, m);
    o.push_str("    /// The payload (all 8 bytes; only `DLC` go on the bus).\n    pub fn data(&self) -> &[u8; 8] {\n        &self.data\n    }\n\n");
    o.push_str("    /// The frame that carries this message.\n    pub fn to_frame(&self) -> CanFrame {\n        CanFrame::from_parts(Self::ID, &self.data, Self::DLC)\n    }\n\n");
    if e2e(m) {
        o.push_str("    /// Sets `AliveCounter` (mod 16) and then `Crc` over the data id and payload.\n    pub fn seal(&mut self, counter: u8) -> &mut Self {\n        crate::e2e::seal(Self::ID, &mut self.data, counter);\n        self\n    }\n\n");
        o.push_str("    /// Whether `Crc` matches the data id and payload.\n    pub fn crc_ok(&self) -> bool {\n        crate::e2e::crc_ok(Self::ID, &self.data)\n    }\n\n");
    }
    for s in &m.signals {
        match enum_name(db, m, s) {
            Some(name) if s.has_special_table() => {
                gen_accessors(o, s);
                gen_special_accessors(o, s, &name);
            }
            Some(name) => gen_enum_accessors(o, s, &name),
            None => gen_accessors(o, s),
        }
    }
    o.push_str("}\n\n");
    let _ = writeln!(
        o,
        "impl Default for {} {{\n    fn default() -> Self {{\n        Self::new()\n    }}\n}}\n",
        m.name
    );
}

/// `from_bytes`: the checks of `MessageMeta::validate` (length, then every signal in DBC
/// order: in range, the invalid value or a value its table names), written out with the
/// signal's constants, so that no signal description has to be in an ECU's flash. A signal
/// whose range is its whole field needs no check.
fn gen_from_bytes(o: &mut String, m: &Message) {
    let _ = writeln!(
        o,
        "    /// Checks the length and that every signal is in range, at its invalid value or at a\n    /// special value its table names (as `META.validate`).\n    pub fn from_bytes(data: &[u8]) -> Result<Self, DecodeError> {{\n        if data.len() != Self::DLC {{\n            return Err(DecodeError::WrongLength);\n        }}\n        let data = crate::frame::pad8(data);"
    );
    for s in &m.signals {
        let (lo, hi) = s.raw_range();
        if (lo, hi) == s.field_bounds() {
            continue;
        }
        let mut accepted = vec![format!("({lo}..={hi}).contains(&raw)")];
        let mut extra: Vec<i64> = s.invalid.into_iter().collect();
        for (v, _) in &s.choices {
            if !(lo..=hi).contains(v) && !extra.contains(v) {
                extra.push(*v);
            }
        }
        accepted.extend(extra.iter().map(|v| format!("raw == {v}")));
        let _ = writeln!(
            o,
            "        let raw = Self::{}.read_raw(&data);\n        if !({}) {{\n            return Err(DecodeError::Range {{ signal: {:?} }});\n        }}",
            sig_const(s),
            accepted.join(" || "),
            s.name
        );
    }
    let _ = writeln!(o, "        Ok({} {{ data }})\n    }}\n", m.name);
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

fn gen_accessors(o: &mut String, s: &Signal) {
    let name = snake(&s.name);
    let doc = signal_doc(s);
    let (ty, from_raw, to_raw) = if s.is_integer() {
        let t = s.int_type();
        (t, format!("raw as {t}"), "v as i64".to_string())
    } else {
        ("f32", "sig.to_phys(raw)".to_string(), String::new())
    };
    let sig = format!("Self::{}", sig_const(s));
    let ret = if s.invalid.is_some() {
        format!("Option<{ty}>")
    } else {
        ty.to_string()
    };
    let body = if s.has_special_table() {
        format!("let sig = &{sig};\n        let raw = sig.read_raw(&self.data);\n        if sig.in_range(raw) {{ Some({from_raw}) }} else {{ None }}")
    } else if s.invalid.is_some() {
        format!("let sig = &{sig};\n        let raw = sig.read_raw(&self.data);\n        if sig.is_invalid(raw) {{ None }} else {{ Some({from_raw}) }}")
    } else {
        format!(
            "let sig = &{sig};\n        let raw = sig.read_raw(&self.data);\n        {from_raw}"
        )
    };
    let none = if s.has_special_table() {
        "; `None` when invalid or at a special value"
    } else if s.invalid.is_some() {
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

/// The special-value accessors of a signal with a table of special values.
fn gen_special_accessors(o: &mut String, s: &Signal, ty: &str) {
    let name = snake(&s.name);
    let sig = format!("Self::{}", sig_const(s));
    let _ = writeln!(
        o,
        "    /// The special value `{}` holds, as [`{ty}`]; `None` when it holds a value in range.\n    pub fn {name}_special(&self) -> Option<{ty}> {{\n        {ty}::from_raw({sig}.read_raw(&self.data))\n    }}\n",
        s.name
    );
    let _ = writeln!(
        o,
        "    /// Sets `{}` to a special value; every variant fits the field.\n    pub fn set_{name}_special(&mut self, v: {ty}) -> &mut Self {{\n        {sig}.put(&mut self.data, v.raw());\n        self\n    }}\n",
        s.name
    );
}

/// Accessors of a value-table signal: the getter and setter take its enum (see
/// [`validate_value_table`]: every variant is in range, every valid raw value a variant).
fn gen_enum_accessors(o: &mut String, s: &Signal, ty: &str) {
    let name = snake(&s.name);
    let doc = signal_doc(s);
    let sig = format!("Self::{}", sig_const(s));
    if s.invalid.is_none() {
        gen_total_enum_accessors(o, s, ty);
        return;
    }
    let _ = writeln!(
        o,
        "    /// {doc}; as [`{ty}`], `None` when invalid.\n    pub fn {name}(&self) -> Option<{ty}> {{\n        let raw = {sig}.read_raw(&self.data);\n        u8::try_from(raw).ok().and_then({ty}::from_raw)\n    }}\n"
    );
    let _ = writeln!(
        o,
        "    /// Raw value of `{}`.\n    pub fn {name}_raw(&self) -> i64 {{\n        {sig}.read_raw(&self.data)\n    }}\n",
        s.name
    );
    let _ = writeln!(
        o,
        "    /// Sets `{}`; every variant is in range.\n    pub fn set_{name}(&mut self, v: {ty}) -> &mut Self {{\n        {sig}.put(&mut self.data, i64::from(v.raw()));\n        self\n    }}\n",
        s.name
    );
    let _ = writeln!(
        o,
        "    /// Marks `{}` as not available.\n    pub fn set_{name}_invalid(&mut self) -> &mut Self {{\n        {sig}.write_invalid(&mut self.data);\n        self\n    }}\n",
        s.name
    );
}

/// Accessors of a signal whose table names every code of its field: no invalid value, the
/// getter returns a variant.
fn gen_total_enum_accessors(o: &mut String, s: &Signal, ty: &str) {
    let name = snake(&s.name);
    let doc = signal_doc(s);
    let sig = format!("Self::{}", sig_const(s));
    let first = s
        .choices
        .iter()
        .min_by_key(|(v, _)| *v)
        .map(|(_, n)| n.as_str())
        .unwrap_or_default();
    let _ = writeln!(
        o,
        "    /// {doc}; as [`{ty}`] (every code of the field is a variant).\n    pub fn {name}(&self) -> {ty} {{\n        let raw = {sig}.read_raw(&self.data);\n        // Every code of the field is a variant: the fallback is never taken.\n        u8::try_from(raw).ok().and_then({ty}::from_raw).unwrap_or({ty}::{first})\n    }}\n"
    );
    let _ = writeln!(
        o,
        "    /// Raw value of `{}`.\n    pub fn {name}_raw(&self) -> i64 {{\n        {sig}.read_raw(&self.data)\n    }}\n",
        s.name
    );
    let _ = writeln!(
        o,
        "    /// Sets `{}`; every variant is in range.\n    pub fn set_{name}(&mut self, v: {ty}) -> &mut Self {{\n        {sig}.put(&mut self.data, i64::from(v.raw()));\n        self\n    }}\n",
        s.name
    );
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
    o.push_str("    /// `(DLC, E2E protected)` of the message with `id`, `None` for an id the database does\n    /// not have: what a receiver checks before decoding, without reaching for the messages'\n    /// descriptions (`MESSAGES`), which then need not be in an ECU's flash.\n    pub const fn frame_format(id: u16) -> Option<(usize, bool)> {\n        match id {\n");
    for m in &db.messages {
        let _ = writeln!(
            o,
            "            {}::ID => Some(({}::DLC, {})),",
            m.name,
            m.name,
            e2e(m)
        );
    }
    o.push_str("            _ => None,\n        }\n    }\n\n");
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The smallest database the generator accepts: one E2E-protected message with one value
    /// signal. Each rejection test changes one thing in it.
    const OK: &str = r#"VERSION "1.0"
BU_: Node Peer
BO_ 256 Ping: 8 Node
 SG_ Crc : 0|8@1+ (1,0) [0|255] "" Peer
 SG_ AliveCounter : 8|4@1+ (1,0) [0|15] "" Peer
 SG_ Level : 12|10@1+ (0.1,0) [0|100] "%" Peer
CM_ BO_ 256 "A test message.";
BA_ "GenMsgCycleTime" BO_ 256 10;
BA_ "GenSigInvalidValue" SG_ 256 Level 1023;
"#;

    fn sig(name: &str) -> String {
        format!("Ping.{name}")
    }

    fn reject(dbc: &str) -> CodegenError {
        match generate(dbc) {
            Ok(_) => panic!("accepted:\n{dbc}"),
            Err(e) => e,
        }
    }

    fn with(from: &str, to: &str) -> String {
        assert!(OK.contains(from), "{from:?} not in the base database");
        OK.replacen(from, to, 1)
    }

    #[test]
    fn accepts_the_base_database() {
        let code = generate(OK).unwrap();
        assert!(code.contains("pub struct Ping"));
        assert!(code.contains("pub fn level(&self) -> Option<f32>"));
        assert!(code.contains("pub fn seal(&mut self, counter: u8)"));
        assert!(code.contains("/// A test message."));
    }

    #[test]
    fn accepts_the_project_database() {
        let code = generate(include_str!("../../brake_controller.dbc")).unwrap();
        assert!(code.contains("pub const BAUDRATE: u32 = 1000000;"));
        assert!(code.contains("pub struct ControllerStatus"));
    }

    #[test]
    fn rejects_motorola_byte_order() {
        for order in ["@0+", "@0-"] {
            assert_eq!(
                reject(&with("12|10@1+", &format!("12|10{order}"))),
                CodegenError::MotorolaByteOrder {
                    signal: "Level".into()
                }
            );
        }
    }

    #[test]
    fn rejects_an_unknown_byte_order_as_malformed() {
        assert!(matches!(
            reject(&with("12|10@1+", "12|10@2+")),
            CodegenError::Malformed {
                statement: "SG_",
                ..
            }
        ));
    }

    #[test]
    fn rejects_multiplexing() {
        // A multiplexor and a multiplexed signal.
        for mux in ["M", "m0"] {
            assert_eq!(
                reject(&with("SG_ Level :", &format!("SG_ Level {mux} :"))),
                CodegenError::Multiplexed {
                    signal: "Level".into()
                }
            );
        }
    }

    #[test]
    fn rejects_overlapping_signals() {
        assert_eq!(
            reject(&with("12|10@1+", "11|10@1+")),
            CodegenError::Overlap {
                signal: sig("Level")
            }
        );
    }

    #[test]
    fn rejects_signals_wider_than_32_bits_or_outside_the_frame() {
        for layout in ["12|33@1+", "12|0@1+", "60|10@1+"] {
            assert_eq!(
                reject(&with("12|10@1+", layout)),
                CodegenError::DoesNotFit {
                    signal: sig("Level")
                },
                "{layout}"
            );
        }
        // Beyond a shorter DLC.
        assert_eq!(
            reject(&with("Ping: 8", "Ping: 2")),
            CodegenError::DoesNotFit {
                signal: sig("Level")
            }
        );
    }

    #[test]
    fn rejects_scaled_signals_wider_than_24_bits() {
        let dbc = with("12|10@1+ (0.1,0) [0|100]", "12|25@1+ (0.1,0) [0|100]");
        assert_eq!(
            reject(&dbc),
            CodegenError::TooWideForF32 {
                signal: sig("Level")
            }
        );
        // An integer signal may be that wide.
        let dbc = with("12|10@1+ (0.1,0) [0|100]", "12|25@1+ (1,0) [0|100]");
        assert!(generate(&dbc).is_ok());
    }

    #[test]
    fn rejects_a_range_the_field_cannot_hold() {
        for range in ["[0|103]", "[-1|100]", "[100|0]"] {
            assert_eq!(
                reject(&with("[0|100]", range)),
                CodegenError::RangeExceedsField {
                    signal: sig("Level"),
                    min: range[1..range.len() - 1].split('|').next().unwrap().into(),
                    max: range[1..range.len() - 1].split('|').nth(1).unwrap().into(),
                },
                "{range}"
            );
        }
    }

    #[test]
    fn rejects_invalid_values_in_range_or_outside_the_field() {
        for value in [0, 1000, 1024, -1] {
            assert_eq!(
                reject(&with("Level 1023;", &format!("Level {value};"))),
                CodegenError::BadInvalidValue {
                    signal: sig("Level"),
                    value
                }
            );
        }
    }

    #[test]
    fn rejects_a_value_signal_without_invalid_value() {
        assert_eq!(
            reject(&with(
                "BA_ \"GenSigInvalidValue\" SG_ 256 Level 1023;\n",
                ""
            )),
            CodegenError::NoInvalidValue {
                signal: sig("Level")
            }
        );
    }

    #[test]
    fn rejects_extended_duplicate_ids_and_bad_dlc() {
        assert_eq!(
            reject(&with("BO_ 256", "BO_ 2048")),
            CodegenError::UnknownMessage(256),
            "the attributes then name a message that does not exist"
        );
        let extended = OK.replace(" 256", " 2048");
        assert_eq!(
            reject(&extended),
            CodegenError::DuplicateOrExtendedId {
                message: "Ping".into(),
                id: 2048
            }
        );
        let twice = format!("{OK}BO_ 256 Pong: 8 Node\n");
        assert_eq!(
            reject(&twice),
            CodegenError::DuplicateOrExtendedId {
                message: "Pong".into(),
                id: 256
            }
        );
        for dlc in ["0", "9"] {
            assert_eq!(
                reject(&with("Ping: 8", &format!("Ping: {dlc}"))),
                CodegenError::BadDlc {
                    message: "Ping".into()
                }
            );
        }
    }

    #[test]
    fn rejects_a_message_without_cycle_time() {
        assert_eq!(
            reject(&with("BA_ \"GenMsgCycleTime\" BO_ 256 10;\n", "")),
            CodegenError::NoCycleTime {
                message: "Ping".into()
            }
        );
    }

    #[test]
    fn rejects_an_e2e_message_without_data() {
        let dbc = with(" SG_ Level : 12|10@1+ (0.1,0) [0|100] \"%\" Peer\n", "")
            .replace("BA_ \"GenSigInvalidValue\" SG_ 256 Level 1023;\n", "");
        assert_eq!(
            reject(&dbc),
            CodegenError::E2eWithoutData {
                message: "Ping".into()
            }
        );
    }

    #[test]
    fn rejects_what_the_parser_does_not_know() {
        assert_eq!(
            reject(&format!("{OK}SIG_GROUP_ 256 G 1 : Level;\n")),
            CodegenError::UnsupportedStatement("SIG_GROUP_".into())
        );
        assert_eq!(
            reject(&format!("{OK}BA_ \"GenMsgSendType\" BO_ 256 0;\n")),
            CodegenError::UnsupportedAttribute("GenMsgSendType".into())
        );
        assert_eq!(
            reject(&format!("{OK}CM_ SG_ 256 Nope \"x\";\n")),
            CodegenError::UnknownSignal {
                message: 256,
                signal: "Nope".into()
            }
        );
        assert_eq!(
            reject(&format!("{OK}CM_ BO_ 257 \"x\";\n")),
            CodegenError::UnknownMessage(257)
        );
        assert_eq!(
            reject(&format!("{OK}CM_ \"never closed;\n")),
            CodegenError::UnterminatedString
        );
        assert_eq!(
            reject(&OK.replacen("BO_ 256 Ping: 8 Node\n", "", 1)),
            CodegenError::SignalBeforeMessage
        );
        assert_eq!(
            reject(&with("Ping: 8 Node", "Ping: 8")),
            CodegenError::Malformed {
                statement: "BO_",
                text: "BO_ 256 Ping 8".into()
            }
        );
        assert_eq!(
            reject(&with("(0.1,0)", "(zero,0)")),
            CodegenError::BadNumber {
                what: "factor",
                text: "zero".into()
            }
        );
        assert!(matches!(
            reject(&format!("{OK}VAL_ 256 Level 0 \"zero\" 1 ;\n")),
            CodegenError::Malformed {
                statement: "VAL_",
                ..
            }
        ));
        assert!(matches!(
            reject(&format!("{OK}BA_ \"GenMsgCycleTime\" BO_;\n")),
            CodegenError::Malformed {
                statement: "BA_",
                ..
            }
        ));
    }

    #[test]
    fn errors_display_what_is_wrong() {
        let cases = [
            (
                CodegenError::MotorolaByteOrder {
                    signal: "Level".into(),
                },
                "Level: only Intel byte order (@1) is supported",
            ),
            (
                CodegenError::Overlap {
                    signal: sig("Level"),
                },
                "Ping.Level: overlaps another signal",
            ),
            (
                CodegenError::RangeExceedsField {
                    signal: sig("Level"),
                    min: "0".into(),
                    max: "103".into(),
                },
                "Ping.Level: range [0, 103] exceeds the field",
            ),
            (
                CodegenError::BadNumber {
                    what: "factor",
                    text: "zero".into(),
                },
                "bad factor: \"zero\"",
            ),
            (CodegenError::UnterminatedString, "unterminated string"),
            (
                CodegenError::BadValueTable {
                    signal: sig("Mode"),
                    reason: "does not name raw value 2".into(),
                },
                "Ping.Mode: value table does not name raw value 2",
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text);
            let dynamic: &dyn std::error::Error = &e;
            assert!(dynamic.source().is_none());
        }
    }

    /// `OK` with an enum signal `Mode` (0 Off, 1 On, 2 Auto; 3 invalid).
    fn with_mode(table: &str) -> String {
        let dbc = with(
            "[0|100] \"%\" Peer\n",
            "[0|100] \"%\" Peer\n SG_ Mode : 22|2@1+ (1,0) [0|2] \"\" Peer\n",
        );
        format!("{dbc}BA_ \"GenSigInvalidValue\" SG_ 256 Mode 3;\nVAL_ 256 Mode {table} ;\n")
    }

    const MODES: &str = "0 \"Off\" 1 \"On\" 2 \"Auto\" 3 \"Invalid\"";

    fn table_error(dbc: &str) -> String {
        match reject(dbc) {
            CodegenError::BadValueTable { signal, reason } => format!("{signal}: {reason}"),
            e => panic!("not a value-table error: {e:?}"),
        }
    }

    #[test]
    fn value_tables_become_enums() {
        let code = generate(&with_mode(MODES)).unwrap();
        assert!(code.contains("#[repr(u8)]\npub enum Mode {"), "{code}");
        for variant in ["Off = 0,", "On = 1,", "Auto = 2,"] {
            assert!(code.contains(variant), "{variant}");
        }
        assert!(
            !code.contains("Invalid = 3"),
            "the invalid value is no variant"
        );
        assert!(code.contains("pub const ALL: [Mode; 3] = [Mode::Off, Mode::On, Mode::Auto];"));
        assert!(code.contains("impl TryFrom<u8> for Mode {"));
        assert!(code.contains("impl From<Mode> for u8 {"));
        assert!(code.contains("pub fn mode(&self) -> Option<Mode>"));
        assert!(code.contains("pub fn set_mode(&mut self, v: Mode) -> &mut Self"));
        assert!(code.contains("pub fn set_mode_invalid(&mut self)"));
        // The invalid value need not be named; the order of the table does not matter.
        let code = generate(&with_mode("2 \"Auto\" 0 \"Off\" 1 \"On\"")).unwrap();
        assert!(code.contains("[Mode::Off, Mode::On, Mode::Auto]"));
    }

    #[test]
    fn signals_of_one_name_share_an_enum_unless_their_tables_differ() {
        let pong = |table: &str| {
            format!(
                "{}BO_ 257 Pong: 8 Node\n SG_ Mode : 0|2@1+ (1,0) [0|2] \"\" Peer\n\
                 BA_ \"GenMsgCycleTime\" BO_ 257 10;\nBA_ \"GenSigInvalidValue\" SG_ 257 Mode 3;\n\
                 VAL_ 257 Mode {table} ;\n",
                with_mode(MODES)
            )
        };
        let code = generate(&pong(MODES)).unwrap();
        assert_eq!(code.matches("pub enum Mode {").count(), 1);
        assert_eq!(code.matches("-> Option<Mode>").count(), 2);
        assert!(code.contains("The value table (`VAL_`) of `Ping.Mode`, `Pong.Mode`"));
        let code = generate(&pong("0 \"Off\" 1 \"On\" 2 \"Eco\" 3 \"Invalid\"")).unwrap();
        assert!(!code.contains("pub enum Mode {"));
        assert!(code.contains("pub enum PingMode {") && code.contains("pub enum PongMode {"));
        assert!(code.contains("Eco = 2,"));
        // A message of the prefixed name: refused rather than a type defined twice.
        let clash = format!(
            "{}BO_ 258 PingMode: 8 Node\n SG_ X : 0|8@1+ (1,0) [0|200] \"\" Peer\n\
             BA_ \"GenMsgCycleTime\" BO_ 258 10;\nBA_ \"GenSigInvalidValue\" SG_ 258 X 255;\n",
            pong("0 \"Off\" 1 \"On\" 2 \"Eco\"")
        );
        assert_eq!(
            table_error(&clash),
            "Ping.Mode: gives the enum name PingMode, which is already taken"
        );
    }

    #[test]
    fn rejects_value_tables_that_are_no_enum() {
        let cases = [
            ("0 \"Off\" 1 \"On\"", "Ping.Mode: does not name raw value 2"),
            (
                "0 \"Off\" 1 \"On\" 2 \"On\"",
                "Ping.Mode: names raw value 2 or \"On\" twice",
            ),
            (
                "0 \"Off\" 1 \"On\" 1 \"Auto\" 2 \"Eco\"",
                "Ping.Mode: names raw value 1 or \"Auto\" twice",
            ),
            (
                "0 \"Off\" 1 \"on\" 2 \"Auto\"",
                "Ping.Mode: name \"on\" is not an UpperCamelCase Rust identifier",
            ),
            (
                "0 \"Off\" 1 \"Self\" 2 \"Auto\"",
                "Ping.Mode: name \"Self\" is not an UpperCamelCase Rust identifier",
            ),
            (
                "0 \"Off\" 1 \"Fan on\" 2 \"Auto\"",
                "Ping.Mode: name \"Fan on\" is not an UpperCamelCase Rust identifier",
            ),
        ];
        for (table, error) in cases {
            assert_eq!(table_error(&with_mode(table)), error, "{table}");
        }
        // A value outside the range and not the invalid value (the field holds 0..=3).
        let narrow = with_mode("2 \"Auto\" 0 \"Off\" 1 \"On\"").replace("[0|2]", "[0|1]");
        assert_eq!(
            table_error(&narrow),
            "Ping.Mode: names raw value 2, neither valid nor invalid"
        );
        // Scaled, signed, wider than 8 bits, or without an invalid value.
        let scaled = format!("{OK}VAL_ 256 Level 0 \"Zero\" ;\n");
        assert_eq!(
            table_error(&scaled),
            "Ping.Level: needs an unscaled, unsigned signal of at most 8 bits"
        );
        let signed = with_mode(MODES)
            .replace("22|2@1+", "22|2@1-")
            .replace("[0|2]", "[-1|0]");
        let signed = signed.replace("Mode 3;", "Mode -2;");
        assert_eq!(
            table_error(&signed),
            "Ping.Mode: needs an unscaled, unsigned signal of at most 8 bits"
        );
        let wide = with_mode(MODES).replace("22|2@1+", "22|9@1+");
        assert_eq!(
            table_error(&wide),
            "Ping.Mode: needs an unscaled, unsigned signal of at most 8 bits"
        );
        let exempt = with_mode(MODES)
            .replace("Mode", "ObjIndex")
            .replace("BA_ \"GenSigInvalidValue\" SG_ 256 ObjIndex 3;\n", "");
        assert_eq!(
            table_error(&exempt),
            "Ping.ObjIndex: needs a signal with GenSigInvalidValue"
        );
    }

    #[test]
    fn tables_of_special_values_become_enums_of_those_codes() {
        // The CAM's confidence coding: a scaled range, then `OutOfRange` and `Unavailable`.
        let dbc = format!(
            "{}VAL_ 256 Level 1022 \"OutOfRange\" 1023 \"Unavailable\" ;\n",
            with("[0|100]", "[0.1|100]")
        );
        let code = generate(&dbc).unwrap();
        assert!(code.contains("pub enum Level {"), "{code}");
        assert!(code.contains("Level::OutOfRange => 1022,"));
        assert!(code.contains("1023 => Some(Level::Unavailable),"));
        assert!(code.contains("pub fn level_special(&self) -> Option<Level>"));
        assert!(code.contains("pub fn set_level_special(&mut self, v: Level) -> &mut Self"));
        // The value getter reads the range only; the plain setter and the invalid stay.
        assert!(code.contains("if sig.in_range(raw) { Some(sig.to_phys(raw)) } else { None }"));
        assert!(code.contains("pub fn set_level(&mut self, v: f32)"));
        assert!(code.contains("pub fn set_level_invalid(&mut self)"));
        // A special value must fit the field; names follow the enum rules.
        let outside = format!("{OK}VAL_ 256 Level 1024 \"Huge\" ;\n");
        assert_eq!(
            table_error(&outside),
            "Ping.Level: names raw value 1024, outside the field"
        );
        let twice = format!("{OK}VAL_ 256 Level 1022 \"Na\" 1023 \"Na\" ;\n");
        assert_eq!(
            table_error(&twice),
            "Ping.Level: names raw value 1023 or \"Na\" twice"
        );
        // A table naming values in range and out of it is an enum table, with its rules.
        let mixed = format!("{OK}VAL_ 256 Level 0 \"Zero\" 1023 \"Unavailable\" ;\n");
        assert_eq!(
            table_error(&mixed),
            "Ping.Level: needs an unscaled, unsigned signal of at most 8 bits"
        );
    }

    #[test]
    fn a_table_of_every_code_needs_no_invalid_value() {
        let dbc = with(
            "[0|100] \"%\" Peer\n",
            "[0|100] \"%\" Peer\n SG_ Kind : 22|1@1+ (1,0) [0|1] \"\" Peer\n",
        );
        let code = generate(&format!("{dbc}VAL_ 256 Kind 0 \"Cam\" 1 \"Cpm\" ;\n")).unwrap();
        assert!(code.contains("pub enum Kind {"));
        assert!(code.contains("pub fn kind(&self) -> Kind {"), "{code}");
        assert!(code.contains("pub fn set_kind(&mut self, v: Kind) -> &mut Self"));
        assert!(!code.contains("set_kind_invalid"));
        // Without a table, or with one that leaves a code unnamed, it still needs one.
        assert_eq!(
            reject(&dbc),
            CodegenError::NoInvalidValue {
                signal: sig("Kind")
            }
        );
        let wide = dbc.replace("22|1@1+ (1,0) [0|1]", "22|2@1+ (1,0) [0|3]");
        assert_eq!(
            reject(&format!(
                "{wide}VAL_ 256 Kind 0 \"Cam\" 1 \"Cpm\" 2 \"Rsu\" ;\n"
            )),
            CodegenError::NoInvalidValue {
                signal: sig("Kind")
            }
        );
    }

    #[test]
    fn names_are_snake_cased() {
        assert_eq!(snake("PosX"), "pos_x");
        assert_eq!(snake("XStopPartial"), "x_stop_partial");
        assert_eq!(snake("V2xObjA"), "v2x_obj_a");
    }
}

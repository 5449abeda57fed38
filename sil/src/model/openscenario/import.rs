//! An OpenSCENARIO file read back into a case: the subset [`xosc`](super::xosc) writes, and
//! the common hand-written shape of it: two vehicles on straight crossing roads (the ego
//! north along x = 0, the opponent along y = 0), each placed by a `TeleportAction` to a
//! `WorldPosition` and started by an `AbsoluteTargetSpeed`, static obstructions (a building
//! `MiscObject`, or parked cars), and the yielding opponent's stop as a timed `SpeedAction`.
//! Everything else is refused with a message naming the element.
//!
//! Each quantity of the case is recovered from the geometry (speeds in km/h as m/s × 3.6, the
//! impact location, encounter and contact time from the start positions) and then taken
//! exactly from a declared parameter of its name ([`xosc::P_EGO_KPH`](super::xosc::P_EGO_KPH),
//! …) when that parameter agrees with the geometry to 1e-6: so a file the SIL wrote gives
//! back its case bit for bit, and a hand-written one the case its numbers imply. The scenario
//! is the configured one whose obstruction the static objects are; a building that matches
//! none gives a scenario of its own (number 0) at its corner.

use crate::model::config::{ObstructionKind, OpponentKind, SimConfig, UseCase, VehicleShape};
use crate::model::limits;
use crate::model::openscenario::expr::{self, Params};
use crate::model::openscenario::xosc::{
    parked_cars, OPPONENT, P_CLUTTER_PET, P_EGO_KPH, P_GAP_PET, P_IMPACT, P_ONCOMING_GAP,
    P_ONCOMING_MEET, P_OPP_KPH, P_YIELD_DECEL, P_YIELD_GAP,
};
use crate::model::others::ABSENT_OPPONENT_M;
use crate::model::scenarios::{self, Case, Encounter, Scenario, ScenarioGeometry, Variation};
use crate::model::{opponent_shape, EGO_LANE_HALF_WIDTH_M};
use roxmltree::Node;
use std::f64::consts::FRAC_PI_2;
use std::fmt;

/// Why a file cannot be read as a case.
#[derive(Clone, Debug, PartialEq)]
pub enum ImportError {
    /// Not well-formed XML.
    Xml(String),
    /// An element outside the subset.
    Unsupported {
        /// The element, as a path from the root.
        element: String,
        /// Why, or what the subset has instead.
        why: String,
    },
    /// An element or attribute the case needs is missing.
    Missing {
        /// Where it was looked for.
        element: String,
        /// What is missing.
        what: String,
    },
    /// A value that cannot be used.
    Value {
        /// The element (and attribute) holding it.
        element: String,
        /// Why.
        why: String,
    },
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImportError::Xml(e) => write!(f, "not an XML document: {e}"),
            ImportError::Unsupported { element, why } => {
                write!(f, "{element}: outside the subset the SIL reads: {why}")
            }
            ImportError::Missing { element, what } => write!(f, "{element}: no {what}"),
            ImportError::Value { element, why } => write!(f, "{element}: {why}"),
        }
    }
}

impl std::error::Error for ImportError {}

/// What a file gives: the case, and the contact time its start positions imply (the
/// configuration's `world.contact_time_s` for a file the SIL wrote with it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imported {
    /// The case.
    pub case: Case,
    /// Unbraked, the ego's front reaches the opponent's path this long after the start (s).
    pub contact_time_s: f64,
}

/// Tolerance of the geometry's agreement with a declared parameter, and of "on the axis".
const SNAP: f64 = 1e-6;
/// Heading tolerance (rad) of a hand-written file.
const HEADING_TOL: f64 = 1e-3;
/// Position tolerance (m) of a hand-written file (x = 0 for the ego, y = 0 for the opponent).
const AXIS_TOL: f64 = 1e-3;

type Result<T> = std::result::Result<T, ImportError>;

/// The element's path from the root, `OpenSCENARIO/Storyboard/Init`, with its `name` or
/// `entityRef` when it has one.
fn path(n: Node) -> String {
    let mut parts: Vec<String> = n
        .ancestors()
        .filter(|a| a.is_element())
        .map(|a| {
            let tag = a.tag_name().name();
            match a.attribute("name").or(a.attribute("entityRef")) {
                Some(v) => format!("{tag}[{v}]"),
                None => tag.to_string(),
            }
        })
        .collect();
    parts.reverse();
    parts.join("/")
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn tag<'a>(n: &Node<'a, '_>) -> &'a str {
    n.tag_name().name()
}

fn unsupported(n: Node, why: &str) -> ImportError {
    ImportError::Unsupported {
        element: path(n),
        why: why.to_string(),
    }
}

/// Refuses any child element not in `allowed`.
fn only(n: Node, allowed: &[&str], why: &str) -> Result<()> {
    match elements(n).find(|c| !allowed.contains(&tag(c))) {
        Some(c) => Err(unsupported(c, why)),
        None => Ok(()),
    }
}

fn child<'a, 'i>(n: Node<'a, 'i>, name: &str) -> Result<Node<'a, 'i>> {
    elements(n)
        .find(|c| tag(c) == name)
        .ok_or_else(|| ImportError::Missing {
            element: path(n),
            what: format!("<{name}>"),
        })
}

fn attr<'a>(n: Node<'a, '_>, name: &str) -> Result<&'a str> {
    n.attribute(name).ok_or_else(|| ImportError::Missing {
        element: path(n),
        what: format!("attribute `{name}`"),
    })
}

fn number(n: Node, name: &str, params: &Params) -> Result<f64> {
    let text = attr(n, name)?;
    let x = expr::value(text, params).map_err(|why| ImportError::Value {
        element: format!("{} @{name}", path(n)),
        why,
    })?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ImportError::Value {
            element: format!("{} @{name}", path(n)),
            why: format!("{x} is not finite"),
        })
    }
}

/// The declared parameters, each overridden by `overrides` (which must name declared ones).
fn parameters(root: Node, overrides: &[(String, f64)]) -> Result<Params> {
    let mut params = Params::new();
    if let Some(decls) = elements(root).find(|c| tag(c) == "ParameterDeclarations") {
        only(
            decls,
            &["ParameterDeclaration"],
            "only ParameterDeclaration",
        )?;
        for d in elements(decls) {
            let name = attr(d, "name")?.to_string();
            let ty = attr(d, "parameterType")?;
            if !["double", "integer", "unsignedInt", "unsignedShort"].contains(&ty) {
                return Err(unsupported(d, "only numeric parameters (double, integer)"));
            }
            let v = number(d, "value", &params)?;
            params.insert(name, v);
        }
    }
    for (name, v) in overrides {
        match params.get_mut(name) {
            Some(slot) => *slot = *v,
            None => {
                return Err(ImportError::Missing {
                    element: path(root),
                    what: format!("declaration of parameter `{name}` (the distribution sets it)"),
                })
            }
        }
    }
    Ok(params)
}

/// A vehicle or static object of the file.
#[derive(Clone, Debug)]
struct Entity<'a, 'i> {
    name: String,
    node: Node<'a, 'i>,
    /// `Some(kind)` for a vehicle, `None` for a static object.
    kind: Option<OpponentKind>,
    length: f64,
    width: f64,
    /// The bounding box's centre relative to the reference point (x forward, y left).
    offset: (f64, f64),
    /// Where it starts (its rectangle's centre) and its heading (rad).
    center: (f64, f64),
    heading: f64,
    speed: f64,
    has_speed: bool,
    /// Placed by the Init.
    placed: bool,
}

fn entity<'a, 'i>(obj: Node<'a, 'i>, params: &Params) -> Result<Entity<'a, 'i>> {
    let name = attr(obj, "name")?.to_string();
    only(
        obj,
        &["Vehicle", "MiscObject"],
        "an entity is a Vehicle or a MiscObject given inline (no catalogue references, \
         pedestrians or controllers)",
    )?;
    let body = elements(obj).next().ok_or_else(|| ImportError::Missing {
        element: path(obj),
        what: "Vehicle or MiscObject".into(),
    })?;
    let kind = match tag(&body) {
        "Vehicle" => match attr(body, "vehicleCategory")? {
            "car" => Some(OpponentKind::Car),
            "bicycle" => Some(OpponentKind::Bicycle),
            other => {
                return Err(unsupported(
                    body,
                    &format!("vehicleCategory `{other}`: the SIL has cars and bicycles"),
                ))
            }
        },
        _ => match attr(body, "miscObjectCategory")? {
            "building" | "obstacle" => None,
            other => {
                return Err(unsupported(
                    body,
                    &format!("miscObjectCategory `{other}`: a static obstruction is a building or an obstacle"),
                ))
            }
        },
    };
    let bb = child(body, "BoundingBox")?;
    let dims = child(bb, "Dimensions")?;
    let center = child(bb, "Center")?;
    Ok(Entity {
        name,
        node: obj,
        kind,
        length: number(dims, "length", params)?,
        width: number(dims, "width", params)?,
        offset: (number(center, "x", params)?, number(center, "y", params)?),
        center: (0.0, 0.0),
        heading: 0.0,
        speed: 0.0,
        has_speed: false,
        placed: false,
    })
}

/// Reads one `Private` of the Init into its entity: a teleport to a world position, and a
/// speed.
fn init_private(p: Node, e: &mut Entity, params: &Params) -> Result<()> {
    let mut placed = false;
    for action in elements(p) {
        if tag(&action) != "PrivateAction" {
            return Err(unsupported(action, "only PrivateAction"));
        }
        only(
            action,
            &["TeleportAction", "LongitudinalAction"],
            "the Init places (TeleportAction) and starts (LongitudinalAction/SpeedAction)",
        )?;
        let Some(a) = elements(action).next() else {
            continue;
        };
        if tag(&a) == "TeleportAction" {
            let pos = child(a, "Position")?;
            only(
                pos,
                &["WorldPosition"],
                "a start is a WorldPosition (the SIL's frame is the world frame)",
            )?;
            let wp = child(pos, "WorldPosition")?;
            let (x, y) = (number(wp, "x", params)?, number(wp, "y", params)?);
            let h = if wp.attribute("h").is_some() {
                number(wp, "h", params)?
            } else {
                0.0
            };
            let (c, s) = (h.cos(), h.sin());
            // The rectangle's centre: the reference point plus the box's offset, turned.
            e.center = (
                x + c * e.offset.0 - s * e.offset.1,
                y + s * e.offset.0 + c * e.offset.1,
            );
            e.heading = h;
            placed = true;
        } else {
            // At once: a step, or any shape over no time or distance.
            e.speed =
                absolute_speed(a, params, |shape, _, value| shape == "step" || value == 0.0)?.1;
            e.has_speed = true;
        }
    }
    if !placed {
        return Err(ImportError::Missing {
            element: path(p),
            what: "TeleportAction (every entity starts at a WorldPosition)".into(),
        });
    }
    e.placed = true;
    Ok(())
}

/// A `LongitudinalAction/SpeedAction` to an `AbsoluteTargetSpeed`: its dynamics' value and
/// the target speed, if `dynamics_ok(shape, dimension, value)`.
fn absolute_speed(
    long: Node,
    params: &Params,
    dynamics_ok: impl Fn(&str, &str, f64) -> bool,
) -> Result<(f64, f64)> {
    only(long, &["SpeedAction"], "only SpeedAction")?;
    let sa = child(long, "SpeedAction")?;
    let dyn_ = child(sa, "SpeedActionDynamics")?;
    let value = number(dyn_, "value", params)?;
    let (shape, dim) = (
        attr(dyn_, "dynamicsShape")?,
        attr(dyn_, "dynamicsDimension")?,
    );
    if !dynamics_ok(shape, dim, value) {
        return Err(unsupported(
            dyn_,
            &format!("dynamics {shape}/{dim} {value}: the Init sets speeds at once (step), a stop brakes linearly at a rate"),
        ));
    }
    let target = child(sa, "SpeedActionTarget")?;
    only(
        target,
        &["AbsoluteTargetSpeed"],
        "speeds are absolute (AbsoluteTargetSpeed)",
    )?;
    let v = number(child(target, "AbsoluteTargetSpeed")?, "value", params)?;
    if v < 0.0 {
        return Err(ImportError::Value {
            element: path(target),
            why: format!("speed {v} m/s is negative"),
        });
    }
    Ok((value, v))
}

/// The yielding opponent's stop: (its deceleration, when it starts braking).
#[derive(Clone, Copy, Debug)]
struct StopEvent {
    decel: f64,
    at_s: f64,
}

/// Reads the stories: nothing, or the opponent's stop. Triggers other than simulation time
/// are refused.
fn stories(board: Node, params: &Params) -> Result<Option<(String, StopEvent)>> {
    let mut stop = None;
    for story in elements(board).filter(|c| tag(c) == "Story") {
        only(
            story,
            &["Act", "ParameterDeclarations"],
            "a Story holds Acts",
        )?;
        for act in elements(story).filter(|c| tag(c) == "Act") {
            only(
                act,
                &["ManeuverGroup", "StartTrigger", "StopTrigger"],
                "an Act holds ManeuverGroups and its triggers",
            )?;
            for t in elements(act).filter(|c| tag(c) == "StartTrigger") {
                let at = time_trigger(t, params)?;
                if at != 0.0 {
                    return Err(unsupported(t, "an Act starts at time 0"));
                }
            }
            for group in elements(act).filter(|c| tag(c) == "ManeuverGroup") {
                only(
                    group,
                    &["Actors", "Maneuver"],
                    "a ManeuverGroup holds Actors and Maneuvers",
                )?;
                for m in elements(group).filter(|c| tag(c) == "Maneuver") {
                    for event in elements(m).filter(|c| tag(c) == "Event") {
                        let found = stop_event(event, group, params)?;
                        if stop.is_some() {
                            return Err(unsupported(event, "one stop event at most"));
                        }
                        stop = Some(found);
                    }
                }
            }
        }
    }
    Ok(stop)
}

/// A `StartTrigger` of one `SimulationTimeCondition` (≥ or >): its time.
fn time_trigger(t: Node, params: &Params) -> Result<f64> {
    let why = "triggers are one SimulationTimeCondition (greaterOrEqual or greaterThan)";
    let groups: Vec<Node> = elements(t).collect();
    let [group] = groups.as_slice() else {
        return Err(unsupported(t, why));
    };
    let conds: Vec<Node> = elements(*group).collect();
    let [cond] = conds.as_slice() else {
        return Err(unsupported(*group, why));
    };
    let by_value = child(*cond, "ByValueCondition")?;
    only(by_value, &["SimulationTimeCondition"], why)?;
    let st = child(by_value, "SimulationTimeCondition")?;
    if !["greaterOrEqual", "greaterThan"].contains(&attr(st, "rule")?) {
        return Err(unsupported(st, why));
    }
    let delay = if cond.attribute("delay").is_some() {
        number(*cond, "delay", params)?
    } else {
        0.0
    };
    Ok(number(st, "value", params)? + delay)
}

fn stop_event(event: Node, group: Node, params: &Params) -> Result<(String, StopEvent)> {
    only(
        event,
        &["Action", "StartTrigger"],
        "an Event holds one Action and its StartTrigger",
    )?;
    let actors = child(group, "Actors")?;
    let refs: Vec<&str> = elements(actors)
        .filter_map(|r| r.attribute("entityRef"))
        .collect();
    let [actor] = refs.as_slice() else {
        return Err(unsupported(
            actors,
            "the stop's ManeuverGroup has one actor",
        ));
    };
    let action = child(event, "Action")?;
    only(
        action,
        &["PrivateAction"],
        "the only story action is the opponent's stop (a PrivateAction)",
    )?;
    let private = child(action, "PrivateAction")?;
    only(
        private,
        &["LongitudinalAction"],
        "the only story action is a stop (LongitudinalAction/SpeedAction to 0)",
    )?;
    let (decel, v) = absolute_speed(child(private, "LongitudinalAction")?, params, |s, d, x| {
        s == "linear" && d == "rate" && x > 0.0
    })?;
    if v != 0.0 {
        return Err(unsupported(
            action,
            "the story's speed change is a stop (to 0 m/s)",
        ));
    }
    let at_s = time_trigger(child(event, "StartTrigger")?, params)?;
    Ok((actor.to_string(), StopEvent { decel, at_s }))
}

/// `x`, or the declared parameter `name` when it agrees with `x` to [`SNAP`].
fn snap(x: f64, params: &Params, name: &str) -> f64 {
    match params.get(name) {
        Some(&p) if (p - x).abs() <= SNAP * x.abs().max(1.0) => p,
        _ => x,
    }
}

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// The angle `h` normalised to (−π, π].
fn wrap(h: f64) -> f64 {
    let t = h.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

fn value_error(e: &Entity, why: String) -> ImportError {
    ImportError::Value {
        element: path(e.node),
        why,
    }
}

/// The vehicle's shape must be the configuration's (the SIL's vehicles are its shapes).
fn check_shape(e: &Entity, shape: &VehicleShape, what: &str) -> Result<()> {
    if near(e.length, shape.length_m, 0.01) && near(e.width, shape.width_m, 0.01) {
        Ok(())
    } else {
        Err(value_error(
            e,
            format!(
                "{} m × {} m, but the SIL's {what} is {} m × {} m (set [vehicles] in the configuration)",
                e.length, e.width, shape.length_m, shape.width_m
            ),
        ))
    }
}

/// The entities of the file, placed and started by the Init.
fn entities<'a, 'i>(root: Node<'a, 'i>, params: &Params) -> Result<Vec<Entity<'a, 'i>>> {
    let ents = child(root, "Entities")?;
    only(
        ents,
        &["ScenarioObject"],
        "entities are ScenarioObjects (no EntitySelection)",
    )?;
    let mut out = Vec::new();
    for obj in elements(ents) {
        out.push(entity(obj, params)?);
    }
    let board = child(root, "Storyboard")?;
    let init = child(board, "Init")?;
    only(init, &["Actions"], "only Actions")?;
    let actions = child(init, "Actions")?;
    only(
        actions,
        &["Private"],
        "the Init holds Private actions only (no GlobalAction, UserDefinedAction)",
    )?;
    for p in elements(actions) {
        let name = attr(p, "entityRef")?;
        let e = out
            .iter_mut()
            .find(|e| e.name == name)
            .ok_or_else(|| ImportError::Value {
                element: path(p),
                why: format!("entity `{name}` is not declared"),
            })?;
        init_private(p, e, params)?;
    }
    if let Some(e) = out.iter().find(|e| !e.placed) {
        return Err(ImportError::Missing {
            element: path(e.node),
            what: "Init TeleportAction for it".into(),
        });
    }
    Ok(out)
}

/// The roles: ego, opponent, oncoming car, parked cars, static objects.
struct Roles<'e, 'a, 'i> {
    ego: &'e Entity<'a, 'i>,
    opp: &'e Entity<'a, 'i>,
    oncoming: Option<&'e Entity<'a, 'i>>,
    parked: Vec<&'e Entity<'a, 'i>>,
    statics: Vec<&'e Entity<'a, 'i>>,
}

fn roles<'e, 'a, 'i>(ents: &'e [Entity<'a, 'i>], root: Node) -> Result<Roles<'e, 'a, 'i>> {
    let ego = ents
        .iter()
        .find(|e| e.name.eq_ignore_ascii_case("ego") && e.kind.is_some())
        .ok_or_else(|| ImportError::Missing {
            element: format!("{}/Entities", path(root)),
            what: "vehicle named `Ego`".into(),
        })?;
    let vehicles = || {
        ents.iter()
            .filter(|e| e.kind.is_some() && e.name != ego.name)
    };
    let along_x = |e: &&Entity| wrap(e.heading).cos().abs() > 1.0 - HEADING_TOL;
    let opp = vehicles()
        .find(|e| e.name == OPPONENT)
        .or_else(|| {
            let moving: Vec<&Entity> = vehicles()
                .filter(|e| e.speed > 0.0)
                .filter(along_x)
                .collect();
            match moving.as_slice() {
                [one] => Some(*one),
                _ => None,
            }
        })
        .ok_or_else(|| ImportError::Missing {
            element: format!("{}/Entities", path(root)),
            what:
                "opponent: a vehicle named `Opponent`, or the one vehicle driving along the x axis"
                    .into(),
        })?;
    let mut oncoming = None;
    let mut parked = Vec::new();
    for e in vehicles().filter(|e| e.name != opp.name) {
        if e.speed > 0.0 {
            if oncoming.is_some() {
                return Err(unsupported(
                    e.node,
                    "one moving vehicle besides the ego and the opponent at most (the oncoming car)",
                ));
            }
            oncoming = Some(e);
        } else {
            parked.push(e);
        }
    }
    let statics = ents.iter().filter(|e| e.kind.is_none()).collect();
    Ok(Roles {
        ego,
        opp,
        oncoming,
        parked,
        statics,
    })
}

/// A scenario that is none of the paper's (number 0): the crossing from `side`
/// (right-hand traffic, as the paper's use cases) with `obstruction` at `d_ego`, `d_opp`.
fn unlisted(
    side: f64,
    opponent: OpponentKind,
    obstruction: ObstructionKind,
    d_ego: f64,
    d_opp: f64,
) -> Scenario {
    Scenario {
        id: 0,
        use_case: if side > 0.0 {
            UseCase::ScpRd
        } else {
            UseCase::ScpLd
        },
        opponent,
        obstruction,
        d_ego,
        d_opp,
    }
}

/// The scenario whose obstruction the static objects and parked cars are.
fn scenario(r: &Roles, side: f64, kind: OpponentKind, cfg: &SimConfig) -> Result<Scenario> {
    let candidates = scenarios::scenarios(cfg)
        .into_iter()
        .filter(|sc| sc.side() == side && sc.opponent == kind);
    match (r.statics.as_slice(), r.parked.is_empty()) {
        ([b], true) => {
            let turned = wrap(b.heading).sin().abs() > 0.5;
            let (dx, dy) = if turned {
                (b.width, b.length)
            } else {
                (b.length, b.width)
            };
            let (xs, ys) = (
                [b.center.0 - 0.5 * dx, b.center.0 + 0.5 * dx],
                [b.center.1 - 0.5 * dy, b.center.1 + 0.5 * dy],
            );
            let nearest = |v: [f64; 2]| if v[0].abs() < v[1].abs() { v[0] } else { v[1] };
            let (d_ego, d_opp) = (nearest(xs).abs(), nearest(ys).abs());
            let found = candidates
                .filter(|sc| sc.obstruction == ObstructionKind::Building)
                .find(|sc| near(sc.d_ego, d_ego, SNAP) && near(sc.d_opp, d_opp, SNAP));
            Ok(found
                .unwrap_or_else(|| unlisted(side, kind, ObstructionKind::Building, d_ego, d_opp)))
        }
        ([], false) => {
            let mut have: Vec<(f64, f64)> = r.parked.iter().map(|e| e.center).collect();
            have.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            candidates
                .filter(|sc| sc.obstruction != ObstructionKind::Building)
                .find(|sc| {
                    let mut want: Vec<(f64, f64)> = parked_cars(sc, cfg)
                        .iter()
                        .map(|c| (c.center.x, c.center.y))
                        .collect();
                    want.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
                    want.len() == have.len()
                        && want
                            .iter()
                            .zip(&have)
                            .all(|(w, h)| near(w.0, h.0, SNAP) && near(w.1, h.1, SNAP))
                })
                .ok_or_else(|| {
                    unsupported(
                        r.parked[0].node,
                        &format!(
                            "the {} parked vehicles are the parked rows of no configured scenario",
                            r.parked.len()
                        ),
                    )
                })
        }
        // Nothing in the way: the open crossing of a test ground (as `sil ncap` runs it).
        ([], true) => Ok(unlisted(side, kind, ObstructionKind::None, 0.0, 0.0)),
        _ => Err(unsupported(
            r.statics.first().map_or(r.parked[0].node, |s| s.node),
            "one building, or parked vehicles: not both, not several buildings",
        )),
    }
}

/// The contact time the ego's start implies, on a whole slot.
fn contact_time(r: &Roles, opp_w: f64, cfg: &SimConfig) -> Result<f64> {
    let t = -(r.ego.center.1 + 0.5 * opp_w + 0.5 * r.ego.length) / r.ego.speed;
    if near(t, cfg.world.contact_time_s, SNAP) {
        return Ok(cfg.world.contact_time_s);
    }
    // A hand-written file's rounded numbers: within a tenth of a slot of a whole one.
    let slots = (t / cfg.world.slot_s).round();
    if t > 0.0 && near(slots * cfg.world.slot_s, t, 0.1 * cfg.world.slot_s) {
        return Ok(slots * cfg.world.slot_s);
    }
    Err(value_error(
        r.ego,
        format!(
            "its start implies contact with the opponent's path at {t} s, not a positive whole number of {} s slots",
            cfg.world.slot_s
        ),
    ))
}

fn kph(e: &Entity, params: &Params, name: &str, what: &'static str) -> Result<f64> {
    let v = snap(e.speed * 3.6, params, name);
    limits::speed_kph(what, v).map_err(|err| value_error(e, err.to_string()))
}

/// The case a scenario file describes, with `overrides` of its declared parameters (a
/// distribution's values).
pub fn import(text: &str, cfg: &SimConfig, overrides: &[(String, f64)]) -> Result<Imported> {
    let doc = roxmltree::Document::parse(text).map_err(|e| ImportError::Xml(e.to_string()))?;
    let root = doc.root_element();
    if tag(&root) != "OpenSCENARIO" {
        return Err(unsupported(root, "the root is OpenSCENARIO"));
    }
    only(
        root,
        &[
            "FileHeader",
            "ParameterDeclarations",
            "CatalogLocations",
            "RoadNetwork",
            "Entities",
            "Storyboard",
        ],
        "a scenario definition (a ParameterValueDistribution is read by `sil sweep --distribution`)",
    )?;
    let header = child(root, "FileHeader")?;
    if attr(header, "revMajor")? != "1" {
        return Err(unsupported(header, "OpenSCENARIO 1.x"));
    }
    let params = parameters(root, overrides)?;
    let board = child(root, "Storyboard")?;
    only(
        board,
        &["Init", "Story", "StopTrigger"],
        "a Storyboard holds Init, Stories and its StopTrigger",
    )?;
    let ents = entities(root, &params)?;
    let r = roles(&ents, root)?;
    let stop = stories(board, &params)?;
    case_of(&r, stop, &params, cfg, root)
}

fn case_of(
    r: &Roles,
    stop: Option<(String, StopEvent)>,
    params: &Params,
    cfg: &SimConfig,
    root: Node,
) -> Result<Imported> {
    let (ego, opp) = (r.ego, r.opp);
    check_shape(ego, &cfg.vehicles.car, "car")?;
    let kind = opp.kind.unwrap_or(OpponentKind::Car);
    let opp_shape = opponent_shape(cfg, kind);
    check_shape(
        opp,
        &opp_shape,
        if kind == OpponentKind::Car {
            "car"
        } else {
            "bicycle"
        },
    )?;
    if !near(wrap(ego.heading), FRAC_PI_2, HEADING_TOL) || !near(ego.center.0, 0.0, AXIS_TOL) {
        return Err(value_error(
            ego,
            "the ego drives north (h = π/2) along x = 0".into(),
        ));
    }
    if !near(opp.center.1, 0.0, AXIS_TOL) || wrap(opp.heading).cos().abs() < 1.0 - HEADING_TOL {
        return Err(value_error(
            opp,
            "the opponent drives along y = 0 (h = 0 or π)".into(),
        ));
    }
    if !ego.has_speed || ego.speed <= 0.0 {
        return Err(value_error(
            ego,
            "the ego needs a positive AbsoluteTargetSpeed".into(),
        ));
    }
    // Heading west: it comes from the east, the right.
    let side = if wrap(opp.heading).cos() < 0.0 {
        1.0
    } else {
        -1.0
    };
    let sc = scenario(r, side, kind, cfg)?;
    let t_c = contact_time(r, opp_shape.width_m, cfg)?;
    let ego_kph = kph(ego, params, P_EGO_KPH, "ego speed")?;
    let v_e = ego_kph / 3.6;
    let (l, car) = (opp_shape.length_m, &cfg.vehicles.car);
    let declared_pct = |fallback: f64| {
        snap(
            params.get(P_IMPACT).copied().unwrap_or(fallback),
            params,
            P_IMPACT,
        )
    };
    let (opp_kph, impact_pct, encounter) = if opp.speed == 0.0 {
        if opp.center.0.abs() < ABSENT_OPPONENT_M - 1.0 {
            return Err(value_error(opp, "a standing opponent stands out of reach (1000 m down its road): a crossing opponent needs a speed".into()));
        }
        let (opp_kph, gap_m, meet_s) = match r.oncoming {
            Some(o) => {
                let opp_kph = kph(o, params, P_OPP_KPH, "opponent speed")?;
                let v_o = opp_kph / 3.6;
                let gap = snap(-o.center.0 - car.width_m, params, P_ONCOMING_GAP);
                let front_y = o.center.1 - 0.5 * car.length_m;
                let meet = (v_o * t_c - front_y - 0.5 * opp_shape.width_m) / (v_e + v_o);
                (opp_kph, gap, snap(meet, params, P_ONCOMING_MEET))
            }
            None => {
                let need = |name: &str| {
                    params.get(name).copied().ok_or_else(|| ImportError::Missing {
                        element: path(root),
                        what: format!("parameter `{name}` (a parked-and-oncoming case without an oncoming car)"),
                    })
                };
                (
                    need(P_OPP_KPH)?,
                    need(P_ONCOMING_GAP)?,
                    need(P_ONCOMING_MEET)?,
                )
            }
        };
        let e = Encounter::ParkedOncoming { gap_m, meet_s };
        (opp_kph, declared_pct(50.0), e)
    } else {
        let opp_kph = kph(opp, params, P_OPP_KPH, "opponent speed")?;
        let v_o = opp_kph / 3.6;
        let sx = side * opp.center.0;
        let pct = 100.0 * (0.5 - (sx - v_o * t_c) / l);
        match stop {
            Some((actor, ev)) => {
                if actor != opp.name {
                    return Err(ImportError::Value {
                        element: format!("{}/Storyboard/Story", path(root)),
                        why: format!("the stop is `{actor}`'s; only the opponent stops"),
                    });
                }
                let decel = snap(ev.decel, params, P_YIELD_DECEL);
                let remaining = v_o * ev.at_s + v_o * v_o / (2.0 * decel);
                let front = sx - 0.5 * l;
                let gap = snap(
                    front - remaining - EGO_LANE_HALF_WIDTH_M,
                    params,
                    P_YIELD_GAP,
                );
                let pct = snap(pct, params, P_IMPACT);
                (
                    opp_kph,
                    pct,
                    Encounter::Yield {
                        decel_mps2: decel,
                        stop_gap_m: gap,
                    },
                )
            }
            None if (-SNAP..=100.0 + SNAP).contains(&pct) => (
                opp_kph,
                snap(pct, params, P_IMPACT).clamp(0.0, 100.0),
                Encounter::Paper,
            ),
            None => {
                let t_in = (sx - 0.5 * car.width_m - 0.5 * l) / v_o;
                let pet = if pct > 100.0 {
                    t_c - (car.width_m + l) / v_o - t_in
                } else {
                    t_c + (opp_shape.width_m + car.length_m) / v_e - t_in
                };
                let e = if params.contains_key(P_CLUTTER_PET) {
                    Encounter::Clutter {
                        pet_s: snap(pet, params, P_CLUTTER_PET),
                    }
                } else {
                    Encounter::Gap {
                        pet_s: snap(pet, params, P_GAP_PET),
                    }
                };
                (opp_kph, declared_pct(50.0), e)
            }
        }
    };
    let impact_pct = limits::impact_pct(impact_pct).map_err(|e| value_error(opp, e.to_string()))?;
    let encounter =
        limits::check_encounter(encounter).map_err(|e| value_error(opp, e.to_string()))?;
    Ok(Imported {
        case: Case {
            scenario: sc,
            variation: Variation {
                ego_kph,
                opp_kph,
                impact_pct,
            },
            encounter,
        },
        contact_time_s: t_c,
    })
}

/// A `ParameterValueDistribution`: the scenario file it varies and its deterministic axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution {
    /// The scenario file, as written (relative to the distribution file's directory).
    pub scenario_file: String,
    /// Each parameter and its values, the first outermost.
    pub axes: Vec<(String, Vec<f64>)>,
}

impl Distribution {
    /// Every combination of the axes' values, the first axis outermost.
    pub fn combinations(&self) -> Vec<Vec<(String, f64)>> {
        let mut out = vec![Vec::new()];
        for (name, values) in &self.axes {
            out = out
                .into_iter()
                .flat_map(|prefix| {
                    values.iter().map(move |v| {
                        let mut p = prefix.clone();
                        p.push((name.clone(), *v));
                        p
                    })
                })
                .collect();
        }
        out
    }
}

/// Reads a deterministic `ParameterValueDistribution` of `DistributionSet`s.
pub fn distribution(text: &str) -> Result<Distribution> {
    let doc = roxmltree::Document::parse(text).map_err(|e| ImportError::Xml(e.to_string()))?;
    let root = doc.root_element();
    let pvd = child(root, "ParameterValueDistribution")?;
    only(
        pvd,
        &["ScenarioFile", "Deterministic"],
        "a deterministic distribution (no Stochastic)",
    )?;
    let scenario_file = attr(child(pvd, "ScenarioFile")?, "filepath")?.to_string();
    let det = child(pvd, "Deterministic")?;
    only(
        det,
        &["DeterministicSingleParameterDistribution"],
        "single-parameter distributions (their combinations are every combination)",
    )?;
    let none = Params::new();
    let mut axes = Vec::new();
    for d in elements(det) {
        let name = attr(d, "parameterName")?.to_string();
        only(d, &["DistributionSet"], "a DistributionSet of values")?;
        let set = child(d, "DistributionSet")?;
        only(set, &["Element"], "Elements")?;
        let values = elements(set)
            .map(|e| number(e, "value", &none))
            .collect::<Result<Vec<f64>>>()?;
        axes.push((name, values));
    }
    Ok(Distribution {
        scenario_file,
        axes,
    })
}

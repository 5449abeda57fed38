//! The OpenDRIVE 1.7 road network of a scenario: two straight roads crossing at the origin,
//! each cut into an approach and an exit arm, and their junction with one connecting road per
//! driving direction. The SIL's frame is OpenDRIVE's inertial frame (x east, y north), so the
//! ego's lane is centred on x = 0 heading north and the opponent's on y = 0.
//!
//! Lanes are 3.5 m wide (the SIL's ego lane, [`EGO_LANE_HALF_WIDTH_M`]; RASt 06 urban lanes are
//! 3.25–3.50 m), right-hand traffic: each road's reference line is the left edge of its driving
//! lane (lane −1), the other direction (lane 1) lies left of it. The ego's road of the
//! one-way use case (`scp_ld_one_way`) has only lane −1.

use crate::model::config::UseCase;
use crate::model::openscenario::xml::Element;
use crate::model::scenarios::{Scenario, ScenarioGeometry};
use crate::model::EGO_LANE_HALF_WIDTH_M;
use std::f64::consts::{FRAC_PI_2, PI};

/// Half the side of the junction's square (m): it holds both roads' lanes (7 m from the
/// reference line each way, plus margin). An assumption of the export, not of the SIL.
pub const JUNCTION_HALF_M: f64 = 6.0;
/// How far each road reaches from the crossing (m): beyond the farthest start of a case (the
/// absent opponent of the parked-and-oncoming family stands 1000 m out).
pub const ROAD_REACH_M: f64 = 1200.0;
/// The junction's id.
const JUNCTION_ID: &str = "100";

/// One straight road of the network.
struct Road {
    id: u32,
    x: f64,
    y: f64,
    hdg: f64,
    length: f64,
    /// Lane 1 (the other direction) besides lane −1.
    two_way: bool,
    /// Part of the junction (a connecting road).
    in_junction: bool,
    predecessor: Option<Link>,
    successor: Option<Link>,
}

/// A road link: to the junction, or to a road's start or end.
enum Link {
    Junction,
    Road(u32, &'static str),
}

impl Link {
    fn element(&self, tag: &str) -> Element {
        match self {
            Link::Junction => Element::new(tag)
                .attr("elementType", "junction")
                .attr("elementId", JUNCTION_ID),
            Link::Road(id, contact) => Element::new(tag)
                .attr("elementType", "road")
                .attr("elementId", id.to_string())
                .attr("contactPoint", *contact),
        }
    }
}

/// A driving lane of the SIL's width.
fn lane(id: i32) -> Element {
    Element::new("lane")
        .attr("id", id.to_string())
        .attr("type", "driving")
        .attr("level", "false")
        .child(
            Element::new("width")
                .num("sOffset", 0.0)
                .num("a", 2.0 * EGO_LANE_HALF_WIDTH_M)
                .num("b", 0.0)
                .num("c", 0.0)
                .num("d", 0.0),
        )
        .child(road_mark())
}

fn road_mark() -> Element {
    Element::new("roadMark")
        .num("sOffset", 0.0)
        .attr("type", "solid")
        .attr("weight", "standard")
        .attr("color", "standard")
        .num("width", 0.12)
}

impl Road {
    fn element(&self) -> Element {
        let mut link = Element::new("link");
        if let Some(p) = &self.predecessor {
            link = link.child(p.element("predecessor"));
        }
        if let Some(s) = &self.successor {
            link = link.child(s.element("successor"));
        }
        let geometry = Element::new("geometry")
            .num("s", 0.0)
            .num("x", self.x)
            .num("y", self.y)
            .num("hdg", self.hdg)
            .num("length", self.length)
            .child(Element::new("line"));
        let mut section = Element::new("laneSection").num("s", 0.0);
        if self.two_way {
            section = section.child(Element::new("left").child(lane(1)));
        }
        section = section
            .child(
                Element::new("center").child(
                    Element::new("lane")
                        .attr("id", "0")
                        .attr("type", "none")
                        .attr("level", "false")
                        .child(road_mark()),
                ),
            )
            .child(Element::new("right").child(lane(-1)));
        let junction = if self.in_junction { JUNCTION_ID } else { "-1" };
        Element::new("road")
            .attr("name", format!("road {}", self.id))
            .num("length", self.length)
            .attr("id", self.id.to_string())
            .attr("junction", junction)
            .attr("rule", "RHT")
            .child(link)
            .child(Element::new("type").num("s", 0.0).attr("type", "town"))
            .child(Element::new("planView").child(geometry))
            .child(Element::new("lanes").child(section))
    }
}

/// A junction connection: traffic from `incoming` (its lane `from`) into lane −1 of
/// `connecting` at its start.
fn connection(id: u32, incoming: u32, connecting: u32, from: i32) -> Element {
    Element::new("connection")
        .attr("id", id.to_string())
        .attr("incomingRoad", incoming.to_string())
        .attr("connectingRoad", connecting.to_string())
        .attr("contactPoint", "start")
        .child(
            Element::new("laneLink")
                .attr("from", from.to_string())
                .attr("to", "-1"),
        )
}

/// The roads of a scenario: 1 and 2 the ego's approach and exit, 3 and 4 the opponent's,
/// 5–8 the connecting roads (ego northbound, southbound; opponent's direction, reverse).
fn roads(sc: &Scenario) -> Vec<Road> {
    let s = sc.side();
    let (j, r, w) = (JUNCTION_HALF_M, ROAD_REACH_M, EGO_LANE_HALF_WIDTH_M);
    let ego_two_way = sc.use_case != UseCase::ScpLdOneWay;
    // The opponent heads (−s, 0); its road's reference line lies `w` to its left.
    let opp_hdg = if s > 0.0 { PI } else { 0.0 };
    let rev_hdg = if s > 0.0 { 0.0 } else { PI };
    let arm = |id, x, y, hdg, two_way, pred, succ| Road {
        id,
        x,
        y,
        hdg,
        length: r - j,
        two_way,
        in_junction: false,
        predecessor: pred,
        successor: succ,
    };
    let through = |id, x, y, hdg, pred, succ| Road {
        id,
        x,
        y,
        hdg,
        length: 2.0 * j,
        two_way: false,
        in_junction: true,
        predecessor: Some(pred),
        successor: Some(succ),
    };
    let mut out = vec![
        arm(
            1,
            -w,
            -r,
            FRAC_PI_2,
            ego_two_way,
            None,
            Some(Link::Junction),
        ),
        arm(2, -w, j, FRAC_PI_2, ego_two_way, Some(Link::Junction), None),
        arm(3, s * r, -s * w, opp_hdg, true, None, Some(Link::Junction)),
        arm(4, -s * j, -s * w, opp_hdg, true, Some(Link::Junction), None),
        through(
            5,
            -w,
            -j,
            FRAC_PI_2,
            Link::Road(1, "end"),
            Link::Road(2, "start"),
        ),
    ];
    if ego_two_way {
        out.push(through(
            6,
            -w,
            j,
            -FRAC_PI_2,
            Link::Road(2, "start"),
            Link::Road(1, "end"),
        ));
    }
    out.push(through(
        7,
        s * j,
        -s * w,
        opp_hdg,
        Link::Road(3, "end"),
        Link::Road(4, "start"),
    ));
    out.push(through(
        8,
        -s * j,
        -s * w,
        rev_hdg,
        Link::Road(4, "start"),
        Link::Road(3, "end"),
    ));
    out
}

/// The OpenDRIVE document of scenario `sc` (the same for every scenario of a use case).
pub fn road_network(sc: &Scenario) -> Element {
    let name = match sc.use_case {
        UseCase::ScpRd => "crossing, opponent from the right",
        UseCase::ScpLd => "crossing, opponent from the left",
        UseCase::ScpLdOneWay => "crossing, opponent from the left, the ego's road one-way",
    };
    let header = Element::new("header")
        .attr("revMajor", "1")
        .attr("revMinor", "7")
        .attr("name", name)
        .attr("version", "1")
        .attr("vendor", "sil");
    let rs = roads(sc);
    let mut junction = Element::new("junction")
        .attr("name", "crossing")
        .attr("id", JUNCTION_ID)
        .attr("type", "default");
    let mut next = 0;
    for (incoming, connecting, from) in [(1, 5, -1), (2, 6, 1), (3, 7, -1), (4, 8, 1)] {
        if rs.iter().any(|r| r.id == connecting) {
            junction = junction.child(connection(next, incoming, connecting, from));
            next += 1;
        }
    }
    Element::new("OpenDRIVE")
        .child(header)
        .children(rs.iter().map(Road::element))
        .child(junction)
}

//! The page of one case (`sil run --html F`): the crossing from above with a time slider,
//! and the curves an ADAS engineer reads first over time: speeds, deceleration (actual and
//! commanded), the critical object's TTC, stage 1's and the AEB's x_stop beside x_crash; then
//! the timeline's events.
//!
//! [`CaseTrace`] records every slot from what the controller answered and the slot view
//! already holds (nothing is added to `sil run --json`); [`page`] renders it.

use crate::engine::{Harness, Observer, Outcome, SlotView};
use crate::model::config::SimConfig;
use crate::model::geometry::Aabb;
use crate::model::scenarios::{Case, ScenarioGeometry};
use crate::model::World;
use crate::report::html::{self, Html, LineChart, Page, Series};
use crate::report::timeline::Event;
use std::fmt::Write as _;

/// One slot of the case: both vehicles and the controller's view.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Ego centre x, y (m) and heading (rad, from east, counter-clockwise).
    pub ego: [f64; 3],
    /// Opponent centre x, y (m) and heading (rad).
    pub opp: [f64; 3],
    /// Ego speed (m/s).
    pub ego_speed: f64,
    /// Opponent speed (m/s).
    pub opp_speed: f64,
    /// The ego's deceleration (m/s²).
    pub decel: f64,
    /// The actuator's target deceleration in force (m/s²).
    pub commanded: f64,
    /// The critical object's TTC (s; NaN without one).
    pub ttc: f64,
    /// The critical object's x_crash (m; NaN without one).
    pub x_crash: f64,
    /// Stage 1's stopping distance x_stop (m).
    pub x_stop_partial: f64,
    /// The AEB's stopping distance x_stop (m).
    pub x_stop_emergency: f64,
    /// The brake request: 0 none, 1 partial, 2 emergency.
    pub level: u8,
}

/// Records every slot of a case for its page.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseTrace {
    /// The slots, in order.
    pub samples: Vec<Sample>,
}

fn pose(v: &crate::model::vehicle::Vehicle) -> [f64; 3] {
    [v.center.x, v.center.y, v.heading.angle()]
}

impl Observer for CaseTrace {
    fn slot(&mut self, v: &SlotView<'_>) {
        let d = &v.outputs.diagnostics;
        let (ttc, x_crash) = d.critical.map_or((f64::NAN, f64::NAN), |c| {
            (f64::from(c.ttc), f64::from(c.x_crash))
        });
        self.samples.push(Sample {
            t: v.time,
            ego: pose(&v.world.ego),
            opp: pose(&v.world.opp),
            ego_speed: v.world.ego.speed,
            opp_speed: v.world.opp.speed,
            decel: v.decel,
            commanded: v.in_force.decel,
            ttc,
            x_crash,
            x_stop_partial: f64::from(d.partial.x_stop),
            x_stop_emergency: f64::from(d.emergency.x_stop),
            level: match v.outputs.request.level {
                controller::io::BrakeLevel::None => 0,
                controller::io::BrakeLevel::Partial => 1,
                controller::io::BrakeLevel::Emergency => 2,
            },
        });
    }
}

/// What the page is of: the configuration, the harness, the case, its outcome and timeline.
pub struct CaseInput<'a> {
    /// The SIL configuration the case ran under.
    pub cfg: &'a SimConfig,
    /// Its harness (the system's label, the TTC threshold).
    pub harness: &'a Harness,
    /// The case.
    pub case: &'a Case,
    /// Its outcome.
    pub outcome: &'a Outcome,
    /// Its timeline's events (closed by `Timeline::finish`).
    pub events: &'a [Event],
    /// Every slot.
    pub trace: &'a CaseTrace,
    /// The `sil run` command that replays it (shown on the page), if known.
    pub command: Option<&'a str>,
}

/// The view of the top drawing: every position, with a margin, clipped to ±80 m of the
/// crossing (as the SVG drawing of `sil run --svg`).
fn view(samples: &[Sample]) -> Aabb {
    let (mut lo, mut hi) = ([-15.0_f64, -25.0_f64], [15.0_f64, 10.0_f64]);
    for s in samples {
        for p in [s.ego, s.opp] {
            lo = [lo[0].min(p[0] - 6.0), lo[1].min(p[1] - 6.0)];
            hi = [hi[0].max(p[0] + 6.0), hi[1].max(p[1] + 6.0)];
        }
    }
    let c = 80.0;
    Aabb {
        min: crate::model::geometry::Point2::new(lo[0].max(-c), lo[1].max(-c)),
        max: crate::model::geometry::Point2::new(hi[0].min(c), hi[1].min(c)),
    }
}

/// The crossing from above: both roads (3.5 m lanes either side of each path, a drawing
/// convention), the obstructions, both paths, and both vehicles (moved by the slider).
fn top_view(input: &CaseInput<'_>) -> Html {
    let v = view(&input.trace.samples);
    let (w, h) = (v.max.x - v.min.x, v.max.y - v.min.y);
    let mut s = format!(
        "<svg id=\"top\" viewBox=\"{:.2} {:.2} {w:.2} {h:.2}\" width=\"{:.0}\" height=\"{:.0}\" style=\"max-width:100%;height:auto\">\n\
         <g transform=\"scale(1,-1)\">\n",
        v.min.x,
        -v.max.y,
        (600.0 * w / w.max(h)).max(200.0),
        (600.0 * h / w.max(h)).max(200.0)
    );
    let _ = writeln!(
        s,
        "<rect x=\"{:.2}\" y=\"-3.5\" width=\"{w:.2}\" height=\"7\" fill=\"#e6e6e6\"/>\
         <rect x=\"-3.5\" y=\"{:.2}\" width=\"7\" height=\"{h:.2}\" fill=\"#e6e6e6\"/>",
        v.min.x, v.min.y
    );
    for b in input.case.scenario.obstructions(&input.cfg.obstruction) {
        let (x0, y0) = (b.min.x.max(v.min.x), b.min.y.max(v.min.y));
        let (x1, y1) = (b.max.x.min(v.max.x), b.max.y.min(v.max.y));
        if x1 > x0 && y1 > y0 {
            let _ = writeln!(
                s,
                "<rect class=\"obstruction\" x=\"{x0:.2}\" y=\"{y0:.2}\" width=\"{:.2}\" height=\"{:.2}\" fill=\"#aaa\"/>",
                x1 - x0,
                y1 - y0
            );
        }
    }
    for (who, colour) in [("ego", "#c33"), ("opp", "#393")] {
        let pts: Vec<String> = input
            .trace
            .samples
            .iter()
            .map(|p| if who == "ego" { p.ego } else { p.opp })
            .filter(|p| (v.min.x..=v.max.x).contains(&p[0]) && (v.min.y..=v.max.y).contains(&p[1]))
            .map(|p| format!("{:.2},{:.2}", p[0], p[1]))
            .collect();
        let _ = writeln!(
            s,
            "<path fill=\"none\" stroke=\"{colour}\" stroke-opacity=\"0.4\" stroke-width=\"0.25\" d=\"M{}\"/>",
            pts.join("L")
        );
    }
    let start = World::place(input.case, input.cfg);
    for (id, shape, colour) in [
        ("ego", start.ego.shape, "#c33"),
        ("opp", start.opp.shape, "#393"),
    ] {
        let _ = writeln!(
            s,
            "<rect id=\"{id}\" x=\"{:.3}\" y=\"{:.3}\" width=\"{:.3}\" height=\"{:.3}\" fill=\"{colour}\" fill-opacity=\"0.75\"/>",
            -0.5 * shape.length_m,
            -0.5 * shape.width_m,
            shape.length_m,
            shape.width_m
        );
    }
    s.push_str("</g>\n</svg>\n");
    Html::markup(s)
}

/// The charts of the case over time.
fn charts(input: &CaseInput<'_>) -> Html {
    let samples = &input.trace.samples;
    let x: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let col = |f: fn(&Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
    let series = |name: &str, colour: &'static str, values: Vec<f64>, dashed: bool| Series {
        name: name.to_owned(),
        colour,
        values,
        dashed,
    };
    let o = &input.outcome.end;
    let mut marks = Vec::new();
    if let Some(t) = o.partial_trigger_s {
        marks.push((t, "stage 1 triggers".to_owned()));
    }
    if let Some(t) = o.emergency_trigger_s {
        marks.push((t, "AEB triggers".to_owned()));
    }
    if let Some(c) = &o.contact {
        marks.push((c.time, "contact".to_owned()));
    }
    let ttc_threshold = input.harness.sys().ttc_threshold_s.unwrap_or(f64::NAN);
    let list = [
        (
            "speed",
            "speed",
            "km/h",
            vec![
                series("ego", "#c33", col(|s| s.ego_speed * 3.6), false),
                series("opponent", "#393", col(|s| s.opp_speed * 3.6), false),
            ],
        ),
        (
            "decel",
            "deceleration",
            "m/s²",
            vec![
                series("actual", "#c33", col(|s| s.decel), false),
                series("commanded", "#333", col(|s| s.commanded), true),
            ],
        ),
        (
            "ttc",
            "TTC of the critical object",
            "s",
            vec![
                series("TTC", "#26a", col(|s| s.ttc), false),
                series(
                    "stage 1 threshold",
                    "#999",
                    x.iter().map(|_| ttc_threshold).collect(),
                    true,
                ),
            ],
        ),
        (
            "distances",
            "x_crash and x_stop",
            "m",
            vec![
                series("x_crash", "#26a", col(|s| s.x_crash), false),
                series("x_stop stage 1", "#e80", col(|s| s.x_stop_partial), true),
                series("x_stop AEB", "#c33", col(|s| s.x_stop_emergency), true),
            ],
        ),
    ];
    let mut out = Html::default();
    for (id, title, unit, ss) in list {
        let chart = LineChart {
            title: title.to_owned(),
            y_label: unit.to_owned(),
            x: x.clone(),
            series: ss,
            marks: marks.clone(),
        };
        out.push(&chart.svg(&format!("chart-{id}")));
    }
    out
}

/// The per-slot data the page's script reads, as a JS object literal.
fn data_js(samples: &[Sample]) -> String {
    let arr = |f: &dyn Fn(&Sample) -> f64, digits: usize| {
        let v: Vec<String> = samples
            .iter()
            .map(|s| {
                let x = f(s);
                if x.is_finite() {
                    format!("{x:.digits$}")
                } else {
                    "null".to_owned()
                }
            })
            .collect();
        format!("[{}]", v.join(","))
    };
    let deg = std::f64::consts::FRAC_1_PI * 180.0;
    format!(
        "const D={{t:{},ex:{},ey:{},eh:{},ox:{},oy:{},oh:{},v:{},a:{},ttc:{},xc:{},lv:{}}};",
        arr(&|s| s.t, 2),
        arr(&|s| s.ego[0], 3),
        arr(&|s| s.ego[1], 3),
        arr(&|s| s.ego[2] * deg, 2),
        arr(&|s| s.opp[0], 3),
        arr(&|s| s.opp[1], 3),
        arr(&|s| s.opp[2] * deg, 2),
        arr(&|s| s.ego_speed * 3.6, 2),
        arr(&|s| s.decel, 2),
        arr(&|s| s.ttc, 3),
        arr(&|s| s.x_crash, 2),
        arr(&|s| f64::from(s.level), 0),
    )
}

/// The slider's script: moves both vehicles and every chart's cursor, writes the readout.
const SCRIPT: &str = r#"
const slider = document.getElementById('slider');
const readout = document.getElementById('readout');
const levels = ['none', 'partial', 'emergency'];
function fmt(x, d) { return x === null ? '–' : x.toFixed(d); }
function place(id, x, y, h) {
  document.getElementById(id).setAttribute('transform', 'translate(' + x + ',' + y + ') rotate(' + h + ')');
}
function show(i) {
  place('ego', D.ex[i], D.ey[i], D.eh[i]);
  place('opp', D.ox[i], D.oy[i], D.oh[i]);
  readout.textContent = 't = ' + fmt(D.t[i], 2) + ' s   ego ' + fmt(D.v[i], 1) + ' km/h   decel ' +
    fmt(D.a[i], 2) + ' m/s²   TTC ' + fmt(D.ttc[i], 3) + ' s   x_crash ' + fmt(D.xc[i], 2) +
    ' m   request ' + levels[D.lv[i]];
  for (const c of document.querySelectorAll('svg.chart')) {
    const x0 = +c.dataset.x0, x1 = +c.dataset.x1, left = +c.dataset.left, w = +c.dataset.width;
    const x = left + (D.t[i] - x0) / (x1 - x0) * w;
    const cur = c.querySelector('.cursor');
    cur.setAttribute('x1', x);
    cur.setAttribute('x2', x);
  }
}
slider.max = D.t.length - 1;
slider.addEventListener('input', () => show(+slider.value));
slider.value = slider.max;
show(D.t.length - 1);
"#;

/// The case's headline: scenario, speeds, system, outcome.
fn summary(input: &CaseInput<'_>) -> Html {
    let (s, v) = (&input.case.scenario, &input.case.variation);
    let o = &input.outcome.end;
    let end = match &o.contact {
        Some(c) => format!(
            "contact at {:.2} s, {:.1} km/h, impact location {:.1} %; sev. ego {:.2} %, sev. opp {:.2} %",
            c.time,
            c.ego_speed * 3.6,
            c.location * 100.0,
            o.sev_ego * 100.0,
            o.sev_opp * 100.0
        ),
        None => format!(
            "avoided; the ego ends at {:.1} km/h after {:.2} s",
            o.end_speed * 3.6,
            o.end_s
        ),
    };
    let mut h = html::para(&format!(
        "Scenario {} ({:?}, {:?} opponent, {:?}), ego {} km/h, opponent {} km/h, impact {} %, \
         encounter {:?}, {}: {end}.",
        s.id,
        s.use_case,
        s.opponent,
        s.obstruction,
        v.ego_kph,
        v.opp_kph,
        v.impact_pct,
        input.case.encounter,
        input.harness.sys().label()
    ));
    if let Some(c) = input.command {
        h.push(&Html::markup(format!(
            "<p>Replay: {}</p>\n",
            html::code(c).as_str()
        )));
    }
    h
}

/// The page of one case.
pub fn page(input: &CaseInput<'_>) -> String {
    let s = &input.case.scenario;
    let mut p = Page::new(&format!(
        "Scenario {}, {}: one case",
        s.id,
        input.harness.sys().label()
    ));
    p.intro(summary(input));
    let mut body = Html::markup(
        "<div style=\"display:grid;grid-template-columns:minmax(0,1fr) 610px;gap:1em;align-items:start\">\n\
         <div style=\"position:sticky;top:0\">\n\
         <p><input type=\"range\" id=\"slider\" min=\"0\" max=\"0\" value=\"0\" style=\"width:100%\"><br>\
         <code id=\"readout\"></code></p>\n",
    );
    body.push(&top_view(input));
    body.push(&html::para(
        "Red: the ego (north along x = 0), green: the opponent; grey boxes: the obstructions; \
         light grey: the roads. The slider moves both vehicles and the cursor of every chart.",
    ));
    body.push(&Html::markup("</div>\n<div>\n"));
    body.push(&charts(input));
    body.push(&Html::markup("</div>\n</div>\n"));
    p.section(
        "crossing",
        "The crossing from above, and the case over time",
        body,
    );
    let rows: Vec<Vec<Html>> = input
        .events
        .iter()
        .map(|e| vec![html::num(Some(e.time_s), 3), Html::text(&e.what)])
        .collect();
    p.section(
        "events",
        "Timeline",
        html::table("events", "Events of the case", &["time (s)", "what"], &rows),
    );
    p.script(&data_js(&input.trace.samples));
    p.script(SCRIPT);
    p.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{system_config, Config, SensorSet, System};
    use crate::engine::run_case;
    use crate::model::scenarios::{paper_case, Variation};
    use crate::report::timeline::Timeline;

    struct Both<'a>(&'a mut Timeline, &'a mut CaseTrace);

    impl Observer for Both<'_> {
        fn slot(&mut self, v: &SlotView<'_>) {
            self.0.slot(v);
            self.1.slot(v);
        }
    }

    #[test]
    fn the_page_of_a_crash_has_the_slider_the_four_charts_and_every_event() {
        let cfg = Config::default();
        let v = Variation {
            ego_kph: 60.0,
            opp_kph: 40.0,
            impact_pct: 25.0,
        };
        let case = paper_case(&cfg, 21, v).unwrap();
        let h = Harness::new(
            &cfg,
            system_config(SensorSet::Min, System::TwoStage, Some(1.25)),
        )
        .unwrap();
        let (mut tl, mut trace) = (Timeline::default(), CaseTrace::default());
        let out = run_case(&h, &case, None, &mut Both(&mut tl, &mut trace)).unwrap();
        let (events, _) = tl.finish(&out);
        assert_eq!(trace.samples.len(), out.end.steps as usize);
        let input = CaseInput {
            cfg: &cfg,
            harness: &h,
            case: &case,
            outcome: &out,
            events: &events,
            trace: &trace,
            command: Some("sil run --scenario 21 <x>"),
        };
        let s = page(&input);
        assert!(s.contains("id=\"slider\"") && s.contains("id=\"top\""));
        assert_eq!(s.matches("<svg class=\"chart\"").count(), 4);
        assert_eq!(s.matches("<svg").count(), s.matches("</svg>").count());
        assert!(s.contains("class=\"obstruction\""));
        assert!(s.contains("sil run --scenario 21 &lt;x&gt;"));
        let table = s.split("<table id=\"events\"").nth(1).unwrap();
        assert_eq!(table.matches("<tr>").count(), events.len() + 1);
        assert!(!s.contains("http:") && !s.contains("https:"));
        assert!(out.contact.is_some(), "this case crashes: its page says so");
        assert!(s.contains("contact at "));
        // The TTC falls as the crossing nears.
        let ttcs: Vec<f64> = trace
            .samples
            .iter()
            .map(|s| s.ttc)
            .filter(|t| t.is_finite())
            .collect();
        assert!(ttcs.len() > 10 && ttcs[0] > *ttcs.last().unwrap());
    }
}

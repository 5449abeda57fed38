//! HTML primitives of the static report pages (`sil report`, `sil run --html`): escaping,
//! the page skeleton, tables, inline SVG (the drawings of [`crate::report::plot`] and the
//! studies embedded as they are) and line charts as SVG polylines with axes.
//!
//! A page is one self-contained file: its style and its script are inline, its figures are
//! inline SVG, and it names no URL (no fonts, scripts or images from anywhere).

use std::fmt::Write as _;

/// A piece of HTML: made from text by [`Html::text`] (escaped) or from markup this module
/// builds; nothing else reaches a page unescaped.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Html(String);

impl Html {
    /// Text, escaped.
    pub fn text(s: &str) -> Html {
        Html(escape(s))
    }

    /// Markup built by this program (never data read from a file).
    pub fn markup(s: impl Into<String>) -> Html {
        Html(s.into())
    }

    /// The markup.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Appends another piece.
    pub fn push(&mut self, other: &Html) {
        self.0.push_str(&other.0);
    }

    /// The markup, owned.
    pub fn into_string(self) -> String {
        self.0
    }
}

/// The one escape of the project's markup (HTML here, the scenario files' XML): `& < > " '`
/// as entities, safe in text and in quoted attribute values.
pub use crate::model::openscenario::xml::escape;

/// A link to a page beside this one (a relative path, escaped).
pub fn link(href: &str, text: &str) -> Html {
    Html(format!("<a href=\"{}\">{}</a>", escape(href), escape(text)))
}

/// A paragraph of text.
pub fn para(text: &str) -> Html {
    Html(format!("<p>{}</p>\n", escape(text)))
}

/// A note that a section's input is missing and which command makes it.
pub fn not_run(what: &str, command: &str) -> Html {
    Html(format!(
        "<p class=\"not-run\">{} not run: make it with <code>{}</code>.</p>\n",
        escape(what),
        escape(command)
    ))
}

/// Text in `<code>`.
pub fn code(text: &str) -> Html {
    Html(format!("<code>{}</code>", escape(text)))
}

/// A table: a caption, the header cells and the rows; `id` names it for the page's tests.
pub fn table(id: &str, caption: &str, header: &[&str], rows: &[Vec<Html>]) -> Html {
    let mut s = format!(
        "<table id=\"{}\">\n<caption>{}</caption>\n<thead><tr>",
        escape(id),
        escape(caption)
    );
    for h in header {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for row in rows {
        s.push_str("<tr>");
        for cell in row {
            if is_number(cell.as_str()) {
                let _ = write!(s, "<td class=\"n\">{}</td>", cell.as_str());
            } else {
                let _ = write!(s, "<td>{}</td>", cell.as_str());
            }
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody>\n</table>\n");
    Html(s)
}

/// Whether a cell reads as a number (right-aligned): a digit, a sign or a dash first.
fn is_number(cell: &str) -> bool {
    cell.chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || "+-−–".contains(c))
}

/// A number with `digits` decimals, `–` for none or not finite.
pub fn num(v: Option<f64>, digits: usize) -> Html {
    match v {
        Some(x) if x.is_finite() => Html(format!("{x:.digits$}")),
        _ => Html("–".to_owned()),
    }
}

/// Why an SVG could not be embedded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SvgError(pub String);

impl std::fmt::Display for SvgError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SvgError {}

/// An SVG document as inline markup: its XML declaration and its namespace declarations
/// dropped (HTML puts inline `<svg>` in the SVG namespace itself), wrapped in a `<figure>`
/// with `caption`. Refuses a document that is not one `<svg>…</svg>` or that refers to
/// anything outside itself (`href`, `url(` of another file, `<script`).
pub fn inline_svg(svg: &str, caption: &str) -> Result<Html, SvgError> {
    let mut body = svg.trim();
    if body.starts_with("<?xml") {
        body = body
            .find("?>")
            .map_or("", |i| body.get(i + 2..).unwrap_or("").trim_start());
    }
    if !body.starts_with("<svg") || !body.ends_with("</svg>") {
        return Err(SvgError(
            "not an SVG document (it must be one <svg>…</svg>)".into(),
        ));
    }
    let cleaned = body
        .replace(" xmlns=\"http://www.w3.org/2000/svg\"", "")
        .replace(" xmlns:xlink=\"http://www.w3.org/1999/xlink\"", "");
    let lower = cleaned.to_ascii_lowercase();
    for bad in ["<script", "href=", "http:", "https:", "<svg", "</svg>"] {
        let n = lower.matches(bad).count();
        let allowed = usize::from(bad.contains("svg"));
        if n > allowed {
            return Err(SvgError(format!(
                "the SVG holds `{bad}` {n} times: it must be one drawing that refers to nothing outside it"
            )));
        }
    }
    Ok(Html(format!(
        "<figure>\n{cleaned}\n<figcaption>{}</figcaption>\n</figure>\n",
        escape(caption)
    )))
}

/// The style of every page.
const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1250px;color:#222;padding:0 1em}\
h1{font-size:1.5em}h2{font-size:1.25em;border-bottom:1px solid #ccc;margin-top:2em}h3{font-size:1.05em}\
table{border-collapse:collapse;margin:0.8em 0;font-size:0.85em}\
caption{text-align:left;font-weight:bold;padding:0.3em 0}\
th,td{border:1px solid #ccc;padding:0.2em 0.5em;text-align:left}\
th{background:#f0f0f0}td.n{text-align:right;font-variant-numeric:tabular-nums}\
tr:nth-child(even) td{background:#fafafa}\
figure{margin:1em 0}figure svg{max-width:100%;height:auto}\
figcaption{font-size:0.85em;color:#555}\
.not-run{background:#fff4e0;border-left:4px solid #e0a030;padding:0.4em 0.8em}\
.ok{color:#070}.out{color:#b00;font-weight:bold}\
nav a{margin-right:1em}code{background:#f4f4f4;padding:0 0.2em}\
.chart text{font-size:11px}.chart .axis{stroke:#444}.chart .grid{stroke:#e4e4e4}\
.chart .cursor{stroke:#d00;stroke-width:1}";

/// One page under construction: a title, its sections (listed in a nav at the top) and an
/// optional inline script.
#[derive(Debug, Default)]
pub struct Page {
    title: String,
    intro: Html,
    sections: Vec<(String, String, Html)>,
    script: String,
}

impl Page {
    /// An empty page titled `title`.
    pub fn new(title: &str) -> Page {
        Page {
            title: title.to_owned(),
            ..Page::default()
        }
    }

    /// What comes under the title, before the nav.
    pub fn intro(&mut self, html: Html) {
        self.intro.push(&html);
    }

    /// A section with heading `heading`, its anchor `s-ID` (apart from the ids of tables).
    pub fn section(&mut self, id: &str, heading: &str, body: Html) {
        self.sections
            .push((id.to_owned(), heading.to_owned(), body));
    }

    /// The page's script (inline; this program's own code and data, no `</script>` inside).
    pub fn script(&mut self, js: &str) {
        self.script.push_str(&js.replace("</", "<\\/"));
    }

    /// The whole document.
    pub fn finish(&self) -> String {
        let mut s = format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n",
            t = escape(&self.title)
        );
        s.push_str(self.intro.as_str());
        if self.sections.len() > 1 {
            s.push_str("<nav>");
            for (id, heading, _) in &self.sections {
                let _ = write!(s, "<a href=\"#s-{}\">{}</a>", escape(id), escape(heading));
            }
            s.push_str("</nav>\n");
        }
        for (id, heading, body) in &self.sections {
            let _ = write!(
                s,
                "<section id=\"s-{}\">\n<h2>{}</h2>\n{}</section>\n",
                escape(id),
                escape(heading),
                body.as_str()
            );
        }
        if !self.script.is_empty() {
            let _ = write!(s, "<script>\n{}\n</script>\n", self.script);
        }
        s.push_str("</body>\n</html>\n");
        s
    }
}

/// One line of a [`LineChart`]: a name, a colour and its values (one per x; a value that is
/// not finite breaks the line).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Its name in the legend.
    pub name: String,
    /// CSS colour.
    pub colour: &'static str,
    /// One value per x of the chart.
    pub values: Vec<f64>,
    /// Drawn dashed.
    pub dashed: bool,
}

/// A chart of lines over a common x (time), as an inline SVG with axes, ticks, a legend and
/// a cursor line (class `cursor`) a script can move; its `data-x0`, `data-x1`, `data-left`
/// and `data-width` attributes say how x maps to the drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Its title.
    pub title: String,
    /// The y axis' label (with its unit).
    pub y_label: String,
    /// The x values.
    pub x: Vec<f64>,
    /// The lines.
    pub series: Vec<Series>,
    /// Vertical marks: x and label.
    pub marks: Vec<(f64, String)>,
}

const W: f64 = 600.0;
const H: f64 = 220.0;
const LEFT: f64 = 52.0;
const RIGHT: f64 = 12.0;
const TOP: f64 = 24.0;
const BOTTOM: f64 = 34.0;

/// About five round steps covering `lo..hi`.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-9);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 && out.len() < 20 {
        out.push(if t.abs() < 1e-12 { 0.0 } else { t });
        t += step;
    }
    out
}

/// The range of the finite values, widened to something drawable.
fn y_range(series: &[Series]) -> (f64, f64) {
    let vals = series
        .iter()
        .flat_map(|s| s.values.iter().copied())
        .filter(|v| v.is_finite());
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let lo = lo.min(0.0);
    let hi = if hi - lo < 1e-9 { lo + 1.0 } else { hi };
    (lo, hi + 0.05 * (hi - lo))
}

impl LineChart {
    /// The chart as inline SVG; `id` names it.
    pub fn svg(&self, id: &str) -> Html {
        let x0 = self.x.first().copied().unwrap_or(0.0);
        let x1 = self
            .x
            .last()
            .copied()
            .filter(|e| *e > x0)
            .unwrap_or(x0 + 1.0);
        let (y0, y1) = y_range(&self.series);
        let pw = W - LEFT - RIGHT;
        let ph = H - TOP - BOTTOM;
        let px = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
        let py = |y: f64| TOP + (1.0 - (y - y0) / (y1 - y0)) * ph;
        let mut s = format!(
            "<svg class=\"chart\" id=\"{}\" viewBox=\"0 0 {W} {H}\" width=\"{W}\" height=\"{H}\" \
             data-x0=\"{x0}\" data-x1=\"{x1}\" data-left=\"{LEFT}\" data-width=\"{pw}\">\n",
            escape(id)
        );
        let _ = writeln!(
            s,
            "<text x=\"{LEFT}\" y=\"15\" font-weight=\"bold\">{}</text>",
            escape(&self.title)
        );
        for t in ticks(y0, y1) {
            let y = py(t);
            let _ = writeln!(
                s,
                "<line class=\"grid\" x1=\"{LEFT}\" x2=\"{:.1}\" y1=\"{y:.1}\" y2=\"{y:.1}\"/>\
                 <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                LEFT + pw,
                LEFT - 4.0,
                y + 4.0,
                fmt_tick(t)
            );
        }
        for t in ticks(x0, x1) {
            let x = px(t);
            let _ = writeln!(
                s,
                "<line class=\"axis\" x1=\"{x:.1}\" x2=\"{x:.1}\" y1=\"{:.1}\" y2=\"{:.1}\"/>\
                 <text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                TOP + ph,
                TOP + ph + 4.0,
                TOP + ph + 15.0,
                fmt_tick(t)
            );
        }
        let _ = writeln!(
            s,
            "<path class=\"axis\" fill=\"none\" d=\"M{LEFT},{TOP}V{:.1}H{:.1}\"/>",
            TOP + ph,
            LEFT + pw
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">time (s)</text>\
             <text transform=\"translate(12,{:.1}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            LEFT + pw / 2.0,
            H - 3.0,
            TOP + ph / 2.0,
            escape(&self.y_label)
        );
        for (x, label) in &self.marks {
            let xx = px(*x);
            let _ = writeln!(
                s,
                "<line x1=\"{xx:.1}\" x2=\"{xx:.1}\" y1=\"{TOP}\" y2=\"{:.1}\" stroke=\"#888\" \
                 stroke-dasharray=\"2,3\"><title>{}</title></line>",
                TOP + ph,
                escape(label)
            );
        }
        for (k, ser) in self.series.iter().enumerate() {
            let d = path_data(&self.x, &ser.values, &px, &py);
            let dash = if ser.dashed {
                " stroke-dasharray=\"6,3\""
            } else {
                ""
            };
            if !d.is_empty() {
                let _ = writeln!(
                    s,
                    "<path class=\"series\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"{dash} d=\"{d}\"/>",
                    ser.colour
                );
            }
            // The legend on the title's line, right of it.
            let lx = LEFT + 170.0 + 125.0 * (k % 3) as f64;
            let ly = 15.0 + 11.0 * (k / 3) as f64;
            let _ = writeln!(
                s,
                "<line x1=\"{lx:.1}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"2\"{dash}/>\
                 <text x=\"{:.1}\" y=\"{ly:.1}\">{}</text>",
                lx + 16.0,
                ly - 4.0,
                ly - 4.0,
                ser.colour,
                lx + 20.0,
                escape(&ser.name)
            );
        }
        let _ = writeln!(
            s,
            "<line class=\"cursor\" x1=\"{LEFT}\" x2=\"{LEFT}\" y1=\"{TOP}\" y2=\"{:.1}\"/>",
            TOP + ph
        );
        s.push_str("</svg>\n");
        Html(s)
    }
}

fn fmt_tick(t: f64) -> String {
    if (t - t.round()).abs() < 1e-9 {
        format!("{t:.0}")
    } else {
        let s = format!("{t:.2}");
        s.trim_end_matches('0').to_owned()
    }
}

/// `M…L…` of the finite points, a new `M` after every gap.
fn path_data(xs: &[f64], ys: &[f64], px: &dyn Fn(f64) -> f64, py: &dyn Fn(f64) -> f64) -> String {
    let mut d = String::new();
    let mut pen_down = false;
    for (x, y) in xs.iter().zip(ys) {
        if !y.is_finite() || !x.is_finite() {
            pen_down = false;
            continue;
        }
        let _ = write!(
            d,
            "{}{:.1},{:.1}",
            if pen_down { "L" } else { "M" },
            px(*x),
            py(*y)
        );
        pen_down = true;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_replaces_every_markup_character() {
        assert_eq!(
            escape("<a href=\"x\">Tom & 'Jerry'</a>"),
            "&lt;a href=&quot;x&quot;&gt;Tom &amp; &apos;Jerry&apos;&lt;/a&gt;"
        );
        assert_eq!(escape("min – 1.25 s ≤ 2"), "min – 1.25 s ≤ 2");
        assert_eq!(Html::text("<b>").as_str(), "&lt;b&gt;");
    }

    #[test]
    fn a_table_has_its_rows_and_escapes_its_header() {
        let rows = vec![
            vec![Html::text("a<b"), num(Some(1.234), 2)],
            vec![Html::text("c"), num(None, 2)],
        ];
        let t = table("t", "cap & co", &["x<", "y"], &rows);
        let s = t.as_str();
        assert_eq!(s.matches("<tr>").count(), 3, "{s}");
        assert!(
            s.contains("<td>a&lt;b</td><td class=\"n\">1.23</td>"),
            "{s}"
        );
        assert!(s.contains("<th>x&lt;</th>") && s.contains("cap &amp; co"));
        assert!(s.contains("<td class=\"n\">–</td>"));
    }

    #[test]
    fn inline_svg_drops_the_declaration_and_namespace_and_refuses_outside_references() {
        let doc = "<?xml version=\"1.0\"?>\n<svg width=\"10\" xmlns=\"http://www.w3.org/2000/svg\"><path d=\"M0,0L1,1\"/></svg>\n";
        let h = inline_svg(doc, "a figure").unwrap();
        assert!(
            h.as_str().starts_with("<figure>\n<svg width=\"10\"><path"),
            "{h:?}"
        );
        assert!(!h.as_str().contains("http"));
        let e = inline_svg("<svg><image href=\"x.png\"/></svg>", "x").unwrap_err();
        assert!(e.0.contains("href="), "{e}");
        assert!(inline_svg("<html></html>", "x").is_err());
        assert!(inline_svg("<svg><svg></svg></svg>", "x").is_err());
    }

    #[test]
    fn a_page_lists_its_sections_and_closes_every_element() {
        let mut p = Page::new("T & V");
        p.section("a", "A", para("one"));
        p.section("b", "B", para("two"));
        p.script("let s = '</script>';");
        let s = p.finish();
        assert!(s.starts_with("<!DOCTYPE html>"));
        assert!(s.contains("<title>T &amp; V</title>"));
        assert!(s.contains("<a href=\"#s-a\">A</a><a href=\"#s-b\">B</a>"));
        assert!(s.contains("<section id=\"s-a\">"));
        assert_eq!(s.matches("<section").count(), 2);
        assert_eq!(s.matches("</section>").count(), 2);
        assert_eq!(
            s.matches("</script>").count(),
            1,
            "the script cannot close itself"
        );
        assert!(s.ends_with("</html>\n"));
    }

    #[test]
    fn a_line_chart_breaks_at_gaps_and_maps_its_ends_to_the_axes() {
        let c = LineChart {
            title: "TTC".into(),
            y_label: "s".into(),
            x: vec![0.0, 1.0, 2.0, 3.0],
            series: vec![Series {
                name: "ttc".into(),
                colour: "#000",
                values: vec![4.0, f64::NAN, 2.0, 1.0],
                dashed: false,
            }],
            marks: vec![(2.0, "trigger".into())],
        };
        let s = c.svg("ttc").into_string();
        let d = s
            .split("class=\"series\"")
            .nth(1)
            .and_then(|r| r.split("d=\"").nth(1))
            .and_then(|r| r.split('"').next())
            .unwrap();
        assert_eq!(d.matches('M').count(), 2, "{d}");
        assert!(d.starts_with(&format!("M{LEFT:.1},")), "{d}");
        assert!(
            d.ends_with(&format!(
                ",{:.1}",
                TOP + (H - TOP - BOTTOM) * (1.0 - 1.0 / 4.2)
            )),
            "{d}"
        );
        assert_eq!(s.matches("<svg").count(), s.matches("</svg>").count());
        assert!(s.contains("class=\"cursor\""));
        assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    }
}

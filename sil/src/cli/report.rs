//! `sil report`: one static, self-contained HTML page of the studies' results (Table V beside
//! the paper's, V2X as it arrives, the encounters that must not brake, the fault sweep, the
//! NCAP grid) and a page per linked case, from the JSON the studies write, read back into the
//! studies' own types; the cheap studies are run when their JSON is missing.

use crate::cli::{load_config, run::case_html, Cli, CliError, CliResult, Command};
use clap::Parser as _;
use sil::report::html::{self, Html, Page};
use sil::report::{plot, Report};
use sil::studies::curves::Curve;
use sil::studies::families::report::FamilyReport;
use sil::studies::faults::report::FaultReport;
use sil::studies::ncap::{self, plot::grid_svg, NcapReport};
use sil::studies::reproduce::{reproduce, reproduce_v2x};
use sil::studies::sections::{self, Linker, STOP_AWARE_CONFIG};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Arguments of `sil report`.
#[derive(Debug, clap::Args)]
#[command(after_help = INPUTS_HELP)]
pub struct ReportArgs {
    /// The directory to write: `index.html`, `cases/*.html` (a page per linked case) and
    /// `inputs/` (the JSON and SVG of the studies run here, to reuse with `--inputs`).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// A directory of the studies' outputs to reuse (names below). Without it, or for a
    /// file missing there, `reproduce` (Table V and its worst crashes), `reproduce --v2x
    /// urban` and `ncap` are run here; the other sections say which command makes their
    /// input (or `--all` runs them too).
    #[arg(long, value_name = "DIR")]
    pub inputs: Option<PathBuf>,
    /// Configuration file for the studies run here (on top of the shipped defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// At most this many case pages (worst cases linked in order; the rest unlinked).
    #[arg(long, default_value_t = 40, value_name = "N")]
    pub max_cases: usize,
    /// Also run the slow studies whose JSON is missing, with their shipped configurations:
    /// `reproduce --v2x etsi`, `false-activations`, the V2X benefit curves
    /// (`sil/config/sweep_v2x.toml`) and the fault sweep (minutes: see below). Not with
    /// `--config` (those studies have their own files).
    #[arg(long, conflicts_with = "config")]
    pub all: bool,
}

/// The shipped sweep of the benefit curves, written beside the inputs for `--all`.
const SWEEP_V2X_TOML: &str = include_str!("../../config/sweep_v2x.toml");

/// The inputs `--inputs` may hold (`--help`).
const INPUTS_HELP: &str = "\
Inputs (in --inputs DIR; FIGURE.svg beside its JSON is embedded when present):
  reproduce.json (+ reproduce.svg)          sil reproduce --json reproduce.json --plot reproduce.svg
                                            [run here when missing, ~3 s]
  table_v_worst.json                        Table V's worst crash per configuration, to link
                                            [run here when missing: reproduce, ~3 s]
  reproduce_urban.json (+ reproduce_urban.svg)
                                            sil reproduce --v2x urban --json reproduce_urban.json
                                                --attribution-plot reproduce_urban.svg
                                            [run here when missing, ~10 s]
  reproduce_etsi.json                       sil reproduce --v2x etsi --json reproduce_etsi.json
                                            [--all: run here when missing, ~10 s]
  curves.json (+ curves.svg)                sil sweep --config sil/config/sweep_v2x.toml --out sweep.csv
                                                --plot curves.svg   [--all: run here when missing, ~4 min]
  false_activations.json (+ false_activations.svg)
                                            sil false-activations --json false_activations.json
                                                --plot false_activations.svg
                                            [--all: run here when missing, ~22 s]
  faults.json                               sil faults --json faults.json
                                            [--all: run here when missing, ~7 min]
  ncap.json (+ ncap.svg)                    sil ncap --json ncap.json --svg ncap.svg
                                            [run here when missing, ~0.1 s]
A section whose input is missing says so and names its command.";

/// Where an input came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Origin {
    Given,
    Computed,
    Missing,
}

/// One input's JSON and figure, and where it came from.
struct Input {
    name: &'static str,
    command: &'static str,
    origin: Origin,
    json: Option<(PathBuf, String)>,
    figure: Option<Html>,
}

impl Input {
    /// The input read back into its study's type.
    fn view<T: for<'de> serde::Deserialize<'de>>(&self) -> Result<Option<T>, CliError> {
        match &self.json {
            None => Ok(None),
            Some((path, text)) => {
                sections::parse(self.name, text)
                    .map(Some)
                    .map_err(|e| CliError::Input {
                        path: path.clone(),
                        why: e.source.to_string(),
                    })
            }
        }
    }
}

/// The inputs' directories: where to look, where to write what is computed.
struct Dirs {
    given: Option<PathBuf>,
    computed: PathBuf,
}

impl Dirs {
    /// `name.json` (and `name.svg`) from the inputs, else from what was computed.
    fn load(
        &self,
        name: &'static str,
        command: &'static str,
        caption: &str,
    ) -> Result<Input, CliError> {
        let mut origin = Origin::Missing;
        let mut json = None;
        let mut figure = None;
        for (dir, o) in [
            (self.given.as_deref(), Origin::Given),
            (Some(self.computed.as_path()), Origin::Computed),
        ] {
            let Some(dir) = dir else { continue };
            let path = dir.join(format!("{name}.json"));
            if !path.is_file() {
                continue;
            }
            let text = std::fs::read_to_string(&path).map_err(|e| CliError::read(&path, e))?;
            json = Some((path, text));
            figure = read_figure(&dir.join(format!("{name}.svg")), caption)?;
            origin = o;
            break;
        }
        Ok(Input {
            name,
            command,
            origin,
            json,
            figure,
        })
    }
}

/// The SVG at `path` as inline markup, if the file exists.
fn read_figure(path: &Path, caption: &str) -> Result<Option<Html>, CliError> {
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(path).map_err(|e| CliError::read(path, e))?;
    html::inline_svg(&text, caption)
        .map(Some)
        .map_err(|e| CliError::Input {
            path: path.to_owned(),
            why: e.0,
        })
}

/// Runs the cheap studies whose JSON is not among the inputs, into `dirs.computed`.
fn compute_missing(args: &ReportArgs, dirs: &Dirs) -> CliResult {
    let has = |name: &str| {
        dirs.given
            .as_ref()
            .is_some_and(|d| d.join(format!("{name}.json")).is_file())
    };
    let need_ideal = !has("reproduce");
    let need_worst = !has("table_v_worst");
    let need_urban = !has("reproduce_urban");
    let need_ncap = !has("ncap");
    if !(need_ideal || need_worst || need_urban || need_ncap || args.all) {
        return Ok(());
    }
    let cfg = load_config(args.config.as_deref())?;
    std::fs::create_dir_all(&dirs.computed).map_err(|e| CliError::write(&dirs.computed, e))?;
    let quiet = |_| {};
    if need_ideal || need_worst {
        println!("running reproduce (for Table V and its worst crashes)");
        let run = reproduce(&cfg, false, &quiet)?;
        if need_ideal {
            let json = dirs.computed.join("reproduce.json");
            std::fs::write(&json, run.report.to_json()).map_err(|e| CliError::write(&json, e))?;
            let svg = dirs.computed.join("reproduce.svg");
            plot::scenario_bars(&run.report, &svg).map_err(|e| CliError::plot(&svg, e))?;
        }
        let json = dirs.computed.join("table_v_worst.json");
        let worst = sections::worst_crashes(&run.direct);
        std::fs::write(&json, serde_json::to_string_pretty(&worst)? + "\n")
            .map_err(|e| CliError::write(&json, e))?;
    }
    if need_urban {
        println!("running reproduce --v2x urban (no reproduce_urban.json among the inputs)");
        let profile = sil::link::v2x_feed::load_profile("urban")?;
        let report = reproduce_v2x(&cfg, &profile, true, &quiet)?.report;
        let json = dirs.computed.join("reproduce_urban.json");
        std::fs::write(&json, report.to_json()).map_err(|e| CliError::write(&json, e))?;
        if let Some(a) = &report.attribution {
            let svg = dirs.computed.join("reproduce_urban.svg");
            a.draw(&svg).map_err(|e| CliError::plot(&svg, e))?;
        }
    }
    if need_ncap {
        println!("running ncap (no ncap.json among the inputs)");
        compute_ncap(&cfg, &dirs.computed)?;
    }
    if args.all {
        compute_slow(dirs, &has)?;
    }
    Ok(())
}

/// `--all`: the slow studies whose JSON is not among the inputs, each run as its own
/// subcommand would run it with its shipped configuration, into `dirs.computed`.
fn compute_slow(dirs: &Dirs, has: &dyn Fn(&str) -> bool) -> CliResult {
    let dir = &dirs.computed;
    if !has("reproduce_etsi") {
        println!("running reproduce --v2x etsi");
        let profile = sil::link::v2x_feed::load_profile("etsi")?;
        let cfg = load_config(None)?;
        let report = reproduce_v2x(&cfg, &profile, true, &|_| {})?.report;
        let json = dir.join("reproduce_etsi.json");
        std::fs::write(&json, report.to_json()).map_err(|e| CliError::write(&json, e))?;
    }
    if !has("false_activations") {
        println!("running false-activations");
        let json = dir.join("false_activations.json");
        let svg = dir.join("false_activations.svg");
        crate::cli::false_activations::false_activations(
            None,
            Some(&json),
            None,
            None,
            Some(&svg),
        )?;
    }
    if !has("curves") {
        println!("running the benefit curves' sweep (sil/config/sweep_v2x.toml)");
        let toml = dir.join("sweep_v2x.toml");
        std::fs::write(&toml, SWEEP_V2X_TOML).map_err(|e| CliError::write(&toml, e))?;
        let csv = dir.join("sweep_v2x.csv");
        let svg = dir.join("curves.svg");
        crate::cli::sweep::sweep(
            &toml,
            &csv,
            None,
            sil::config::Scalar::F32,
            false,
            Some(&svg),
        )?;
    }
    if !has("faults") {
        println!("running the fault sweep (minutes)");
        let json = dir.join("faults.json");
        crate::cli::faults::faults(None, Some(&json))?;
    }
    Ok(())
}

/// Runs the NCAP grid of `cfg` and writes `ncap.json` and its drawing `ncap.svg` into `dir`
/// (what `sil ncap --json ncap.json --svg ncap.svg` writes).
fn compute_ncap(cfg: &sil::model::config::SimConfig, dir: &Path) -> CliResult {
    let report = ncap::run(cfg, &|_| {}).map_err(crate::cli::ncap::cli_error)?;
    let json = dir.join("ncap.json");
    std::fs::write(&json, serde_json::to_string_pretty(&report)? + "\n")
        .map_err(|e| CliError::write(&json, e))?;
    let svg = dir.join("ncap.svg");
    grid_svg(&report, &svg).map_err(|e| CliError::plot(&svg, e))
}

/// The case pages the sections link: each command once, numbered in the order asked.
struct Cases {
    max: usize,
    pages: Vec<String>,
    index: HashMap<String, String>,
}

impl Cases {
    fn link(&mut self, command: &str) -> Option<String> {
        if let Some(href) = self.index.get(command) {
            return Some(href.clone());
        }
        if self.pages.len() >= self.max {
            return None;
        }
        let href = format!("cases/case-{:03}.html", self.pages.len() + 1);
        self.pages.push(command.to_owned());
        self.index.insert(command.to_owned(), href.clone());
        Some(href)
    }
}

/// The `sil run` arguments of a page's command (`--config stop_aware.toml` read from `dir`).
fn run_args(command: &str, dir: &Path) -> Result<crate::cli::RunArgs, CliError> {
    let words = command.split_whitespace().map(|w| {
        if w == STOP_AWARE_CONFIG {
            dir.join(w).to_string_lossy().into_owned()
        } else {
            w.to_owned()
        }
    });
    let bad = |why: String| CliError::Input {
        path: PathBuf::from("a linked case"),
        why: format!("`{command}` is not a `sil run` command: {why}"),
    };
    match Cli::try_parse_from(words) {
        Ok(Cli {
            command: Command::Run(args),
        }) => Ok(args),
        Ok(_) => Err(bad("another subcommand".into())),
        Err(e) => Err(bad(e.kind().to_string())),
    }
}

/// Writes every linked case's page into `out/cases/`.
fn write_cases(out: &Path, commands: &[String]) -> CliResult {
    let dir = out.join("cases");
    std::fs::create_dir_all(&dir).map_err(|e| CliError::write(&dir, e))?;
    if commands.iter().any(|c| c.contains(STOP_AWARE_CONFIG)) {
        let stop_aware = dir.join(STOP_AWARE_CONFIG);
        std::fs::write(&stop_aware, "[controller]\nstop_aware = true\n")
            .map_err(|e| CliError::write(&stop_aware, e))?;
    }
    for (k, cmd) in commands.iter().enumerate() {
        let args = run_args(cmd, &dir)?;
        let page = case_html(&args, Some(cmd))?;
        let path = dir.join(format!("case-{:03}.html", k + 1));
        std::fs::write(&path, page).map_err(|e| CliError::write(&path, e))?;
    }
    Ok(())
}

/// The table of the inputs: each one's origin and command (table `inputs`).
fn inputs_table(inputs: &[&Input]) -> Html {
    let rows: Vec<Vec<Html>> = inputs
        .iter()
        .map(|i| {
            vec![
                Html::text(&format!("{}.json", i.name)),
                Html::text(match i.origin {
                    Origin::Given => "given (--inputs)",
                    Origin::Computed => "run by sil report",
                    Origin::Missing => "not run",
                }),
                Html::text(if i.figure.is_some() { "yes" } else { "no" }),
                html::code(i.command),
            ]
        })
        .collect();
    html::table(
        "inputs",
        "What this page is made of",
        &["input", "origin", "figure", "made by"],
        &rows,
    )
}

/// `sil report`.
pub fn report(args: &ReportArgs) -> CliResult {
    let dirs = Dirs {
        given: args.inputs.clone(),
        computed: args.out.join("inputs"),
    };
    if let Some(d) = &dirs.given {
        if !d.is_dir() {
            return Err(CliError::Input {
                path: d.clone(),
                why: "--inputs must be a directory".into(),
            });
        }
    }
    std::fs::create_dir_all(&args.out).map_err(|e| CliError::write(&args.out, e))?;
    compute_missing(args, &dirs)?;
    let ideal = dirs.load(
        "reproduce",
        "sil reproduce --json reproduce.json --plot reproduce.svg",
        "Avoided crashes and severities per scenario, medium sensor set (sil reproduce --plot).",
    )?;
    let worst = dirs.load(
        "table_v_worst",
        "sil report (it runs reproduce for them when they are missing)",
        "",
    )?;
    let urban = dirs.load(
        "reproduce_urban",
        "sil reproduce --v2x urban --json reproduce_urban.json --attribution-plot reproduce_urban.svg",
        "Attribution of the medium set's 2-stage cases per scenario, urban profile.",
    )?;
    let etsi = dirs.load(
        "reproduce_etsi",
        "sil reproduce --v2x etsi --json reproduce_etsi.json",
        "",
    )?;
    let curves = dirs.load(
        "curves",
        "sil sweep --config sil/config/sweep_v2x.toml --out sweep.csv --plot curves.svg",
        "Benefit curves over loss, latency, GNSS error and penetration (sil sweep --plot).",
    )?;
    let fa = dirs.load(
        "false_activations",
        "sil false-activations --json false_activations.json --plot false_activations.svg",
        "Activations per 1,000 encounters that must not brake, paper and improved mode.",
    )?;
    let faults = dirs.load("faults", "sil faults --json faults.json", "")?;
    let ncap = dirs.load(
        "ncap",
        "sil ncap --json ncap.json --svg ncap.svg",
        "The NCAP grid.",
    )?;

    let mut cases = Cases {
        max: args.max_cases,
        pages: Vec::new(),
        index: HashMap::new(),
    };
    let mut page = Page::new("V2X-enhanced 2-stage brake: SIL report");
    page.intro(html::para(
        "The software-in-the-loop results of the V2X-enhanced 2-stage brake against the paper \
         (Zimmermann et al., Benefit evaluation of V2X-enhanced braking in view obstructed \
         crossing use cases). Linked cases open their own page: the crossing from above with a \
         time slider, and speed, deceleration, TTC, x_stop and x_crash over time.",
    ));
    let ideal_view: Option<Report> = ideal.view()?;
    let worst_view: Option<Vec<sections::WorstCrash>> = worst.view()?;
    let mut link = |c: &str| cases.link(c);
    page.section(
        "table-v",
        "Table V",
        match &ideal_view {
            Some(r) => sections::table_v(r, ideal.figure.clone(), worst_view.as_deref(), &mut link),
            None => html::not_run("Table V", ideal.command),
        },
    );
    let v2x = v2x_section(&ideal_view, &urban, &etsi, &curves, &mut link)?;
    page.section("v2x", "V2X as it arrives", v2x);
    page.section(
        "false-activations",
        "Encounters that must not brake",
        match fa.view::<FamilyReport>()? {
            Some(f) => sections::false_activations(&f, fa.figure.clone(), &mut link),
            None => html::not_run("The false-activation study", fa.command),
        },
    );
    page.section(
        "faults",
        "Faults and the fail-safe",
        match faults.view::<FaultReport>()? {
            Some(f) => sections::faults(&f),
            None => html::not_run("The fault sweep", faults.command),
        },
    );
    page.section(
        "ncap",
        "NCAP grid",
        match ncap.view::<NcapReport>()? {
            Some(n) => sections::ncap(&n, ncap.figure.clone()),
            None => html::not_run("The NCAP grid", ncap.command),
        },
    );
    page.section(
        "inputs",
        "Inputs",
        inputs_table(&[&ideal, &worst, &urban, &etsi, &curves, &fa, &faults, &ncap]),
    );
    let index = args.out.join("index.html");
    std::fs::write(&index, page.finish()).map_err(|e| CliError::write(&index, e))?;
    write_cases(&args.out, &cases.pages)?;
    println!(
        "report written to {} ({} case pages)",
        index.display(),
        cases.pages.len()
    );
    Ok(())
}

/// The V2X section: the profiles beside the ideal V2X, the attribution, the benefit curves.
fn v2x_section(
    ideal: &Option<Report>,
    urban: &Input,
    etsi: &Input,
    curves: &Input,
    link: &mut Linker<'_>,
) -> Result<Html, CliError> {
    let urban_view: Option<Report> = urban.view()?;
    let etsi_view: Option<Report> = etsi.view()?;
    let mut h = Html::markup("<h3>Profiles</h3>\n");
    match ideal {
        Some(i) => h.push(&sections::v2x_profiles(
            i,
            &[("urban", urban_view.as_ref()), ("etsi", etsi_view.as_ref())],
        )),
        None => h.push(&html::not_run(
            "Table V under the ideal V2X",
            "sil reproduce",
        )),
    }
    h.push(&Html::markup("<h3>Attribution</h3>\n"));
    match urban_view.as_ref().and_then(|u| u.attribution.as_ref()) {
        Some(a) => h.push(&sections::attribution(a, urban.figure.clone(), link)),
        None => h.push(&html::not_run("The attribution", urban.command)),
    }
    h.push(&Html::markup("<h3>Benefit curves</h3>\n"));
    match curves.view::<Vec<Curve>>()? {
        Some(cs) => h.push(&sections::curves(&cs, curves.figure.clone())),
        None => h.push(&html::not_run("The benefit curves", curves.command)),
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use crate::cli::{main_with, Cli};
    use clap::Parser;
    use std::path::{Path, PathBuf};

    /// Table V as `sil reproduce --json` writes it (the golden file: 12 configurations).
    const GOLDEN: &str = include_str!("../../../tests/golden/reproduce.json");

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sil-report-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The urban run: Table V's rows again, and one case that crashed only with V2X.
    fn urban() -> String {
        let mut v: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
        v["v2x"] = "urban".into();
        v["attribution"] = serde_json::json!({
            "profile": "urban",
            "rows": [{
                "configuration": "mid - 1.25 s", "sensor_set": "mid", "ttc_threshold_s": 1.25,
                "total": {"avoided_only_with_v2x": 10, "avoided_either_way": 20,
                          "crashed_either_way": 3, "crashed_only_with_v2x": 1},
                "per_scenario": {},
                "crashed_only_with_v2x": [{"scenario": 2, "ego_kph": 50.0, "opp_kph": 30.0, "impact_pct": 50.0}]
            }]
        });
        v.to_string()
    }

    /// A false-activation row of the improved mode and its worst case.
    const FAMILIES: &str = r#"{"rows":[{"mode":"improved","family":"yield","v2x":"ideal",
      "sensor_set":"min","system":"aeb","ttc_threshold_s":null,"encounters":12,"partial_activations":0,
      "aeb_activations":1,"partial_per_1000":0,"aeb_per_1000":83.3,
      "partial_by_source":{"v2x":0,"sensor":0,"fused":0},"contacts":0,"mean_brake_s":0.4,
      "mean_speed_lost_kph":6.0,"worst":[
      {"speed_lost_kph":6.0,"brake_s":0.4,"command":"sil run --scenario 2 --ego-kph 40 --opp-kph 30 --impact-pct 50 --encounter yield:3.5:0.5 --sensor min --system aeb"}]}],
      "trade":[]}"#;

    /// Table V's worst crash of one configuration (as `sil report` writes them).
    const WORST: &str = r#"[{"configuration":"min - 1.25 s","impact_kph":37.3,"sev_ego_pct":9.8,
      "sev_opp_pct":11.2,"command":"sil run --scenario 21 --ego-kph 60 --opp-kph 40 --impact-pct 25 --encounter paper --sensor min --system two_stage --ttc 1.25"}]"#;

    fn sil(args: &[&str]) -> Result<(), crate::cli::CliError> {
        main_with(Cli::try_parse_from(std::iter::once("sil").chain(args.iter().copied())).unwrap())
    }

    fn read(p: &Path) -> String {
        std::fs::read_to_string(p).unwrap()
    }

    #[test]
    fn the_page_holds_table_v_the_linked_cases_and_says_what_was_not_run() {
        let d = dir("page");
        let inputs = d.join("in");
        std::fs::create_dir_all(&inputs).unwrap();
        std::fs::write(inputs.join("reproduce.json"), GOLDEN).unwrap();
        std::fs::write(inputs.join("reproduce_urban.json"), urban()).unwrap();
        std::fs::write(inputs.join("false_activations.json"), FAMILIES).unwrap();
        std::fs::write(inputs.join("table_v_worst.json"), WORST).unwrap();
        std::fs::write(
            inputs.join("false_activations.svg"),
            "<?xml version=\"1.0\"?><svg xmlns=\"http://www.w3.org/2000/svg\"><path d=\"M0,0L1,1\"/></svg>",
        )
        .unwrap();
        let out = d.join("out");
        let (o, i) = (out.to_str().unwrap(), inputs.to_str().unwrap());
        sil(&["report", "--out", o, "--inputs", i]).unwrap();
        let index = read(&out.join("index.html"));
        let table_v = index.split("<table id=\"table-v\"").nth(1).unwrap();
        let body = table_v
            .split("<tbody>")
            .nth(1)
            .unwrap()
            .split("</tbody>")
            .next()
            .unwrap();
        assert_eq!(
            body.matches("<tr>").count(),
            12,
            "Table V's 12 configurations"
        );
        assert_eq!(
            index.matches("<svg").count(),
            index.matches("</svg>").count()
        );
        assert_eq!(
            index.matches("<svg").count(),
            2,
            "the one figure given and the NCAP grid drawn here"
        );
        let ncap = index.split("<section id=\"s-ncap\"").nth(1).unwrap();
        let ncap = ncap.split("</section>").next().unwrap();
        assert!(
            ncap.contains("<table id=\"ncap-scores\"") && ncap.contains("<svg"),
            "sil ncap run here, its scores and its grid: {ncap}"
        );
        assert!(index.contains("<td>ncap.json</td><td>run by sil report</td><td>yes</td>"));
        assert!(out.join("inputs/ncap.json").is_file() && out.join("inputs/ncap.svg").is_file());
        assert!(
            !index.contains("http:") && !index.contains("https:"),
            "no URL at all"
        );
        for missing in [
            "The benefit curves",
            "The fault sweep",
            "The per-scenario figure",
        ] {
            assert!(
                index.contains(&format!("{missing} not run: make it with")),
                "{missing}"
            );
        }
        let links: Vec<&str> = index
            .split("<a href=\"cases/")
            .skip(1)
            .map(|s| s.split('"').next().unwrap())
            .collect();
        assert_eq!(
            links,
            ["case-001.html", "case-002.html", "case-003.html"],
            "Table V's worst crash, the harmed case, the worst encounter"
        );
        let crash = read(&out.join("cases/case-001.html"));
        assert!(crash.contains("contact at "), "the worst crash crashes");
        let harmed = read(&out.join("cases/case-002.html"));
        assert!(harmed.contains("--v2x urban") && harmed.contains("id=\"slider\""));
        let worst = read(&out.join("cases/case-003.html"));
        assert!(
            worst.contains("--config stop_aware.toml"),
            "the improved mode replays stop-aware"
        );
        assert!(worst.contains("Yield"));
        for page in [&crash, &harmed, &worst] {
            assert_eq!(
                page.matches("<svg").count(),
                5,
                "the top view and four charts"
            );
            assert!(!page.contains("http:") && !page.contains("https:"));
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn all_runs_the_shipped_studies_so_it_takes_no_config() {
        use crate::cli::tests::parse;
        use crate::cli::Command;
        let Ok(Cli {
            command: Command::Report(a),
        }) = parse(&["report", "--out", "r", "--all"])
        else {
            panic!("--all parses");
        };
        assert!(a.all && a.config.is_none());
        assert!(parse(&["report", "--out", "r"]).is_ok_and(|c| matches!(
            c.command,
            Command::Report(ref a) if !a.all
        )));
        let e = parse(&["report", "--out", "r", "--all", "--config", "c.toml"]).unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::ArgumentConflict);
    }

    #[test]
    fn a_broken_input_is_named_and_inputs_must_be_a_directory() {
        let d = dir("broken");
        std::fs::write(d.join("reproduce.json"), GOLDEN).unwrap();
        std::fs::write(d.join("reproduce_urban.json"), GOLDEN).unwrap();
        std::fs::write(d.join("table_v_worst.json"), "[]").unwrap();
        std::fs::write(d.join("faults.json"), "{\"rows\": 1}").unwrap();
        let out = d.join("out");
        let e = sil(&[
            "report",
            "--out",
            out.to_str().unwrap(),
            "--inputs",
            d.to_str().unwrap(),
        ])
        .unwrap_err()
        .report();
        assert!(e.contains("faults.json: invalid type: integer `1`"), "{e}");
        let e = sil(&[
            "report",
            "--out",
            out.to_str().unwrap(),
            "--inputs",
            "no/such/dir",
        ])
        .unwrap_err()
        .report();
        assert_eq!(e, "no/such/dir: --inputs must be a directory");
        let _ = std::fs::remove_dir_all(&d);
    }
}

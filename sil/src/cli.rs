//! The `sil` command line: `reproduce`, `run`, `sweep`.

use crate::config::{Config, SensorSet, System};
use crate::report::{defaults_in_force, CanComparison, Report};
use crate::runner::{run_all_over, Transport};
use crate::scenarios::cases;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Software-in-the-loop harness of the V2X-enhanced 2-stage brake.
#[derive(Debug, Parser)]
#[command(name = "sil", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// All configurations of Table V against the paper.
    Reproduce {
        /// Configuration file read on top of the shipped defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write the report as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Draw the per-scenario comparison (medium sensor set) as SVG.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Also run every configuration over CAN and report its KPI differences to the
        /// direct run (JSON: `can`).
        #[arg(long)]
        can: bool,
    },
    /// One case, with its timeline.
    Run(RunArgs),
    /// Any set of cases from a file, one CSV row per case.
    Sweep {
        /// Configuration file with a `[sweep]` table.
        #[arg(long)]
        config: PathBuf,
        /// CSV output.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Arguments of `sil run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario number (1…35).
    #[arg(long)]
    pub scenario: u32,
    /// Ego speed (km/h).
    #[arg(long)]
    pub ego_kph: f64,
    /// Opponent speed (km/h).
    #[arg(long)]
    pub opp_kph: f64,
    /// Unbraked impact location (% of the opponent's length from its front).
    #[arg(long)]
    pub impact_pct: f64,
    /// Onboard sensor set.
    #[arg(long, value_enum)]
    pub sensor: SensorArg,
    /// System.
    #[arg(long, value_enum)]
    pub system: SystemArg,
    /// Stage 1's TTC threshold (s), two_stage only (default 1.5).
    #[arg(long)]
    pub ttc: Option<f64>,
    /// Configuration file read on top of the shipped defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write the timeline and outcome as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the crossing from above as SVG.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Drive the controller only through CAN frames.
    ///
    /// The world encodes its inputs into frames, the controller's adapter decodes them, the
    /// controller steps, and its request is encoded and decoded by the brake system, which
    /// brakes as decoded (see can_dbc/README.md).
    #[arg(long)]
    pub can: bool,
    /// Write the case's bus traffic as a candump log (implies --can).
    ///
    /// One line per frame, e.g. `(1700000000.010000) can0 1A0#0011223344556677`, in
    /// transmission order. Per 10 ms slot k: the world's frames (EgoMotion, EgoPose,
    /// DriverInputs, SensorListHeader and V2xListHeader, each header followed by an A and a
    /// B frame per reported object), then the controller's BrakeRequest and
    /// ControllerStatus: 7 frames plus 2 per reported object. Every
    /// frame of slot k is stamped with the slot time, 1700000000 s + k × 10 ms. Check a log
    /// with `ci/cantools.sh F`.
    #[arg(long, value_name = "F")]
    pub candump: Option<PathBuf>,
}

impl RunArgs {
    /// Whether the case runs over CAN (`--can`, or implied by `--candump`).
    pub fn over_can(&self) -> bool {
        self.can || self.candump.is_some()
    }
}

/// Sensor set on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SensorArg {
    /// Minimal.
    Min,
    /// Medium.
    Mid,
    /// Premium.
    Prem,
}

impl From<SensorArg> for SensorSet {
    fn from(s: SensorArg) -> SensorSet {
        match s {
            SensorArg::Min => SensorSet::Min,
            SensorArg::Mid => SensorSet::Mid,
            SensorArg::Prem => SensorSet::Prem,
        }
    }
}

/// System on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SystemArg {
    /// AEB only.
    Aeb,
    /// 2-stage brake.
    #[value(name = "two_stage")]
    TwoStage,
}

impl From<SystemArg> for System {
    fn from(s: SystemArg) -> System {
        match s {
            SystemArg::Aeb => System::Aeb,
            SystemArg::TwoStage => System::TwoStage,
        }
    }
}

/// Any error of a command, as text for the user.
pub type CliResult = Result<(), Box<dyn std::error::Error>>;

/// Runs the command line.
pub fn main_with(cli: Cli) -> CliResult {
    match cli.command {
        Command::Reproduce {
            config,
            json,
            plot,
            can,
        } => reproduce(config.as_deref(), json.as_deref(), plot.as_deref(), can),
        Command::Run(args) => crate::cli_run::run(&args),
        Command::Sweep { config, out } => crate::cli_run::sweep(&config, &out),
    }
}

/// Loads `--config` or the defaults.
pub fn load_config(path: Option<&Path>) -> Result<Config, Box<dyn std::error::Error>> {
    Ok(match path {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    })
}

/// A progress bar on a terminal, nothing otherwise.
pub fn progress_bar(total: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} cases ({eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Runs every configuration of the config and builds the report; with `can`, runs them
/// over CAN as well and adds the comparison.
pub fn reproduce_report(
    cfg: &Config,
    can: bool,
    bar: &ProgressBar,
) -> Result<Report, Box<dyn std::error::Error>> {
    let all = cases(cfg);
    let (runs, wall) = timed_run(cfg, &all, Transport::Direct, bar)?;
    let mut report = Report::new(cfg, &runs, wall);
    if can {
        // The CAN pass only compares KPIs: timing its steps would cost ~10 % and show nothing.
        let mut untimed = cfg.clone();
        untimed.timing.enabled = false;
        let (can_runs, can_wall) = timed_run(&untimed, &all, Transport::Can, bar)?;
        report.can = Some(CanComparison::new(&report, &runs, &can_runs, can_wall));
    }
    Ok(report)
}

/// All configurations of the config over `transport`, and the wall time (s).
fn timed_run(
    cfg: &Config,
    all: &[crate::scenarios::Case],
    transport: Transport,
    bar: &ProgressBar,
) -> Result<(Vec<crate::runner::ConfigRun>, f64), Box<dyn std::error::Error>> {
    let start = Instant::now();
    let runs = run_all_over(cfg, &cfg.configurations, all, transport, &|n| bar.inc(n))?;
    Ok((runs, start.elapsed().as_secs_f64()))
}

fn reproduce(
    config: Option<&Path>,
    json: Option<&Path>,
    plot: Option<&Path>,
    can: bool,
) -> CliResult {
    let cfg = load_config(config)?;
    let passes = if can { 2 } else { 1 };
    let total = (cases(&cfg).len() * cfg.configurations.len() * passes) as u64;
    let bar = progress_bar(total);
    let report = reproduce_report(&cfg, can, &bar)?;
    bar.finish_and_clear();
    println!("{}", report.table());
    if let Some(c) = &report.can {
        println!("{}", c.table());
    }
    println!("{}", report.timing_table());
    println!("{}", defaults_in_force(&cfg, &cfg.configurations));
    if let Some(p) = json {
        std::fs::write(p, report.to_json())?;
    }
    if let Some(p) = plot {
        crate::plot::scenario_bars(&report, p)?;
    }
    Ok(())
}

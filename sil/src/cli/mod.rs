//! The `sil` command line: arguments, errors, and the subcommands `reproduce`, `run`,
//! `sweep` and `merge`. It is the binary's own code: the library never depends on it.

mod error;
mod merge;
mod reproduce;
mod run;
mod sweep;

pub use error::CliError;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sil::config::{Config, SensorSet, System};
use sil::run::shard::Shard;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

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
        /// Run only shard K of N (1 ≤ K ≤ N) and write its manifest beside the CSV
        /// (`OUT.manifest.json`).
        ///
        /// The rows (configuration-major, as the CSV lists them) are cut into N contiguous
        /// ranges of about equal expected cost (controller slots: the contact time plus the
        /// opponent's crossing). `sil merge` puts the shards back together into exactly the
        /// file of the unsharded sweep.
        #[arg(long, value_name = "K/N")]
        shard: Option<Shard>,
    },
    /// Shards of `sil sweep --shard K/N` into the file of the unsharded sweep.
    ///
    /// Refuses shards of another configuration, missing or duplicated rows, and CSVs whose
    /// row count is not their manifest's; the message names the file and the rows.
    Merge {
        /// The merged CSV.
        #[arg(long)]
        out: PathBuf,
        /// The shards' CSVs (each with its `.manifest.json` beside it), in any order.
        #[arg(required = true, value_name = "SHARD")]
        shards: Vec<PathBuf>,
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

/// What a command ends with.
pub type CliResult = Result<(), CliError>;

/// Runs the command line.
pub fn main_with(cli: Cli) -> CliResult {
    match cli.command {
        Command::Reproduce {
            config,
            json,
            plot,
            can,
        } => reproduce::reproduce(config.as_deref(), json.as_deref(), plot.as_deref(), can),
        Command::Run(args) => run::run(&args),
        Command::Sweep { config, out, shard } => sweep::sweep(&config, &out, shard),
        Command::Merge { out, shards } => merge::merge(&out, &shards),
    }
}

/// Loads `--config` or the defaults.
fn load_config(path: Option<&Path>) -> Result<Config, CliError> {
    Ok(match path {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    })
}

/// A progress bar on a terminal, nothing otherwise.
fn progress_bar(total: u64) -> ProgressBar {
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

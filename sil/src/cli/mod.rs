//! The `sil` command line: arguments, errors, and the subcommands `reproduce`, `run`,
//! `sweep`, `merge`, `b2b`, `false-activations`, `faults`, `ncap`, `attacks`, `rsu`,
//! `export` and `report`. It is the
//! binary's own code: the library never depends on it.

mod attacks;
mod b2b;
mod error;
mod export;
mod false_activations;
mod faults;
mod merge;
mod ncap;
mod report;
mod reproduce;
mod rsu;
mod run;
mod sweep;

pub use error::CliError;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sil::config::{Config, Scalar, SensorSet, System};
use sil::model::limits;
use sil::studies::shard::Shard;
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
// Parsed once per process: the size of its largest variant (`sil run`'s arguments) costs
// nothing, boxing it would only clutter the matches.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// All configurations of Table V against the paper.
    Reproduce(ReproduceArgs),
    /// One case, with its timeline (every slot stepped and shown).
    Run(RunArgs),
    /// Any set of cases from a file, one CSV row per case.
    Sweep {
        /// Configuration file with a `[sweep]` table (with `--distribution`: any
        /// configuration, read on top of the shipped defaults; its systems are run).
        #[arg(long, required_unless_present = "distribution")]
        config: Option<PathBuf>,
        /// The cases of an OpenSCENARIO `ParameterValueDistribution` (deterministic
        /// distribution sets, every combination, the first parameter outermost) over its
        /// scenario file (or `--xosc`), instead of the `[sweep]` table.
        #[arg(long, value_name = "D.xosc", conflicts_with_all = ["shard", "plot"])]
        distribution: Option<PathBuf>,
        /// The scenario file the distribution varies (default: its `ScenarioFile`, relative
        /// to the distribution's directory).
        #[arg(long, value_name = "F.xosc", requires = "distribution")]
        xosc: Option<PathBuf>,
        /// CSV output.
        #[arg(long)]
        out: PathBuf,
        /// Step the controller in every slot (same rows, slower).
        #[arg(long)]
        every_slot: bool,
        /// The controller's scalar (as for `reproduce`).
        #[arg(long, value_enum, default_value = "f32")]
        scalar: Scalar,
        /// Run only shard K of N (1 ≤ K ≤ N) and write its manifest beside the CSV
        /// (`OUT.manifest.json`).
        ///
        /// The cases are cut into N contiguous ranges of about equal expected cost
        /// (controller slots: the contact time plus the opponent's crossing); a shard runs its
        /// cases for every configuration. `sil merge` puts the shards back together into
        /// exactly the file of the unsharded sweep.
        #[arg(long, value_name = "K/N")]
        shard: Option<Shard>,
        /// Draw the benefit curves of a sweep with V2X axes (`[sweep.v2x]`) as SVG: per
        /// axis, avoided crashes and both severities of the medium set's 2-stage
        /// configurations, mean and 95 % interval over the seeds; their values beside it
        /// (`F.json`). Not with `--shard`.
        #[arg(long, value_name = "F")]
        plot: Option<PathBuf>,
    },
    /// The fixed-point controller back to back with the f32 one on every case of Table V.
    B2b {
        /// Configuration file read on top of the shipped defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write the report (every differing case included) as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Drive both controllers only through CAN frames.
        #[arg(long)]
        can: bool,
        /// List at most this many differing cases.
        #[arg(long, default_value_t = 20)]
        list: usize,
    },
    /// Encounters that must not brake (gap acceptance, yielding opponents): how often each
    /// stage fires in them, per family and configuration, in the paper's mode and the
    /// improved (stop-aware) one, beside Table V in both.
    FalseActivations {
        /// Configuration file with a `[families]` table, on top of the shipped defaults
        /// (default: `sil/config/families.toml`).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write the rows (and each row's worst encounters) as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// The 2-stage systems' V2X (as for `reproduce`; default `ideal`).
        #[arg(long, value_name = "PROFILE")]
        v2x: Option<String>,
        /// The GNSS σ per axis (m, 0…3) of a CAM-chain `--v2x` profile instead of its own.
        #[arg(long, value_name = "M", allow_negative_numbers = true, value_parser = number)]
        gnss_sigma_m: Option<f64>,
        /// Draw stage 1's and the AEB's activations per 1,000 encounters, per family and
        /// configuration, paper mode beside improved mode (SVG); with `--trade`, the
        /// trade-off chart.
        #[arg(long, value_name = "F.svg")]
        plot: Option<PathBuf>,
        /// The trade-off chart instead: per setting of `[trade]` (the `--config` file's, else
        /// `sil/config/trade.toml`), Table V's avoided % against false activations per 1,000
        /// over every family under each of its V2X profiles, and the Pareto front. A long run
        /// (`docs/results.md`).
        #[arg(long, conflicts_with_all = ["v2x", "gnss_sigma_m"])]
        trade: bool,
    },
    /// The fault sweep: every fault of the CAN link's injector at its rates and durations,
    /// on Table V's cases and the encounters that must not brake, beside the fault-free run.
    ///
    /// Exits non-zero when a corrupted frame got through the CRC or the AEB fired without a
    /// sensor object.
    Faults {
        /// Configuration file with a `[faults]` table, on top of the shipped defaults
        /// (default: `sil/config/faults.toml`).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write the rows as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// The Euro NCAP Car-to-Car crossing grid (CCCscp, VUT and target 20–80 km/h) of the
    /// medium set's AEB and 2-stage configurations, unobstructed and behind a building, with
    /// the protocol's points.
    Ncap {
        /// Configuration file read on top of the shipped defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write the rows and scores as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Draw the coloured grids (SVG).
        #[arg(long, value_name = "F.svg")]
        svg: Option<PathBuf>,
    },
    /// V2X attacks on the paper's crossings (outsiders: unsigned, wrong key, self-signed,
    /// expired, wrong PSID, replays; insiders with a valid ticket: ghost, position and speed
    /// lies, eventual stop, Sybil, flood) under each defence (none, signatures,
    /// signatures+checks), over the 2-stage configurations; and what each defence costs the
    /// genuine opponents of Table V.
    Attacks(attacks::AttacksArgs),
    /// Collective perception: Table V's cases of the medium set's 2-stage configurations
    /// under CAM only, CPM only (a roadside unit at the crossing, ETSI TS 103 324) and CAM +
    /// CPM at penetration 0, 0.5 and 1, and every case attributed to the source that avoided
    /// it (or that made it crash).
    Rsu(rsu::RsuArgs),
    /// One static, self-contained HTML page of the studies' results (`DIR/index.html`), and a
    /// page per linked case, from the JSON the studies write.
    Report(report::ReportArgs),
    /// A case as an OpenSCENARIO XML 1.2 file and its OpenDRIVE 1.7 road network (`F.xodr`
    /// beside `F.xosc`), or with `--catalogue DIR` every scenario as a parameterised file with
    /// the distribution of the paper's variations.
    Export(ExportArgs),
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

/// Arguments of `sil export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The scenario file to write (`.xosc`; its road network goes beside it as `.xodr`).
    #[arg(
        long,
        required_unless_present = "catalogue",
        conflicts_with = "catalogue"
    )]
    pub out: Option<PathBuf>,
    /// Scenario number (1…35).
    #[arg(long, required_unless_present = "catalogue")]
    pub scenario: Option<u32>,
    /// Ego speed (km/h), 0 < v ≤ 360.
    #[arg(long, allow_negative_numbers = true, value_parser = ego_kph, required_unless_present = "catalogue")]
    pub ego_kph: Option<f64>,
    /// Opponent speed (km/h), 0 < v ≤ 360.
    #[arg(long, allow_negative_numbers = true, value_parser = opp_kph, required_unless_present = "catalogue")]
    pub opp_kph: Option<f64>,
    /// Unbraked impact location (% of the opponent's length from its front), 0…100.
    #[arg(long, allow_negative_numbers = true, value_parser = impact_pct, required_unless_present = "catalogue")]
    pub impact_pct: Option<f64>,
    /// How the opponent moves, as for `sil run`.
    #[arg(long, default_value = "paper", allow_hyphen_values = true, value_parser = limits::parse_encounter)]
    pub encounter: sil::model::scenarios::Encounter,
    /// Write every scenario to this directory: `scenario_NN.xosc` (speeds and impact location
    /// as parameters), `scenario_NN.xodr` and `scenario_NN_variations.xosc` (the
    /// `ParameterValueDistribution` of the configuration's variation lists).
    #[arg(long, value_name = "DIR")]
    pub catalogue: Option<PathBuf>,
    /// Configuration file read on top of the shipped defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// Arguments of `sil reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Configuration file read on top of the shipped defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Write the report as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the per-scenario comparison (medium sensor set) as SVG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also run every configuration over CAN and report its KPI differences to the
    /// direct run (JSON: `can`).
    #[arg(long)]
    pub can: bool,
    /// Step the controller in every slot and time every step (the slot-by-slot run;
    /// same results, slower). Without it, slots in which the controller provably idles
    /// are not stepped and one step in `timing.sample_every` is timed.
    #[arg(long)]
    pub every_slot: bool,
    /// The controller's scalar: `f32`, or `fixed` (Q32.32, inputs converted at the
    /// controller's boundary, outputs back to `f32`; prints its saturations).
    #[arg(long, value_enum, default_value = "f32")]
    pub scalar: Scalar,
    /// The 2-stage rows' V2X: a shipped profile (`ideal`, the default and the paper's;
    /// `etsi`; `urban`) or a profile file. A CAM-chain profile also runs every 2-stage case
    /// without V2X and classes it (attribution). Not with `--can`.
    #[arg(long, value_name = "PROFILE")]
    pub v2x: Option<String>,
    /// What guards the on-board unit of a CAM-chain `--v2x` profile, instead of the
    /// profile's own: `none`, `signatures` (ETSI TS 103 097) or `signatures+checks` (and the
    /// misbehaviour checks).
    #[arg(long, value_name = "D", value_parser = sil::link::v2x_feed::parse_defence)]
    pub defence: Option<v2x::credentials::Defence>,
    /// Attribution under the ideal profile too (chain profiles have it by default).
    #[arg(long, conflicts_with = "no_attribution")]
    pub attribution: bool,
    /// No attribution under a chain profile (Table V alone: what `--v2x` itself costs).
    #[arg(long)]
    pub no_attribution: bool,
    /// Draw the attribution of the medium set per scenario as SVG (with attribution only).
    #[arg(long, value_name = "F")]
    pub attribution_plot: Option<PathBuf>,
}

/// Arguments of `sil run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario number (1…35).
    #[arg(long, required_unless_present = "xosc")]
    pub scenario: Option<u32>,
    /// Ego speed (km/h), 0 < v ≤ 360.
    #[arg(long, allow_negative_numbers = true, value_parser = ego_kph, required_unless_present = "xosc")]
    pub ego_kph: Option<f64>,
    /// Opponent speed (km/h), 0 < v ≤ 360.
    #[arg(long, allow_negative_numbers = true, value_parser = opp_kph, required_unless_present = "xosc")]
    pub opp_kph: Option<f64>,
    /// Unbraked impact location (% of the opponent's length from its front), 0…100.
    #[arg(long, allow_negative_numbers = true, value_parser = impact_pct, required_unless_present = "xosc")]
    pub impact_pct: Option<f64>,
    /// The case from an OpenSCENARIO file instead (what `sil export` writes, or its
    /// hand-written shape); its start positions may imply another `world.contact_time_s`.
    #[arg(long, value_name = "F.xosc", conflicts_with_all = ["scenario", "ego_kph", "opp_kph", "impact_pct", "encounter"])]
    pub xosc: Option<PathBuf>,
    /// How the opponent moves: `paper`, `gap:PET` or `yield:DECEL:GAP` (see `sil
    /// false-activations`).
    #[arg(long, default_value = "paper", allow_hyphen_values = true, value_parser = limits::parse_encounter)]
    pub encounter: sil::model::scenarios::Encounter,
    /// Onboard sensor set.
    #[arg(long, value_enum)]
    pub sensor: SensorSet,
    /// System.
    #[arg(long, value_enum)]
    pub system: System,
    /// Stage 1's TTC threshold (s), two_stage only (default 1.5), 0 < t ≤ the prediction
    /// horizon.
    #[arg(long, allow_negative_numbers = true, value_parser = ttc_s)]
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
    /// Write the case's page: one self-contained HTML file with the crossing from above at a
    /// time slider's moment, and speed, deceleration, TTC, x_stop and x_crash over time.
    #[arg(long, value_name = "F")]
    pub html: Option<PathBuf>,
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
    /// DriverInputs, SensorListHeader and V2xListHeader, each header followed per reported
    /// object by its A, B and C frames, and a V2X object's D), then the controller's
    /// BrakeRequest and ControllerStatus: 7 frames plus 3 per sensor and 4 per V2X object. Every
    /// frame of slot k is stamped with the slot time, 1700000000 s + k × 10 ms. Check a log
    /// with `ci/cantools.sh F`.
    #[arg(long, value_name = "F")]
    pub candump: Option<PathBuf>,
    /// The controller's scalar (as for `reproduce`).
    #[arg(long, value_enum, default_value = "f32")]
    pub scalar: Scalar,
    /// The V2X (two_stage): a shipped profile (`ideal`, the default; `etsi`; `urban`) or a
    /// profile file. With a CAM-chain profile every CAM sent, lost or received is on the
    /// timeline, in the JSON (`cams`) and on the drawing.
    #[arg(long, value_name = "PROFILE")]
    pub v2x: Option<String>,
    /// Write one CSV row per CAM event: `t_s,station_id,event,uper_hex` (event = sent, lost,
    /// received, or refused:WHY; the same UPER bytes for a CAM's sent and received rows),
    /// then `secured_hex,tbs_hex,signer_cert_hex,signature_hex,public_key_hex` when the
    /// station signed it (ETSI TS 103 097; empty for a bare CAM). Needs a CAM-chain `--v2x`
    /// profile.
    #[arg(long, value_name = "F")]
    pub cam_log: Option<PathBuf>,
    /// Write one CSV row per CPM event of the roadside unit: `t_s,station_id,event,uper_hex`
    /// (event = sent, lost, received, stale, malformed or refused:WHY; `uper_hex` the whole
    /// CPM, ETSI TS 103 324). Needs a `--v2x` profile with a roadside unit (`urban-rsu`,
    /// `rsu-only` or a file).
    #[arg(long, value_name = "F")]
    pub cpm_log: Option<PathBuf>,
    /// Messages received as if from the air: a CSV of `t_s,hex` rows (the bytes as received:
    /// a bare CAM or an ETSI TS 103 097 secured message), each handed to the on-board unit in
    /// the first slot at or after its time. What the unit did with each (`injected`, then
    /// `received`, `malformed`, `stale` or why it was dropped) is on the timeline, in the
    /// JSON and the CAM log. Needs a CAM-chain `--v2x` profile.
    #[arg(long, value_name = "F")]
    pub inject: Option<PathBuf>,
    /// What guards the on-board unit of a CAM-chain `--v2x` profile, instead of the
    /// profile's own: `none`, `signatures` or `signatures+checks` (as for `reproduce`).
    #[arg(long, value_name = "D", value_parser = sil::link::v2x_feed::parse_defence)]
    pub defence: Option<v2x::credentials::Defence>,
    /// A V2X attack: the genuine opponent crosses 2 s ahead and an attacker of this kind
    /// sends (`sil attacks` lists the kinds); the same as `--encounter attack:KIND`. What it
    /// sent, what the unit dropped and why is on the timeline. Needs a CAM-chain `--v2x`.
    #[arg(long, value_name = "KIND", conflicts_with = "encounter", value_parser = attack_kind)]
    pub attack: Option<sil::schema::AttackKind>,
    /// The GNSS σ per axis (m, 0…3) of a CAM-chain `--v2x` profile instead of its own (as
    /// `sil false-activations --gnss-sigma-m` runs it).
    #[arg(long, value_name = "M", allow_negative_numbers = true, value_parser = number)]
    pub gnss_sigma_m: Option<f64>,
    /// Inject a fault on the CAN link (implies --can), as `sil faults` does: `drop:P`,
    /// `delay:P:MAX_CYCLES`, `duplicate:P`, `bit_flip:P`, `silence:MESSAGE:MS`,
    /// `frozen_counter:MESSAGE`, `frozen_speed`, `actuator_dead`.
    #[arg(long, value_name = "FAULT", value_parser = sil::studies::faults::parse_fault)]
    pub fault: Option<sil::studies::faults::Setting>,
    /// The seed the fault's random choices come from (the shipped sweep's by default, so a
    /// case of `sil faults` replays as it ran there).
    #[arg(long, value_name = "N", default_value_t = 2026)]
    pub fault_seed: u64,
}

impl RunArgs {
    /// Whether the case runs over CAN (`--can`, or implied by `--candump` or `--fault`).
    pub fn over_can(&self) -> bool {
        self.can || self.candump.is_some() || self.fault.is_some()
    }
}

/// What a command ends with.
pub type CliResult = Result<(), CliError>;

/// Runs the command line.
pub fn main_with(cli: Cli) -> CliResult {
    match cli.command {
        Command::Reproduce(args) => reproduce::reproduce(&args),
        Command::Run(args) => run::run(&args),
        Command::Sweep {
            config,
            distribution: Some(d),
            xosc,
            out,
            scalar,
            every_slot,
            ..
        } => sweep::sweep_distribution(
            &d,
            xosc.as_deref(),
            config.as_deref(),
            &out,
            scalar,
            every_slot,
        ),
        Command::Sweep {
            config,
            out,
            scalar,
            every_slot,
            shard,
            plot,
            ..
        } => match config {
            Some(c) => sweep::sweep(&c, &out, shard, scalar, every_slot, plot.as_deref()),
            None => Err(CliError::Usage(
                "sil sweep needs --config or --distribution",
            )),
        },
        Command::B2b {
            config,
            json,
            can,
            list,
        } => b2b::b2b(config.as_deref(), json.as_deref(), can, list),
        Command::Merge { out, shards } => merge::merge(&out, &shards),
        Command::Export(args) => export::export(&args),
        Command::FalseActivations {
            config,
            json,
            plot,
            trade: true,
            ..
        } => {
            false_activations::trade_chart_run(config.as_deref(), json.as_deref(), plot.as_deref())
        }
        Command::FalseActivations {
            config,
            json,
            v2x,
            gnss_sigma_m,
            plot,
            trade: false,
        } => false_activations::false_activations(
            config.as_deref(),
            json.as_deref(),
            v2x.as_deref(),
            gnss_sigma_m,
            plot.as_deref(),
        ),
        Command::Faults { config, json } => faults::faults(config.as_deref(), json.as_deref()),
        Command::Ncap { config, json, svg } => {
            ncap::ncap(config.as_deref(), json.as_deref(), svg.as_deref())
        }
        Command::Report(args) => report::report(&args),
        Command::Attacks(args) => attacks::attacks(&args),
        Command::Rsu(args) => rsu::rsu(&args),
    }
}

/// Loads `--config` or the defaults.
/// A number as the command line gives it.
fn number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("`{s}` is not a number"))
}

/// `--ego-kph`: a speed the world accepts ([`limits::speed_kph`]).
fn ego_kph(s: &str) -> Result<f64, String> {
    limits::speed_kph("ego speed", number(s)?).map_err(|e| e.to_string())
}

/// `--opp-kph`: a speed the world accepts.
fn opp_kph(s: &str) -> Result<f64, String> {
    limits::speed_kph("opponent speed", number(s)?).map_err(|e| e.to_string())
}

/// `--impact-pct`: 0–100 % of the opponent's length.
fn impact_pct(s: &str) -> Result<f64, String> {
    limits::impact_pct(number(s)?).map_err(|e| e.to_string())
}

/// `--ttc`: a positive, finite time; its upper bound, the prediction horizon, is the
/// controller parameters' to check.
fn ttc_s(s: &str) -> Result<f64, String> {
    let t = number(s)?;
    if limits::ttc_threshold(System::TwoStage, Some(t)).is_ok() {
        Ok(t)
    } else {
        Err(format!(
            "{t} is not a valid TTC threshold: a finite number of seconds, 0 < t ≤ the prediction horizon (controller.horizon, 5 s by default)"
        ))
    }
}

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

/// An attack kind by name.
pub(crate) fn attack_kind(name: &str) -> Result<sil::schema::AttackKind, String> {
    v2x::attack::parse_kind(name).map_err(|e| e.to_string())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The command line `sil ARGS…` parsed (the tests of every subcommand use it).
    pub(crate) fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("sil").chain(args.iter().copied()))
    }

    #[test]
    fn scalar_defaults_to_f32_and_takes_fixed() {
        match parse(&["reproduce"]).unwrap().command {
            Command::Reproduce(a) => {
                assert_eq!(a.scalar, Scalar::F32);
                assert_eq!(a.v2x, None);
            }
            c => panic!("{c:?}"),
        }
        match parse(&["reproduce", "--scalar", "fixed", "--can"])
            .unwrap()
            .command
        {
            Command::Reproduce(a) => {
                assert_eq!(a.scalar, Scalar::Fixed);
                assert!(a.can);
            }
            c => panic!("{c:?}"),
        }
        match parse(&[
            "sweep", "--config", "s.toml", "--out", "o.csv", "--scalar", "fixed",
        ])
        .unwrap()
        .command
        {
            Command::Sweep { scalar, .. } => assert_eq!(scalar, Scalar::Fixed),
            c => panic!("{c:?}"),
        }
        let run = [
            "run",
            "--scenario",
            "2",
            "--ego-kph",
            "50",
            "--opp-kph",
            "30",
            "--impact-pct",
            "50",
            "--sensor",
            "mid",
            "--system",
            "two_stage",
        ];
        match parse(&run).unwrap().command {
            Command::Run(a) => assert_eq!(a.scalar, Scalar::F32),
            c => panic!("{c:?}"),
        }
        let fixed: Vec<&str> = run.iter().copied().chain(["--scalar", "fixed"]).collect();
        match parse(&fixed).unwrap().command {
            Command::Run(a) => assert_eq!(a.scalar, Scalar::Fixed),
            c => panic!("{c:?}"),
        }
        match parse(&["b2b", "--can", "--list", "3"]).unwrap().command {
            Command::B2b {
                can, list, json, ..
            } => {
                assert!(can && list == 3 && json.is_none());
            }
            c => panic!("{c:?}"),
        }
    }

    #[test]
    fn an_unknown_or_missing_scalar_is_refused_with_the_choices() {
        for bad in [
            &["reproduce", "--scalar", "f64"][..],
            &["reproduce", "--scalar", "Q16.16"],
            &["reproduce", "--scalar"],
        ] {
            let e = parse(bad).unwrap_err();
            let text = e.to_string();
            assert!(
                matches!(
                    e.kind(),
                    clap::error::ErrorKind::InvalidValue | clap::error::ErrorKind::NoEquals
                ),
                "{bad:?}: {text}"
            );
            assert!(
                text.contains("f32") && text.contains("fixed"),
                "{bad:?}: {text}"
            );
        }
    }

    /// `sil run` with one argument replaced.
    fn run_with(key: &str, value: &str) -> Vec<String> {
        let mut args: Vec<String> = [
            "run",
            "--scenario",
            "21",
            "--ego-kph",
            "50",
            "--opp-kph",
            "30",
            "--impact-pct",
            "50",
            "--sensor",
            "mid",
            "--system",
            "two_stage",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        match args.iter().position(|a| a == key) {
            Some(i) => args[i + 1] = value.to_owned(),
            None => args.extend([key.to_owned(), value.to_owned()]),
        }
        args
    }

    #[test]
    fn bad_numbers_are_refused_naming_the_argument_and_the_range() {
        let cases = [
            (
                "--ego-kph",
                "nan",
                "NaN is not a valid ego speed",
                "0 < v ≤ 360",
            ),
            (
                "--ego-kph",
                "inf",
                "inf is not a valid ego speed",
                "0 < v ≤ 360",
            ),
            (
                "--ego-kph",
                "-5",
                "-5 is not a valid ego speed",
                "0 < v ≤ 360",
            ),
            (
                "--ego-kph",
                "0",
                "0 is not a valid ego speed",
                "0 < v ≤ 360",
            ),
            (
                "--opp-kph",
                "0",
                "0 is not a valid opponent speed",
                "0 < v ≤ 360",
            ),
            (
                "--opp-kph",
                "400",
                "400 is not a valid opponent speed",
                "0 < v ≤ 360",
            ),
            (
                "--impact-pct",
                "120",
                "120 is not a valid impact location",
                "0 ≤ p ≤ 100",
            ),
            (
                "--impact-pct",
                "-1",
                "-1 is not a valid impact location",
                "0 ≤ p ≤ 100",
            ),
            (
                "--ttc",
                "0",
                "0 is not a valid TTC threshold",
                "prediction horizon",
            ),
            (
                "--ttc",
                "NaN",
                "NaN is not a valid TTC threshold",
                "prediction horizon",
            ),
            ("--ego-kph", "fast", "`fast` is not a number", ""),
        ];
        for (key, value, what, range) in cases {
            let args = run_with(key, value);
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let e = parse(&refs).unwrap_err();
            let text = e.to_string();
            assert_eq!(e.kind(), clap::error::ErrorKind::ValueValidation, "{text}");
            assert!(
                text.contains(&format!("for '{key} <")),
                "{key} {value}: {text}"
            );
            assert!(
                text.contains(what) && text.contains(range),
                "{key} {value}: {text}"
            );
        }
        // The edges of the ranges are accepted.
        for (key, value) in [
            ("--ego-kph", "360"),
            ("--impact-pct", "0"),
            ("--impact-pct", "100"),
        ] {
            let args = run_with(key, value);
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            assert!(parse(&refs).is_ok(), "{key} {value}");
        }
    }

    #[test]
    fn a_threshold_for_the_aeb_alone_is_refused() {
        let mut args = run_with("--system", "aeb");
        args.extend(["--ttc".to_owned(), "1.5".to_owned()]);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let Command::Run(a) = parse(&refs).unwrap().command else {
            panic!("not a run");
        };
        let e = run::run(&a).unwrap_err().report();
        assert!(e.starts_with("--ttc is stage 1's TTC threshold"), "{e}");
    }

    #[test]
    fn an_encounter_is_parsed_or_refused_with_the_families() {
        let args = run_with("--encounter", "gap:-2");
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let Command::Run(a) = parse(&refs).unwrap().command else {
            panic!("not a run");
        };
        assert_eq!(
            a.encounter,
            sil::model::scenarios::Encounter::Gap { pet_s: -2.0 }
        );
        for (bad, says) in [
            ("overtake", "unknown encounter family `overtake`"),
            ("gap:0", "0 is not a valid post-encroachment time"),
            ("yield:0:1", "0 is not a valid yielding deceleration"),
            ("yield:3", "`yield:3` is not an encounter"),
        ] {
            let args = run_with("--encounter", bad);
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let text = parse(&refs).unwrap_err().to_string();
            assert!(
                text.contains("'--encounter <ENCOUNTER>'") && text.contains(says),
                "{bad}: {text}"
            );
        }
    }
}

//! The `maglev` command line: clap definitions that parse flags into the library's task requests.
//! No capability lives here; every command calls one `tasks::…::run`.

pub mod cluster;
mod curved;
mod excitation;
mod passage;
mod run;
mod sweep;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

mod pem;

use crate::error::{Error, Result};
use crate::scenario::kind::ScenarioKind;
use crate::spectra::Catalogue;
use crate::tasks::{self, Progress};

pub mod frequency;
mod rare;

/// Stochastic dynamics of maglev vehicles on elevated guideways.
#[derive(Debug, Parser)]
#[command(name = "maglev", version, about, long_about = None)]
pub struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    /// Folder with extra or replacement spectrum files (default: $MAGLEV_SPECTRA_DIR, else ./spectra if present).
    #[arg(long, global = true)]
    pub spectra_dir: Option<PathBuf>,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the irregularity spectrum catalogue.
    Spectra,
    /// Generate irregularity profiles from a catalogue spectrum.
    Irregularity(excitation::IrregularityArgs),
    /// The main job: Monte Carlo over random guideways for every speed of a scenario.
    Run(run::RunArgs),
    /// Merge runs of one scenario and seed over disjoint realisation ranges into the run over
    /// their union (bit-identical to running the union at once).
    Merge(run::MergeArgs),
    /// Plot any output of the tool (PNG or SVG), by its kind.
    Plot(PlotArgs),
    /// Passages over a dense speed grid: peaks, dynamic amplification, resonance maps.
    Sweep(sweep::SweepArgs),
    /// Design-level exceedance probability of a passage extreme by subset simulation, with the
    /// most probable failing guideway.
    Rare(rare::RareArgs),
    /// σ(t) of a passage by the pseudo-excitation method, with no sampling error.
    Pem(pem::PemArgs),
    /// Run on a Slurm cluster: submit a job array over realisation ranges, status, resume.
    Cluster(cluster::ClusterArgs),
    /// Curved-track model (paper 003): eigenvalue scan and critical speeds of a scenario.
    #[command(allow_negative_numbers = true)]
    Stability(curved::StabilityArgs),
    /// Curved-track model: Lyapunov vs Monte Carlo covariance and response PSDs at one speed.
    #[command(allow_negative_numbers = true)]
    CurveResponse(curved::CurveResponseArgs),
    /// Natural frequencies of the bare spans and of the car–guideway system frozen at a position.
    Modes(passage::ModesArgs),
    /// One passage of the scenario's vehicle over the VFIFE guideway.
    Simulate(passage::SimulateArgs),
    /// Welch PSD of a column of a record (Parquet or CSV).
    Psd(excitation::PsdArgs),
    /// First vertical mode frequency of a measured record, with its uncertainty.
    Frequency(Box<frequency::FrequencyArgs>),
    /// About scenario files: `maglev scenario keys [KIND]` lists every key with unit and default.
    #[command(subcommand)]
    Scenario(ScenarioCommand),
}

/// `maglev scenario …` commands.
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Every key of a scenario file (both kinds without KIND): meaning, unit, default.
    Keys {
        /// The kind of scenario.
        kind: Option<KindArg>,
    },
}

/// A kind of scenario file on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum KindArg {
    /// VFIFE guideway scenarios (modes, simulate, run, sweep, pem, rare).
    Guideway,
    /// Curved-track scenarios (stability, curve-response).
    CurvedTrack,
}

impl From<KindArg> for ScenarioKind {
    fn from(k: KindArg) -> Self {
        match k {
            KindArg::Guideway => ScenarioKind::Guideway,
            KindArg::CurvedTrack => ScenarioKind::CurvedTrack,
        }
    }
}

/// Plot arguments.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A Parquet file written by this tool.
    pub file: PathBuf,
    /// Output image (.png or .svg; default: the input with .png).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Time series only: the channels to draw, comma-separated (default: all, one panel per unit).
    #[arg(long, value_delimiter = ',')]
    pub channels: Option<Vec<String>>,
    /// Overwrite an existing image.
    #[arg(long)]
    pub force: bool,
}

impl PlotArgs {
    /// The request these flags describe.
    pub fn into_request(self) -> tasks::plot::PlotRequest {
        tasks::plot::PlotRequest {
            file: self.file,
            out: self.out,
            channels: self.channels,
            force: self.force,
        }
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
struct Bar(indicatif::ProgressBar);

impl Bar {
    fn new(what: &str) -> Self {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{what} [{{bar:40}}] {{pos}}/{{len}} ({{per_sec}}, ETA {{eta}})"
            ))
            .expect("valid template"),
        );
        Self(bar)
    }
}

impl Progress for Bar {
    fn start(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// Runs the parsed command line; returns the text to print.
pub fn run(cli: Cli) -> Result<String> {
    if let Some(t) = cli.threads {
        crate::limits::check_threads(t)?;
        // A second call in the same process (tests) keeps the first pool; results do not depend on it.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let catalogue = || Catalogue::discover(cli.spectra_dir.as_deref());
    match cli.command {
        Command::Spectra => Ok(tasks::spectra_list::render(&tasks::spectra_list::rows(
            &catalogue()?,
        ))),
        Command::Irregularity(args) => Ok(args
            .into_request()?
            .run(&catalogue()?, &Bar::new("realizations"))
            .map_err(|e| match e {
                Error::Unknown {
                    kind,
                    name,
                    available,
                } if kind == "spectrum" => Error::invalid(
                    "--spectrum",
                    &name,
                    format!("unknown spectrum '{name}'; available: {available}"),
                ),
                e => e.named_as(&[("length_m", "--length-m"), ("dx_m", "--dx-m")]),
            })?
            .render()),
        Command::Run(args) => Ok(args
            .into_request()
            .run(&catalogue()?, &Bar::new("passages"))?
            .render()),
        Command::Merge(args) => Ok(args.into_request().run()?.render()),
        Command::Cluster(args) => args.run(cli.spectra_dir.clone()),
        Command::Pem(args) => Ok(args
            .into_request()?
            .run(&catalogue()?, &Bar::new("lines"))?
            .render()),
        Command::Rare(args) => Ok(args
            .into_request()?
            .run(&catalogue()?, &Bar::new("passages"))?
            .render()),
        Command::Sweep(args) => Ok(args
            .into_request()?
            .run(&catalogue()?, &Bar::new("passages"))?
            .render()),
        Command::Plot(args) => Ok(args.into_request().run()?.render()),
        Command::Stability(args) => Ok(args.into_request().run()?.render()),
        Command::CurveResponse(args) => Ok(args.into_request().run()?.render()),
        Command::Modes(args) => Ok(args.into_request().run()?.render()),
        Command::Simulate(args) => Ok(args.into_request().run(&catalogue()?)?.render()),
        Command::Psd(args) => Ok(args.into_request()?.run()?.render()),
        Command::Frequency(args) => Ok(args.into_request()?.run()?.render()),
        Command::Scenario(ScenarioCommand::Keys { kind }) => Ok(match kind {
            Some(k) => ScenarioKind::from(k).render_keys(),
            None => ScenarioKind::ALL.map(ScenarioKind::render_keys).join("\n"),
        }),
    }
}

//! quietwheel-master: runs genetic-algorithm optimisations of railway wheel designs,
//! evaluating candidates on workers over Zenoh (or on in-process workers by default).

use clap::{Parser, Subcommand};
use quietwheel_core::FieldError;
use quietwheel_master::config::{ConfigError, RunConfig};
use quietwheel_master::optimise::{Optimisation, Summary};
use quietwheel_master::runner::{RunNetwork, default_local_workers, dispatch_options, new_run_id};
use quietwheel_master::{
    bench, perforated_noise_report, perforated_report, track_report, wheel_report,
};
use quietwheel_worker::NetworkArgs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(version, about = "Genetic-algorithm master of quietwheel", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Warnings and errors only, no progress bar (the results are still printed).
    #[arg(long, short, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Debug log lines besides the progress.
    #[arg(long, short, global = true)]
    verbose: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run an optimisation (the embedded default config when no file is given).
    Optimise(OptimiseArgs),
    /// Response surfaces (thesis 4.4.3): for pairs of genes, a grid over their bounds with
    /// the other genes at a centre design, evaluated through the workers as one sweep run;
    /// writes each surface as CSV and SVG with its minimum, in <run dir>/surfaces/.
    ResponseSurface(ResponseSurfaceArgs),
    /// Figures and a summary of a run (convergence, NF/LAW correlation, best vs reference
    /// wheel) in <run dir>/report/; written at the end of every run, and on demand.
    Report(ReportArgs),
    /// Continue a run from its directory; ends exactly where an uninterrupted run would.
    Resume(ResumeArgs),
    /// Check a run config and print it with all defaults filled in.
    Check(CheckArgs),
    /// Ask running masters on the network how their runs stand: workers (id, host, slots,
    /// evaluations, median evaluation time, last seen), queue and retries, generation,
    /// best so far. Read-only: the run is not disturbed.
    Status(StatusArgs),
    /// Print the embedded default run config.
    DefaultConfig,
    /// Benchmark the dispatch of trivial jobs through the workers on the network.
    BenchDispatch(bench::BenchArgs),
    /// Track receptances and decay rates as CSV and SVG (Timoshenko beam, or the deformable
    /// cross-section model with `model = "deformable"`, which also writes its waves, its
    /// section receptances beside the beam's of the same config, and the head's lateral
    /// receptance and twist beside the lateral-torsional beam's).
    Track(TrackArgs),
    /// Print the default track config (thesis Table 4.2).
    DefaultTrackConfig,
    /// The thesis's track study (4.5, Tables 4.14-4.15, Figs. 4.28-4.29): the reference
    /// wheel on UIC54 and an optimised wheel on the modified profile with four
    /// foundations, deformable track; table_4_15.csv/.md beside the thesis's values, band
    /// SWL of rail, sleeper and total per case (SVG), each case's noise report.
    TrackStudy(TrackStudyArgs),
    /// Modal analysis of one wheel: mode table (CSV, JSON), 3D mode shapes (VTK) and
    /// receptances (CSV, SVG). The wheel is a genome (default: the thesis's reference)
    /// or an outline file with its landmarks.
    Modal(ModalArgs),
    /// EN 13979-1 fatigue check of one wheel: summary (JSON), stress range per node (CSV),
    /// maps of the section (SVG, VTK). Exit status 0 whether or not the wheel passes.
    Fatigue(FatigueArgs),
    /// Rolling noise of one wheel on the config's track (Timoshenko or deformable): band
    /// SWL of wheel, rail and sleeper, L_A,W / L_A,R / L_A,Sl / L_A,T, mode shares, contact
    /// force, rail receptances and decay rates (CSV, JSON, SVG).
    #[command(alias = "evaluate")]
    Noise(NoiseArgs),
    /// Modal analysis of a perforated wheel's 3D model (thesis 3.5.1): mode table (CSV,
    /// JSON) with harmonic, purity and class, the mesh and mode shapes (VTK), drawings of
    /// the planform and section (SVG). Exit status 3 for an infeasible scheme.
    PerforatedModal(perforated_report::PerforatedModalArgs),
    /// Sound power of a perforated wheel (thesis 2.3.4, 2.6.1.2): the contact force of
    /// the study (time signal and lines, CSV and SVG), the modal time-domain response
    /// and the band SWL with radiation efficiency 1, L_A,W and the modes' shares (CSV,
    /// JSON, SVG), beside the modal report. Exit status 3 for an infeasible scheme.
    PerforatedNoise(perforated_noise_report::PerforatedNoiseArgs),
    /// Print the default modal config (wheel template, modal options, material).
    DefaultModalConfig,
    /// Write the reference and Table 3.2 bound sections (outline files, table, drawing).
    WheelSections(WheelSectionsArgs),
    /// Write the UIC54 and modified UIC54 rail profiles (outline files, properties, SVG).
    RailProfiles(RailProfilesArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let progress = quietwheel_master::progress::ProgressMode::detect(cli.quiet);
    let runs = matches!(
        cli.command,
        Command::Optimise(_) | Command::Resume(_) | Command::ResponseSurface(_)
    );
    // A progress bar stands for the info lines of a run; RUST_LOG overrides all.
    let filter = if cli.quiet {
        "warn,zenoh=error"
    } else if cli.verbose {
        "debug,zenoh=info"
    } else if runs && progress == quietwheel_master::progress::ProgressMode::Bar {
        "warn,zenoh=warn"
    } else {
        "info,zenoh=warn"
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| filter.into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    match run(cli.command, progress) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<ConfigError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Runtime::new()?)
}

fn run(
    command: Command,
    progress: quietwheel_master::progress::ProgressMode,
) -> anyhow::Result<ExitCode> {
    match command {
        Command::DefaultConfig => {
            print!("{}", quietwheel_master::config::DEFAULT_CONFIG);
            Ok(ExitCode::SUCCESS)
        }
        Command::Check(args) => args.run(),
        Command::Status(args) => {
            let rt = runtime()?;
            rt.block_on(args.run())
        }
        Command::Optimise(args) => args.run(progress),
        Command::ResponseSurface(args) => args.run(progress),
        Command::Report(args) => args.run(),
        Command::Resume(args) => args.run(progress),
        Command::RailProfiles(args) => args.run(),
        Command::Modal(args) => args.run(),
        Command::PerforatedModal(args) => args.run(),
        Command::PerforatedNoise(args) => args.run(),
        Command::Fatigue(args) => args.run(),
        Command::Noise(args) => args.run(),
        Command::DefaultModalConfig => {
            print!(
                "{}",
                toml::to_string_pretty(&wheel_report::default_wheel_config())?
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::WheelSections(args) => args.run(),
        Command::DefaultTrackConfig => {
            print!(
                "{}",
                toml::to_string_pretty(&quietwheel_core::track::TrackConfig::default())?
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Track(args) => args.run(progress),
        Command::TrackStudy(args) => args.run(progress),
        Command::BenchDispatch(args) => {
            let rt = runtime()?;
            rt.block_on(bench::run(args))?;
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The wheel of a `modal`, `fatigue` or `noise` command and its options.
#[derive(clap::Args, Debug)]
struct WheelInput {
    /// Genes x1,x2,x3,x4 [m, m, -, m] of the parametric section (thesis Table 3.2;
    /// default: the thesis's reference).
    #[arg(long, conflicts_with_all = ["outline", "landmarks"])]
    genome: Option<String>,
    /// A section outline file (format: docs/wheel-geometry.md); needs --landmarks.
    #[arg(long, requires = "landmarks")]
    outline: Option<PathBuf>,
    /// Landmarks of the outline (bore, radii, rings, contact point; TOML).
    #[arg(long, requires = "outline")]
    landmarks: Option<PathBuf>,
    /// Wheel template, modal, material, fatigue, track, rolling and roughness options
    /// (TOML; see `quietwheel-master default-modal-config`).
    #[arg(long)]
    config: Option<PathBuf>,
}

impl WheelInput {
    /// The options and the section: an outline with landmarks, or a genome.
    fn load(
        &self,
    ) -> anyhow::Result<(
        quietwheel_core::pipeline::analysis::WheelAnalysis,
        quietwheel_core::wheel::WheelSection,
    )> {
        let analysis = wheel_report::wheel_config_or_default(self.config.as_deref())?;
        let section = match (&self.outline, &self.landmarks) {
            (Some(outline), Some(landmarks)) => wheel_report::load_section(outline, landmarks)?,
            _ => {
                let genes = match &self.genome {
                    Some(text) => wheel_report::parse_genome(text)?,
                    None => quietwheel_core::wheel::WheelGenes::REFERENCE,
                };
                analysis
                    .section(&genes)
                    .map_err(|e| ConfigError::Field(FieldError::new("--genome", e.to_string())))?
            }
        };
        Ok((analysis, section))
    }
}

/// A frequency grid on the command line [Hz].
#[derive(clap::Args, Debug)]
struct GridArgs {
    #[arg(long, default_value_t = 50.0)]
    min_hz: f64,
    #[arg(long, default_value_t = 5000.0)]
    max_hz: f64,
    #[arg(long, default_value_t = 1.0)]
    step_hz: f64,
}

impl GridArgs {
    fn frequencies(&self) -> Result<Vec<f64>, ConfigError> {
        track_report::frequency_grid(self.min_hz, self.max_hz, self.step_hz)
    }
}

/// How a run shows itself: progress while it goes, text or JSON at the end.
#[derive(Clone, Copy, Debug)]
struct RunOutput {
    progress: quietwheel_master::progress::ProgressMode,
    json: bool,
}

fn drive(
    mut optimisation: Optimisation,
    dir: &Path,
    network: &NetworkArgs,
    local_workers: Option<usize>,
    output: RunOutput,
) -> anyhow::Result<ExitCode> {
    if optimisation.is_finished() {
        return Ok(report(&optimisation.summary(), dir, output.json));
    }
    optimisation.show_progress(output.progress);
    let local = local_workers.unwrap_or_else(default_local_workers);
    let rt = runtime()?;
    let code = rt.block_on(async move {
        let limits = quietwheel_core::EvaluationLimits {
            max_mesh_elements: optimisation.config().dispatch.max_mesh_elements,
        };
        let mut net = RunNetwork::start(
            network,
            optimisation.run_id(),
            dispatch_options(optimisation.config()),
            local,
            limits,
        )
        .await?;
        let outcome = tokio::select! {
            result = optimisation.run(&mut net.dispatcher) => Some(result),
            _ = tokio::signal::ctrl_c() => None,
        };
        let stats = net.dispatcher.stats().clone();
        tokio::time::timeout(Duration::from_secs(3), net.shutdown())
            .await
            .ok();
        match outcome {
            Some(Ok(summary)) => {
                tracing::debug!(?stats, "dispatch statistics");
                Ok(report(&summary, dir, output.json))
            }
            Some(Err(e)) => Err(e),
            None => {
                eprintln!(
                    "interrupted; every finished evaluation is kept. Continue with:\n  quietwheel-master resume {}",
                    dir.display()
                );
                Ok(ExitCode::from(130))
            }
        }
    });
    // An embedded evaluation still running (a stale job given to another worker, a stuck
    // design) must not keep the process alive once the run is over.
    rt.shutdown_timeout(Duration::from_millis(200));
    code
}

/// Exit status of a run in which no design was feasible.
const NO_FEASIBLE_DESIGN: u8 = 3;

/// Writes the run's report and prints its result (names and units, or JSON with
/// `json`); the exit status says whether a feasible design was found.
fn report(summary: &Summary, dir: &Path, json: bool) -> ExitCode {
    // Figures and summary; a failure here loses nothing of the run.
    if let Err(e) = quietwheel_master::study_report::write_run_report(dir) {
        tracing::warn!("the run report could not be written: {e:#}");
    }
    match RunConfig::load(&dir.join("run.toml")) {
        Ok(config) => {
            let result = quietwheel_master::run_summary::RunResult::of(summary, &config, dir);
            if json {
                match serde_json::to_string_pretty(&result) {
                    Ok(text) => println!("{text}"),
                    Err(e) => tracing::warn!("the result could not be written as JSON: {e}"),
                }
            } else {
                print!("{}", result.to_text());
            }
        }
        Err(e) => {
            tracing::warn!("the run's config could not be read back: {e:#}");
            println!("results in {}", dir.display());
        }
    }
    if summary.best.is_some() || !summary.front.is_empty() {
        return ExitCode::SUCCESS;
    }
    match quietwheel_master::store::outcome_reasons(dir) {
        Ok(reasons) => {
            eprintln!("error: no design of the run was feasible; what the designs gave:");
            for (reason, count) in reasons {
                eprintln!("  {count:>6}  {reason}");
            }
        }
        Err(e) => eprintln!("error: no design of the run was feasible ({e:#})"),
    }
    ExitCode::from(NO_FEASIBLE_DESIGN)
}

#[derive(clap::Args, Debug)]
struct OptimiseArgs {
    /// Run config (TOML); see `quietwheel-master default-config`.
    config: Option<PathBuf>,
    /// Run directory (default: runs/<run id>).
    #[arg(long)]
    run_dir: Option<PathBuf>,
    /// Run id on the network (default: study name, UTC time and a random suffix).
    #[arg(long)]
    run_id: Option<String>,
    /// Seed of the random numbers (overrides run.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// In-process workers (default: one per core); 0 waits for external workers.
    #[arg(long)]
    local_workers: Option<usize>,
    /// Print the result as JSON (best design with names and units, reference, paths).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    network: NetworkArgs,
}

impl OptimiseArgs {
    fn run(self, progress: quietwheel_master::progress::ProgressMode) -> anyhow::Result<ExitCode> {
        let Self {
            config,
            run_dir,
            run_id,
            seed,
            local_workers,
            json,
            network,
        } = self;
        let mut config = match &config {
            Some(path) => RunConfig::load(path)?,
            None => RunConfig::embedded_default(),
        };
        if let Some(seed) = seed {
            config.run.seed = seed;
        }
        network.zenoh_config().map_err(|e| {
            ConfigError::Field(FieldError::new("network options", format!("{e:#}")))
        })?;
        let run_id = run_id.unwrap_or_else(|| new_run_id(&config.run.name));
        if !quietwheel_protocol::messages::is_valid_id(&run_id) {
            return Err(ConfigError::Field(FieldError::new(
                "--run-id",
                format!("{run_id:?} must be 1 to 64 letters, digits, '-', '_' or '.'"),
            ))
            .into());
        }
        let dir = run_dir.unwrap_or_else(|| Path::new("runs").join(&run_id));
        let optimisation = Optimisation::create(config, &dir, &run_id)?;
        eprintln!("run {run_id} in {}", dir.display());
        drive(
            optimisation,
            &dir,
            &network,
            local_workers,
            RunOutput { progress, json },
        )
    }
}

#[derive(clap::Args, Debug)]
struct ResponseSurfaceArgs {
    /// Base study (TOML; default: the embedded default).
    config: Option<PathBuf>,
    /// Centre design, comma-separated genes.
    #[arg(long, conflicts_with = "from")]
    centre: Option<String>,
    /// Take the centre from a finished run's best design (its run directory).
    #[arg(long)]
    from: Option<PathBuf>,
    /// Gene pairs, `x1:x3,x2:x4` (default: every pair).
    #[arg(long)]
    pairs: Option<String>,
    /// Grid points per gene (thesis: 26).
    #[arg(long, default_value_t = 26)]
    points: usize,
    /// Mark another run's best design on every surface, as LABEL=RUN_DIR (repeatable).
    #[arg(long = "mark", value_name = "LABEL=RUN_DIR")]
    extra_marks: Vec<quietwheel_master::front_report::Mark>,
    #[arg(long)]
    run_dir: Option<PathBuf>,
    /// In-process workers (default: one per core); 0 waits for external workers.
    #[arg(long)]
    local_workers: Option<usize>,
    #[command(flatten)]
    network: NetworkArgs,
}

impl ResponseSurfaceArgs {
    fn run(self, progress: quietwheel_master::progress::ProgressMode) -> anyhow::Result<ExitCode> {
        let Self {
            config,
            centre,
            from,
            pairs,
            points,
            extra_marks,
            run_dir,
            local_workers,
            network,
        } = self;
        let base = match &config {
            Some(path) => RunConfig::load(path)?,
            None => RunConfig::embedded_default(),
        };
        let names: Vec<String> = base.genes.iter().map(|g| g.name.clone()).collect();
        let centre: Vec<f64> = match (&centre, &from) {
            (Some(text), _) => text
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| {
                    ConfigError::Field(FieldError::new("--centre", format!("{text:?}: {e}")))
                })?,
            (None, Some(dir)) => {
                let path = dir.join("best.json");
                let text = std::fs::read_to_string(&path).map_err(|source| ConfigError::Io {
                    path: path.display().to_string(),
                    source,
                })?;
                let json: serde_json::Value = serde_json::from_str(&text)?;
                json["best"]["genome"]
                    .as_array()
                    .and_then(|a| a.iter().map(serde_json::Value::as_f64).collect())
                    .ok_or_else(|| {
                        ConfigError::Field(FieldError::new(
                            "--from",
                            format!("{} holds no best design", path.display()),
                        ))
                    })?
            }
            (None, None) => {
                return Err(ConfigError::Field(FieldError::new(
                    "--centre",
                    "give the centre design (--centre) or a finished run (--from)",
                ))
                .into());
            }
        };
        let pairs = match &pairs {
            Some(text) => quietwheel_master::surface::parse_pairs(text, &names)?,
            None => quietwheel_master::surface::all_pairs(names.len()),
        };
        let run_id = new_run_id(&format!("{}-surfaces", base.run.name));
        let dir = run_dir.unwrap_or_else(|| Path::new("runs").join(&run_id));
        // Beside the run directory: the run directory must be new for the run store.
        let population_file = std::path::absolute(dir.with_file_name(format!(
            "{}.sweep_population.csv",
            dir.file_name().and_then(|n| n.to_str()).unwrap_or("sweep")
        )))?;
        let (sweep, population) = quietwheel_master::surface::sweep_config(
            &base,
            &centre,
            &pairs,
            points,
            &population_file,
        )?;
        sweep.validate()?;
        // A directory that holds this sweep already continues it (or, finished, only
        // writes the surfaces again); any other run there is refused.
        let optimisation = if dir.join(quietwheel_master::store::RUN_META).is_file() {
            let optimisation = Optimisation::resume(&dir)?;
            let same_designs = std::fs::read_to_string(&population_file).is_ok_and(|text| {
                text == quietwheel_master::surface::population_text(&sweep, &population)
            });
            if optimisation.config() != &sweep || !same_designs {
                return Err(ConfigError::Field(FieldError::new(
                    "--run-dir",
                    format!(
                        "{} holds another run than this sweep (a new directory starts a new sweep)",
                        dir.display()
                    ),
                ))
                .into());
            }
            optimisation
        } else {
            quietwheel_master::surface::write_population(&population_file, &sweep, &population)?;
            Optimisation::create(sweep.clone(), &dir, &run_id)?
        };
        eprintln!(
            "response surfaces: {} designs ({} pairs x {points} x {points}) in {}",
            population.len(),
            pairs.len(),
            dir.display()
        );
        let output = RunOutput {
            progress,
            json: false,
        };
        let code = drive(optimisation, &dir, &network, local_workers, output)?;
        if code != ExitCode::SUCCESS {
            return Ok(code);
        }
        let mut marks = vec![quietwheel_master::surface::SurfaceMark {
            label: match &from {
                // The run's directory name, not its path: figures travel.
                Some(run) => format!(
                    "centre: best of {}",
                    run.file_name()
                        .map_or_else(|| run.display().to_string(), |n| n.display().to_string())
                ),
                None => "centre design".into(),
            },
            genome: centre.clone(),
        }];
        for mark in &extra_marks {
            marks.push(quietwheel_master::surface::SurfaceMark {
                label: mark.label.clone(),
                genome: quietwheel_master::front_report::best_genome(&mark.run_dir)?,
            });
        }
        let minima = quietwheel_master::surface::write_surfaces(
            &dir,
            &sweep,
            &centre,
            &pairs,
            points,
            &marks,
            &dir.join("surfaces"),
        )?;
        for m in &minima {
            println!(
                "{} x {}: minimum {} = {:.4} at {:?} ({} infeasible)",
                names[m.pair.a],
                names[m.pair.b],
                sweep.run.objective,
                m.objective,
                m.genome,
                m.infeasible
            );
        }
        Ok(ExitCode::SUCCESS)
    }
}

/// The all-parameter LAW-min best design of docs/results.md (seed 1), the track study's
/// optimised wheel unless another is given.
const LAW_MIN_FULL_BEST: [f64; 4] = [
    0.4314058556575437,
    0.04498791769707199,
    0.09838436692760663,
    -0.019678940626367658,
];

#[derive(clap::Args, Debug)]
struct TrackStudyArgs {
    /// The optimised wheel, genes x1,x2,x3,x4 (default: the all-parameter LAW-min best of
    /// docs/results.md).
    #[arg(long, conflicts_with = "from")]
    genome: Option<String>,
    /// Take the optimised wheel from a finished run's best design.
    #[arg(long)]
    from: Option<PathBuf>,
    /// Wheel, modal, rolling and roughness options (TOML, as for `noise`); the track's
    /// model, rail profile and foundation are set per case.
    #[arg(long)]
    config: Option<PathBuf>,
    /// A further case: the best design of a `track_section` run, LABEL=RUN_DIR
    /// (repeatable).
    #[arg(long, value_name = "LABEL=RUN_DIR")]
    design: Vec<String>,
    #[arg(long, default_value = "track-study")]
    out: PathBuf,
}

impl TrackStudyArgs {
    fn run(self, progress: quietwheel_master::progress::ProgressMode) -> anyhow::Result<ExitCode> {
        let genes = match (&self.genome, &self.from) {
            (Some(text), _) => wheel_report::parse_genome(text)?,
            (None, Some(dir)) => {
                let genome = quietwheel_master::front_report::best_genome(dir)?;
                quietwheel_core::wheel::WheelGenes::from_genome(&genome).map_err(|e| {
                    ConfigError::Field(FieldError::new("--from", format!("{}: {e}", dir.display())))
                })?
            }
            (None, None) => quietwheel_core::wheel::WheelGenes::from_genome(&LAW_MIN_FULL_BEST)
                .map_err(|e| anyhow::anyhow!("the default wheel: {e}"))?,
        };
        let analysis = wheel_report::wheel_config_or_default(self.config.as_deref())?;
        let designs = self
            .design
            .iter()
            .enumerate()
            .map(|(k, text)| {
                let (label, dir) = text
                    .split_once('=')
                    .filter(|(label, _)| !label.is_empty() && !label.contains([',', '"', '|']))
                    .ok_or_else(|| {
                        ConfigError::Field(FieldError::new(
                            "--design",
                            format!(
                                "{text:?}: expected LABEL=RUN_DIR, the label without commas, \
                                 quotes or bars (it heads a table row)"
                            ),
                        ))
                    })?;
                quietwheel_master::track_study::run_case(label, Path::new(dir), k)
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let results = quietwheel_master::track_study::write_track_study(
            analysis.config(),
            genes,
            designs,
            &self.out,
            progress,
        )?;
        print!(
            "{}",
            std::fs::read_to_string(self.out.join("table_4_15.md")).unwrap_or_default()
        );
        println!(
            "{} cases; tables, figures and each case's noise report in {}",
            results.len(),
            self.out.display()
        );
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct StatusArgs {
    /// The run id (default: every run whose master answers).
    run: Option<String>,
    /// How long to wait for answers [s].
    #[arg(long, default_value_t = 3.0)]
    wait_s: f64,
    /// Print the answers as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    network: NetworkArgs,
}

impl StatusArgs {
    async fn run(self) -> anyhow::Result<ExitCode> {
        use quietwheel_protocol::{RunKeys, RunStatus, decode};
        if !(self.wait_s.is_finite() && (0.1..=60.0).contains(&self.wait_s)) {
            return Err(ConfigError::Field(FieldError::new(
                "--wait-s",
                format!("must lie between 0.1 and 60 s, got {}", self.wait_s),
            ))
            .into());
        }
        let key = match &self.run {
            Some(run) => RunKeys::new(&self.network.prefix, run)
                .map_err(|e| ConfigError::Field(FieldError::new("RUN", e.to_string())))?
                .status(),
            None => quietwheel_protocol::keys::all_run_status(&self.network.prefix),
        };
        self.network.zenoh_config().map_err(|e| {
            ConfigError::Field(FieldError::new("network options", format!("{e:#}")))
        })?;
        let session = self.network.open().await?;
        let replies = session
            .get(&key)
            .timeout(Duration::from_secs_f64(self.wait_s))
            .await
            .map_err(|e| anyhow::anyhow!("cannot query {key}: {e}"))?;
        let mut answers: Vec<RunStatus> = Vec::new();
        while let Ok(reply) = replies.recv_async().await {
            let Ok(sample) = reply.result() else {
                continue;
            };
            match decode::<RunStatus>(&sample.payload().to_bytes()) {
                Ok(status) => answers.push(status),
                Err(e) => {
                    tracing::warn!(key = %sample.key_expr(), "dropping a malformed status answer: {e}")
                }
            }
        }
        session.close().await.ok();
        answers.sort_by(|a, b| a.run_id.cmp(&b.run_id));
        answers.dedup_by(|a, b| a.run_id == b.run_id);
        if self.json {
            println!("{}", serde_json::to_string_pretty(&answers)?);
        } else {
            for status in &answers {
                print!("{}", quietwheel_master::status::status_text(status));
            }
        }
        if answers.is_empty() {
            eprintln!(
                "no master answered on {key} within {} s (is the run going, and is this process on its network: --connect, --no-multicast, --prefix?)",
                self.wait_s
            );
            return Ok(ExitCode::from(1));
        }
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct ReportArgs {
    run_dir: PathBuf,
    /// Multi-objective runs: mark another run's best design on the front figure, as
    /// LABEL=RUN_DIR (repeatable).
    #[arg(long = "mark", value_name = "LABEL=RUN_DIR")]
    marks: Vec<quietwheel_master::front_report::Mark>,
}

impl ReportArgs {
    fn run(self) -> anyhow::Result<ExitCode> {
        let Self { run_dir, marks } = self;
        quietwheel_master::study_report::write_run_report_marking(&run_dir, &marks)?;
        println!("report in {}", run_dir.join("report").display());
        // A response-surface sweep: its maps again, from their tables.
        if run_dir.join("surfaces").is_dir() {
            let config = RunConfig::load(&run_dir.join("run.toml"))?;
            let drawn = quietwheel_master::surface::redraw_surfaces(&run_dir, &config)?;
            println!(
                "{drawn} response surfaces drawn in {}",
                run_dir.join("surfaces").display()
            );
        }
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct ResumeArgs {
    run_dir: PathBuf,
    /// In-process workers (default: one per core); 0 waits for external workers.
    #[arg(long)]
    local_workers: Option<usize>,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    network: NetworkArgs,
}

impl ResumeArgs {
    fn run(self, progress: quietwheel_master::progress::ProgressMode) -> anyhow::Result<ExitCode> {
        let Self {
            run_dir,
            local_workers,
            json,
            network,
        } = self;
        let optimisation = Optimisation::resume(&run_dir)?;
        drive(
            optimisation,
            &run_dir,
            &network,
            local_workers,
            RunOutput { progress, json },
        )
    }
}

#[derive(clap::Args, Debug)]
struct CheckArgs {
    config: PathBuf,
}

impl CheckArgs {
    fn run(self) -> anyhow::Result<ExitCode> {
        let Self { config } = self;
        let config = RunConfig::load(&config)?;
        print!("{}", config.to_toml());
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct TrackArgs {
    /// Track config (TOML; default: the thesis's Table 4.2 track, see
    /// `quietwheel-master default-track-config`).
    config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "track")]
    out: PathBuf,
    #[command(flatten)]
    grid: GridArgs,
    /// A rail outline file (the format `rail-profiles` writes) replacing the config's
    /// parametric profile for the deformable model and the rail radiation.
    #[arg(long)]
    rail_outline: Option<PathBuf>,
}

impl TrackArgs {
    fn run(self, progress: quietwheel_master::progress::ProgressMode) -> anyhow::Result<ExitCode> {
        let Self {
            config,
            out,
            grid,
            rail_outline,
        } = self;
        let mut config = match &config {
            Some(path) => track_report::load_track_config(path)?,
            None => quietwheel_core::track::TrackConfig::default(),
        };
        if let Some(path) = rail_outline {
            config.rail_outline =
                Some(
                    std::fs::read_to_string(&path).map_err(|source| ConfigError::Io {
                        path: path.display().to_string(),
                        source,
                    })?,
                );
            config.validate().map_err(ConfigError::Field)?;
        }
        let grid = grid.frequencies()?;
        track_report::write_track_report(&config, &grid, &out, progress)?;
        println!("track receptances and decay rates in {}", out.display());
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct ModalArgs {
    #[command(flatten)]
    wheel: WheelInput,
    #[arg(long, default_value = "modal")]
    out: PathBuf,
    #[command(flatten)]
    grid: GridArgs,
    /// Angular slices of the 3D mode-shape reconstruction.
    #[arg(long, default_value_t = 36)]
    vtk_slices: usize,
    /// Print the results as JSON (the report's JSON files) instead of a line of text.
    #[arg(long)]
    json: bool,
}

impl ModalArgs {
    fn run(self) -> anyhow::Result<ExitCode> {
        let Self {
            wheel,
            out,
            grid,
            vtk_slices,
            json,
        } = self;
        if !(3..=720).contains(&vtk_slices) {
            return Err(ConfigError::Field(FieldError::new(
                "--vtk-slices",
                format!("must be in [3, 720], got {vtk_slices}"),
            ))
            .into());
        }
        let (config, section) = wheel.load()?;
        let grid = grid.frequencies()?;
        let solution =
            wheel_report::write_modal_report(&section, &config, &grid, vtk_slices, &out)?;
        if json {
            quietwheel_master::run_summary::print_report_json(&out, &["modes.json"])?;
            return Ok(ExitCode::SUCCESS);
        }
        println!(
            "{} modes up to {:.1} Hz in {} ({:.0} ms)",
            solution.modes.iter().map(|m| m.multiplicity).sum::<usize>(),
            solution.modes.last().map_or(0.0, |m| m.frequency_hz),
            out.display(),
            solution.timings.total().as_secs_f64() * 1e3
        );
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct FatigueArgs {
    #[command(flatten)]
    wheel: WheelInput,
    #[arg(long, default_value = "fatigue")]
    out: PathBuf,
    /// Print the results as JSON (the report's JSON files) instead of a line of text.
    #[arg(long)]
    json: bool,
}

impl FatigueArgs {
    fn run(self) -> anyhow::Result<ExitCode> {
        let Self { wheel, out, json } = self;
        let (config, section) = wheel.load()?;
        let result = wheel_report::write_fatigue_report(&section, &config, &out)?;
        if json {
            quietwheel_master::run_summary::print_report_json(&out, &["fatigue.json"])?;
            return Ok(ExitCode::SUCCESS);
        }
        println!(
            "largest stress range {:.1} MPa (permissible {:.0} MPa): margin {:.3}, {}; report in {}",
            result.max_range / 1e6,
            result.permissible_range / 1e6,
            result.margin,
            if result.feasible { "passes" } else { "FAILS" },
            out.display()
        );
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct NoiseArgs {
    #[command(flatten)]
    wheel: WheelInput,
    #[arg(long, default_value = "noise")]
    out: PathBuf,
    #[command(flatten)]
    grid: GridArgs,
    /// Print the results as JSON (the report's JSON files) instead of a line of text.
    #[arg(long)]
    json: bool,
}

impl NoiseArgs {
    fn run(self) -> anyhow::Result<ExitCode> {
        let Self {
            wheel,
            out,
            grid,
            json,
        } = self;
        let (config, section) = wheel.load()?;
        let grid = grid.frequencies()?;
        let noise = wheel_report::write_noise_report(&section, &config, &grid, &out)?;
        if json {
            quietwheel_master::run_summary::print_report_json(&out, &["noise.json"])?;
            return Ok(ExitCode::SUCCESS);
        }
        println!(
            "L_A,W = {:.2}, L_A,R = {:.2}, L_A,Sl = {:.2}, L_A,T = {:.2} dB(A); report in {}",
            noise.law,
            noise.lar,
            noise.lasl,
            noise.lat,
            out.display()
        );
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct WheelSectionsArgs {
    /// Wheel template (the `[wheel]` table of a modal config).
    #[arg(long)]
    config: Option<PathBuf>,
    #[arg(long, default_value = "wheel-sections")]
    out: PathBuf,
}

impl WheelSectionsArgs {
    fn run(self) -> anyhow::Result<ExitCode> {
        let Self { config, out } = self;
        let analysis = wheel_report::wheel_config_or_default(config.as_deref())?;
        wheel_report::write_wheel_sections(&analysis.config().wheel, &out)?;
        println!("wheel sections in {}", out.display());
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args, Debug)]
struct RailProfilesArgs {
    #[arg(long, default_value = "rail-profiles")]
    out: PathBuf,
}

impl RailProfilesArgs {
    fn run(self) -> anyhow::Result<ExitCode> {
        let Self { out } = self;
        track_report::write_rail_profiles(&out)?;
        println!("rail profiles in {}", out.display());
        Ok(ExitCode::SUCCESS)
    }
}

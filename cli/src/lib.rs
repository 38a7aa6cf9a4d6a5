//! `stancekit`: stability polygons of multi-contact stances from the command line.
//!
//! Exit codes: 0 done, 1 a computation with no answer (no equilibrium, unbounded region),
//! 2 bad input or usage. Results go to stdout or files; progress and logs go to stderr.

mod output;
mod progress;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use output::Text as _;

/// stancekit: stability polygons and smooth multi-contact transitions for humanoid robots.
#[derive(Debug, Parser)]
#[command(name = "stancekit", version, about)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Static stability polygon of a stance file (TOML or JSON).
    Polygon(PolygonArgs),
    /// Morph between two polygon files (as written by `stancekit polygon --format json`).
    Morph(MorphArgs),
    /// The kappa-gamma relation of one contact of a stance (paper Fig. 4).
    KappaGamma(KappaGammaArgs),
    /// Precompute a motion's stance library to MCAP (the main job). No file: the stairs example.
    Precompute(PrecomputeArgs),
    /// Print what a stance library holds.
    Inspect(InspectArgs),
    /// Draw every stance's polygon and each transition's morph of a library (small multiples).
    Plot(PlotArgs),
    /// Combine the shards of one motion into the library an unsharded run writes.
    Merge(MergeArgs),
    /// Run a scenario in closed loop (controller and simulated robot) and log it to MCAP.
    Simulate(SimulateArgs),
}

#[derive(Debug, clap::Args)]
#[allow(clippy::struct_excessive_bools)] // independent command-line switches
struct SimulateArgs {
    /// Scenario file (.toml or .json), as in assets/scenarios/.
    scenario: PathBuf,
    /// The MCAP log to write.
    #[arg(short, long, value_name = "RUN.mcap")]
    output: PathBuf,
    /// Also draw the normal forces and kappa over time (Fig. 10) and the CoM path inside the
    /// morphing polygons (Fig. 6) to this SVG.
    #[arg(long, value_name = "RUN.svg")]
    plot: Option<PathBuf>,
    /// Write the log as JSON (format version 1: the project's channels and the polygon scene,
    /// without link frames, robot, forces or CoM in 3D) instead of protobuf.
    #[arg(long, conflicts_with = "log_exact")]
    log_json: bool,
    /// Keep every digit in the protobuf log (by default each number that changes between
    /// periods is rounded to a multiple of 2^-16 of its SI unit, 15 um, 15 urad, 15 uN, joint
    /// velocities to 2^-12 and efforts to 2^-10, so that the log compresses about 3x better).
    #[arg(long)]
    log_exact: bool,
    /// Also serve the run live over the Foxglove WebSocket protocol, the protobuf log's
    /// channels (in Foxglove: Open connection, Foxglove WebSocket, ws://HOST:PORT). The run
    /// starts once a viewer subscribes, goes at --live-rate, and when it ends the server stays
    /// up until every viewer has disconnected (or Ctrl-C).
    #[arg(long)]
    live: bool,
    /// TCP port of the live view (0: any free one, printed).
    #[arg(long, value_name = "PORT", default_value_t = 8765, requires = "live")]
    live_port: u16,
    /// Address the live view binds (0.0.0.0 to be reachable from other machines).
    #[arg(
        long,
        value_name = "HOST",
        default_value = "127.0.0.1",
        requires = "live"
    )]
    live_host: String,
    /// Simulated seconds per second of the live view (1: real time; 0: as fast as it runs).
    #[arg(long, value_name = "RATE", default_value_t = 1.0, requires = "live")]
    live_rate: f64,
    /// Print nothing on stderr but errors (no progress bar).
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Debug, clap::Args)]
struct PlotArgs {
    /// A stance library written by `stancekit precompute`.
    file: PathBuf,
    /// The SVG to write.
    #[arg(short, long, value_name = "OUT.svg")]
    output: PathBuf,
}

#[derive(Debug, clap::Args)]
struct PrecomputeArgs {
    /// Motion file (.toml or .json); default: the stairs-with-handrail example.
    motion: Option<PathBuf>,
    /// Output MCAP file (default: <motion name>.mcap).
    #[arg(short, long, value_name = "OUT.mcap")]
    output: Option<PathBuf>,
    /// Override the file's polygon precision (m^2).
    #[arg(long, value_name = "M2", allow_negative_numbers = true)]
    precision: Option<f64>,
    /// Override the file's gammas (comma-separated force fractions).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    gammas: Option<Vec<f64>>,
    /// Override the file's outputs (comma-separated: removals, restricted, transitions).
    #[arg(long, value_delimiter = ',', value_parser = parse_output)]
    outputs: Option<Vec<files::Output>>,
    /// Compute only the K-th of N slices of the work (0-based), for `stancekit merge`.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    shard: Option<(usize, usize)>,
    /// No progress bar or summary on stderr.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_output(s: &str) -> Result<files::Output, String> {
    match s.trim() {
        "removals" => Ok(files::Output::Removals),
        "restricted" => Ok(files::Output::Restricted),
        "transitions" => Ok(files::Output::Transitions),
        other => Err(format!(
            "{other:?}: expected removals, restricted or transitions"
        )),
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("{s:?}: expected K/N, for example 0/4"))?;
    let k: usize = k
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: K must be a whole number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: N must be a whole number"))?;
    if n == 0 || k >= n {
        return Err(format!("{s:?}: need 0 <= K < N"));
    }
    Ok((k, n))
}

#[derive(Debug, clap::Args)]
struct MergeArgs {
    /// Shards written by `stancekit precompute --shard K/N`, all N of them.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// The merged library.
    #[arg(short, long, value_name = "OUT.mcap")]
    output: PathBuf,
}

#[derive(Debug, clap::Args)]
struct InspectArgs {
    /// A stance library written by `stancekit precompute`.
    file: PathBuf,
}

/// The stairs example, built in so `stancekit precompute` runs anywhere.
const STAIRS: &str = include_str!("../../assets/motions/stairs_handrail.toml");
/// The project's humanoid, which the built-in example names.
const HUMANOID: &[u8] = include_bytes!("../../assets/robots/stancekit_humanoid.urdf");

#[derive(Debug, clap::Args)]
struct MorphArgs {
    /// Start polygon (JSON with `vertices`).
    from: PathBuf,
    /// Target polygon (JSON with `vertices`).
    to: PathBuf,
    /// Interpolation index in [0, 1].
    #[arg(long, allow_negative_numbers = true)]
    kappa: f64,
    /// What to print on stdout.
    #[arg(long, value_enum, default_value_t = OutputFormat::Text)]
    format: OutputFormat,
    /// Draw the paper's Fig. 2 (start, target, interpolates, motions, normals) to this SVG.
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
struct KappaGammaArgs {
    /// Stance file (.toml or .json).
    stance: PathBuf,
    /// Name of the contact whose force is limited.
    #[arg(long)]
    contact: String,
    /// Force fractions gamma (the contact's force norm <= gamma m g), comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1",
        allow_negative_numbers = true
    )]
    gammas: Vec<f64>,
    /// Stop when outer minus inner area is below this (m^2).
    #[arg(
        long,
        default_value_t = 1e-3,
        value_name = "M2",
        allow_negative_numbers = true
    )]
    precision: f64,
    /// What to print on stdout.
    #[arg(long, value_enum, default_value_t = OutputFormat::Text)]
    format: OutputFormat,
    /// Draw kappa against gamma (the paper's Fig. 4) to this SVG.
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
}

/// Output format on stdout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OutputFormat {
    /// A human-readable summary.
    Text,
    /// The polygon as JSON.
    Json,
}

#[derive(Debug, clap::Args)]
struct PolygonArgs {
    /// Stance file (.toml or .json).
    stance: PathBuf,
    /// Stop when outer minus inner area is below this (m^2).
    #[arg(
        long,
        default_value_t = 1e-3,
        value_name = "M2",
        allow_negative_numbers = true
    )]
    precision: f64,
    /// Stop after this many refinement steps.
    #[arg(
        long,
        default_value_t = 200,
        value_name = "N",
        allow_negative_numbers = true
    )]
    max_iterations: usize,
    /// What to print on stdout.
    #[arg(long, value_enum, default_value_t = OutputFormat::Text)]
    format: OutputFormat,
    /// Also write the JSON result to this file (written atomically).
    #[arg(short, long, value_name = "OUT.json")]
    output: Option<PathBuf>,
    /// Draw the contacts, the inner and outer polygons and the support points to this SVG.
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
    /// Print nothing on stderr but errors.
    #[arg(short, long)]
    quiet: bool,
}

/// What went wrong, with the exit code it maps to.
enum Failure {
    /// Bad input or usage (exit 2).
    Input(anyhow::Error),
    /// A computation with no answer (exit 1).
    NoAnswer(String),
}

impl From<files::FileError> for Failure {
    fn from(e: files::FileError) -> Self {
        Failure::Input(e.into())
    }
}

/// A polygon setting's error, naming the flag it came from (`--precision`, `--max-iterations`).
#[allow(clippy::needless_pass_by_value)] // used as map_err(flag_error)
fn flag_error(e: polygon::PolygonError) -> Failure {
    let field = match &e {
        polygon::PolygonError::BadSetting { field, .. }
        | polygon::PolygonError::BelowResolution { field, .. } => Some(field.replace('_', "-")),
        _ => None,
    };
    Failure::Input(match field {
        Some(f) => anyhow::anyhow!("--{f}: {e}"),
        None => anyhow::anyhow!("{e}"),
    })
}

impl PolygonArgs {
    fn to_settings(&self) -> Result<polygon::Settings, Failure> {
        let settings = polygon::Settings {
            precision: self.precision,
            max_iterations: self.max_iterations,
            ..Default::default()
        };
        settings.validate().map_err(flag_error)?;
        Ok(settings)
    }
}

/// Prints a report on stdout as JSON or text.
fn emit<R: serde::Serialize + output::Text>(
    format: OutputFormat,
    report: &R,
) -> Result<(), Failure> {
    match format {
        OutputFormat::Json => output::print(&format!(
            "{}\n",
            serde_json::to_string_pretty(report)
                .context("serializing the result")
                .map_err(Failure::Input)?
        )),
        OutputFormat::Text => output::print(&report.text()),
    }
    Ok(())
}

/// Checks a run's output paths before any work: each replaceable, none an input or another
/// output ([`files::prepare_output`]); their folders are created.
fn check_outputs(
    outputs: &[Option<&std::path::Path>],
    inputs: &[&std::path::Path],
) -> Result<(), Failure> {
    let outs: Vec<&std::path::Path> = outputs.iter().flatten().copied().collect();
    for (i, o) in outs.iter().enumerate() {
        let others: Vec<&std::path::Path> = outs[..i].to_vec();
        files::prepare_output(o, inputs, &others)?;
    }
    Ok(())
}

/// A file name from a motion's name: its letters, digits, `-`, `_` and `.` (others become `_`),
/// never a path (no separators, no leading dot), never empty.
fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let s = s.trim_start_matches('.').to_owned();
    if s.is_empty() {
        "library".into()
    } else {
        s
    }
}

/// Writes an output file atomically, creating its folder if needed.
fn write_file(path: &std::path::Path, contents: &[u8]) -> Result<(), Failure> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            Failure::Input(anyhow::anyhow!(
                "{}: cannot create folder: {e}",
                dir.display()
            ))
        })?;
    }
    files::write_atomic(path, contents)?;
    Ok(())
}

fn run_polygon(args: &PolygonArgs) -> Result<(), Failure> {
    let settings = args.to_settings()?;
    check_outputs(
        &[args.output.as_deref(), args.plot.as_deref()],
        &[&args.stance],
    )?;
    let stance = files::read_stance(&args.stance)?;
    if !args.quiet {
        eprintln!(
            "stancekit: {}: {} contacts, {} points, precision {} m^2",
            stance.name,
            stance.contacts.len(),
            stance
                .contacts
                .iter()
                .map(|c| c.points.len())
                .sum::<usize>(),
            settings.precision
        );
    }
    let start = Instant::now();
    let result = polygon::compute(&stance, &settings);
    let seconds = start.elapsed().as_secs_f64();
    let poly = match result {
        Ok(Some(p)) => p,
        Ok(None) => {
            return Err(Failure::NoAnswer(format!(
                "{}: no static equilibrium: no CoM position can be balanced by these contacts",
                args.stance.display()
            )))
        }
        Err(e @ polygon::PolygonError::Unbounded { .. }) => {
            return Err(Failure::NoAnswer(format!("{}: {e}", args.stance.display())))
        }
        Err(e @ polygon::PolygonError::Stance(_)) => {
            return Err(Failure::Input(anyhow::anyhow!(
                "{}: {e}",
                args.stance.display()
            )))
        }
        Err(e) => return Err(Failure::NoAnswer(format!("{}: {e}", args.stance.display()))),
    };
    let report = output::Report::new(&stance, &poly, seconds);
    let json = serde_json::to_string_pretty(&report)
        .context("serializing the result")
        .map_err(Failure::Input)?;
    if let Some(path) = &args.output {
        write_file(path, format!("{json}\n").as_bytes())?;
    }
    if let Some(path) = &args.plot {
        let svg = plot::polygon_svg(&stance, &poly).map_err(|e| Failure::Input(e.into()))?;
        write_file(path, svg.as_bytes())?;
    }
    match args.format {
        OutputFormat::Json => output::print(&format!("{json}\n")),
        OutputFormat::Text => output::print(&report.text()),
    }
    if !args.quiet {
        if !poly.converged {
            eprintln!(
                "stancekit: warning: stopped after {} iterations with outer - inner = {:.3e} m^2 > precision",
                poly.iterations,
                poly.outer_area - poly.area
            );
        }
        eprintln!(
            "stancekit: {} SOCPs in {:.2} ms",
            poly.solves,
            seconds * 1e3
        );
        for (what, path) in [("JSON", &args.output), ("SVG", &args.plot)] {
            if let Some(p) = path {
                eprintln!("stancekit: wrote {what} {}", p.display());
            }
        }
    }
    Ok(())
}

fn run_morph(args: &MorphArgs) -> Result<(), Failure> {
    check_outputs(&[args.plot.as_deref()], &[&args.from, &args.to])?;
    let from = files::read_polygon_vertices(&args.from)?;
    let to = files::read_polygon_vertices(&args.to)?;
    let input = |path: &PathBuf, e: morph::MorphError| {
        Failure::Input(anyhow::anyhow!("{}: {e}", path.display()))
    };
    let start = geom::ConvexPolygon::new(from).map_err(|e| {
        input(
            &args.from,
            morph::MorphError::Polygon {
                which: "start",
                source: e,
            },
        )
    })?;
    let target = geom::ConvexPolygon::new(to).map_err(|e| {
        input(
            &args.to,
            morph::MorphError::Polygon {
                which: "target",
                source: e,
            },
        )
    })?;
    let m = morph::Morph::between(&start, &target).map_err(|e| input(&args.from, e))?;
    let at = m
        .at(args.kappa)
        .map_err(|e| Failure::Input(anyhow::anyhow!("--kappa: {e}")))?;
    let report = output::MorphReport::new(&m, &at);
    if let Some(path) = &args.plot {
        let svg = plot::morph_svg(&m, args.kappa).map_err(|e| Failure::Input(e.into()))?;
        write_file(path, svg.as_bytes())?;
    }
    emit(args.format, &report)
}

/// Every force fraction of `--gammas` (or of the motion file) must be finite and >= 0.
fn check_gammas(gammas: &[f64]) -> Result<(), Failure> {
    match gammas.iter().find(|g| !(g.is_finite() && **g >= 0.0)) {
        Some(g) => Err(Failure::Input(anyhow::anyhow!(
            "--gammas: {g} must be finite and >= 0"
        ))),
        None => Ok(()),
    }
}

fn run_kappa_gamma(args: &KappaGammaArgs) -> Result<(), Failure> {
    let settings = polygon::Settings {
        precision: args.precision,
        ..Default::default()
    };
    settings.validate().map_err(flag_error)?;
    check_gammas(&args.gammas)?;
    check_outputs(&[args.plot.as_deref()], &[&args.stance])?;
    let stance = files::read_stance(&args.stance)?;
    let table = match transition::kappa_gamma(&stance, &args.contact, &args.gammas, &settings) {
        Ok(t) => t,
        Err(e @ transition::TransitionError::NoSuchContact(_)) => {
            return Err(Failure::Input(anyhow::anyhow!(
                "{}: --contact: {e}",
                args.stance.display()
            )))
        }
        Err(e) => return Err(Failure::NoAnswer(format!("{}: {e}", args.stance.display()))),
    };
    let report = output::KappaGammaReport::new(&table);
    if let Some(path) = &args.plot {
        let svg = plot::kappa_gamma_svg(&stance.name, &args.contact, &table)
            .map_err(|e| Failure::Input(e.into()))?;
        write_file(path, svg.as_bytes())?;
    }
    emit(args.format, &report)
}

fn run_precompute(args: &PrecomputeArgs) -> Result<(), Failure> {
    let path_for_errors = args
        .motion
        .clone()
        .unwrap_or_else(|| PathBuf::from("stairs_handrail.toml"));
    let input = match &args.motion {
        Some(p) => library::read_motion_input(p)?,
        // The built-in example's robot is built in too.
        None => library::motion_input(&path_for_errors, STAIRS.as_bytes().to_vec(), &|_| {
            Ok(HUMANOID.to_vec())
        })?,
    };
    let (motion, mut meta, input_files) = (input.motion, input.meta, input.files);
    meta.shard = args.shard;
    let mut settings = library::Settings::from_motion(&motion.settings);
    if let Some(p) = args.precision {
        settings.polygon.precision = p;
    }
    if let Some(g) = &args.gammas {
        settings.gammas.clone_from(g);
    }
    if let Some(o) = &args.outputs {
        settings.outputs.clone_from(o);
    }
    settings.polygon.validate().map_err(|e| {
        if args.precision.is_some() {
            flag_error(e)
        } else {
            // From the motion file's [settings].
            Failure::Input(anyhow::anyhow!(
                "{}: settings: {e}",
                path_for_errors.display()
            ))
        }
    })?;
    check_gammas(&settings.gammas)?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.mcap", file_stem(&motion.name))));
    let inputs: Vec<&std::path::Path> = input_files.iter().map(PathBuf::as_path).collect();
    check_outputs(&[Some(&output)], &inputs)?;
    let bar = progress::Bar::new(args.quiet, "precompute");
    let start = Instant::now();
    let no_answer = |e: library::LibraryError| match e {
        library::LibraryError::File { .. } => Failure::Input(anyhow::anyhow!("{e}")),
        other => Failure::NoAnswer(format!("{}: {other}", path_for_errors.display())),
    };
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            Failure::Input(anyhow::anyhow!(
                "{}: cannot create folder: {e}",
                dir.display()
            ))
        })?;
    }
    let summary = library::precompute_to_file(
        &motion.name,
        &motion.stances,
        &settings,
        args.shard,
        &meta,
        &output,
        &|d, t| {
            bar.set(d, t);
        },
    )
    .map_err(no_answer)?;
    bar.finish();
    let seconds = start.elapsed().as_secs_f64();
    if !args.quiet {
        eprintln!(
            "stancekit: {}: {} stances, {} polygons, {} transitions in {:.2} s; wrote {}",
            motion.name,
            summary.stances,
            summary.polygons,
            summary.transitions,
            seconds,
            output.display()
        );
    }
    Ok(())
}

fn run_merge(args: &MergeArgs) -> Result<(), Failure> {
    // merge_files checks the output against the parts before it reads them.
    let parts: Vec<&std::path::Path> = args.parts.iter().map(PathBuf::as_path).collect();
    library::merge_files(&parts, &args.output).map_err(|e| Failure::Input(anyhow::anyhow!("{e}")))
}

fn run_inspect(args: &InspectArgs) -> Result<(), Failure> {
    let c = library::read(&args.file).map_err(|e| Failure::Input(anyhow::anyhow!("{e}")))?;
    output::print(&output::inspect_text(&c));
    Ok(())
}

fn run_plot(args: &PlotArgs) -> Result<(), Failure> {
    check_outputs(&[Some(&args.output)], &[&args.file])?;
    let c = library::read(&args.file).map_err(|e| Failure::Input(anyhow::anyhow!("{e}")))?;
    let svg = plot::library_svg(&c).map_err(|e| {
        Failure::Input(anyhow::Error::from(e).context(args.file.display().to_string()))
    })?;
    write_file(&args.output, svg.as_bytes())
}

/// Set by Ctrl-C during `simulate`.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
/// Whether the running command stops by itself on Ctrl-C (`simulate`).
static GRACEFUL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// SIGINT or SIGTERM: a command that stops by itself (`simulate`) is asked to, once; otherwise
/// the temporary files of outputs being written are removed and the process exits (130), so a
/// killed command leaves neither a partial output nor a temporary file.
fn on_signal() {
    use std::sync::atomic::Ordering::SeqCst;
    if GRACEFUL.load(SeqCst) && !STOP.swap(true, SeqCst) {
        return;
    }
    files::remove_temps();
    std::process::exit(130);
}

fn run_simulate(args: &SimulateArgs) -> Result<(), Failure> {
    let input = |e: scenario::ScenarioError| Failure::Input(anyhow::anyhow!("{e}"));
    let sc = scenario::Scenario::read(&args.scenario).map_err(input)?;
    check_outputs(
        &[Some(&args.output), args.plot.as_deref()],
        &[&args.scenario, &sc.robot.0],
    )?;
    // Ctrl-C ends the run at the next control period and still writes its log (a second one
    // quits at once: see `on_signal`).
    GRACEFUL.store(true, std::sync::atomic::Ordering::SeqCst);
    // Progress in control periods (a terminal only): a long hold shows it is under way.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let periods = (sc.duration() / sc.file.simulation.control_dt)
        .ceil()
        .max(1.0) as usize;
    let stop = || STOP.load(std::sync::atomic::Ordering::SeqCst);
    let mut live = if args.live {
        let options = scenario::LiveOptions {
            host: args.live_host.clone(),
            port: args.live_port,
            rate: args.live_rate,
        };
        let live = scenario::Live::serve(&sc, &options).map_err(input)?;
        if !args.quiet {
            eprintln!(
                "live: serving ws://{}:{} (Foxglove: Open connection, Foxglove WebSocket); the run starts once a viewer subscribes",
                args.live_host,
                live.port()
            );
        }
        live.wait_for_subscriber(&stop);
        Some(live)
    } else {
        None
    };
    let bar = progress::Bar::new(args.quiet, "simulate (control periods)");
    let mut done = 0usize;
    let run = scenario::run_streaming(
        &sc,
        &mut |_| {
            done += 1;
            if done % 20 == 0 {
                bar.set(done, periods);
            }
        },
        &stop,
        &mut |run, runner| {
            if let Some(live) = live.as_mut() {
                live.period(run, runner);
            }
        },
    )
    .map_err(input)?;
    bar.finish();
    if let Some(live) = live.as_mut() {
        live.finish(&run);
    }
    let encoding = if args.log_json {
        scenario::LogEncoding::Json
    } else if args.log_exact {
        scenario::LogEncoding::ProtobufExact
    } else {
        scenario::LogEncoding::Protobuf
    };
    scenario::write_mcap_as(&run, &sc, &args.output, encoding).map_err(input)?;
    if let Some(svg_path) = &args.plot {
        let svg = plot::run_svg(&run, &scenario::snapshots(&run, &sc)).map_err(|e| {
            Failure::Input(anyhow::Error::from(e).context(svg_path.display().to_string()))
        })?;
        write_file(svg_path, svg.as_bytes())?;
    }
    if !args.quiet {
        let t = run.samples.last().map_or(0.0, |s| s.t);
        let tm = &run.timing;
        eprintln!(
            "{}: {t:.2} s simulated in {:.2} s ({:.2}x real time): physics {:.2} s, dynamics {:.2} s, QP assembly {:.2} s, QP {:.2} s",
            run.name, tm.total, run.real_time_factor(), tm.physics, tm.dynamics, tm.assembly, tm.qp
        );
        for r in &run.removals {
            eprintln!(
                "  {} at kappa = 1 (t = {:.3} s): measured {:.1} N ({:.1}% of m g), commanded {:.1} N{}",
                r.contact,
                r.t,
                r.measured,
                100.0 * r.measured / (run.mass * run.gravity),
                r.commanded,
                if r.dropped_by_controller { "" } else { ", still loaded: dropped at the end of its phase" }
            );
        }
        if !run.polygon_times.is_empty() {
            let ms: Vec<f64> = run.polygon_times.iter().map(|p| p.seconds * 1e3).collect();
            let solves: usize = run.polygon_times.iter().map(|p| p.solves).sum();
            let clarabel: usize = run.polygon_times.iter().map(|p| p.fallbacks).sum();
            eprintln!(
                "  {} phase polygon{} at their phases' start{}: largest {:.2} ms, mean {:.2} ms ({} support problems, {} by Clarabel)",
                ms.len(),
                if ms.len() == 1 { "" } else { "s" },
                if run.polygon_times.iter().any(|p| p.measured) { " from the measured placements" } else { "" },
                ms.iter().copied().fold(0.0, f64::max),
                ms.iter().sum::<f64>() / ms.len() as f64,
                solves,
                clarabel
            );
        }
        eprintln!("wrote {}", args.output.display());
    }
    if let Some(live) = live {
        if !args.quiet {
            eprintln!(
                "live: the run is over; serving until every viewer disconnects (Ctrl-C quits)"
            );
        }
        while live.clients() > 0 && !stop() {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        live.stop();
    }
    match &run.failure {
        Some(f) => Err(Failure::NoAnswer(format!(
            "the run stopped early ({f}); the log holds what happened until then"
        ))),
        None => Ok(()),
    }
}

/// Runs the command line on `args` (the first item is the program name) and returns the exit
/// code: 0 done, 1 a computation with no answer, 2 bad input or usage. `--help` and `--version`
/// print to stdout and return 0. Used by the `stancekit` binary and by `python -m stancekit`.
pub fn run<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args = match Args::try_parse_from(args) {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            // Printing the usage can only fail on a closed stream; nothing is left to say then.
            let _ = e.print();
            return code;
        }
    };
    let _ = ctrlc::set_handler(on_signal);
    let result = match &args.command {
        Command::Polygon(a) => run_polygon(a),
        Command::Morph(a) => run_morph(a),
        Command::KappaGamma(a) => run_kappa_gamma(a),
        Command::Precompute(a) => run_precompute(a),
        Command::Inspect(a) => run_inspect(a),
        Command::Plot(a) => run_plot(a),
        Command::Merge(a) => run_merge(a),
        Command::Simulate(a) => run_simulate(a),
    };
    match result {
        Ok(()) => 0,
        Err(Failure::NoAnswer(msg)) => {
            eprintln!("stancekit: {msg}");
            1
        }
        Err(Failure::Input(e)) => {
            eprintln!("stancekit: error: {e:#}");
            2
        }
    }
}

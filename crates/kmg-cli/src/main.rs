//! `kmg`: the KMG mesh generator on the command line.
//!
//! Exit codes: 0 success, 1 bad input (the message names what is wrong), 2 the mesh did not
//! converge (it is still written, with a warning).

/// `println!` that ends the program quietly when stdout is closed (`kmg bench | head`)
/// instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

/// `eprintln!` that ignores a closed stderr.
macro_rules! err {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod bench;
mod check;
mod mesh_cmd;
mod progress;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Exit code of a run whose mesh did not converge.
const EXIT_NOT_CONVERGED: u8 = 2;

/// KMG: finite-element triangle meshes from signed distance functions (Koko's KMG2D on top of
/// Persson–Strang's distmesh).
#[derive(Parser, Debug)]
#[command(name = "kmg", version, about, long_about = None, propagate_version = true)]
#[command(
    after_help = "Exit codes: 0 success, 1 bad input, 2 the mesh did not converge \
                        (it is still written)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Generate a mesh from a scene file or a built-in example, refine it and write it.
    Mesh(MeshArgs),
    /// List the built-in example domains.
    Examples,
    /// Load a mesh file, check every invariant and report quality statistics.
    Check(CheckArgs),
    /// Rerun the paper's tables and print them beside the paper's figures.
    Bench(BenchArgs),
}

/// The force law, as named on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Force {
    /// F = (1 - L^4) exp(-L^4) / L (the paper's default).
    BossenHeckbert,
    /// F = max(1 - L, 0) / L (distmesh).
    PerssonStrang,
}

/// The mesher's schedule, as named on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ScheduleArg {
    /// Coarse levels refined 1 -> 4, each smoothed, then a quality polish (the default).
    Multilevel,
    /// The paper's Algorithm 1 from Step 0 at h0 (what `kmg bench` uses for Tables 5-8).
    Paper,
}

/// Arguments of `kmg mesh`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
#[command(
    after_help = "Examples:\n  kmg mesh --example lshape -o lshape.msh\n  \
                        kmg mesh --example disc-graded --h0 0.025 --refine 5 --stats-json s.json\n  \
                        kmg mesh --example hook --order 2 --curved -o hook.vtu"
)]
struct MeshArgs {
    /// A scene file (RON, see assets/scenes/); its refine and order apply unless overridden.
    #[arg(value_name = "SCENE_FILE", required_unless_present = "example")]
    scene: Option<PathBuf>,
    /// A built-in example instead of a scene file (see `kmg examples`).
    #[arg(long, value_name = "NAME", conflicts_with = "scene")]
    example: Option<String>,
    /// The output file; its extension picks the format unless --format is given.
    #[arg(short, long, value_name = "OUT")]
    output: Option<PathBuf>,
    /// Output format: msh (Gmsh 4.1), msh22, vtu, vtk, triangle, matlab, json, svg.
    #[arg(long, value_name = "F")]
    format: Option<String>,
    /// Reference edge length h0 (overrides the scene's).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    h0: Option<f64>,
    /// Seed of the rejection step's random numbers.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    seed: Option<u64>,
    /// Regular refinements (1 -> 4 splits) after meshing [default: the scene file's, or 0].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    refine: Option<u32>,
    /// Element order: 1 (3-node) or 2 (6-node triangles) [default: the scene file's, or 1].
    #[arg(long, value_name = "1|2", value_parser = clap::value_parser!(u8).range(1..=2))]
    order: Option<u8>,
    /// With --order 2: put boundary midpoints on the curved boundary (straight by default).
    #[arg(long)]
    curved: bool,
    /// α of the geometry-based size function (> 0; only for scenes that use it).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    alpha: Option<f64>,
    /// The guaranteed minimum triangle quality, in [0, 1).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    qmin: Option<f64>,
    /// The force law.
    #[arg(long, value_enum, value_name = "LAW")]
    force: Option<Force>,
    /// The schedule [default: the scene file's, or multilevel].
    #[arg(long, value_enum, value_name = "S")]
    schedule: Option<ScheduleArg>,
    /// The iteration limit (the mesh is returned, not converged, when it is reached).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    iter_max: Option<usize>,
    /// Write statistics of the run as one JSON object to FILE.
    #[arg(long, value_name = "FILE")]
    stats_json: Option<PathBuf>,
    /// Print the node count and memory the size asks for (and the size objects' warnings)
    /// without meshing.
    #[arg(long)]
    estimate: bool,
    /// Run refinement on one thread (the result is the same bit for bit).
    #[arg(long)]
    sequential: bool,
    /// No progress bar and no summary line (warnings and errors are still printed).
    #[arg(short, long)]
    quiet: bool,
}

/// Arguments of `kmg check`.
#[derive(Args, Debug)]
struct CheckArgs {
    /// The mesh file (any format `kmg mesh` writes, except SVG).
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// The file's format, when its extension does not tell.
    #[arg(long, value_name = "F")]
    format: Option<String>,
    /// Also check against a built-in example's geometry: boundary nodes on the boundary, every
    /// node inside, the fixed points present and unmoved.
    #[arg(long, value_name = "NAME")]
    example: Option<String>,
    /// Also check against a scene file's geometry (as --example does) and its regions: each
    /// triangle's region, every interface and curve node on its curve.
    #[arg(long, value_name = "SCENE", conflicts_with = "example")]
    scene: Option<PathBuf>,
    /// With --scene: the h0 the mesh was made with (`kmg mesh --h0`), when it is not the
    /// file's; regions, curves and size objects are built at it.
    #[arg(long, value_name = "H", requires = "scene")]
    h0: Option<f64>,
    /// With --example, boundary midpoints of 6-node meshes are expected on the curved boundary.
    #[arg(long)]
    curved: bool,
    /// Also report how closely the mesh follows this scene file's size: achieved over asked
    /// edge length on the interior edges (median, 5 % and 95 %).
    #[arg(long, value_name = "SCENE_FILE")]
    size: Option<PathBuf>,
}

/// Arguments of `kmg bench`.
#[derive(Args, Debug)]
struct BenchArgs {
    /// Table 8 down to h0 = 0.05/32 (116 000 nodes) instead of 0.05/8.
    #[arg(long)]
    full: bool,
    /// Only these tables: 5, 6, 8, 9, geometry (comma separated; default all).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    tables: Vec<String>,
    /// Instead of the paper's tables: ours beside Gmsh's Frontal-Delaunay, one thread,
    /// median of 5, on the L-shape and uniform cases (needs Python with the gmsh package).
    #[arg(long)]
    peers: bool,
    /// The schedule of ours with --peers: multilevel or paper.
    #[arg(long, default_value = "multilevel", value_name = "NAME")]
    schedule: String,
    /// The Python that runs the Gmsh side (default: $KMG_PYTHON, else .venv/bin/python, else python3).
    #[arg(long, value_name = "PATH")]
    python: Option<String>,
    /// Instead of the paper's tables: time and peak memory per stage and level of one run of
    /// each case (the unit disc at about 1 M nodes and the uniform L-shape at 116 k).
    #[arg(long)]
    profile: bool,
    /// Instead of the paper's tables: ours (one thread) beside Triangle -pq30 at the same node
    /// count on the uniform L-shape (7k, 29k, 116k) and the unit disc at 1 M nodes, CPU time
    /// and peak memory of each side, then the disc on 2 threads (needs Python with the
    /// `triangle` package).
    #[arg(long)]
    triangle: bool,
    /// With --profile: these cases instead, as EXAMPLE:H0 (uniform size; repeatable).
    #[arg(long = "case", value_name = "EXAMPLE:H0")]
    cases: Vec<String>,
    /// With --profile and --triangle: mesh on this many threads (default 1).
    #[arg(long, default_value_t = 1, value_name = "N")]
    threads: usize,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with status 0; usage errors exit 1.
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let outcome = match cli.command {
        Command::Mesh(args) => mesh_cmd::run(&args),
        Command::Examples => {
            print_examples();
            Ok(Outcome::Done)
        }
        Command::Check(args) => check::run(&args),
        Command::Bench(args) => bench::run(&args),
    };
    match outcome {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::NotConverged) => ExitCode::from(EXIT_NOT_CONVERGED),
        Err(e) => {
            err!("error: {}", message(&e));
            ExitCode::from(1)
        }
    }
}

/// The error and its causes on one line, each cause once (I/O errors name their source in
/// their own message already).
fn message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.contains(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg
}

/// How a command ended, when it did not fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// Success.
    Done,
    /// A mesh was produced (and written) but did not converge.
    NotConverged,
}

fn print_examples() {
    let width = kmg_core::examples::EXAMPLES
        .iter()
        .map(|e| e.name.len())
        .max()
        .unwrap_or(0);
    for ex in kmg_core::examples::EXAMPLES {
        out!(
            "{:width$}  {}  [paper: {}]",
            ex.name,
            ex.description(),
            ex.paper
        );
    }
}

/// The names of the built-in examples, for error messages.
fn example_names() -> String {
    kmg_core::examples::EXAMPLES
        .iter()
        .map(|e| e.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The scene of a built-in example, or an error listing the names.
fn example_scene(name: &str) -> anyhow::Result<kmg_core::Scene> {
    kmg_core::examples::scene(name).ok_or_else(|| {
        anyhow::anyhow!(
            "unknown example {name:?}; the examples are: {}",
            example_names()
        )
    })
}

/// A `--format` value, or the format from the file's extension.
fn pick_format(
    path: &std::path::Path,
    format: Option<&str>,
) -> anyhow::Result<kmg_core::io::Format> {
    use kmg_core::io::Format;
    let names = || {
        Format::ALL
            .iter()
            .map(|f| f.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match format {
        Some(name) => Format::from_name(name)
            .ok_or_else(|| anyhow::anyhow!("unknown --format {name:?}; known: {}", names())),
        None => Format::from_path(path).ok_or_else(|| {
            anyhow::anyhow!(
                "cannot tell the format of {} from its extension; use --format ({})",
                path.display(),
                names()
            )
        }),
    }
}

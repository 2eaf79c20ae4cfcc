//! The `calor` command line: parses arguments, calls the library, maps errors to exit codes
//! (2 bad input, 3 instability, 1 other).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use calor::driver::RunOptions;
use calor::scene::builtin;
use calor::schedule::Schedule;

#[derive(Parser)]
#[command(
    name = "calor",
    version,
    about = "SPH heat conduction on the GPU with a CPU reference path"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    /// The f64 reference path (rayon).
    Cpu,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write final.csv, probes.csv and summary.json (and frames when asked).
    Run {
        /// A scene file, or a built-in scene name (see `calor scenes`).
        #[arg(default_value = "bar-dirichlet")]
        scene: String,
        /// Which backend computes.
        #[arg(long, value_enum, default_value = "cpu")]
        backend: BackendArg,
        /// Output folder [default: out/<scene name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scene key by its dotted path, e.g. `--set blocks.0.dx=0.02`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print which passes run, why and how often, then exit.
        #[arg(long)]
        explain: bool,
    },
    /// Draw a saved `final.csv` or `.vtu` frame as a PNG image, without re-running.
    Render {
        /// A `final.csv` or a `frames/NNNNN.vtu` file.
        file: PathBuf,
        /// x, y, z or iso.
        #[arg(long, default_value = "iso")]
        view: String,
        /// Image size in pixels, WIDTHxHEIGHT.
        #[arg(long, default_value = "640x360")]
        size: String,
        /// inferno, turbo or viridis.
        #[arg(long, default_value = "inferno")]
        colormap: String,
        /// Colour range MIN,MAX [default: the frame's own range].
        #[arg(long, allow_hyphen_values = true)]
        range: Option<String>,
        /// Draw only particles within half a spacing of a plane, AXIS=VALUE (e.g. z=0.05).
        #[arg(long, allow_hyphen_values = true)]
        slice: Option<String>,
        /// Isotherm levels L1,L2,...
        #[arg(long, allow_hyphen_values = true)]
        contours: Option<String>,
        /// Unit shown in the caption "temperature [UNIT]".
        #[arg(long, default_value = calor::render::DEFAULT_UNIT)]
        unit: String,
        /// Simulated time shown [default: the .vtu's time, or summary.json's next to the file].
        #[arg(long)]
        time: Option<f64>,
        /// Output PNG [default: FILE with the extension .png].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the built-in scenes.
    Scenes,
    /// What accuracy costs: run every combination of --vary values and write study.csv,
    /// study.md and study.png (error against wall time). No --vary: the preset on the seed bar.
    Study {
        /// A scene with an [analytic] closed form (a file or a built-in name).
        #[arg(default_value = "bar-dirichlet")]
        scene: String,
        /// KEY=V1,V2,... (dotted scene keys, or dx, kernel, h_over_dx, c_th, laplacian); repeatable.
        #[arg(long, value_name = "KEY=V1,V2,...")]
        vary: Vec<String>,
        /// Backends to compare: cpu, gpu, or cpu,gpu [default: every one the machine has].
        #[arg(long)]
        backend: Vec<String>,
        /// Output folder [default: out/study-<scene>].
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run(cli: Cli) -> calor::Result<()> {
    match cli.command {
        Command::Render {
            file,
            view,
            size,
            colormap,
            range,
            slice,
            contours,
            unit,
            time,
            out,
        } => {
            let args = calor::render::cli::RenderArgs {
                view,
                size,
                colormap,
                range,
                slice,
                contours,
                unit,
                time,
            };
            let (out, drawn) = calor::render::cli::render_file(&file, &args, out.as_deref())?;
            println!("{}: {drawn} particles -> {}", file.display(), out.display());
            Ok(())
        }
        Command::Study {
            scene,
            vary,
            backend,
            out,
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("study-{scene}")));
            calor::study::cli::run(&scene, &vary, &backend, &out)?;
            Ok(())
        }
        Command::Scenes => {
            let width = builtin::ALL.iter().map(|b| b.name.len()).max().unwrap_or(0);
            for b in builtin::ALL {
                println!("{:<width$}  {}", b.name, b.summary);
            }
            Ok(())
        }
        Command::Run {
            scene,
            backend: BackendArg::Cpu,
            out,
            set,
            explain,
        } => {
            let scene = calor::load_scene(&scene, &set)?;
            for w in &scene.warnings {
                eprintln!("warning: {w}");
            }
            if explain {
                println!(
                    "scene {} ({}): {} particles in {} block(s), end time {}, {} output time(s)",
                    scene.name,
                    scene.file,
                    scene.particles(),
                    scene.blocks.len(),
                    scene.end_time,
                    scene.output_times.len()
                );
                match scene.fixed_dt {
                    Some(dt) => println!("time step: fixed dt = {dt:e} (time.dt)"),
                    None => println!(
                        "time step: dt = C_th min(rho c h^2 / k) with C_th = {} (PHYSICS.md eq 12)",
                        scene.c_th
                    ),
                }
                print!("{}", Schedule::build(&scene).explain());
                return Ok(());
            }
            let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            let opts = RunOptions {
                out_dir: out_dir.clone(),
                progress: std::io::stderr().is_terminal(),
            };
            let s = calor::run_cpu(&scene, &opts)?.summary;
            // Warnings raised during the run (e.g. images skipped for want of an adapter).
            for w in s.warnings.iter().filter(|w| !scene.warnings.contains(w)) {
                eprintln!("warning: {w}");
            }
            println!(
                "{}: {} particles, {} steps of dt {:.3e} to t = {} on {} in {:.2} s ({:.2e} particle-steps/s); energy error {:.1e} -> {}",
                s.scene,
                s.particles,
                s.steps,
                s.dt,
                s.time,
                s.backend,
                s.wall_seconds,
                s.particle_steps_per_second,
                s.energy_error_relative,
                out_dir.display()
            );
            Ok(())
        }
    }
}

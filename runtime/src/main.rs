//! The `pushrec` command line.

use clap::{Parser, Subcommand};
use pushrec::scenario::Scenario;
use pushrec_control::TorqueLaw;
use std::io::{stdin, stdout};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "pushrec", version, about = "Push recovery of a quadruped on generated dynamics kernels")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the kernels on JSON Lines states from stdin: {"q": [18], "qd": [18]} per line,
    /// with an optional "normals": [12] (the ground normal under each foot; world z if absent).
    Kernels {
        /// Evaluate the generic f64 algorithms instead of the generated code.
        #[arg(long)]
        generic: bool,
        /// With --generic: give every foot this ball radius (m) instead of the robot's own.
        #[arg(long, requires = "generic")]
        foot_radius: Option<f64>,
    },
    /// Run one scenario and write log.csv, summary.json, figures and snapshots.
    Simulate {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/simulate")]
        out: PathBuf,
        /// Override the scenario's torque law.
        #[arg(long, value_parser = ["paper", "consistent", "optimal"])]
        law: Option<String>,
    },
    /// Run every paper scenario with each torque law and write report.md.
    Reproduce {
        /// Output folder.
        #[arg(long, default_value = "out/reproduce")]
        out: PathBuf,
        /// Folder of the scenario files.
        #[arg(long, default_value = "scenarios")]
        scenarios: PathBuf,
    },
    /// Serve control ticks over stdin/stdout, one JSON line each (see README).
    Serve {
        /// Use stdin/stdout (the only transport).
        #[arg(long)]
        stdio: bool,
        /// Scenario giving the gains, law, backend and terrain (contact frames, μ).
        #[arg(long)]
        scenario: PathBuf,
        /// Override the scenario's torque law.
        #[arg(long, value_parser = ["paper", "consistent", "optimal"])]
        law: Option<String>,
    },
    /// Bisect the largest survivable push per direction, duration, terrain and controller variant.
    Sweep {
        /// Sweep spec (TOML, see sweeps/quick.toml).
        spec: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Run only shard i of n (jobs i, i+n, i+2n, ...), e.g. 0/4.
        #[arg(long)]
        shard: Option<pushrec::sweep::Shard>,
        /// Reuse the finished bisections in OUT/journal.csv of an interrupted run
        /// of the same spec and shard; run only the rest.
        #[arg(long)]
        resume: bool,
    },
    /// Join sweep shard folders into one results.csv, polar plots and sweep.md.
    SweepMerge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Show the generated kernels of the robot this binary was built for.
    Codegen {
        /// Print the whole generated source.
        #[arg(long)]
        print: bool,
    },
    /// Robot descriptions (any robot; no build needed).
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
}

#[derive(Subcommand)]
enum RobotCommand {
    /// Write a robot.toml for a URDF: legs in cycle order, feet, a stance by inverse kinematics.
    Init {
        /// The robot's URDF.
        urdf: PathBuf,
        /// Folder of the new robot.toml (default: the URDF's folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Base height above the ground, m (default: knees at 90°).
        #[arg(long)]
        height: Option<f64>,
        /// Knee direction (default: what the joint limits admit, else the zero pose's bend, else inward).
        #[arg(long, value_parser = ["forward", "backward", "inward", "outward"])]
        knees: Option<String>,
        /// Copy the URDF beside robot.toml instead of naming it by a relative path.
        #[arg(long)]
        copy_urdf: bool,
        /// Overwrite an existing robot.toml.
        #[arg(long)]
        force: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Kernels { generic, foot_radius } => kernels(generic, foot_radius),
        Command::Simulate { scenario, out, law } => simulate(&scenario, &out, law.as_deref()),
        Command::Reproduce { out, scenarios } => reproduce(&scenarios, &out),
        Command::Serve { stdio: _, scenario, law } => serve(&scenario, law.as_deref()),
        Command::Sweep { spec, out, shard, resume } => sweep(&spec, &out, shard, resume),
        Command::SweepMerge { dirs, out } => sweep_merge(&dirs, &out),
        Command::Codegen { print } => codegen(print),
        Command::Robot { command: RobotCommand::Init { urdf, out, height, knees, copy_urdf, force } } => {
            let knees = knees.as_deref().and_then(pushrec_codegen::init::Knees::parse);
            let options = pushrec_codegen::init::InitOptions { height, knees };
            robot_init(&pushrec::robot_init::InitRequest { urdf, out, options, copy_urdf, force })
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn kernels(generic: bool, foot_radius: Option<f64>) -> Result<(), String> {
    let input = stdin().lock();
    let output = std::io::BufWriter::new(stdout().lock());
    let result = if generic {
        let mut reference = pushrec_generated::built_robot()
            .map(|r| pushrec_codegen::reference::GenericKernels::new(&r))
            .map_err(|e| e.to_string())?;
        if let Some(radius) = foot_radius {
            if !(radius.is_finite() && radius >= 0.0) {
                return Err(format!("--foot-radius {radius}: must be a finite number >= 0 (m)"));
            }
            reference.model.feet.iter_mut().for_each(|f| f.radius = radius);
        }
        pushrec::kernels_cli::run(&reference, input, output)
    } else {
        pushrec::kernels_cli::run(&pushrec_generated::Generated, input, output)
    };
    result.map(|_| ()).map_err(|e| e.to_string())
}

fn robot_init(request: &pushrec::robot_init::InitRequest) -> Result<(), String> {
    let written = pushrec::robot_init::init(request)?;
    let mut text = written.init.summary();
    text += &format!("wrote {} (urdf = \"{}\")\n", written.toml_path.display(), written.urdf_ref);
    write_stdout(&text)
}

fn codegen(print: bool) -> Result<(), String> {
    use pushrec_generated::kernels as k;
    use std::fmt::Write as _;
    let mut text = String::new();
    if print {
        text.push_str(pushrec_generated::SOURCE);
    } else {
        let row = |t: &mut String, cells: [&dyn std::fmt::Display; 9]| {
            let [a, b, c, d, e, f, g, h, i] = cells;
            let _ = writeln!(t, "{a:<14} {b:>6} {c:>6} {d:>5} {e:>5} {f:>5} {g:>5} {h:>6} {i:>6}");
        };
        let _ = writeln!(
            text,
            "robot {} ({}), generator {}",
            k::ROBOT_NAME,
            k::ROBOT_TOML_PATH,
            k::GENERATOR_VERSION
        );
        row(&mut text, [&"kernel", &"adds", &"muls", &"divs", &"negs", &"trig", &"sqrt", &"lines", &"lanes"]);
        for c in k::KERNEL_COSTS {
            row(
                &mut text,
                [&c.name, &c.adds, &c.muls, &c.divs, &c.negs, &c.trig, &c.sqrts, &c.lines, &c.in_lanes],
            );
        }
        let _ = writeln!(text, "total lines: {}", pushrec_generated::SOURCE.lines().count());
    }
    write_stdout(&text)
}

/// Writes to stdout; a closed pipe (`| head`) is not an error.
fn write_stdout(text: &str) -> Result<(), String> {
    use std::io::Write as _;
    match stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.to_string()),
        _ => Ok(()),
    }
}

fn load_scenario(path: &Path, law: Option<&str>) -> Result<Scenario, String> {
    let mut scenario = Scenario::load(path).map_err(|e| e.to_string())?;
    if let Some(law) = law {
        scenario.control.torque_law = match law {
            "consistent" => TorqueLaw::Consistent,
            "optimal" => TorqueLaw::Optimal,
            _ => TorqueLaw::Paper,
        };
    }
    Ok(scenario)
}

fn simulate(path: &Path, out: &Path, law: Option<&str>) -> Result<(), String> {
    let scenario = load_scenario(path, law)?;
    let robot = pushrec_generated::built_robot().map_err(|e| e.to_string())?;
    let mut progress = pushrec::progress::RunProgress::new(&scenario.name);
    let written = pushrec::outputs::simulate_to_dir(&scenario, &robot, out, &mut |f| progress.update(f))
        .map_err(|e| e.to_string())?;
    progress.finish(written.output.ended_early.as_deref().unwrap_or("done"));
    let m = &written.metrics;
    let mut text = format!(
        "x RMS {:.4} m, max {:.4} m; z RMS {:.4} m, max {:.4} m; pitch RMS {:.4} rad, max {:.4} rad\n",
        m.x.rms, m.x.max, m.z.rms, m.z.max, m.pitch.rms, m.pitch.max
    );
    if let Some(why) = &written.output.ended_early {
        text += &format!("ended early: {why}\n");
    }
    text += &format!("wrote {}\n", out.display());
    write_stdout(&text)
}

fn reproduce(scenarios: &Path, out: &Path) -> Result<(), String> {
    let robot = pushrec_generated::built_robot().map_err(|e| e.to_string())?;
    let report = pushrec::reproduce::reproduce(scenarios, out, &robot).map_err(|e| e.to_string())?;
    write_stdout(&format!("wrote {}\n", report.display()))
}

fn serve(path: &Path, law: Option<&str>) -> Result<(), String> {
    let scenario = load_scenario(path, law)?;
    let robot = pushrec_generated::built_robot().map_err(|e| e.to_string())?;
    let (mut controller, frames) =
        pushrec::serve::scenario_controller(&scenario, &robot).map_err(|e| e.to_string())?;
    let gait = pushrec::serve::ServeGait::of(&scenario, &robot)?;
    pushrec::serve::serve_with(&mut controller, frames, gait, stdin().lock(), stdout().lock())
        .map_err(|e| e.to_string())?;
    Ok(())
}

fn sweep(spec: &Path, out: &Path, shard: Option<pushrec::sweep::Shard>, resume: bool) -> Result<(), String> {
    let shard = shard.unwrap_or(pushrec::sweep::Shard::ALL);
    let options = pushrec::sweep::SweepOptions { shard, progress: true, resume };
    let outcome = pushrec::sweep::run_sweep(spec, out, &options).map_err(|e| e.to_string())?;
    print_sweep(&outcome, out)
}

fn sweep_merge(dirs: &[PathBuf], out: &Path) -> Result<(), String> {
    let outcome = pushrec::sweep::merge(dirs, out).map_err(|e| e.to_string())?;
    print_sweep(&outcome, out)
}

fn print_sweep(outcome: &pushrec::sweep::SweepOutcome, out: &Path) -> Result<(), String> {
    let runs: u64 = outcome.rows.iter().map(|r| u64::from(r.runs)).sum();
    let mut text = format!("{} bisections, {runs} simulations\n", outcome.rows.len());
    if outcome.resumed > 0 {
        text += &format!("{} of them resumed from {}\n", outcome.resumed, pushrec::sweep::journal::FILE);
    }
    if !outcome.complete {
        text += "partial (a shard): merge the shard folders with `pushrec sweep-merge`\n";
    }
    text += &format!("wrote {}\n", out.display());
    write_stdout(&text)
}

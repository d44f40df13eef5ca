//! The `pushrec` command line.

use clap::{Parser, Subcommand};
use std::io::{stdin, stdout};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "pushrec", version, about = "Push recovery of a quadruped on generated dynamics kernels")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the kernels on JSON Lines states from stdin: {"q": [18], "qd": [18]} per line.
    Kernels {
        /// Evaluate the generic f64 algorithms instead of the generated code.
        #[arg(long)]
        generic: bool,
    },
    /// Show the generated kernels of the robot this binary was built for.
    Codegen {
        /// Print the whole generated source.
        #[arg(long)]
        print: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Kernels { generic } => kernels(generic),
        Command::Codegen { print } => {
            codegen(print);
            Ok(())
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

fn kernels(generic: bool) -> Result<(), String> {
    let input = stdin().lock();
    let output = std::io::BufWriter::new(stdout().lock());
    let result = if generic {
        let reference = pushrec::robot::generic_kernels().map_err(|e| e.to_string())?;
        pushrec::kernels_cli::run(&reference, input, output)
    } else {
        pushrec::kernels_cli::run(&pushrec_generated::Generated, input, output)
    };
    result.map(|_| ()).map_err(|e| e.to_string())
}

fn codegen(print: bool) {
    use pushrec_generated::kernels as k;
    if print {
        print!("{}", pushrec_generated::SOURCE);
        return;
    }
    println!("robot {} ({}), generator {}", k::ROBOT_NAME, k::ROBOT_TOML_PATH, k::GENERATOR_VERSION);
    println!(
        "{:<14} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>6}",
        "kernel", "adds", "muls", "divs", "negs", "trig", "sqrt", "lines"
    );
    for c in k::KERNEL_COSTS {
        println!(
            "{:<14} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>6}",
            c.name, c.adds, c.muls, c.divs, c.negs, c.trig, c.sqrts, c.lines
        );
    }
    println!("total lines: {}", pushrec_generated::SOURCE.lines().count());
}

//! `hoverlab`: the command-line front of the toolkit.
//!
//! One module per command under `commands/`; the readers, the metric, the evaluation and the
//! tuner are the `hoverlab-replay` library's.

/// `print!` through [`common::write_stdout`], returning early with its error (so a full
/// disk ends the command with exit 1, a closed pipe is not an error): never `print!`, which
/// panics when stdout fails.
macro_rules! out {
    ($($t:tt)*) => {
        $crate::common::write_stdout(&::std::format!($($t)*))?
    };
}

/// `println!` through [`common::write_stdout`] (see [`out!`]).
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::common::write_stdout(&::std::format!("{}\n", ::std::format_args!($($t)*)))?
    };
}

mod commands;
mod common;
mod output;
mod report;
mod tables;

use clap::{CommandFactory, Parser, Subcommand};

/// Estimation and control of a quadrotor attitude: the paper, simulated, designed, and on real logs.
#[derive(Parser)]
#[command(
    name = "hoverlab",
    version,
    about,
    after_help = "Examples:
  hoverlab paper                       (every experiment of the paper, report in out/paper)
  hoverlab estimate FILE --filter mekf (score an estimator on a recording)
Docs: docs/ in the repository (architecture, conventions, the paper's equations in the code)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every experiment of the paper and write the report (the main job).
    Paper(commands::paper::Args),
    /// Print the vehicle parameters (default: the paper's prototype) as TOML.
    Vehicle(commands::vehicle::Args),
    /// Linearize the vehicle about hover and design the paper's LQR controllers.
    Design(commands::design::Args),
    /// Run attitude estimators on a recorded IMU file and score them against its reference.
    Estimate(commands::estimate::Args),
    /// Run every estimator on many recordings and average the scores.
    Evaluate(commands::evaluate::Args),
    /// Search an estimator's parameters that minimise the RMSE on recordings.
    Tune(commands::tune::Args),
    /// Identify vehicle parameters from bench measurements.
    Identify(commands::identify::Args),
    /// Run a closed-loop scenario file.
    Simulate(commands::simulate::Args),
    /// Fly the paper's hover and a waypoint flight under wind and uncertainty for each design; write a report.
    Robustness(commands::robustness::Args),
    /// Measure the speed of the loop, the estimators and the Riccati solvers.
    Bench(commands::bench::Args),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions(commands::completions::Args),
    /// Print the man page (roff), or write one page per command into a directory.
    Man(commands::man::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Paper(a) => commands::paper::run(a),
        Command::Vehicle(a) => commands::vehicle::run(a),
        Command::Design(a) => commands::design::run(a),
        Command::Estimate(a) => commands::estimate::run(a),
        Command::Evaluate(a) => commands::evaluate::run(a),
        Command::Tune(a) => commands::tune::run(a),
        Command::Identify(a) => commands::identify::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Robustness(a) => commands::robustness::run(a),
        Command::Bench(a) => commands::bench::run(a),
        Command::Completions(a) => commands::completions::run(a, Cli::command()),
        Command::Man(a) => commands::man::run(a, Cli::command()),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

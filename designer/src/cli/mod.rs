//! The `gianduja` command line: argument parsing and dispatch.

mod controller;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Automatic design of robot-swarm control software with local communication.
#[derive(Debug, Parser)]
#[command(name = "gianduja", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Import, export, convert and show controller files.
    #[command(subcommand)]
    Controller(controller::Command),
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Controller(c) => controller::run(c),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gianduja: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

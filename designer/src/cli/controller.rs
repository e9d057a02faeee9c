//! `gianduja controller ...`: controller files in and out of every form.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Subcommand, ValueEnum};
use fsm_format::{Method, automode, describe, text};

use crate::files::{read_controller, write_controller};

#[derive(Debug, Subcommand)]
pub(super) enum Command {
    /// Read an AutoMoDe controller string and write it as a controller file.
    Import {
        /// The method whose parser reads the string (chocolate, gianduja, gianduja-e, gianduja2, ...).
        #[arg(long)]
        method: Method,
        /// The string, as given to automode_main --fsm-config.
        #[arg(long, allow_hyphen_values = true, required_unless_present = "irace_line")]
        automode: Option<String>,
        /// A configuration line as irace prints its best ones (`ID  --nstates ...`).
        #[arg(long, allow_hyphen_values = true, conflicts_with = "automode")]
        irace_line: Option<String>,
        /// Output file; the extension chooses the form (.gfsm, .toml, .automode).
        #[arg(short, long)]
        output: PathBuf,
        /// Refuse keys the method does not use, instead of ignoring them with a warning.
        #[arg(long)]
        strict: bool,
    },
    /// Print a controller file as an AutoMoDe string or in the text form.
    Export {
        /// The controller file.
        file: PathBuf,
        /// What to print.
        #[arg(long, value_enum)]
        format: ExportFormat,
        /// Method of an .automode input without a `# method:` line.
        #[arg(long)]
        method: Option<Method>,
    },
    /// Convert a controller file to another form, chosen by the output's extension.
    Convert {
        /// Input file.
        input: PathBuf,
        /// Output file.
        output: PathBuf,
        /// Method of an .automode input without a `# method:` line.
        #[arg(long)]
        method: Option<Method>,
    },
    /// Describe a controller: its states, transitions and what each module does.
    Show {
        /// The controller file.
        file: PathBuf,
        /// Print the PFSM as a Graphviz DOT graph instead.
        #[arg(long)]
        dot: bool,
        /// Method of an .automode input without a `# method:` line.
        #[arg(long)]
        method: Option<Method>,
    },
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(super) enum ExportFormat {
    /// The AutoMoDe controller string (PFSMs only).
    Automode,
    /// The readable TOML text form.
    Text,
}

pub(super) fn run(command: Command) -> Result<()> {
    match command {
        Command::Import { method, automode: string, irace_line, output, strict } => {
            let controller = match (string, irace_line) {
                (Some(string), _) => {
                    let parsed = automode::parse(method, &string, automode::Options { strict })
                        .context("cannot import the AutoMoDe string")?;
                    for w in &parsed.warnings {
                        eprintln!("warning: {w}");
                    }
                    parsed.controller
                }
                (None, Some(line)) => crate::interop::from_irace_line(method, &line)?,
                (None, None) => unreachable!("clap requires one"),
            };
            write_controller(&output, &controller)?;
            eprintln!("wrote {} ({})", output.display(), summary(&controller));
            Ok(())
        }
        Command::Export { file, format, method } => {
            let c = read_controller(&file, method, false)?;
            match format {
                ExportFormat::Automode => {
                    let Ok(s) = automode::write(&c) else {
                        bail!("{}: {} controllers are networks; they have no AutoMoDe string", file.display(), c.method)
                    };
                    println!("{s}");
                }
                ExportFormat::Text => print!("{}", text::write(&c)),
            }
            Ok(())
        }
        Command::Convert { input, output, method } => {
            let c = read_controller(&input, method, false)?;
            write_controller(&output, &c)?;
            eprintln!("wrote {} ({})", output.display(), summary(&c));
            Ok(())
        }
        Command::Show { file, dot, method } => {
            let c = read_controller(&file, method, false)?;
            if dot {
                match describe::dot(&c) {
                    Some(d) => print!("{d}"),
                    None => bail!("{}: a network has no state diagram", file.display()),
                }
            } else {
                print!("{}", describe::describe(&c));
                if let Ok(s) = automode::write(&c) {
                    println!(
                        "AutoMoDe string ({}): {s}",
                        c.method.automode_switch().map_or("Chocolate build".to_string(), |m| format!("-m {m}"))
                    );
                }
            }
            Ok(())
        }
    }
}

fn summary(c: &fsm_format::Controller) -> String {
    match c.pfsm() {
        Some(p) => format!("{} PFSM, {} states, {} transitions", c.method, p.states.len(), p.transition_count()),
        None => format!("{} network", c.method),
    }
}

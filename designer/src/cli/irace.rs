//! `gianduja irace export`: a scenario for the real irace with our simulator as target runner.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use fsm_format::Method;

use crate::optimise::interop::{self, Export};

#[derive(Debug, Subcommand)]
pub(super) enum Irace {
    /// Write parameters.txt, scenario.txt, instances.txt and target-runner into DIR.
    Export {
        /// The PFSM method to tune.
        #[arg(long)]
        method: Method,
        /// The mission (name or file).
        #[arg(long)]
        mission: String,
        /// The model (name or file).
        #[arg(long, default_value = "design")]
        model: String,
        /// irace's maxExperiments (simulations).
        #[arg(long, default_value_t = 200_000, value_parser = super::values::budget)]
        budget: u64,
        /// irace's seed (0 to 2147483646), and the seed the instances are drawn from.
        #[arg(long, default_value_t = 1, value_parser = super::values::irace_seed)]
        seed: u64,
        /// Target runs at once (irace's `parallel`).
        #[arg(long, default_value_t = 1, value_parser = super::values::cores)]
        parallel: usize,
        /// How many instances (simulation seeds) to list.
        #[arg(long, default_value_t = 2000, value_parser = super::values::count)]
        instances: usize,
        /// The scenario directory.
        dir: PathBuf,
        /// Replace files in DIR that an earlier export did not write (a scenario edited by
        /// hand).
        #[arg(long)]
        force: bool,
    },
}

pub(super) fn run(command: Irace) -> Result<()> {
    match command {
        Irace::Export { method, mission, model, budget, seed, parallel, instances, dir, force } => {
            // Check the mission and model now, not in irace's first run.
            let scenario = crate::evaluate::scenario::Scenario::load(&mission, &model)?;
            // Refused as `design` refuses it: no tuning can make robots hear a byte they lack.
            if let Some(why) = crate::evaluate::scenario::cannot_hear(method, &scenario.mission) {
                bail!("{why}");
            }
            // irace runs the target runner inside `dir`: a mission or model file named
            // relative to here must be named absolutely there.
            let mission = crate::files::absolute_if_file(&mission)?;
            let model = crate::files::absolute_if_file(&model)?;
            let exe = std::env::current_exe().context("locating the gianduja binary")?;
            let e = Export { method, mission, model, budget, seed, parallel, instances };
            interop::export(&dir, &e, &exe, force)?;
            // A directory name with a control character cannot be pasted as shown (found by the
            // twenty-sixth probe: `new\nline` read as another name): no command is offered for it.
            let quoted = crate::text::quote(&dir.to_string_lossy());
            let shown = crate::text::printable_line(&quoted);
            let run =
                if shown == quoted { format!("cd -- {quoted} && irace") } else { "in that directory, irace".into() };
            println!(
                "wrote {}/{{parameters.txt,scenario.txt,instances.txt,target-runner}}; run: {run} --scenario \
                 scenario.txt (irace is the R package's bin/irace; Debian: /usr/lib/R/site-library/irace/bin/irace)",
                hal::host::shown(&dir),
            );
            Ok(())
        }
    }
}

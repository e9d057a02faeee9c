//! `gianduja parity`: the same controllers in our simulator and in ARGoS3, side by side.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;

use crate::evaluate::argos::ArgosConfig;
use crate::evaluate::parity::{ArgosJournal, Entry, Sampling, compare, markdown, read_groups};
use crate::files::{check_outputs, write_atomic};
use crate::text::shell_word;

#[derive(Debug, Args)]
pub(super) struct Parity {
    /// Lists of controllers: `[MISSION METHOD]` groups of AutoMoDe strings (the format of the
    /// paper's designs, designer/data/paper-designs.txt).
    lists: Vec<PathBuf>,
    /// Also the first N of each group of the paper's own designs.
    #[arg(long, value_name = "N", value_parser = super::values::count)]
    paper: Option<usize>,
    /// Runs per controller in each engine.
    #[arg(long, default_value_t = 100, value_parser = super::values::runs)]
    runs: u64,
    /// Evaluation seed (ARGoS's seeds are made from the same run seeds).
    #[arg(long, default_value_t = 1, value_parser = super::values::seed)]
    seed: u64,
    /// Threads of our simulator, and ARGoS3 processes at a time.
    #[arg(long, default_value_t = 0, value_parser = super::values::threads)]
    threads: usize,
    /// The ARGoS3 installation's configuration (default: $GIANDUJA_ARGOS, then
    /// ~/.config/gianduja/argos.toml).
    #[arg(long, value_name = "FILE")]
    argos_config: Option<PathBuf>,
    /// Write the whole report (Markdown) to this file instead of printing the table.
    #[arg(long, value_name = "FILE")]
    markdown: Option<PathBuf>,
}

/// The first line of a report of `parity --markdown`, by which a later one knows it may replace it.
const TITLE: &str = "# Fidelity: the same controllers in gianduja and in ARGoS3";

pub(super) fn run(a: Parity) -> Result<()> {
    let mut entries: Vec<Entry> = Vec::new();
    for list in &a.lists {
        let text = crate::files::read_text(list, crate::files::limit::LIST, "controller list")?;
        let name = list.file_name().map_or_else(|| list.display().to_string(), |n| n.to_string_lossy().into_owned());
        entries.extend(read_groups(&text, &name, None)?);
    }
    if let Some(n) = a.paper {
        let largest = crate::experiment::paper::designs()?.iter().map(|d| d.index + 1).max().unwrap_or(0);
        if n > largest {
            // Found by the twenty-third probe: 15 ran the paper's 14 without a word.
            bail!("--paper {n}: the paper gives at most {largest} designs per mission and method");
        }
        entries.extend(read_groups(crate::experiment::paper::TEXT, "paper", Some(n))?);
    }
    if entries.is_empty() {
        bail!("no controllers: give lists of `[MISSION METHOD]` groups, or --paper N");
    }
    if a.runs < 2 {
        bail!("--runs must be at least 2");
    }
    let config = ArgosConfig::load(a.argos_config.as_deref())?;
    // The report's path is checked before the runs (hours of ARGoS3), not after them.
    if let Some(path) = &a.markdown {
        let mut inputs: Vec<(&str, &Path)> = a.lists.iter().map(|l| ("controller list", l.as_path())).collect();
        inputs.push(("the ARGoS3 configuration", Path::new(&config.origin)));
        inputs.push(("automode_main", &config.automode_main));
        inputs.extend(config.automode_main_e.as_deref().map(|e| ("automode_main_e", e)));
        check_outputs(&inputs, &[("--markdown", path)])?;
        crate::files::check_extension(path, "a Markdown report", &["md"])?;
        // Its ARGoS3 runs are kept in a file beside it: there is none beside a device (found by
        // the twenty-third probe: `/dev/stdout.argos-runs.jsonl`).
        if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) || crate::files::is_standard_output(path) {
            bail!(
                "--markdown {}: not a regular file; the report's ARGoS3 runs are kept beside it, so it must be one \
                 (leave --markdown out to print the table)",
                hal::host::shown(path)
            );
        }
        refuse_to_replace(path)?;
    }
    let threads = if a.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { a.threads };
    let total = entries.len();
    // Beside the report, each controller's ARGoS3 runs once they have all ended: an interrupted
    // call (the full comparison takes an hour) resumes from them.
    let sampling = Sampling { runs: a.runs, seed: a.seed, threads };
    let mut journal = match &a.markdown {
        Some(path) => Some(open_journal(path, &config, &entries, sampling)?),
        None => None,
    };
    let mut warnings = std::collections::BTreeSet::new();
    let rows = compare(
        &config,
        &entries,
        sampling,
        journal.as_mut(),
        |k, e| super::progress::say(&format!("parity: {}/{total} {}", k + 1, e.label)),
        &mut |w| {
            warnings.insert(w.to_string());
        },
    )?;
    for w in &warnings {
        tracing::warn!("{w}");
    }
    let table = markdown(&rows);
    let agreeing = rows.iter().filter(|r| r.agree()).count();
    let summary = format!(
        "{agreeing} of {} controllers agree (rank-sum p > 0.01 and means within 5%; DECISION and BEACON DECISION per case).",
        rows.len()
    );
    match &a.markdown {
        None => {
            print!("{table}");
            println!("\n{summary}");
        }
        Some(path) => {
            let mut doc = String::new();
            doc.push_str(&format!("{TITLE}\n\n"));
            doc.push_str("Generated by this command (see the section *Regenerating* below; do not edit by hand):\n\n");
            doc.push_str(&format!("    {}\n\n", command_line()));
            doc.push_str(&format!("**{summary}**\n\n"));
            doc.push_str(&format!(
                "Each controller ran {} times in each engine: in gianduja on `MISSION@argos` (the objective as the \
                 stack's loop functions compute it) under the design model; in ARGoS3 3.0.0-beta48 + argos3-epuck + \
                 AutoMoDe-Gianduja (giandujaNeo) with the mission files of docs/argos.md, {} processes at a time. \
                 The engines draw from different random streams, so runs are compared as distributions: medians, means, \
                 their ratio (ours over ARGoS3's), the two-sided rank-sum p-value, and CPU milliseconds per run.\n\n",
                a.runs, threads
            ));
            for w in &warnings {
                doc.push_str(&format!("Note: {w}.\n\n"));
            }
            doc.push_str(&table);
            let mut body = doc;
            body.push_str(FOOTER);
            // Checked again: the runs took an hour, in which the file may have been replaced.
            refuse_to_replace(path)?;
            write_atomic(path, body.as_bytes())?;
            tracing::info!("wrote {} ({summary})", hal::host::shown(path));
            journal.map_or(Ok(()), ArgosJournal::remove)?;
        }
    }
    Ok(())
}

/// Refuses to write the report over a file at `path` that is not an earlier report (one whose
/// first line is [`TITLE`]: docs/fidelity.md, regenerated): a plan, notes.
fn refuse_to_replace(path: &Path) -> Result<()> {
    let ours = |head: &[u8]| head.starts_with(TITLE.as_bytes());
    hal::host::refuse_anothers("--markdown", path, "a parity report", ours).map_err(anyhow::Error::msg)
}

/// The journal of the ARGoS3 runs of the report `path` (`path.argos-runs.jsonl`), with what an
/// interrupted call kept there of `entries`, said on stderr.
fn open_journal(path: &Path, config: &ArgosConfig, entries: &[Entry], sampling: Sampling) -> Result<ArgosJournal> {
    let journal_path = crate::files::appended(path, ".argos-runs.jsonl");
    let journal = ArgosJournal::open(&journal_path)?;
    match journal.holds(config, entries, sampling) {
        0 => tracing::info!(
            "each controller's ARGoS3 runs are kept in {} once they have all ended: an interrupted call resumes \
             from the controllers done",
            journal_path.display()
        ),
        kept => tracing::info!(
            "{} holds the ARGoS3 runs of {kept} of this call's {} from an interrupted call: they are taken from it",
            journal_path.display(),
            crate::text::counted(entries.len(), "controller")
        ),
    }
    Ok(journal)
}

/// This process's command line for the report's indented code block, where Markdown acts on
/// nothing: one line (control characters as spaces), each argument shell-quoted unless plain,
/// so that it can be pasted back.
fn command_line() -> String {
    std::env::args_os()
        .map(|a| {
            shell_word(&a.to_string_lossy().chars().map(|c| if c.is_control() { ' ' } else { c }).collect::<String>())
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The end of the report: how to read it, and how to make it again.
const FOOTER: &str = r#"
## Reading the table

- *case*: `all`, then on DECISION and BEACON DECISION each case (the spot's colour; the beacon's
  first message), on which those controllers are judged.
- *n*: runs of ours / of ARGoS3.
- *ratio*: mean of ours over mean of ARGoS3.
- *agree*: rank-sum p > 0.01 and means within 5% of the larger (per case where there are cases).

What the differences come from, fixed or kept: docs/semantics.md (W1, W14 and the notes on
the ARGoS3 comparison).

## Setting up ARGoS3, regenerating

Build the reference stack outside this repository as [argos.md](argos.md) says (ARGoS3
3.0.0-beta48, argos3-epuck v48, demiurge-epuck-dao, experiments-loop-functions 02333bd,
AutoMoDe-Gianduja `giandujaNeo` e1593bd; a second AutoMoDe build with the E rule
`if (n > m_unThreshold)` for the E methods), then describe it in a TOML file:

```toml
automode_main = "/opt/argos/bin/automode_main"       # or a wrapper that sets LD_LIBRARY_PATH
automode_main_e = "/opt/argos/bin/automode_main_e"   # optional: the E methods' build
missions = "/opt/argos/missions"                     # aggregation.argos, stop.argos, ..., beacon_decision.argos
timeout_s = 300                                      # optional: longest run, 1 s to a week
```

and pass it with `--argos-config FILE`, or `GIANDUJA_ARGOS=FILE`, or put it at
`~/.config/gianduja/argos.toml`. `gianduja evaluate FILE --mission M --engine argos` then runs
any PFSM controller there; `scripts/parity.sh` regenerates this page.
"#;

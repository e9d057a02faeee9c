//! `gianduja controller ...`: controller files in and out of every form.

use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Subcommand, ValueEnum};
use fsm_format::{Method, automode, describe, text};

use crate::files::{read_controller, write_controller};

#[derive(Debug, Subcommand)]
pub(super) enum Command {
    /// Read an AutoMoDe controller string and write it as a controller file.
    #[command(group(clap::ArgGroup::new("input").required(true).args(["file", "automode", "irace_line"])))]
    Import {
        /// The method whose parser reads the string (chocolate, gianduja, gianduja-e, gianduja2, ...).
        #[arg(long)]
        method: Method,
        /// A file holding the string (`-`: standard input); blank lines and `#` comments are
        /// skipped.
        #[arg(conflicts_with_all = ["automode", "irace_line"])]
        file: Option<PathBuf>,
        /// The string, as given to automode_main --fsm-config.
        #[arg(long, allow_hyphen_values = true)]
        automode: Option<String>,
        /// A configuration line as irace prints its best ones (`ID  --nstates ...`).
        #[arg(long, allow_hyphen_values = true, conflicts_with = "automode")]
        irace_line: Option<String>,
        /// Output file; the extension chooses the form (.gfsm, .toml, .automode). A file already
        /// there is refused unless --force is given.
        #[arg(short, long)]
        output: PathBuf,
        /// Refuse keys the method does not use, instead of ignoring them with a warning.
        #[arg(long)]
        strict: bool,
        /// Replace the output if it is already there.
        #[arg(long)]
        force: bool,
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
        /// Output file; a file already there is refused unless --force is given.
        output: PathBuf,
        /// Method of an .automode input without a `# method:` line.
        #[arg(long)]
        method: Option<Method>,
        /// Replace the output if it is already there.
        #[arg(long)]
        force: bool,
        /// Mark a network's ground inputs: `filtered` for one designed with the filtered floor
        /// that its file calls each-sensor (written by a build from a1e2b42 to 075f1e1, see
        /// docs/formats.md); `each-sensor` for the other way round.
        #[arg(long, value_enum)]
        floor: Option<FloorArg>,
    },
    /// Describe a controller: its states, transitions and what each module does.
    Show {
        /// The controller file.
        file: PathBuf,
        /// Print the PFSM as a Graphviz DOT graph instead.
        #[arg(long)]
        dot: bool,
        /// Draw the controller as an SVG file: a PFSM's states and transitions, a network's
        /// weights as a heat map.
        #[arg(long, value_name = "OUT", conflicts_with = "dot")]
        svg: Option<PathBuf>,
        /// Who draws a PFSM: Graphviz when installed (auto), or gianduja's own layout.
        #[arg(long, value_enum, default_value_t = Renderer::Auto, requires = "svg")]
        renderer: Renderer,
        /// Method of an .automode input without a `# method:` line.
        #[arg(long)]
        method: Option<Method>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(super) enum Renderer {
    /// Graphviz's `dot` if it is on the PATH, else our own.
    Auto,
    /// Graphviz's `dot` (an error if it is missing).
    Graphviz,
    /// gianduja's own layout.
    Own,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(super) enum FloorArg {
    /// The reference model's filtered floor in all three ground inputs (this build's designs).
    Filtered,
    /// Each ground sensor's own level (the designs of builds before a1e2b42).
    EachSensor,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(super) enum ExportFormat {
    /// The AutoMoDe controller string (PFSMs only).
    Automode,
    /// The readable TOML text form.
    Text,
}

/// The AutoMoDe string that `file` holds (`-`: standard input), its one line that is neither
/// blank nor a `#` comment, and the method its `# method:` line names, if it has one.
fn string_in(file: &std::path::Path) -> Result<(String, Option<Method>)> {
    let limit = crate::files::limit::CONFIG;
    let text = if file.as_os_str() == "-" {
        let bytes = hal::host::read_bounded_from(std::io::stdin(), limit).context("cannot read standard input")?;
        String::from_utf8(bytes).context("standard input is not UTF-8 text")?
    } else {
        crate::files::read_text(file, limit, "AutoMoDe string file")?
    };
    // Editors on some systems begin a text file with a byte-order mark.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let lines: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).collect();
    // The `# method:` line as a controller file's reader takes it.
    let (_, method) = fsm_format::automode_file(text).with_context(|| format!("{}", file.display()))?;
    match lines[..] {
        [line] => Ok((line.to_string(), method)),
        [] => bail!("{}: no AutoMoDe string in it (only blank lines and # comments)", file.display()),
        _ => bail!(
            "{}: {} lines, expected one AutoMoDe string (blank lines and # comments aside); \
             for a file of several, import them one by one",
            file.display(),
            lines.len()
        ),
    }
}

/// Refuses to replace a file already at `output` (a mission, a plan, a finished design's
/// controller: whatever its extension says, it may be the user's work) unless `force`. A special
/// file (a FIFO, a terminal) is written to, not replaced, and stays allowed.
fn refuse_to_replace(output: &Path, force: bool) -> Result<()> {
    if !force && std::fs::metadata(output).is_ok_and(|m| m.is_file()) {
        bail!("{} is already there: give another output, or --force to replace it", output.display());
    }
    Ok(())
}

pub(super) fn run(command: Command) -> Result<()> {
    match command {
        Command::Import { method, file, automode: string, irace_line, output, strict, force } => {
            crate::files::output_form(&output)?;
            // What the string's errors are said of (they begin "AutoMoDe string, token k").
            let source = file.as_ref().map_or_else(|| "--automode".to_string(), |f| f.display().to_string());
            let string = match (string, file) {
                (Some(s), _) => Some(s),
                (None, Some(file)) => {
                    crate::files::check_outputs(&[("the string file", &file)], &[("-o", &output)])?;
                    let (string, named) = string_in(&file)?;
                    // As `convert` and `show` refuse it: the string would be read under
                    // another method's grammar, its parameters silently dropped.
                    if let Some(named) = named.filter(|&named| named != method) {
                        bail!(
                            "{}: the file holds a {named} controller (its `# method:` line), not a {method} one: \
                             import it with --method {named}",
                            file.display()
                        );
                    }
                    Some(string)
                }
                (None, None) => None,
            };
            let controller = match (string, irace_line) {
                (Some(string), _) => crate::files::controller_from_automode(method, &string, strict, &source)?,
                (None, Some(line)) => crate::optimise::interop::from_irace_line(method, &line, strict)?,
                (None, None) => unreachable!("clap requires one"),
            };
            let lock = crate::lock::hold_controller(&output)?;
            refuse_to_replace(&output, force)?;
            write_controller(&output, &controller)?;
            drop(lock);
            tracing::info!("wrote {} ({})", hal::host::shown(&output), summary(&controller));
            crate::files::warn_unreachable(&controller, &output.display().to_string());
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
        Command::Convert { input, output, method, force, floor } => convert(&input, &output, method, force, floor),
        Command::Show { file, dot, svg, renderer, method } => {
            if let Some(out) = &svg {
                crate::files::check_outputs(&[("the controller", &file)], &[("--svg", out)])?;
                crate::files::check_extension(out, "an SVG drawing", &["svg"])?;
                // Not over another SVG (a report's figure, a hand-made drawing): only over one
                // this command drew, which carries its mark.
                hal::host::refuse_anothers("--svg", out, "a drawing of `controller show`", drawn_by_show)
                    .map_err(anyhow::Error::msg)?;
            }
            let c = read_controller(&file, method, false)?;
            if let Some(out) = svg {
                let (text, by) = draw_svg(&c, renderer)?;
                crate::files::write_atomic(&out, marked(&text).as_bytes())?;
                // On stderr, as `convert` says it: the drawing may go to standard output.
                tracing::info!("wrote {} (drawn by {by})", crate::text::printable_line(&out.display().to_string()));
                return Ok(());
            }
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

/// The comment that marks an SVG drawn by `controller show`, which a later one may replace.
const SVG_MARK: &str = "<!-- A controller drawn by `gianduja controller show` -->";

/// Whether an SVG's first 4 KiB are of a drawing of `controller show`: its mark, or (drawings
/// made before it had one) the opening of gianduja's own layout, whose fonts no other drawing
/// names so.
fn drawn_by_show(head: &[u8]) -> bool {
    let mark = SVG_MARK.as_bytes();
    head.windows(mark.len()).any(|w| w == mark) || crate::view::diagram::is_own_drawing(head)
}

/// `svg` with [`SVG_MARK`] just inside its `<svg …>` element, so that the file still begins as
/// it did (with `<svg`, or Graphviz's XML declaration).
fn marked(svg: &str) -> String {
    let at = svg.find("<svg").and_then(|start| svg[start..].find('>').map(|end| start + end + 1)).unwrap_or(0);
    format!("{}{SVG_MARK}{}", &svg[..at], &svg[at..])
}

/// The controller's SVG and who drew it.
fn draw_svg(c: &fsm_format::Controller, renderer: Renderer) -> Result<(String, &'static str)> {
    let dot = describe::dot(c);
    match (dot, renderer) {
        (None, _) => Ok((crate::view::diagram::svg(c), "gianduja (a network: its weight matrix as a heat map)")),
        (Some(_), Renderer::Own) => Ok((crate::view::diagram::svg(c), "gianduja's own layout")),
        (Some(dot), Renderer::Auto) => match graphviz(&["-V"], "", GRAPHVIZ_VERSION_TIMEOUT) {
            Ok(_) => Ok((svg_by_graphviz(&dot)?, "Graphviz (dot)")),
            Err(e) => {
                tracing::debug!("{e:#}");
                let missing = e.downcast_ref::<std::io::Error>().is_some_and(|e| e.kind() == ErrorKind::NotFound);
                let who = if missing {
                    "gianduja's own layout (Graphviz is not installed)"
                } else {
                    "gianduja's own layout (Graphviz's `dot -V` failed)"
                };
                Ok((crate::view::diagram::svg(c), who))
            }
        },
        (Some(dot), Renderer::Graphviz) => {
            Ok((svg_by_graphviz(&dot).context("--renderer graphviz")?, "Graphviz (dot)"))
        }
    }
}

/// How long Graphviz may take to say its version, and to lay out a controller of a few states.
const GRAPHVIZ_VERSION_TIMEOUT: Duration = Duration::from_secs(5);
const GRAPHVIZ_TIMEOUT: Duration = Duration::from_secs(30);

/// `dot`'s SVG of the graph `dot`.
fn svg_by_graphviz(dot: &str) -> Result<String> {
    let out = graphviz(&["-Tsvg"], dot, GRAPHVIZ_TIMEOUT)?;
    let svg = String::from_utf8(out).context("Graphviz wrote something that is not UTF-8")?;
    // A `dot` that succeeds without a picture (a wrapper, a broken plugin) must not leave an
    // empty file under the picture's name.
    if !svg.contains("<svg") {
        bail!("Graphviz's `dot` succeeded but wrote no SVG ({} bytes); try --renderer own", svg.len());
    }
    Ok(svg)
}

/// Runs Graphviz's `dot` with `args` and `input` on its standard input, within `limit`: its
/// standard output, or why there is none (a spawn error keeps its `io::Error`, so that a missing
/// program can be told apart).
fn graphviz(args: &[&str], input: &str, limit: Duration) -> Result<Vec<u8>> {
    use crate::process::{Unfinished, run_within};
    let done = match run_within(std::process::Command::new("dot").args(args), input.as_bytes(), limit) {
        Ok(done) => done,
        Err(Unfinished::Spawn(e)) => {
            return Err(anyhow::Error::new(e).context("cannot run Graphviz's `dot` (Debian: apt install graphviz)"));
        }
        Err(e) => bail!("Graphviz's `dot`: {e}"),
    };
    if !done.status.success() {
        let said = crate::text::printable_line(String::from_utf8_lossy(&done.stderr).trim());
        bail!("Graphviz's `dot` failed ({}){}{said}", done.status, if said.is_empty() { "" } else { ": " });
    }
    Ok(done.stdout)
}

fn summary(c: &fsm_format::Controller) -> String {
    match c.pfsm() {
        Some(p) => format!("{} PFSM, {}", c.method, p.size_text()),
        None => format!("{} network", c.method),
    }
}

/// `controller convert`: `input` written as `output`'s extension says, its network's floor
/// inputs marked as `floor` says.
fn convert(input: &Path, output: &Path, method: Option<Method>, force: bool, floor: Option<FloorArg>) -> Result<()> {
    crate::files::output_form(output)?;
    crate::files::check_outputs(&[("the input", input)], &[("the output", output)])?;
    let mut c = read_controller(input, method, false)?;
    if let Some(floor) = floor {
        let fsm_format::Body::Network(network) = &mut c.body else {
            bail!("{}: --floor marks a network's ground inputs, and this is a PFSM", input.display());
        };
        network.floor = match floor {
            FloorArg::Filtered => fsm_format::FloorInputs::Filtered,
            FloorArg::EachSensor => fsm_format::FloorInputs::EachSensor,
        };
    }
    let lock = crate::lock::hold_controller(output)?;
    refuse_to_replace(output, force)?;
    write_controller(output, &c)?;
    drop(lock);
    tracing::info!("wrote {} ({})", hal::host::shown(output), summary(&c));
    Ok(())
}

//! irace interoperability: a scenario for the real irace (R) that tunes a PFSM method with our
//! simulator as its target runner, and irace's printed configurations read back as controllers.
//!
//! `gianduja irace export` writes, in one directory:
//! - `parameters.txt`: the method's design space ([`Space`]) in irace ≥ 3.5 syntax, the
//!   transition targets with the dependent domain `(0, "NumStates-2")`;
//! - `scenario.txt`: the budget, 2 digits as the AutoMoDe scenarios, the parallelism, the seed;
//! - `instances.txt`: one simulation seed per line (irace's instances);
//! - `target-runner`: runs `gianduja evaluate` on one seed and prints the negated score, since
//!   irace minimises.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Result, bail};
use fsm_format::{Controller, Method};
use hal::rng::derive_seed;

use crate::files::Mode;
use crate::optimise::space::{Condition, Kind, Param, Role, Space};

/// The values irace sees for parameter `p`: message ids become payload bytes, since irace's
/// printed configurations are AutoMoDe strings.
fn shown(space: &Space, p: &Param, v: f64) -> String {
    let message = matches!(
        p.role,
        Role::BehaviourParam(_, fsm_format::Key::Brd | fsm_format::Key::Mes)
            | Role::ConditionParam(_, _, fsm_format::Key::M)
    );
    if message { space.method.message_byte(v as u8).unwrap_or(0).to_string() } else { format!("{v}") }
}

/// `parameters.txt` for `space`.
pub fn parameters(space: &Space) -> String {
    let mut out = format!(
        "# irace parameters of {} (written by gianduja irace export): name, switch, type, domain, condition.\n",
        space.method.paper_name()
    );
    for p in &space.params {
        let (kind, domain) = match &p.kind {
            Kind::Categorical(values) => {
                ("c", format!("({})", values.iter().map(|&v| shown(space, p, v)).collect::<Vec<_>>().join(",")))
            }
            Kind::Integer { lo, .. } if p.dependent => ("i", format!("({lo}, \"NumStates-2\")")),
            Kind::Integer { lo, hi } => ("i", format!("({lo},{hi})")),
            Kind::Real { lo, hi } => ("r", format!("({lo},{hi})")),
        };
        let condition = match &p.condition {
            Condition::Always => String::new(),
            Condition::Greater { param, than } => format!(" | {} > {than}", space.params[*param].name),
            Condition::In { param, values } => {
                let parent = &space.params[*param];
                let quoted: Vec<String> = values.iter().map(|&v| format!("\"{}\"", shown(space, parent, v))).collect();
                format!(" | {} %in% c({})", parent.name, quoted.join(","))
            }
        };
        let _ = writeln!(out, "{:<16} \"{}\" {kind} {domain}{condition}", p.name, p.switch);
    }
    out
}

/// What to tune.
#[derive(Debug, Clone)]
pub struct Export {
    /// The PFSM method.
    pub method: Method,
    /// The mission (name or file).
    pub mission: String,
    /// The model (name or file).
    pub model: String,
    /// irace's `maxExperiments`: simulations.
    pub budget: u64,
    /// irace's seed, and the seed the instances are drawn from.
    pub seed: u64,
    /// Target runs at once.
    pub parallel: usize,
    /// Instances (simulation seeds) to list.
    pub instances: usize,
}

/// The files of a scenario.
/// The largest seed irace takes as its own: its seeds are integers below 2^31 − 1.
pub const MAX_IRACE_SEED: u64 = 2_147_483_646;

const FILES: [&str; 4] = ["parameters.txt", "instances.txt", "scenario.txt", "target-runner"];

/// Writes the scenario into `dir`; `gianduja` is the binary the target runner calls. Files of
/// an earlier export are replaced, any other file of the same name only if `force`.
pub fn export(dir: &Path, e: &Export, gianduja: &Path, force: bool) -> Result<()> {
    if e.method.architecture() != fsm_format::Architecture::Pfsm {
        bail!("{}: irace tunes the PFSM methods; EvoCom's networks are designed by evolution", e.method);
    }
    // The names reach irace's scenario (R code) in comments and the runner (a shell script,
    // quoted): a newline would start a line of R. Refuse any control character.
    for (what, name) in [("mission", &e.mission), ("model", &e.model)] {
        if let Some(c) = hal::host::unprintable(name, false) {
            bail!(
                "the {what} name {name:?} holds the control character {c:?}: refused, since it would reach irace's R scenario file"
            );
        }
    }
    // irace itself stops at once on a budget below its minimum ("Insufficient budget").
    let minimum = crate::optimise::design::minimum_budget(e.method, crate::optimise::design::Optimizer::Method);
    if e.budget < minimum {
        bail!("budget {} is too small: irace needs at least {minimum} simulations to tune {}", e.budget, e.method);
    }
    let space = Space::of(e.method)?;
    if dir.exists() && !dir.is_dir() {
        bail!("{} is a file, not a directory for the scenario", dir.display());
    }
    // Every file checked before any is written (in a directory that is there: a new one holds
    // none): a failed export leaves the directory as it was.
    let files = FILES.map(|name| dir.join(name));
    if dir.is_dir() {
        let outputs: Vec<(&str, &Path)> = files.iter().map(|path| ("the scenario's file", path.as_path())).collect();
        crate::files::check_outputs(&[], &outputs)?;
        // A scenario tuned by hand, or a file behind a link, is not lost (found by the
        // eighteenth probe: a warning, then a plan behind `parameters.txt` was replaced).
        if !force {
            let recorded = recorded_sums(dir);
            for (name, path) in FILES.iter().zip(&files) {
                refuse_edited(name, path, recorded.get(*name).copied())?;
            }
        }
        if dir.join("scenario.txt").exists() {
            tracing::info!("{} holds a scenario already: its files are replaced", dir.display());
        }
    }
    // irace seeds and instance names are integers below 2^31.
    let instances: String = (0..e.instances)
        .map(|i| format!("{}\n", derive_seed(derive_seed(e.seed, 7), i as u64) % (MAX_IRACE_SEED + 1) + 1))
        .collect();
    let contents = [parameters(&space), instances, scenario(e, &space), target_runner(e, gianduja)];
    // All four or none (a full disk): irace would run a scenario with some files missing. With
    // them, the record of what they hold, by which a later export knows an edited one.
    let modes = [Mode::Data, Mode::Data, Mode::Data, Mode::Executable];
    let sums: String = FILES
        .iter()
        .zip(&contents)
        .map(|(name, text)| format!("{:08x} {name}\n", crc32fast::hash(text.as_bytes())))
        .collect();
    let record = dir.join(SUMS);
    let mut writes: Vec<(&Path, &[u8], Mode)> = files
        .iter()
        .zip(&contents)
        .zip(modes)
        .map(|((path, text), mode)| (path.as_path(), text.as_bytes(), mode))
        .collect();
    writes.push((&record, sums.as_bytes(), Mode::Data));
    crate::files::write_all_atomic_making(dir, &writes)
}

/// The file beside a scenario's that records the CRC-32 of each as the export wrote it.
const SUMS: &str = ".gianduja-export";

/// The CRC-32 of each file of the scenario in `dir` as its export wrote it (none before exports
/// kept the record, or if it is not there).
fn recorded_sums(dir: &Path) -> std::collections::HashMap<String, u32> {
    let text = crate::files::read_text(&dir.join(SUMS), 1 << 12, "export record").unwrap_or_default();
    text.lines()
        .filter_map(|l| l.split_once(' '))
        .filter_map(|(sum, name)| Some((name.to_string(), u32::from_str_radix(sum, 16).ok()?)))
        .collect()
}

/// Refuses to replace the scenario's file `name` at `path` unless it is as an export wrote it:
/// as its record says (`recorded`), or, without a record, a file that says it was exported.
fn refuse_edited(name: &str, path: &Path, recorded: Option<u32>) -> Result<()> {
    if std::fs::symlink_metadata(path).is_err() {
        return Ok(());
    }
    let refuse = |how: &str| bail!("{}: {how}: give --force to replace it, or remove it first", hal::host::shown(path));
    let bytes = crate::files::read_checked(path, 1 << 24, name, |_| Ok(()))?;
    match recorded {
        Some(sum) if crc32fast::hash(&bytes) == sum => Ok(()),
        Some(_) => refuse("edited since `irace export` wrote it"),
        None if exported(name, &bytes[..bytes.len().min(4096)]) => Ok(()),
        None => refuse("not a file of `irace export`"),
    }
}

/// Whether the first 4 KiB of the scenario's file `name` are of one this command wrote: the
/// instances are integers alone, the other files say who wrote them in their first line.
fn exported(name: &str, head: &[u8]) -> bool {
    const MARK: &[u8] = b"written by gianduja";
    match name {
        "instances.txt" => head.iter().all(|b| b.is_ascii_digit() || b.is_ascii_whitespace()),
        _ => head.windows(MARK.len()).any(|w| w == MARK),
    }
}

/// irace's `scenario.txt`: the files beside it, the budget, the seed.
fn scenario(e: &Export, space: &Space) -> String {
    format!(
        "## irace scenario written by gianduja: {method} on {mission} under the {model} model.
## Run it here: irace --scenario scenario.txt (Debian: /usr/lib/R/site-library/irace/bin/irace).
parameterFile = \"parameters.txt\"
trainInstancesFile = \"instances.txt\"
trainInstancesDir = \"\"
targetRunner = \"./target-runner\"
execDir = \".\"
maxExperiments = {budget}
digits = {digits}
parallel = {parallel}
seed = {seed}
",
        method = e.method.paper_name(),
        mission = e.mission,
        model = e.model,
        budget = e.budget,
        digits = space.digits,
        parallel = e.parallel.max(1),
        seed = e.seed,
    )
}

/// The target runner's shell script: `gianduja evaluate` of one configuration on one instance,
/// printing the negated score.
fn target_runner(e: &Export, gianduja: &Path) -> String {
    let quote = crate::text::quote;
    format!(
        "#!/bin/sh
# irace target runner written by gianduja: evaluates one configuration on one instance.
# Arguments: configuration id, instance id, irace's seed, the instance (our simulation seed),
# then the configuration as an AutoMoDe string. Prints the cost: the negated score.
GIANDUJA=${{GIANDUJA:-{exe}}}
# The instance is a seed; strip any directory irace may have put in front.
config=$1; instance=${{4##*/}}
# Both name this runner's files: letters, digits and _ (irace's ids are numbers, and
# testConfig1 when it checks a scenario), and the instance a number, our simulation seed.
case \"$config\" in
  ''|*[!0-9A-Za-z_]*) echo \"the configuration id must be letters, digits or _, not $config\" >&2; exit 1 ;;
esac
case \"$instance\" in
  ''|*[!0-9]*) echo \"the instance must be a number (a simulation seed), not $instance\" >&2; exit 1 ;;
esac
shift 4
file=c$config-$instance-$$.automode
said=c$config-$instance-$$.stderr
# Whatever ends this runner (irace's timeout, Ctrl-C) takes its two files with it.
trap 'rm -f \"$file\" \"$said\"' EXIT
trap 'exit 1' INT TERM HUP
printf '# method: %s\\n%s\\n' {method} \"$*\" > \"$file\"
# The score is read from the CSV alone: warnings go to their own file, said only on failure.
if ! out=$(\"$GIANDUJA\" evaluate \"$file\" --mission {mission} --model {model} --runs 1 --seed \"$instance\" --threads 1 --format csv 2>\"$said\"); then
  echo \"gianduja evaluate failed on configuration $config: $(cat \"$said\")\" >&2
  exit 1
fi
# The score as written, negated as text (awk's arithmetic would round it to 6 digits).
score=$(printf '%s\\n' \"$out\" | awk -F, '$1 == \"0\" {{ print $3 }}')
case \"$score\" in
  '') cost= ;;
  -*) cost=${{score#-}} ;;
  *) cost=-$score ;;
esac
if [ -z \"$cost\" ]; then
  echo \"gianduja evaluate printed no score for configuration $config: $out\" >&2
  exit 1
fi
printf '%s\\n' \"$cost\"
",
        exe = quote(&gianduja.display().to_string()),
        method = quote(e.method.name()),
        mission = quote(&e.mission),
        model = quote(&e.model),
    )
}

/// A controller from one of irace's printed configuration lines: an optional configuration id,
/// then the command line (`1234  --nstates 2 --s0 ...`); `strict` as for an AutoMoDe string.
pub fn from_irace_line(method: Method, line: &str, strict: bool) -> Result<Controller> {
    let start = line.trim_start();
    let string = match start.split_once(char::is_whitespace) {
        Some((first, _)) if first.chars().all(|c| c.is_ascii_digit()) => &start[first.len()..],
        _ => start,
    };
    if !string.trim_start().starts_with("--") {
        bail!("not an irace configuration line (expected `[ID] --nstates ...`): {}", line.trim());
    }
    // Blanks where the id was, so that the columns of errors are the line's as given.
    let string = format!("{}{string}", " ".repeat(line[..line.len() - string.len()].chars().count()));
    crate::files::controller_from_automode(method, &string, strict, "the irace configuration line")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_follow_the_reference_grammar_lines() {
        let text = parameters(&Space::of(Method::Chocolate).unwrap());
        let line = |name: &str| {
            text.lines()
                .find(|l| l.split_whitespace().next() == Some(name))
                .unwrap_or_else(|| panic!("{name}"))
                .to_string()
        };
        let squash = |s: String| s.split_whitespace().collect::<Vec<_>>().join(" ");
        assert_eq!(squash(line("NumStates")), "NumStates \"--nstates \" i (1,4)");
        assert_eq!(squash(line("S1")), "S1 \"--s1 \" c (0,1,2,3,4,5) | NumStates > 1");
        assert_eq!(squash(line("RWM0")), "RWM0 \"--rwm0 \" i (1,100) | S0 %in% c(\"0\")");
        assert_eq!(squash(line("N0x1")), "N0x1 \"--n0x1 \" i (0, \"NumStates-2\") | NumConnections0 > 1");
        assert_eq!(squash(line("P0x0")), "P0x0 \"--p0x0 \" r (0,1) | C0x0 %in% c(\"0\",\"1\",\"2\",\"5\")");
        assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 133);
        // Message parameters are payload bytes, as in the AutoMoDe string.
        let g2 = parameters(&Space::of(Method::Gianduja2).unwrap());
        assert!(g2.lines().any(|l| l.starts_with("BRD0") && l.contains("c (0,10,160,170)")), "{g2}");
    }

    #[test]
    fn irace_lines_become_controllers() {
        let c = from_irace_line(Method::Gianduja, "  17   --nstates 1 --s0 0 --rwm0 5 --brd0 85", true).unwrap();
        assert_eq!(fsm_format::automode::write(&c).unwrap(), "--nstates 1 --s0 0 --rwm0 5 --brd0 85");
        assert!(from_irace_line(Method::Gianduja, "--nstates 1 --s0 1 --brd0 0", true).is_ok());
        let e = from_irace_line(Method::Gianduja, "Best configurations:", false).unwrap_err();
        assert!(e.to_string().contains("not an irace configuration line"), "{e}");
        // Found by a hostile-input probe: `--strict` was ignored, and columns counted from the
        // string after the id.
        let extra = "12 --nstates 1 --s0 1 --brd0 0 --extra 5";
        assert!(from_irace_line(Method::Gianduja, extra, false).is_ok());
        let e = format!("{:#}", from_irace_line(Method::Gianduja, extra, true).unwrap_err());
        assert!(e.contains("--extra"), "{e}");
        let line = "12 --nstates 2 --s0 0 --rwm0 NA --s1 1";
        let e = format!("{:#}", from_irace_line(Method::Chocolate, line, false).unwrap_err());
        assert!(e.contains(&format!("column {}", line.find("NA").unwrap() + 1)), "{e}");
    }
}

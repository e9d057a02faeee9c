//! ARGoS3 as an evaluation engine: the same controller, as its AutoMoDe string, run in the
//! user's own ARGoS3 + AutoMoDe-Gianduja installation (`automode_main`), one process per run.
//!
//! The installation is described by a small TOML file (see [`ArgosConfig`] and
//! docs/fidelity.md): the `automode_main` binary, optionally a second build with the E rule of
//! the experiment period (released AutoMoDe-Gianduja never fires an E transition whose threshold
//! is 0), and a folder of `.argos` mission files named after the built-in missions
//! (`beacon_stop.argos`, ...). ARGoS scores a run with today's loop functions, so its scores
//! compare with our `MISSION@argos` variants.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use fsm_format::{Controller, Method, automode};
use hal::limits::Shown;
use serde::Deserialize;
use sim_hal::Mission;

/// Where the config is looked for when no `--argos-config` is given: `$GIANDUJA_ARGOS`, then
/// this file under `$HOME`.
pub const DEFAULT_CONFIG: &str = ".config/gianduja/argos.toml";

/// How to run ARGoS3 (the `argos.toml` file).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArgosConfig {
    /// `automode_main` of AutoMoDe-Gianduja (KenN7/argos3-AutoMoDe, branch giandujaNeo), or a
    /// wrapper that sets its library path.
    pub automode_main: PathBuf,
    /// The same built with the experiment period's E rule (`if (n > m_unThreshold)`), for the
    /// E methods. Without it, E methods run with the released rule, and a warning says so.
    #[serde(default)]
    pub automode_main_e: Option<PathBuf>,
    /// The folder of mission files: `aggregation.argos`, `stop.argos`, `decision.argos`,
    /// `beacon_aggregation.argos`, `beacon_stop.argos`, `beacon_decision.argos`.
    pub missions: PathBuf,
    /// Longest a run may take, seconds (default 300).
    #[serde(default = "default_timeout")]
    pub timeout_s: f64,
    /// Where the config came from, for messages.
    #[serde(skip)]
    pub origin: String,
}

fn default_timeout() -> f64 {
    300.0
}

impl ArgosConfig {
    /// Reads the config: `explicit`, or `$GIANDUJA_ARGOS`, or `~/.config/gianduja/argos.toml`;
    /// relative paths in it are relative to the file. Says exactly what is missing.
    pub fn load(explicit: Option<&Path>) -> Result<ArgosConfig> {
        let path = match explicit {
            Some(p) => p.to_path_buf(),
            // Set but empty is unset, as for PATH-like variables (`GIANDUJA_ARGOS= gianduja ...`).
            None => match std::env::var_os("GIANDUJA_ARGOS").filter(|p| !p.is_empty()) {
                Some(p) => PathBuf::from(p),
                None => match std::env::var_os("HOME") {
                    Some(home) => Path::new(&home).join(DEFAULT_CONFIG),
                    None => bail!("no ARGoS3 configuration: pass --argos-config FILE or set GIANDUJA_ARGOS"),
                },
            },
        };
        if path.exists() && !path.is_file() {
            bail!("the ARGoS3 configuration {} is not a regular file: give the path of a TOML file", path.display());
        }
        if !path.is_file() {
            bail!(
                "no ARGoS3 configuration at {}: write one (see docs/fidelity.md) with\n  \
                 automode_main = \"/path/to/automode_main\"\n  automode_main_e = \"/path/to/automode_main_e\"   # optional\n  \
                 missions = \"/path/to/folder/of/.argos/files\"\n\
                 and pass it with --argos-config or GIANDUJA_ARGOS",
                path.display()
            );
        }
        let text = crate::files::read_text(&path, crate::files::limit::CONFIG, "ARGoS3 configuration")?;
        let mut config: ArgosConfig =
            toml::from_str(&text).with_context(|| format!("{}: not an ARGoS3 configuration", path.display()))?;
        config.origin = path.display().to_string();
        // Absolute: the runs start in scratch directories of their own.
        let base = std::path::absolute(hal::host::directory_of(&path))
            .with_context(|| format!("locating the directory of {}", path.display()))?;
        for p in [Some(&mut config.automode_main), config.automode_main_e.as_mut(), Some(&mut config.missions)]
            .into_iter()
            .flatten()
        {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        }
        // A second to a week: less is no ARGoS3 run, more is no timeout (and no `Duration`).
        if let Err(e) = hal::limits::seconds("timeout_s", config.timeout_s, 1.0, hal::limits::MAX_SECONDS) {
            bail!("{}: {e}", config.origin);
        }
        for (what, p) in
            [("automode_main", Some(&config.automode_main)), ("automode_main_e", config.automode_main_e.as_ref())]
        {
            if let Some(p) = p
                && !p.is_file()
            {
                bail!("{}: {what} = {} does not exist", config.origin, p.display());
            }
        }
        if !config.missions.is_dir() {
            bail!("{}: missions = {} is not a folder", config.origin, config.missions.display());
        }
        Ok(config)
    }

    /// The mission file for built-in mission `mission` (with or without `@reference`).
    pub fn mission_file(&self, mission: &str) -> Result<PathBuf> {
        let base = sim_hal::mission::Variant::of(mission).0;
        if Mission::builtin(base).is_none() {
            bail!("the ARGoS3 engine runs the built-in missions only, not `{mission}`");
        }
        let file = self.missions.join(format!("{}.argos", base.replace('-', "_")));
        if !file.is_file() {
            bail!("{}: no mission file {} for mission {base}", self.origin, file.display());
        }
        Ok(file)
    }

    /// The binary for `method`, and a warning when an E method runs with the released E rule.
    pub fn binary(&self, method: Method) -> (&Path, Option<String>) {
        match (method.embedded_gate(), &self.automode_main_e) {
            (true, Some(e)) => (e, None),
            (true, None) => (
                &self.automode_main,
                Some(format!(
                    "{}: no automode_main_e: the E method {} runs with the released E rule, under which a \
                     transition with threshold 0 never fires (the paper's experiments fired it)",
                    self.origin,
                    method.name()
                )),
            ),
            (false, _) => (&self.automode_main, None),
        }
    }
}

/// AutoMoDe-Gianduja's `-m` flag for `method`. Chocolate runs as Gianduja with nothing
/// broadcast (the paper's Chocolate designs were made that way); networks cannot run.
pub fn method_flag(method: Method) -> Result<&'static str> {
    match method {
        Method::Chocolate => Ok("1"),
        m => m.automode_switch().with_context(|| {
            format!("the ARGoS3 engine runs PFSM methods only: {} controllers need EvoCom's own controller", m.name())
        }),
    }
}

/// The controller's tokens for AutoMoDe-Gianduja's `--fsm-config`: our AutoMoDe string, with
/// `--brdI 0` added to every Chocolate state (giandujaNeo's parser needs it).
pub fn fsm_tokens(controller: &Controller) -> Result<Vec<String>> {
    let string = automode::write(controller).context("the controller has no AutoMoDe string")?;
    let mut tokens: Vec<String> = string.split_whitespace().map(String::from).collect();
    if controller.method == Method::Chocolate {
        let mut out = Vec::with_capacity(tokens.len() + 8);
        let mut k = 0;
        while k < tokens.len() {
            out.push(tokens[k].clone());
            if let Some(state) = tokens[k].strip_prefix("--s")
                && state.chars().all(|c| c.is_ascii_digit())
                && k + 1 < tokens.len()
            {
                out.push(tokens[k + 1].clone());
                out.push(format!("--brd{state}"));
                out.push("0".to_string());
                k += 2;
                continue;
            }
            k += 1;
        }
        tokens = out;
    }
    Ok(tokens)
}

/// ARGoS's seed for our run seed (ARGoS takes a positive 32-bit seed).
pub fn argos_seed(run_seed: u64) -> u32 {
    (run_seed % 2_147_483_646) as u32 + 1
}

/// The arguments of one run.
pub fn arguments(mission_file: &Path, seed: u32, method: Method, tokens: &[String]) -> Result<Vec<String>> {
    let mut args = vec![
        "-n".to_string(),
        "-c".to_string(),
        mission_file.display().to_string(),
        "--seed".to_string(),
        seed.to_string(),
        "-m".to_string(),
        method_flag(method)?.to_string(),
        "--fsm-config".to_string(),
    ];
    args.extend(tokens.iter().cloned());
    Ok(args)
}

/// What one ARGoS run printed that we use: the score, and the case where the loop functions
/// say it (DECISION prints CCBLACK or CCWHITE; BEACON DECISION's beacon prints its first
/// message).
#[derive(Debug, Clone, PartialEq)]
pub struct Printed {
    /// The `Score` line's value.
    pub score: f64,
    /// The run's case, as a case name of `mission`.
    pub case: Option<String>,
}

/// Reads the output of a run of `mission`.
pub fn parse_output(stdout: &str, mission: &Mission) -> Result<Printed> {
    let scores: Vec<&str> = stdout.lines().filter_map(|l| l.trim().strip_prefix("Score ")).collect();
    let score = match scores[..] {
        [] => bail!("ARGoS3 printed no `Score` line"),
        [one] => one,
        _ => bail!("ARGoS3 printed {} `Score` lines ({}): which one is the run's?", scores.len(), scores.join(", ")),
    };
    let score: f64 = score.trim().parse().with_context(|| format!("ARGoS3's score `{score}` is not a number"))?;
    if !(score.abs() <= crate::experiment::MAX_SCORE) {
        bail!(
            "ARGoS3's score {} is not a score: expected a finite number of at most {:e} in magnitude",
            Shown(score),
            crate::experiment::MAX_SCORE
        );
    }
    let case = if stdout.lines().any(|l| l.contains("CCBLACK")) {
        Some("black".to_string())
    } else if stdout.lines().any(|l| l.contains("CCWHITE")) {
        Some("white".to_string())
    } else {
        stdout.lines().find_map(|l| l.trim().strip_prefix("becmes:")).and_then(|m| {
            let byte: u8 = m.trim().parse().ok()?;
            mission.cases.iter().find(|c| c.beacon_message == Some(byte)).map(|c| c.name.clone())
        })
    };
    // A case the mission does not have is not this mission's run (found by the twenty-second
    // probe: STOP's run was recorded with DECISION's case "black").
    if let Some(case) = case.as_ref().filter(|&c| !mission.cases.iter().any(|m| &m.name == c)) {
        let cases = mission.cases.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ");
        bail!(
            "ARGoS3 printed the case `{case}`, which {} does not have (its cases: {cases}): is it another mission's experiment file?",
            mission.name
        );
    }
    Ok(Printed { score, case })
}

/// One run in ARGoS3.
#[derive(Debug, Clone)]
pub struct ArgosRun {
    /// Our run seed, and ARGoS's.
    pub run_seed: u64,
    /// ARGoS's seed.
    pub seed: u32,
    /// What it printed.
    pub printed: Printed,
    /// Wall time of the process.
    pub wall: Duration,
}

/// Runs `controller` on built-in mission `mission` once per run seed, `threads` processes at a
/// time, each in its own scratch folder. Returns the runs in seed order and the CPU time of all
/// the processes together (user + system).
pub fn evaluate(
    config: &ArgosConfig,
    controller: &Controller,
    mission: &Mission,
    run_seeds: &[u64],
    threads: usize,
    warn: &mut dyn FnMut(&str),
) -> Result<(Vec<ArgosRun>, Duration)> {
    let file = config.mission_file(&mission.name)?;
    // ARGoS3 runs its own file of the built-in mission: a mission file that only bears its name
    // (an edited copy) would be scored as the built-in without a word.
    if Mission::builtin(&mission.name).is_none_or(|builtin| !builtin.is_ok_and(|b| b.simulates_as(mission))) {
        bail!(
            "the ARGoS3 engine runs the built-in missions only; this file is named `{}` but is not that mission \
             (an edited copy?)",
            mission.name.escape_debug()
        );
    }
    let tokens = fsm_tokens(controller)?;
    let (binary, warning) = config.binary(controller.method);
    if let Some(w) = warning {
        warn(&w);
    }
    let scratch = crate::files::Scratch::new("gianduja-argos")?;
    let timeout = Duration::from_secs_f64(config.timeout_s);
    let cpu_before = children_cpu();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<ArgosRun>>>> = Mutex::new((0..run_seeds.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1).min(run_seeds.len()) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&run_seed) = run_seeds.get(i) else { break };
                    let run = one_run(
                        binary,
                        &file,
                        &scratch.path().join(i.to_string()),
                        run_seed,
                        controller.method,
                        &tokens,
                        mission,
                        timeout,
                    );
                    results.lock().expect("no worker panics holding the lock")[i] = Some(run);
                }
            });
        }
    });
    drop(scratch);
    let runs = results
        .into_inner()
        .expect("workers finished")
        .into_iter()
        .map(|r| r.expect("every run ran"))
        .collect::<Result<Vec<_>>>()?;
    Ok((runs, children_cpu().saturating_sub(cpu_before)))
}

#[allow(clippy::too_many_arguments)]
fn one_run(
    binary: &Path,
    file: &Path,
    scratch: &Path,
    run_seed: u64,
    method: Method,
    tokens: &[String],
    mission: &Mission,
    timeout: Duration,
) -> Result<ArgosRun> {
    std::fs::create_dir_all(scratch).with_context(|| format!("cannot create {}", scratch.display()))?;
    let seed = argos_seed(run_seed);
    let start = Instant::now();
    let mut command = Command::new(binary);
    command.args(arguments(file, seed, method, tokens)?).current_dir(scratch);
    // Past the limit, what a wrapper script started goes too (the run stays in our process
    // group, so that Ctrl-C at the terminal reaches it as well).
    let done = match crate::process::run_within(&mut command, b"", timeout) {
        Ok(done) => done,
        Err(crate::process::Unfinished::TimedOut(_)) => {
            bail!("ARGoS3 run with seed {seed} took longer than {:.0} s: stopped", timeout.as_secs_f64())
        }
        Err(crate::process::Unfinished::Spawn(e)) => {
            return Err(e).with_context(|| format!("cannot start {}", binary.display()));
        }
        Err(e) => return Err(e).context("ARGoS3"),
    };
    let wall = start.elapsed();
    let status = done.status;
    let (stdout, stderr) = (String::from_utf8_lossy(&done.stdout), String::from_utf8_lossy(&done.stderr));
    if !status.success() {
        let tail: Vec<&str> = stderr.lines().chain(stdout.lines()).filter(|l| !l.trim().is_empty()).collect();
        bail!(
            "ARGoS3 run with seed {seed} failed ({status}): {}",
            crate::text::shortened(
                &crate::text::printable_line(&tail.iter().rev().take(3).rev().copied().collect::<Vec<_>>().join(" | ")),
                crate::text::LINE_CHARS
            )
        );
    }
    let printed = parse_output(&stdout, mission).with_context(|| format!("ARGoS3 run with seed {seed}"))?;
    Ok(ArgosRun { run_seed, seed, printed, wall })
}

/// CPU time (user + system) of this process's waited-for children so far.
fn children_cpu() -> Duration {
    crate::process::cpu_time(nix::sys::resource::UsageWho::RUSAGE_CHILDREN)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(method: Method, s: &str) -> Controller {
        automode::parse(method, s, automode::Options::default()).unwrap().controller
    }

    #[test]
    fn a_timeout_beyond_a_week_or_below_a_second_is_refused_when_read() {
        let dir = std::env::temp_dir().join(format!("gianduja-argos-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (timeout, refused) in [("1e300", true), ("1e-300", true), ("nan", true), ("300", false)] {
            let path = dir.join("argos.toml");
            let text = format!("automode_main = \"automode_main\"\nmissions = \"m\"\ntimeout_s = {timeout}\n");
            std::fs::write(&path, text).unwrap();
            // (The missing binary is named after the timeout: a refused timeout comes first.)
            let e = format!("{:#}", ArgosConfig::load(Some(&path)).unwrap_err());
            assert_eq!(e.contains("timeout_s"), refused, "timeout_s = {timeout}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn methods_map_to_automode_flags_and_networks_are_refused() {
        assert_eq!(method_flag(Method::Chocolate).unwrap(), "1");
        assert_eq!(method_flag(Method::Gianduja).unwrap(), "1");
        assert_eq!(method_flag(Method::GiandujaE).unwrap(), "1E");
        assert_eq!(method_flag(Method::Gianduja3E).unwrap(), "2E");
        assert!(method_flag(Method::EvoCom).unwrap_err().to_string().contains("PFSM methods only"));
    }

    #[test]
    fn chocolate_states_get_the_broadcast_giandujaneo_needs() {
        let c = parse(Method::Chocolate, "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 2 --p0x0 1 --s1 1");
        let tokens = fsm_tokens(&c).unwrap().join(" ");
        assert!(tokens.starts_with("--nstates 2 --s0 0 --brd0 0 --rwm0 5"), "{tokens}");
        assert!(tokens.ends_with("--s1 1 --brd1 0"), "{tokens}");
    }

    #[test]
    fn the_score_and_the_case_are_read_from_the_output() {
        let decision = Mission::builtin("decision").unwrap().unwrap();
        let out = "[INFO] Loaded\nCostI :840 / CostO :0\nCCWHITE\n23160\nScore 23160\n";
        assert_eq!(parse_output(out, &decision).unwrap(), Printed { score: 23160.0, case: Some("white".into()) });
        let stop = Mission::builtin("stop").unwrap().unwrap();
        let e = parse_output(out, &stop).unwrap_err().to_string();
        assert!(e.contains("ARGoS3 printed the case `white`, which stop does not have (its cases: default)"), "{e}");
        let beacon = Mission::builtin("beacon-decision").unwrap().unwrap();
        let out = "becmes: 160\ntime1 triggered.\nbecmes: 10\n13127\nScore 13127\n";
        let case = parse_output(out, &beacon).unwrap().case.unwrap();
        assert_eq!(beacon.cases.iter().find(|c| c.name == case).unwrap().beacon_message, Some(160));
        assert!(parse_output("nothing\n", &beacon).unwrap_err().to_string().contains("no `Score` line"));
        assert!(parse_output("Score NaN\n", &beacon).is_err());
        // A score no mission can give, or two of them, is refused.
        let e = parse_output("Score 1e308\n", &beacon).unwrap_err().to_string();
        assert!(e.contains("score 1e308 is not a score"), "{e}");
        let e = parse_output("Score 5\nScore 7\n", &beacon).unwrap_err().to_string();
        assert!(e.contains("printed 2 `Score` lines (5, 7)"), "{e}");
    }

    #[test]
    fn seeds_are_positive_32_bit_numbers() {
        assert_eq!(argos_seed(0), 1);
        assert!(argos_seed(u64::MAX) >= 1);
        assert_eq!(argos_seed(2_147_483_646), 1);
    }
}

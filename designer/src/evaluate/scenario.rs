//! What an evaluation runs in: a mission and a simulation model, loaded by name or from files.

use std::collections::BTreeSet;
use std::path::Path;

use anyhow::{Result, bail};
use fsm_format::Method;
use sim_hal::mission::Variant;
use sim_hal::{Mission, SimulationModel};

/// A mission with the model it runs under (the model already carries the mission's overrides).
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The mission.
    pub mission: Mission,
    /// The effective model.
    pub model: SimulationModel,
}

impl Scenario {
    /// `mission` under `model`, with the mission's model overrides applied.
    pub fn new(mission: Mission, model: &SimulationModel) -> Result<Scenario> {
        let model = mission.effective_model(model)?;
        Ok(Scenario { mission, model })
    }

    /// Loads a mission (built-in name or file) and a model (built-in name or file).
    pub fn load(mission: &str, model: &str) -> Result<Scenario> {
        let (loaded, model_name) = (load_mission(mission)?, model);
        let model = load_model(model_name)?;
        // A model file is named as itself, its `name` may be a built-in's (found by the
        // twenty-seventh probe, as the nineteenth found it elsewhere).
        let shown = match given_model_file(model_name) {
            Some(file) => format!("model {} (file {})", model.name, hal::host::printable(file)),
            None => format!("model {}", model.name),
        };
        // A mistake in a mission file's [model] table is the file's: say which (found by the
        // twenty-first probe: the error named the mission only).
        match loaded.effective_model_of(&model, &shown) {
            Err(e) if Mission::builtin(mission).is_none() => {
                Err(anyhow::Error::new(e).context(format!("mission file {mission}")))
            }
            Err(e) => Err(e.into()),
            Ok(effective) => Ok(Scenario { mission: loaded, model: effective }),
        }
    }
}

/// The mission file `mission` names, if it names one rather than a built-in mission: a file is
/// shown as itself, since its `name` may be a built-in's (found by the eighteenth and nineteenth
/// probes: an edited copy of STOP was reported as `stop`, a renamed one as `aggregation`).
pub fn given_mission_file(mission: &str) -> Option<&str> {
    Mission::builtin(mission).is_none().then_some(mission)
}

/// The model file `model` names, if it names one rather than a built-in model.
pub fn given_model_file(model: &str) -> Option<&str> {
    SimulationModel::builtin(model).is_none().then_some(model)
}

/// A built-in mission (`stop`, `beacon-stop@reference`, `stop@argos`, ...) or a mission file
/// (optionally with `@reference` or `@argos` after the path).
pub fn load_mission(name: &str) -> Result<Mission> {
    if let Some(builtin) = Mission::builtin(name) {
        return Ok(builtin?);
    }
    let (path, variant) = match Variant::of(name) {
        // A file whose own name ends in `@reference` (found by the nineteenth probe: it was
        // "no such file"): taken as it is named when no file of the shorter name is there.
        (base, _) if !Path::new(base).exists() && Path::new(name).is_file() => (name, Variant::Paper),
        split => split,
    };
    if !Path::new(path).exists() {
        let names = Mission::builtin_names();
        bail!(
            "unknown mission `{}`{}: not a built-in mission ({}; each also with @argos, ARGoS3's \
             objective) and no such file",
            crate::text::printable_line(name),
            did_you_mean(path, names.iter().map(String::as_str)),
            names.join(", ")
        );
    }
    let text = crate::files::read_text(Path::new(path), crate::files::limit::CONFIG, "mission file")?;
    let mission = Mission::parse(&text, path, variant)?;
    let crowded = crowded_start(&mission);
    if let Some(share) = crowded.filter(|&share| share > 1.0) {
        bail!(
            "{path}: the robots' bodies would cover {:.0}% of the start area: they cannot all be placed; \
             give a larger [start] area or fewer robots",
            100.0 * share
        );
    }
    // Said once per file, however often a command reads it.
    static WARNED: std::sync::Mutex<BTreeSet<String>> = std::sync::Mutex::new(BTreeSet::new());
    let first = || WARNED.lock().map_or(true, |mut warned| warned.insert(path.to_string()));
    if let Some(share) = crowded
        && first()
    {
        tracing::warn!(
            "{path}: the robots' bodies cover {:.0}% of the start area: placing them may fail on some \
             run seeds (a design fails at the first); the built-in missions cover at most 10%",
            100.0 * share
        );
    }
    Ok(mission)
}

/// The share of the start rectangle the robots' bodies cover, where it is above a quarter: robots
/// placed one by one at random (as the reference does) then jam on some seeds.
fn crowded_start(mission: &Mission) -> Option<f64> {
    let ([x0, x1], [y0, y1]) = mission.start;
    let r = sim_hal::world::BODY_RADIUS_M;
    // A body may stand out of the rectangle by its radius.
    let area = (x1 - x0 + 2.0 * r) * (y1 - y0 + 2.0 * r);
    let share = mission.robots as f64 * std::f64::consts::PI * r * r / area;
    (share > 0.25).then_some(share)
}

/// A built-in model (`design`, `pseudo-reality`) or a model file.
pub fn load_model(name: &str) -> Result<SimulationModel> {
    if let Some(m) = SimulationModel::builtin(name) {
        return Ok(m);
    }
    if !Path::new(name).exists() {
        bail!(
            "unknown model `{}`{}: expected design, pseudo-reality or a model file",
            crate::text::printable_line(name),
            did_you_mean(name, ["design", "pseudo-reality"])
        );
    }
    let text = crate::files::read_text(Path::new(name), crate::files::limit::CONFIG, "model file")?;
    Ok(SimulationModel::parse(&text, name)?)
}

/// Why `method` cannot design for `mission`, if it cannot: the mission's beacon speaks bytes
/// the method's robots cannot hear.
pub fn cannot_hear(method: Method, mission: &Mission) -> Option<String> {
    let missing: Vec<u8> = mission.messages.iter().copied().filter(|&b| method.message_id(b).is_none()).collect();
    if missing.is_empty() {
        return None;
    }
    let capable: Vec<&str> = Method::ALL
        .iter()
        .filter(|m| mission.messages.iter().all(|&b| m.message_id(b).is_some()))
        .map(|m| m.name())
        .collect();
    let others = if capable.is_empty() {
        "no method's robots hear them all".to_string()
    } else {
        format!("methods that can: {}", capable.join(", "))
    };
    let listed = |bytes: &[u8]| bytes.iter().map(u8::to_string).collect::<Vec<_>>().join(", ");
    let has = match method.message_bytes().as_slice() {
        [] => "it has none".to_string(),
        bytes => format!("its bytes are {}", listed(bytes)),
    };
    let (noun, missing) = (if missing.len() == 1 { "byte" } else { "bytes" }, listed(&missing));
    Some(format!(
        "mission {} needs robots that hear message {noun} {missing}, which {method} does not have ({has}); {others}",
        mission.name
    ))
}

/// " (did you mean `stop`?)" when one of `candidates` is a typo away from `name` (at most one
/// edit per three characters, two at most), else nothing.
fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let limit = (name.chars().count() / 3).clamp(1, 2);
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|&(d, _)| d <= limit)
        .min()
        .map_or_else(String::new, |(_, c)| format!(" (did you mean `{c}`?)"))
}

/// Levenshtein distance, by characters, counting a swap of neighbours as one edit.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typos_get_a_suggestion_and_other_names_do_not() {
        let e = load_mission("stpo").unwrap_err().to_string();
        assert!(e.contains("unknown mission `stpo` (did you mean `stop`?)"), "{e}");
        let e = load_mission("becon-stop").unwrap_err().to_string();
        assert!(e.contains("(did you mean `beacon-stop`?)"), "{e}");
        let e = load_mission("foraging").unwrap_err().to_string();
        assert!(!e.contains("did you mean"), "{e}");
        let e = load_model("pseudo-realty").unwrap_err().to_string();
        assert!(e.contains("(did you mean `pseudo-reality`?)"), "{e}");
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("ab", "ba"), 1);
    }

    #[test]
    fn a_method_that_cannot_hear_the_beacon_is_told_which_can() {
        let beacon_stop = load_mission("beacon-stop").unwrap();
        let why = cannot_hear(Method::Gianduja, &beacon_stop).unwrap();
        assert!(why.contains("bytes 10, 160, which gianduja") && why.contains("methods that can: gianduja2"), "{why}");
        assert!(cannot_hear(Method::Gianduja2, &beacon_stop).is_none());
        // Bytes no method's robots hear: the list of those that can was empty.
        let mut unheard = beacon_stop.clone();
        unheard.messages = vec![200];
        let why = cannot_hear(Method::Gianduja, &unheard).unwrap();
        assert!(why.ends_with("no method's robots hear them all"), "{why}");
    }
}

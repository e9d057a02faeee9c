//! What an evaluation runs in: a mission and a simulation model, loaded by name or from files.

use std::path::Path;

use anyhow::{Context, Result, bail};
use fsm_format::Method;
use sim_hal::mission::Variant;
use sim_hal::{Mission, Model};

/// A mission with the model it runs under (the model already carries the mission's overrides).
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The mission.
    pub mission: Mission,
    /// The effective model.
    pub model: Model,
}

impl Scenario {
    /// `mission` under `model`, with the mission's model overrides applied.
    pub fn new(mission: Mission, model: &Model) -> Result<Scenario> {
        let model = mission.effective_model(model)?;
        Ok(Scenario { mission, model })
    }

    /// Loads a mission (built-in name or file) and a model (built-in name or file).
    pub fn load(mission: &str, model: &str) -> Result<Scenario> {
        Scenario::new(load_mission(mission)?, &load_model(model)?)
    }
}

/// A built-in mission (`stop`, `beacon-stop@reference`, `stop@argos`, ...) or a mission file
/// (optionally with `@reference` or `@argos` after the path).
pub fn load_mission(name: &str) -> Result<Mission> {
    if let Some(builtin) = Mission::builtin(name) {
        return Ok(builtin?);
    }
    let (path, variant) = Variant::of(name);
    if !Path::new(path).exists() {
        bail!(
            "unknown mission `{name}`: not a built-in mission ({}) and no such file",
            Mission::builtin_names().join(", ")
        );
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read mission file {path}"))?;
    Ok(Mission::parse(&text, path, variant)?)
}

/// A built-in model (`design`, `pseudo-reality`) or a model file.
pub fn load_model(name: &str) -> Result<Model> {
    if let Some(m) = Model::builtin(name) {
        return Ok(m);
    }
    if !Path::new(name).exists() {
        bail!("unknown model `{name}`: expected design, pseudo-reality or a model file");
    }
    let text = std::fs::read_to_string(name).with_context(|| format!("cannot read model file {name}"))?;
    Ok(Model::parse(&text, name)?)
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
    Some(format!(
        "mission {} needs robots that hear message bytes {:?}, which {method} does not have (its bytes: {:?}); methods that can: {}",
        mission.name,
        missing,
        method.message_bytes(),
        capable.join(", ")
    ))
}

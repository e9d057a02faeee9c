//! Simulation models: noise levels, range-and-bearing settings and pseudo-reality perturbations,
//! read from TOML files whose every value carries its unit.

use hal::limits::Shown;
use serde::Deserialize;

use crate::SimError;

/// The longest range-and-bearing range a model or a beacon may have, m (the board's is 0.5-0.7).
pub const MAX_RAB_RANGE_M: f64 = 300.0;

/// The design model's file (values of the reference Gianduja experiment files).
pub const DESIGN: &str = include_str!("../models/design.toml");
/// The pseudo-reality's file.
pub const PSEUDO_REALITY: &str = include_str!("../models/pseudo-reality.toml");

/// A simulation model, in the paper's sense: the noise, losses and perturbations under which
/// the simulated robots sense and act (the design model, a pseudo-reality).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationModel {
    /// Short name (`design`, `pseudo-reality`).
    pub name: String,
    /// One line saying what it is.
    #[serde(default)]
    pub description: String,
    /// Wheel actuation.
    pub wheels: Wheels,
    /// Proximity sensors.
    pub proximity: SensorNoise,
    /// Light sensors.
    pub light: SensorNoise,
    /// Ground sensors.
    pub ground: SensorNoise,
    /// Range-and-bearing board.
    pub rab: Rab,
    /// Per-run perturbations (pseudo-realities only).
    #[serde(default)]
    pub perturbation: Perturbation,
    /// The TOML table it was read from, for applying a mission's overrides.
    #[serde(skip)]
    pub(crate) table: toml::Table,
}

/// Wheel actuation noise.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheels {
    /// σ of the multiplicative Gaussian noise: each wheel v ← v + v·N(0, σ) every step.
    pub noise_std_dev: f64,
}

/// Uniform sensor noise.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorNoise {
    /// L: U(−L, L) added to every reading every step, then clamped to [0, 1].
    pub noise_level: f64,
}

/// Range-and-bearing settings of the robots.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rab {
    /// Emission range of a robot, in metres (centre to centre).
    pub range_m: f64,
    /// Probability that a packet in range is lost.
    pub loss_probability: f64,
    /// σ, in metres, of the random 3-D vector added to the sender's relative position.
    pub noise_std_dev_m: f64,
    /// Largest number of packets delivered per step (0 = no limit).
    pub max_packets: u32,
}

/// The warp T(x) of a pseudo-reality: convex or concave (½ each), α = max_alpha·U(0, 1).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Warp {
    /// Largest α (0 = no warp, 1 = strongest).
    pub max_alpha: f64,
    /// M for range warps, in cm.
    #[serde(default)]
    pub scale_cm: Option<f64>,
    /// M for wheel warps, in m/s.
    #[serde(default)]
    pub scale_m_s: Option<f64>,
}

/// Per-packet bearing offsets of a pseudo-reality.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingOffset {
    /// σ of the normal offset, degrees.
    pub std_dev_deg: f64,
    /// Truncation of the offset to ±limit, degrees.
    pub limit_deg: f64,
}

/// The per-run perturbations of a pseudo-reality; absent ones are off.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Warp of the reported range (needs `scale_cm`).
    pub rab_range: Option<Warp>,
    /// Offset of each packet's bearing.
    pub rab_bearing: Option<BearingOffset>,
    /// Warp of each wheel's speed (needs `scale_m_s`).
    pub wheels: Option<Warp>,
    /// Warp of each proximity reading (M = 1).
    pub proximity: Option<Warp>,
}

impl SimulationModel {
    /// The TOML table this model was read from (with any overrides applied).
    pub fn table(&self) -> &toml::Table {
        &self.table
    }

    /// The built-in model named `name` (`design` or `pseudo-reality`).
    pub fn builtin(name: &str) -> Option<SimulationModel> {
        let text = match name {
            "design" => DESIGN,
            "pseudo-reality" => PSEUDO_REALITY,
            _ => return None,
        };
        Some(SimulationModel::parse(text, &format!("built-in model {name}")).expect("built-in models are valid"))
    }

    /// The design model.
    pub fn design() -> SimulationModel {
        SimulationModel::builtin("design").expect("built in")
    }

    /// Whether `self` and `other` simulate the same (noise, losses, perturbations), whatever
    /// their names and descriptions.
    pub fn simulates_as(&self, other: &SimulationModel) -> bool {
        (self.wheels, self.proximity, self.light, self.ground, &self.rab, &self.perturbation)
            == (other.wheels, other.proximity, other.light, other.ground, &other.rab, &other.perturbation)
    }

    /// Reads a model from TOML text; `origin` names the file in errors.
    pub fn parse(text: &str, origin: &str) -> Result<SimulationModel, SimError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| SimError::file(origin, e))?;
        // Read from the text, where a mistake has its line and column (from the table it has only
        // its key; found by the twenty-first probe).
        let model: SimulationModel = toml::from_str(text).map_err(|e| SimError::file(origin, e))?;
        model.checked(table, origin)
    }

    /// Reads a model from a TOML table (a model with a mission's overrides), then checks its
    /// values.
    pub(crate) fn from_table(table: toml::Table, origin: &str) -> Result<SimulationModel, SimError> {
        let model: SimulationModel =
            SimulationModel::deserialize(table.clone()).map_err(|e| SimError::file(origin, e))?;
        model.checked(table, origin)
    }

    /// This model, read from `table`, once its values are checked.
    fn checked(mut self, table: toml::Table, origin: &str) -> Result<SimulationModel, SimError> {
        self.table = table;
        self.check().map_err(|problem| SimError::Invalid { origin: origin.to_string(), problem })?;
        Ok(self)
    }

    fn check(&self) -> Result<(), String> {
        // Names and descriptions reach terminals and reports, where a control character would
        // act instead of being read.
        if let Some(c) = hal::host::unprintable(&self.name, false) {
            return Err(format!("the model's name {:?} holds the control character {c:?}", self.name));
        }
        if self.name.trim().is_empty() {
            return Err("the model's name is empty: give it a name".into());
        }
        if let Some(c) = hal::host::unprintable(&self.description, true) {
            return Err(format!("the description holds the control character {c:?}"));
        }
        // Upper bounds far beyond any real robot's, low enough to keep every pose a finite,
        // modest number: with a wheel's relative noise of 10, a one-sigma draw turns a robot
        // about 4.5 rad in a step; readings are clamped to [0, 1] anyway.
        let bounded = [
            ("wheels.noise_std_dev", self.wheels.noise_std_dev, 10.0),
            ("proximity.noise_level", self.proximity.noise_level, 1.0),
            ("light.noise_level", self.light.noise_level, 1.0),
            ("ground.noise_level", self.ground.noise_level, 1.0),
            ("rab.range_m", self.rab.range_m, MAX_RAB_RANGE_M),
            ("rab.noise_std_dev_m", self.rab.noise_std_dev_m, 10.0),
        ];
        for (name, v, most) in bounded {
            if !(v.is_finite() && (0.0..=most).contains(&v)) {
                return Err(format!("`{name}` is {}, expected a number from 0 to {most}", Shown(v)));
            }
        }
        if !(0.0..=1.0).contains(&self.rab.loss_probability) {
            return Err(format!(
                "`rab.loss_probability` is {}, expected a probability in [0, 1]",
                Shown(self.rab.loss_probability)
            ));
        }
        let p = &self.perturbation;
        for (name, warp) in [("rab_range", p.rab_range), ("wheels", p.wheels), ("proximity", p.proximity)] {
            if let Some(w) = warp
                && !(0.0..=1.0).contains(&w.max_alpha)
            {
                return Err(format!("`perturbation.{name}.max_alpha` is {}, expected [0, 1]", Shown(w.max_alpha)));
            }
        }
        // A scale is where the warp meets the identity: beyond any range the board reports or
        // any speed a wheel reaches, the warp would change nothing that can be measured; far
        // below the smallest it resolves, the warp would blow every reading up to infinity.
        let scale = |name: &str, m: Option<f64>, least: f64, most: f64| match m {
            Some(m) if (least..=most).contains(&m) => Ok(()),
            Some(m) => Err(format!("`{name}` is {}, expected a number from {least} to {most}", Shown(m))),
            None => Err(format!("`{name}` is missing: the warp needs its scale, a number from {least} to {most}")),
        };
        if let Some(w) = p.rab_range {
            scale("perturbation.rab_range.scale_cm", w.scale_cm, 1.0, 30_000.0)?;
        }
        if let Some(w) = p.wheels {
            scale("perturbation.wheels.scale_m_s", w.scale_m_s, 0.001, 10.0)?;
        }
        if let Some(b) = p.rab_bearing {
            // A limit of 0 is no offset at all; the offsets are drawn by the inverse distribution
            // function, so no truncation can make the draw loop.
            for (name, v) in [("std_dev_deg", b.std_dev_deg), ("limit_deg", b.limit_deg)] {
                hal::limits::non_negative(&format!("`perturbation.rab_bearing.{name}`"), v)
                    .map_err(|e| e.to_string())?;
            }
            // An offset beyond half a turn is another, smaller one.
            if b.limit_deg > 180.0 {
                return Err(format!(
                    "`perturbation.rab_bearing.limit_deg` is {}, expected at most 180 (half a turn)",
                    Shown(b.limit_deg)
                ));
            }
        }
        Ok(())
    }
}

/// Merges `overrides` into `base`, table by table (a mission's `[model]` over a model file).
pub(crate) fn merge(base: &mut toml::Table, overrides: &toml::Table) {
    for (key, value) in overrides {
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

impl Warp {
    /// T(x) for this run's α and shape (`convex` or its inverse), scale `m`; x ≥ 0.
    pub fn apply(alpha: f64, convex: bool, m: f64, x: f64) -> f64 {
        if alpha <= 0.0 {
            return x;
        }
        let u = x / m;
        let y = if convex {
            (1.0 - alpha) * u + alpha * u * u
        } else {
            (-(1.0 - alpha) + ((1.0 - alpha).powi(2) + 4.0 * alpha * u).max(0.0).sqrt()) / (2.0 * alpha)
        };
        (m * y).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_models_carry_the_reference_values() {
        let d = SimulationModel::design();
        assert_eq!((d.wheels.noise_std_dev, d.rab.range_m, d.rab.loss_probability), (0.05, 0.5, 0.8));
        assert_eq!((d.ground.noise_level, d.rab.noise_std_dev_m, d.rab.max_packets), (0.002, 0.0, 0));
        assert_eq!(d.perturbation, Perturbation::default());
        let p = SimulationModel::builtin("pseudo-reality").unwrap();
        assert_eq!((p.wheels.noise_std_dev, p.rab.loss_probability, p.light.noise_level), (0.15, 0.9, 0.9));
        assert!(p.perturbation.rab_range.is_some() && p.perturbation.proximity.is_some());
    }

    #[test]
    fn unknown_and_bad_fields_are_refused_with_their_name() {
        let typo = DESIGN.replace("noise_std_dev_m", "nois_std_deviation");
        let e = SimulationModel::parse(&typo, "typo.toml").unwrap_err().to_string();
        assert!(e.contains("typo.toml") && e.contains("unknown field `nois_std_deviation`"), "{e}");
        let bad = DESIGN.replace("loss_probability = 0.8", "loss_probability = 1.8");
        let e = SimulationModel::parse(&bad, "bad.toml").unwrap_err().to_string();
        assert!(e.contains("rab.loss_probability") && e.contains("1.8"), "{e}");
        // Found by a hostile-input probe: a wheel noise of 1e300 sent headings to 1e298, which the
        // trace reader then refused.
        let huge = DESIGN.replace("noise_std_dev = 0.05", "noise_std_dev = 1e300");
        let e = SimulationModel::parse(&huge, "huge.toml").unwrap_err().to_string();
        assert!(e.contains("`wheels.noise_std_dev` is 1e300, expected a number from 0 to 10"), "{e}");
        // A warp's scale far beyond any speed the wheels reach would warp nothing.
        let far = PSEUDO_REALITY.replace("scale_m_s = 0.16", "scale_m_s = 1e308");
        let e = SimulationModel::parse(&far, "far.toml").unwrap_err().to_string();
        assert!(e.contains("`perturbation.wheels.scale_m_s` is 1e308, expected a number from 0.001 to 10"), "{e}");
        let named = DESIGN.replace("name = \"design\"", "name = \"a\\u001b[2J\"");
        assert_ne!(named, DESIGN);
        let e = SimulationModel::parse(&named, "named.toml").unwrap_err().to_string();
        assert!(e.contains("the model's name \"a\\u{1b}[2J\" holds the control character '\\u{1b}'"), "{e}");
        let unnamed = DESIGN.replace("name = \"design\"", "name = \" \"");
        let e = SimulationModel::parse(&unnamed, "unnamed.toml").unwrap_err().to_string();
        assert!(e.contains("the model's name is empty"), "{e}");
        let described = DESIGN.replace("description = \"", "description = \"two\\nlines, \\u202e reversed? ");
        let e = SimulationModel::parse(&described, "described.toml").unwrap_err().to_string();
        assert!(e.contains("the description holds the control character '\\u{202e}'"), "{e}");
        let described = DESIGN.replace("description = \"", "description = \"two\\nlines\\tand a tab: ");
        assert!(SimulationModel::parse(&described, "described.toml").is_ok());
        // Found by a hostile-input probe: a scale of 1e-300 warped every speed to infinity, the
        // poses to NaN and every score to 0.
        for (line, tiny) in [("scale_m_s = 0.16", "scale_m_s = 1e-300"), ("scale_cm = 100.0", "scale_cm = 1e-300")] {
            assert!(PSEUDO_REALITY.contains(line), "{line}");
            let e = SimulationModel::parse(&PSEUDO_REALITY.replace(line, tiny), "tiny.toml").unwrap_err().to_string();
            assert!(e.contains("is 1e-300, expected a number from"), "{e}");
        }
    }

    #[test]
    fn warps_fix_the_ends_and_invert_each_other() {
        for convex in [true, false] {
            assert!((Warp::apply(0.5, convex, 100.0, 0.0)).abs() < 1e-12);
            assert!((Warp::apply(0.5, convex, 100.0, 100.0) - 100.0).abs() < 1e-9);
        }
        let x = 37.0;
        let y = Warp::apply(0.4, true, 100.0, x);
        assert!(y < x);
        assert!((Warp::apply(0.4, false, 100.0, y) - x).abs() < 1e-9);
        assert_eq!(Warp::apply(0.0, true, 100.0, x), x);
    }
}

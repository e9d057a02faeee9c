//! The design space of a PFSM method, as the reference irace grammars define it.
//!
//! Derived from the method's module tables in `fsm-format` ([`Method::behaviour_params`],
//! [`Method::condition_params`]), never written twice; only the irace parameter *names* follow
//! the grammar files (for example ξ of neighbour-count is `B`, of inverted-neighbour-count
//! `BI`), because they fix how many parameters there are, which sets irace's number of
//! iterations and survivors.
//!
//! Parameters, in dependency order: `NumStates`; per state i: `S`i (behaviour), its parameters
//! (`RWM`i, `ATT`i, `REP`i, `BRD`i, `MES`i), `NumConnections`i; per transition i, j: `N`ixj
//! (target index, upper bound NumStates − 2), `C`ixj (condition) and its parameters (`P`, `B`,
//! `W`, `BI`, `WI`, `M`, `T`). Each is active only when its condition holds.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use anyhow::{Result, bail};
use fsm_format::method::{MAX_STATES, MAX_TRANSITIONS};
use fsm_format::{
    Behaviour, BehaviourKind, Body, ConditionKind, Controller, Domain, Key, Method, Pfsm, State, Transition,
};
use hal::rng::Draw;

/// What values a parameter takes.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// One of these values (behaviour or condition codes, message ids).
    Categorical(Vec<f64>),
    /// An integer in [lo, hi]; for dependent parameters hi is NumStates − 2.
    Integer {
        /// Lower bound.
        lo: i64,
        /// Upper bound (the largest possible when dependent).
        hi: i64,
    },
    /// A real in [lo, hi], rounded to the space's digits.
    Real {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

/// When a parameter is active.
#[derive(Debug, Clone, PartialEq)]
pub enum Condition {
    /// Always.
    Always,
    /// Parameter `param` is active and greater than `than`.
    Greater {
        /// Index of the parameter tested.
        param: usize,
        /// Threshold.
        than: f64,
    },
    /// Parameter `param` is active and one of `values`.
    In {
        /// Index of the parameter tested.
        param: usize,
        /// Accepted values.
        values: Vec<f64>,
    },
}

/// What a parameter stands for in a PFSM.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The number of states.
    States,
    /// State i's behaviour.
    Behaviour(usize),
    /// A parameter of state i's behaviour.
    BehaviourParam(usize, Key),
    /// State i's number of transitions.
    Connections(usize),
    /// Transition (i, j)'s target index among the other states.
    Target(usize, usize),
    /// Transition (i, j)'s condition.
    ConditionOf(usize, usize),
    /// A parameter of transition (i, j)'s condition (or gate).
    ConditionParam(usize, usize, Key),
}

/// One parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// irace name (`S0`, `N1x2`, `WI0x3`).
    pub name: String,
    /// AutoMoDe switch, with irace's trailing space (`--s0 `).
    pub switch: String,
    /// Its values.
    pub kind: Kind,
    /// Whether its upper bound is NumStates − 2 (the transition targets).
    pub dependent: bool,
    /// When active.
    pub condition: Condition,
    /// What it stands for.
    pub role: Role,
}

/// A point of the space: one value per parameter, `None` where inactive.
pub type Values = Vec<Option<f64>>;

/// The design space of a PFSM method.
#[derive(Debug, Clone)]
pub struct Space {
    /// The method.
    pub method: Method,
    /// Parameters in dependency order.
    pub params: Vec<Param>,
    /// Decimal digits of real parameters (AutoMoDe's scenarios use 2).
    pub digits: i32,
}

/// The irace grammars' name for the parameter holding `key` of condition `c`.
fn condition_param_name(c: ConditionKind, key: Key, domain: Domain) -> &'static str {
    // The grammars pair neighbour-count with inverted-message-count, and inverted-neighbour-count
    // with message-count, for ξ and η.
    let first = matches!(c, ConditionKind::NeighborCount | ConditionKind::InvertedMessageCount);
    match (key, domain) {
        (Key::P, Domain::Real { .. }) => "P",
        (Key::P, _) if first => "B",
        (Key::P, _) => "BI",
        (Key::W, _) if first => "W",
        (Key::W, _) => "WI",
        (Key::M, _) => "M",
        _ => "T",
    }
}

fn kind_of(domain: Domain) -> Kind {
    match domain {
        Domain::Integer { min, max } => Kind::Integer { lo: min, hi: max },
        Domain::Real { min, max } => Kind::Real { lo: min, hi: max },
        Domain::Message { max, with_none } => Kind::Categorical((u8::from(!with_none)..=max).map(f64::from).collect()),
    }
}

fn codes(kinds: impl Iterator<Item = u8>) -> Vec<f64> {
    kinds.map(f64::from).collect()
}

/// One design parameter per behaviour key, with the codes of the behaviours that take it, in
/// AutoMoDe's order (rwm, att, rep, brd, mes).
fn behaviour_keys(method: Method) -> Vec<(Key, Domain, Vec<u8>)> {
    let mut by_key: Vec<(Key, Domain, Vec<u8>)> = Vec::new();
    for &b in method.behaviours() {
        for spec in method.behaviour_params(b).into_iter().filter(|s| !s.implicit) {
            match by_key.iter_mut().find(|(k, _, _)| *k == spec.key) {
                Some((_, domain, users)) => {
                    assert_eq!(*domain, spec.domain, "{method}: {} has one domain", spec.key.automode());
                    users.push(b.code());
                }
                None => by_key.push((spec.key, spec.domain, vec![b.code()])),
            }
        }
    }
    let order = [Key::Rwm, Key::Att, Key::Rep, Key::Brd, Key::Mes];
    by_key.sort_by_key(|(k, _, _)| order.iter().position(|o| o == k));
    by_key
}

/// Condition parameters by (slot, irace name), with the codes of the conditions that take
/// them: one parameter per name, in AutoMoDe's order (P, B, W, BI, WI, M, T).
type ConditionKeys = BTreeMap<(usize, &'static str), (Key, Domain, Vec<u8>)>;

fn condition_keys(method: Method) -> ConditionKeys {
    let mut by_name = ConditionKeys::new();
    for &cond in method.conditions() {
        for (order, spec) in method.condition_params(cond).into_iter().filter(|s| !s.implicit).enumerate() {
            let name = condition_param_name(cond, spec.key, spec.domain);
            let slot = ["P", "B", "W", "BI", "WI", "M", "T"].iter().position(|n| *n == name).unwrap_or(order);
            let entry = by_name.entry((slot, name)).or_insert((spec.key, spec.domain, Vec::new()));
            assert_eq!(entry.1, spec.domain, "{method}: {name} has one domain");
            entry.2.push(cond.code());
        }
    }
    by_name
}

/// Transition j of state i: its target, its condition and the condition's parameters; `n` is
/// the index of the state's NumConnections.
fn push_transition(params: &mut Vec<Param>, method: Method, (i, j): (usize, usize), n: usize, keys: &ConditionKeys) {
    params.push(Param {
        name: format!("N{i}x{j}"),
        switch: format!("--n{i}x{j} "),
        kind: Kind::Integer { lo: 0, hi: MAX_STATES as i64 - 2 },
        dependent: true,
        condition: Condition::Greater { param: n, than: j as f64 },
        role: Role::Target(i, j),
    });
    let c = params.len();
    params.push(Param {
        name: format!("C{i}x{j}"),
        switch: format!("--c{i}x{j} "),
        kind: Kind::Categorical(codes(method.conditions().iter().map(|c| c.code()))),
        dependent: false,
        condition: Condition::Greater { param: n, than: j as f64 },
        role: Role::ConditionOf(i, j),
    });
    for ((_, name), (key, domain, users)) in keys {
        params.push(Param {
            name: format!("{name}{i}x{j}"),
            switch: format!("--{}{i}x{j} ", key.automode()),
            kind: kind_of(*domain),
            dependent: false,
            condition: Condition::In { param: c, values: codes(users.iter().copied()) },
            role: Role::ConditionParam(i, j, *key),
        });
    }
}

impl Space {
    /// The space of PFSM method `method`: the number of states, then per state its behaviour,
    /// the behaviour's parameters, its number of transitions, and per transition its target,
    /// condition and the condition's parameters, as AutoMoDe's irace files lay them out.
    pub fn of(method: Method) -> Result<Space> {
        if method.architecture() != fsm_format::Architecture::Pfsm {
            bail!("{method} designs networks; it has no PFSM design space");
        }
        let mut params = vec![Param {
            name: "NumStates".into(),
            switch: "--nstates ".into(),
            kind: Kind::Integer { lo: 1, hi: MAX_STATES as i64 },
            dependent: false,
            condition: Condition::Always,
            role: Role::States,
        }];
        let behaviour_keys = behaviour_keys(method);
        let condition_keys = condition_keys(method);
        for i in 0..MAX_STATES {
            let s = params.len();
            params.push(Param {
                name: format!("S{i}"),
                switch: format!("--s{i} "),
                kind: Kind::Categorical(codes(method.behaviours().iter().map(|b| b.code()))),
                dependent: false,
                condition: Condition::Greater { param: 0, than: i as f64 },
                role: Role::Behaviour(i),
            });
            for (key, domain, users) in &behaviour_keys {
                params.push(Param {
                    name: format!("{}{i}", key.automode().to_uppercase()),
                    switch: format!("--{}{i} ", key.automode()),
                    kind: kind_of(*domain),
                    dependent: false,
                    condition: Condition::In { param: s, values: codes(users.iter().copied()) },
                    role: Role::BehaviourParam(i, *key),
                });
            }
            let n = params.len();
            params.push(Param {
                name: format!("NumConnections{i}"),
                switch: format!("--n{i} "),
                kind: Kind::Integer { lo: 1, hi: MAX_TRANSITIONS as i64 },
                dependent: false,
                condition: Condition::Greater { param: 0, than: i.max(1) as f64 },
                role: Role::Connections(i),
            });
            for j in 0..MAX_TRANSITIONS {
                push_transition(&mut params, method, (i, j), n, &condition_keys);
            }
        }
        Ok(Space { method, params, digits: 2 })
    }

    /// d: the number of parameters that are not fixed (a single value).
    pub fn dimension(&self) -> usize {
        self.params.iter().filter(|p| !matches!(&p.kind, Kind::Categorical(v) if v.len() == 1)).count()
    }

    /// Whether parameter `k`'s condition holds in the partial point `values`.
    pub fn active(&self, k: usize, values: &[Option<f64>]) -> bool {
        match &self.params[k].condition {
            Condition::Always => true,
            Condition::Greater { param, than } => values[*param].is_some_and(|v| v > *than),
            Condition::In { param, values: allowed } => values[*param].is_some_and(|v| allowed.contains(&v)),
        }
    }

    /// The bounds of numeric parameter `k` given the partial point `values` (dependent upper
    /// bounds evaluated), or `None` for categorical ones.
    pub fn bounds(&self, k: usize, values: &[Option<f64>]) -> Option<(f64, f64)> {
        match self.params[k].kind {
            Kind::Categorical(_) => None,
            Kind::Real { lo, hi } => Some((lo, hi)),
            Kind::Integer { lo, hi } => {
                let hi = if self.params[k].dependent { values[0].map_or(hi as f64, |n| n - 2.0) } else { hi as f64 };
                Some((lo as f64, hi))
            }
        }
    }

    /// Rounds a real to the space's digits.
    pub fn round(&self, x: f64) -> f64 {
        let f = 10f64.powi(self.digits);
        (x * f).round() / f
    }

    /// A point drawn uniformly: categorical levels uniformly, integers as ⌊U(lo, hi + 1)⌋,
    /// reals as U(lo, hi) rounded to the digits (irace 3.5's initial sampling).
    pub fn sample_uniform<R: Draw + ?Sized>(&self, rng: &mut R) -> Values {
        let mut values: Values = vec![None; self.params.len()];
        for k in 0..self.params.len() {
            if !self.active(k, &values) {
                continue;
            }
            values[k] = Some(match &self.params[k].kind {
                Kind::Categorical(levels) => levels[rng.below(levels.len() as u32) as usize],
                Kind::Integer { .. } => {
                    let (lo, hi) = self.bounds(k, &values).expect("numeric");
                    (lo + (rng.uniform() * (hi - lo + 1.0)).floor()).min(hi)
                }
                Kind::Real { lo, hi } => self.round(rng.uniform_in(*lo, *hi)).clamp(*lo, *hi),
            });
        }
        values
    }

    /// The controller a point describes.
    pub fn controller(&self, values: &[Option<f64>]) -> Result<Controller> {
        // Several parameters can share a role (ξ is `B` or `BI`): at most one is active.
        let get = |role: Role| self.params.iter().zip(values).filter(|(p, _)| p.role == role).find_map(|(_, v)| *v);
        let n = get(Role::States).unwrap_or(1.0) as usize;
        let mut states = Vec::with_capacity(n);
        for i in 0..n {
            let Some(kind) = get(Role::Behaviour(i)).and_then(|b| BehaviourKind::from_code(b as u8)) else {
                bail!("point has no behaviour for state {i}")
            };
            let behaviour = Behaviour::from_params(self.method, kind, |key| get(Role::BehaviourParam(i, key)))
                .map_err(|e| anyhow::anyhow!("state {i}: {e}"))?;
            let connections = get(Role::Connections(i)).unwrap_or(0.0) as usize;
            let mut transitions = Vec::with_capacity(connections);
            for j in 0..connections {
                let index = get(Role::Target(i, j)).unwrap_or(0.0) as usize;
                let target = if index < i { index } else { index + 1 };
                let Some(cond) = get(Role::ConditionOf(i, j)).and_then(|c| ConditionKind::from_code(c as u8)) else {
                    bail!("point has no condition for transition {i}x{j}")
                };
                let t = Transition::from_params(self.method, target as u8, cond, |key| {
                    get(Role::ConditionParam(i, j, key))
                })
                .map_err(|e| anyhow::anyhow!("transition {i}x{j}: {e}"))?;
                transitions.push(t);
            }
            states.push(State { behaviour, transitions });
        }
        let controller = Controller { method: self.method, body: Body::Pfsm(Pfsm { states }) };
        controller.validate()?;
        Ok(controller)
    }

    /// The point as irace prints a configuration: `switch value` pairs of the active
    /// parameters, message ids written as payload bytes (this is the AutoMoDe string).
    pub fn command_line(&self, values: &[Option<f64>]) -> String {
        let mut out = String::new();
        for (p, v) in self.params.iter().zip(values) {
            let Some(v) = v else { continue };
            let message =
                matches!(p.role, Role::BehaviourParam(_, Key::Brd | Key::Mes) | Role::ConditionParam(_, _, Key::M));
            let text =
                if message { self.method.message_byte(*v as u8).unwrap_or(0).to_string() } else { format!("{v}") };
            let _ = write!(out, "{}{} ", p.switch, text);
        }
        out.trim_end().to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hal::rng::generator;

    #[test]
    fn dimensions_match_the_reference_grammars() {
        // Chocolate: 1 + 4 × (S, RWM, ATT, REP, NumConnections) + 16 × (N, C, P, B, W, BI, WI).
        assert_eq!(Space::of(Method::Chocolate).unwrap().dimension(), 1 + 4 * 5 + 16 * 7);
        // Gianduja adds BRD per state; GiandujaE adds M and T per transition.
        assert_eq!(Space::of(Method::Gianduja).unwrap().dimension(), 1 + 4 * 6 + 16 * 7);
        assert_eq!(Space::of(Method::GiandujaE).unwrap().dimension(), 1 + 4 * 6 + 16 * 9);
        // Gianduja2 adds MES per state and M per transition; 2E: M and T.
        assert_eq!(Space::of(Method::Gianduja2).unwrap().dimension(), 1 + 4 * 7 + 16 * 8);
        assert_eq!(Space::of(Method::Gianduja3E).unwrap().dimension(), 1 + 4 * 7 + 16 * 9);
        assert!(Space::of(Method::EvoCom).is_err());
    }

    #[test]
    fn parameter_names_and_conditions_follow_the_grammar() {
        let s = Space::of(Method::Gianduja2).unwrap();
        let names: Vec<&str> = s.params.iter().take(12).map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "NumStates",
                "S0",
                "RWM0",
                "ATT0",
                "REP0",
                "BRD0",
                "MES0",
                "NumConnections0",
                "N0x0",
                "C0x0",
                "P0x0",
                "B0x0"
            ]
        );
        let find = |n: &str| s.params.iter().find(|p| p.name == n).unwrap();
        assert_eq!(
            find("ATT1").condition,
            Condition::In { param: s.params.iter().position(|p| p.name == "S1").unwrap(), values: vec![4.0, 6.0] }
        );
        let c = s.params.iter().position(|p| p.name == "C2x1").unwrap();
        assert_eq!(find("W2x1").condition, Condition::In { param: c, values: vec![3.0, 7.0] });
        assert_eq!(find("WI2x1").condition, Condition::In { param: c, values: vec![4.0, 6.0] });
        assert_eq!(find("M2x1").condition, Condition::In { param: c, values: vec![6.0, 7.0] });
        assert_eq!(find("BRD0").kind, Kind::Categorical(vec![0.0, 1.0, 2.0, 3.0]));
        assert_eq!(find("MES3").kind, Kind::Categorical(vec![1.0, 2.0, 3.0]));
        assert_eq!(find("NumConnections0").condition, Condition::Greater { param: 0, than: 1.0 });
        assert!(find("N3x3").dependent);
    }

    #[test]
    fn uniform_points_stay_in_range_leave_inactive_parameters_out_and_make_valid_controllers() {
        for method in [Method::Chocolate, Method::Gianduja, Method::GiandujaE, Method::Gianduja2, Method::Gianduja3E] {
            let s = Space::of(method).unwrap();
            let mut rng = generator(method.code().into());
            for _ in 0..300 {
                let v = s.sample_uniform(&mut rng);
                for (k, p) in s.params.iter().enumerate() {
                    assert_eq!(v[k].is_some(), s.active(k, &v), "{method} {}", p.name);
                    let Some(x) = v[k] else { continue };
                    match &p.kind {
                        Kind::Categorical(levels) => assert!(levels.contains(&x)),
                        Kind::Integer { .. } => {
                            let (lo, hi) = s.bounds(k, &v).unwrap();
                            assert!(x.fract() == 0.0 && x >= lo && x <= hi, "{} = {x}", p.name);
                        }
                        Kind::Real { lo, hi } => assert!(x >= *lo && x <= *hi && s.round(x) == x),
                    }
                }
                let c = s.controller(&v).unwrap();
                // Targets are valid other states; the AutoMoDe string reads back the same.
                for (i, st) in c.pfsm().unwrap().states.iter().enumerate() {
                    assert!(st.transitions.iter().all(|t| usize::from(t.target) != i));
                }
                let back = fsm_format::automode::parse(
                    method,
                    &s.command_line(&v),
                    fsm_format::automode::Options { strict: true },
                );
                assert_eq!(back.unwrap().controller, c);
            }
        }
    }

    #[test]
    fn single_state_machines_have_no_transitions() {
        let s = Space::of(Method::Gianduja).unwrap();
        let mut v: Values = vec![None; s.params.len()];
        v[0] = Some(1.0);
        for k in 1..s.params.len() {
            if s.active(k, &v) {
                v[k] = Some(match &s.params[k].kind {
                    Kind::Categorical(l) => l[0],
                    Kind::Integer { lo, .. } => *lo as f64,
                    Kind::Real { lo, .. } => *lo,
                });
            }
        }
        assert!(v.iter().skip(1).filter(|x| x.is_some()).count() <= 3);
        assert!(s.controller(&v).unwrap().pfsm().unwrap().states[0].transitions.is_empty());
    }
}

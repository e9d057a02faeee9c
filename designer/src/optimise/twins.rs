//! Runs a design need not simulate: a PFSM that differs from one already simulated only in
//! states no chain of transitions reaches from state 0 runs exactly as it, step for step and
//! draw for draw, so on the same run seed it scores the same.
//!
//! The method's space samples every state's behaviour and transitions whether or not a
//! transition leads to the state, and iterated F-race samples new candidates around its elites,
//! so such twins come back again and again: one simulation in 11 of a paper-budget Gianduja
//! design on STOP (docs/performance.md). Each is still counted in the budget, as in
//! irace; only its simulation is spared. Networks are not compared (two weight vectors are
//! almost never equal, and their keys would be large).

use std::collections::HashMap;

use fsm_format::{Body, Controller};

/// The scores of the PFSMs simulated so far, by running part and run seed.
#[derive(Debug, Default)]
pub(crate) struct Twins {
    /// Each running part seen (its postcard bytes), numbered.
    forms: HashMap<Vec<u8>, u32>,
    scores: HashMap<(u32, u64), f64>,
}

/// A PFSM's running part, numbered: what decides its score on a seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct Form(u32);

impl Twins {
    /// The number of `controller`'s running part, a new one if unseen; `None` for a network.
    pub(crate) fn form(&mut self, controller: &Controller) -> Option<Form> {
        let Body::Pfsm(pfsm) = &controller.body else { return None };
        let bytes = postcard::to_allocvec(&pfsm.running_part()).expect("a PFSM serialises");
        let next = self.forms.len() as u32;
        Some(Form(*self.forms.entry(bytes).or_insert(next)))
    }

    /// The score of a twin of `form` on `run_seed`, if one was simulated.
    pub(crate) fn score(&self, form: Form, run_seed: u64) -> Option<f64> {
        self.scores.get(&(form.0, run_seed)).copied()
    }

    /// Records the score of `form` on `run_seed`.
    pub(crate) fn record(&mut self, form: Form, run_seed: u64, score: f64) {
        self.scores.insert((form.0, run_seed), score);
    }
}

#[cfg(test)]
mod tests {
    use fsm_format::{Architecture, Method};
    use hal::rng::generator;

    use super::*;
    use crate::evaluate::engine::{Engine, Task, Threads};
    use crate::evaluate::scenario::Scenario;
    use crate::optimise::space::Space;

    /// Random candidates of `method`'s space that have unreachable states, each with its running
    /// part (which differs from it, in those states).
    fn candidates_with_unreachable_states(method: Method, seed: u64, wanted: usize) -> Vec<(Controller, Controller)> {
        let space = Space::of(method).unwrap();
        let mut rng = generator(seed);
        let mut found = Vec::new();
        while found.len() < wanted {
            let c = space.controller(&space.sample_uniform(&mut rng)).unwrap();
            let pfsm = c.pfsm().unwrap();
            let part = pfsm.running_part();
            if part != *pfsm {
                found.push((c.clone(), Controller { method, body: Body::Pfsm(part) }));
            }
        }
        found
    }

    #[test]
    fn unreachable_states_change_no_score() {
        // The claim the twins rest on, on missions where messages, neighbours, the floor and a
        // beacon matter: a candidate and its running part score the same on every seed.
        let cases = [
            ("stop", Method::Gianduja),
            ("decision", Method::Gianduja3E),
            ("aggregation", Method::Chocolate),
            ("beacon-stop", Method::Gianduja2E),
        ];
        for (mission, method) in cases {
            let engine = Threads::new(Scenario::load(mission, "design").unwrap(), 2);
            let pairs = candidates_with_unreachable_states(method, 11, 4);
            let mut tasks = Vec::new();
            for (candidate, part) in &pairs {
                for run_seed in [1, 2] {
                    tasks.push(Task { controller: candidate, run_seed });
                    tasks.push(Task { controller: part, run_seed });
                }
            }
            let scores = engine.scores(&tasks).unwrap();
            for (k, pair) in scores.chunks(2).enumerate() {
                assert_eq!(pair[0], pair[1], "{mission}, {method:?}, candidate {} and its running part", k / 2);
            }
            // Not a vacuous test: the scores vary from candidate to candidate.
            assert!(scores.iter().any(|&s| s != scores[0]), "{mission}: every score is {}", scores[0]);
        }
    }

    #[test]
    fn twins_share_a_form_and_others_do_not() {
        let mut twins = Twins::default();
        let pairs = candidates_with_unreachable_states(Method::Gianduja2, 3, 3);
        let forms: Vec<(Form, Form)> =
            pairs.iter().map(|(c, part)| (twins.form(c).unwrap(), twins.form(part).unwrap())).collect();
        for (k, &(a, b)) in forms.iter().enumerate() {
            assert_eq!(a, b, "candidate {k} and its running part");
            assert!(
                forms.iter().skip(k + 1).all(|&(other, _)| other != a),
                "candidate {k} shares a form with a later one"
            );
        }
        twins.record(forms[0].0, 7, 12.5);
        assert_eq!(twins.score(forms[0].1, 7), Some(12.5));
        assert_eq!(twins.score(forms[0].0, 8), None);
        assert_eq!(twins.score(forms[1].0, 7), None);
        let network =
            Controller { method: Method::EvoCom, body: Body::Network(fsm_format::Network::zeros(Method::EvoCom)) };
        assert_eq!(network.architecture(), Architecture::Network);
        assert_eq!(twins.form(&network), None);
    }
}

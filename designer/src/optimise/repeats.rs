//! Runs a design need not simulate: a candidate that repeats an earlier one.
//!
//! Iterated F-race samples new candidates around its elites, and as irace (which drops
//! duplicates only among the elites) it sometimes samples the very PFSM of an earlier
//! candidate: one simulation in 11 of a paper-budget Gianduja design on STOP
//! (docs/performance.md). Simulations are deterministic, so on a run seed the earlier one has
//! run on, the repeat takes its score. Each such run still counts in the budget, as irace counts
//! it, so the race and the designed controller do not change; only the simulation is spared.
//! Networks are not compared: two weight vectors are almost never equal.

use std::collections::HashMap;

use fsm_format::{Body, Controller};

/// The scores of the PFSMs simulated so far, by machine and run seed.
#[derive(Debug, Default)]
pub(crate) struct Repeats {
    /// Each machine seen (its postcard bytes), numbered.
    machines: HashMap<Vec<u8>, u32>,
    scores: HashMap<(u32, u64), f64>,
}

/// The number of a machine among those seen: equal for equal PFSMs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct Machine(u32);

impl Repeats {
    /// The number of `controller`'s machine, a new one if unseen; `None` for a network.
    pub(crate) fn machine(&mut self, controller: &Controller) -> Option<Machine> {
        let Body::Pfsm(pfsm) = &controller.body else { return None };
        let bytes = postcard::to_allocvec(pfsm).expect("a PFSM serialises");
        let next = self.machines.len() as u32;
        Some(Machine(*self.machines.entry(bytes).or_insert(next)))
    }

    /// The score of `machine` on `run_seed`, if it has run there.
    pub(crate) fn score(&self, machine: Machine, run_seed: u64) -> Option<f64> {
        self.scores.get(&(machine.0, run_seed)).copied()
    }

    /// Records the score of `machine` on `run_seed`.
    pub(crate) fn record(&mut self, machine: Machine, run_seed: u64, score: f64) {
        self.scores.insert((machine.0, run_seed), score);
    }
}

#[cfg(test)]
mod tests {
    use fsm_format::{Method, Network};
    use hal::rng::generator;

    use super::*;
    use crate::optimise::space::Space;

    #[test]
    fn equal_machines_share_a_number_and_their_scores() {
        let space = Space::of(Method::Gianduja2).unwrap();
        let mut rng = generator(3);
        let candidates: Vec<Controller> =
            (0..5).map(|_| space.controller(&space.sample_uniform(&mut rng)).unwrap()).collect();
        let mut repeats = Repeats::default();
        let numbers: Vec<Machine> = candidates.iter().map(|c| repeats.machine(c).unwrap()).collect();
        for (k, c) in candidates.iter().enumerate() {
            assert_eq!(repeats.machine(&c.clone()), Some(numbers[k]), "candidate {k} again");
            assert!(numbers.iter().skip(k + 1).all(|&other| other != numbers[k]), "candidate {k} and a later one");
        }
        repeats.record(numbers[0], 7, 12.5);
        assert_eq!(repeats.score(numbers[0], 7), Some(12.5));
        assert_eq!(repeats.score(numbers[0], 8), None);
        assert_eq!(repeats.score(numbers[1], 7), None);
        let network = Controller { method: Method::EvoCom, body: Body::Network(Network::zeros(Method::EvoCom)) };
        assert_eq!(repeats.machine(&network), None);
    }
}

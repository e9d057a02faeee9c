//! Executing a probabilistic finite-state machine.
//!
//! Per step: on entering a state its behaviour is reset; the current behaviour runs and sets the
//! wheels and message for this step; then, except on the step a state is entered, the state's
//! transitions are shuffled and walked in that order, and the first that fires selects the
//! state of the next step. Conditions after the winner are not evaluated (they draw nothing).

use fsm_format::{MessageCounting, Method, Pfsm};
use hal::rng::Draw;

use crate::behaviours::{self, BehaviourState, Wheels};
use crate::conditions;
use crate::reference::Perception;

/// The running state of one robot's PFSM.
#[derive(Debug, Clone)]
pub struct PfsmExecutor {
    pfsm: Pfsm,
    counting: MessageCounting,
    current: usize,
    entering: bool,
    behaviour: BehaviourState,
    /// Evaluation order of the current state's transitions; the permutation carries over from
    /// step to step, as the reference's in-place shuffle does.
    order: Vec<u8>,
}

impl PfsmExecutor {
    /// A machine in state 0, about to enter it.
    pub fn new(method: Method, pfsm: Pfsm) -> PfsmExecutor {
        PfsmExecutor {
            pfsm,
            counting: method.message_counting(),
            current: 0,
            entering: true,
            behaviour: BehaviourState::default(),
            order: Vec::with_capacity(fsm_format::method::MAX_TRANSITIONS),
        }
    }

    /// The state whose behaviour runs in the next step.
    pub fn current_state(&self) -> usize {
        self.current
    }

    /// Whether the machine can no longer change what it does: its state is a Stop with no way
    /// out, and that Stop has run (so the last command stopped the wheels). Every later step
    /// gives the same command, draws nothing and reads nothing.
    pub fn is_frozen(&self) -> bool {
        let state = &self.pfsm.states[self.current];
        !self.entering && state.transitions.is_empty() && matches!(state.behaviour, fsm_format::Behaviour::Stop { .. })
    }

    /// Whether the next step's behaviour reads no proximity and no light: an Exploration turning
    /// on the spot (its transitions still read the floor and the packets, whose histories the
    /// reference model keeps). A state entered afresh starts its random walk, which reads them.
    pub fn behaviour_reads_nothing(&self) -> bool {
        let turning = !self.entering && self.behaviour.is_turning();
        debug_assert!(
            !turning || matches!(self.pfsm.states[self.current].behaviour, fsm_format::Behaviour::Exploration { .. }),
            "only Exploration turns on the spot"
        );
        turning
    }

    /// The machine.
    pub fn pfsm(&self) -> &Pfsm {
        &self.pfsm
    }

    /// One control step: the wheels and the message id to broadcast.
    pub fn step<R: Draw + ?Sized>(&mut self, p: &Perception, rng: &mut R) -> (Wheels, u8) {
        let state = &self.pfsm.states[self.current];
        if self.entering {
            self.behaviour.reset();
        }
        let wheels = behaviours::step(&state.behaviour, &mut self.behaviour, p, rng);
        let broadcast = state.behaviour.broadcast();
        if self.entering {
            self.entering = false;
            self.order.clear();
            self.order.extend(0..state.transitions.len() as u8);
        } else {
            rng.shuffle(&mut self.order);
            for &t in &self.order {
                let t = &state.transitions[usize::from(t)];
                if conditions::fires(&t.condition, t.gate, self.counting, p, rng) {
                    self.current = usize::from(t.target);
                    self.entering = true;
                    break;
                }
            }
        }
        (wheels, broadcast)
    }
}

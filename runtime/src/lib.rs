//! Executes gianduja controllers: the one executor the designer, the simulator and the robot
//! share.
//!
//! An [`Executor`] holds one robot's running controller: the reference model's state (floor
//! filter, message buffer) and the PFSM's or network's. [`Executor::step`] is pure: readings and
//! a seeded generator in, a command out; no clock, no I/O. [`tick`] does sense → step → act on a
//! [`hal::Robot`], and [`run::run`] repeats it every 100 ms on a real robot.
//!
//! Message ids cross into payload bytes here and only here: the executor turns the bytes of
//! received packets into the paper's message ids h and the id it broadcasts back into a byte
//! ([`fsm_format::Method::message_byte`]).
//!
//! # Layout
//! - [`mod@reference`]: the RM2.x preprocessing ([`reference::Perception`]).
//! - [`behaviours`], [`conditions`]: the modules.
//! - [`pfsm`], [`network`]: the two architectures.
//! - [`mod@run`]: [`tick`], the timed loop and its stop guarantees.
//! - [`vector`]: a small 2-D vector.

pub mod behaviours;
pub mod conditions;
pub mod network;
pub mod pfsm;
pub mod reference;
pub mod run;
pub mod vector;

use fsm_format::{Behaviour, BehaviourKind, Body, Condition, Controller, Invalid, Method};
use hal::rng::Draw;
use hal::{Command, Readings, Sensing};

pub use run::{RunError, RunOptions, RunReport, run, tick};

use crate::behaviours::Wheels;
use crate::network::NetworkExecutor;
use crate::pfsm::PfsmExecutor;
use crate::reference::{Perceiver, Perception};

/// The sensors `controller` reads at some point: networks read everything; a PFSM reads
/// proximity unless all its behaviours are Stop, light only through (anti-)phototaxis, the floor
/// only through the floor conditions, and packets through attraction, repulsion, the message
/// behaviours, the count conditions and the E gates.
pub fn sensing(controller: &Controller) -> Sensing {
    let Some(pfsm) = controller.pfsm() else { return Sensing::ALL };
    state_needs(pfsm).into_iter().fold(Sensing::NONE, Sensing::union)
}

/// What each state of `pfsm` reads in a step it runs: its behaviour's sensors and the
/// histories the reference model keeps ([`history_sensing`]).
fn state_needs(pfsm: &fsm_format::Pfsm) -> Vec<Sensing> {
    let history = history_sensing(pfsm);
    pfsm.states.iter().map(|s| behaviour_sensing(&s.behaviour).union(history)).collect()
}

/// What a behaviour reads in the step it runs. Proximity and light are read afresh each step;
/// the packets feed the reference model's 11-step buffer (see [`history_sensing`]).
fn behaviour_sensing(behaviour: &Behaviour) -> Sensing {
    Sensing {
        proximity: !matches!(behaviour, Behaviour::Stop { .. }),
        light: matches!(behaviour, Behaviour::Phototaxis { .. } | Behaviour::AntiPhototaxis { .. }),
        ground: false,
        packets: false,
    }
}

/// Which packets a module reads: none, every neighbour's (a count or the attraction of them
/// all), or one message's (its count, its vector). Every module says it in an exhaustive match,
/// so that a new one cannot be left out of [`Executor::heard_bytes`]'s filter by mistake.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Packets {
    None,
    Neighbours,
    Message(u8),
}

/// The packets `behaviour` steers by.
fn behaviour_packets(behaviour: &Behaviour) -> Packets {
    match *behaviour {
        Behaviour::Exploration { .. }
        | Behaviour::Stop { .. }
        | Behaviour::Phototaxis { .. }
        | Behaviour::AntiPhototaxis { .. } => Packets::None,
        Behaviour::Attraction { .. } | Behaviour::Repulsion { .. } => Packets::Neighbours,
        Behaviour::AttractionToMessage { message, .. } | Behaviour::RepulsionFromMessage { message, .. } => {
            Packets::Message(message)
        }
    }
}

/// The packets `condition` counts (its E gate aside).
fn condition_packets(condition: &Condition) -> Packets {
    match *condition {
        Condition::BlackFloor { .. }
        | Condition::GrayFloor { .. }
        | Condition::WhiteFloor { .. }
        | Condition::FixedProbability { .. } => Packets::None,
        Condition::NeighborCount { .. } | Condition::InvertedNeighborCount { .. } => Packets::Neighbours,
        Condition::MessageCount { message, .. } | Condition::InvertedMessageCount { message, .. } => {
            Packets::Message(message)
        }
    }
}

/// The packets the modules of `pfsm` read: its behaviours', its conditions' and its gates'.
fn pfsm_packets(pfsm: &fsm_format::Pfsm) -> impl Iterator<Item = Packets> + '_ {
    let behaviours = pfsm.states.iter().map(|s| behaviour_packets(&s.behaviour));
    let transitions = pfsm.states.iter().flat_map(|s| &s.transitions);
    let conditions = transitions.clone().map(|t| condition_packets(&t.condition));
    let gates = transitions.filter(|t| t.gate.message > 0).map(|t| Packets::Message(t.gate.message));
    behaviours.chain(conditions).chain(gates)
}

/// The sensors whose readings the reference model keeps across steps (the floor filter's 5
/// readings, the 11-step packet buffer): a machine that reads them anywhere reads them every
/// step, so that the state that needs them sees the same history as on the robot.
fn history_sensing(pfsm: &fsm_format::Pfsm) -> Sensing {
    let transitions = || pfsm.states.iter().flat_map(|s| &s.transitions);
    Sensing {
        proximity: false,
        light: false,
        ground: transitions().any(|t| {
            matches!(
                t.condition,
                Condition::BlackFloor { .. } | Condition::GrayFloor { .. } | Condition::WhiteFloor { .. }
            )
        }),
        packets: pfsm_packets(pfsm).any(|p| p != Packets::None),
    }
}

#[derive(Debug, Clone)]
enum Architecture {
    Pfsm(PfsmExecutor),
    Network(NetworkExecutor),
}

/// One robot's running controller.
#[derive(Debug, Clone)]
pub struct Executor {
    method: Method,
    perceiver: Perceiver,
    architecture: Architecture,
    perception: Perception,
    /// What each PFSM state's step reads (one entry, everything, for a network).
    needs: Vec<Sensing>,
    /// What the next step reads ([`Executor::needs`]), set after each step.
    next: Sensing,
}

impl Executor {
    /// Prepares `controller` to run on the robot with id `robot_id`, after checking it against
    /// its method.
    pub fn new(controller: &Controller, robot_id: u8) -> Result<Executor, Invalid> {
        controller.validate()?;
        let method = controller.method;
        let perceiver = Perceiver::new(method, robot_id);
        let (architecture, needs, perceiver) = match &controller.body {
            Body::Pfsm(p) => {
                let needs = state_needs(p);
                let perceiver = if p.states.iter().any(|s| behaviour_packets(&s.behaviour) != Packets::None) {
                    perceiver
                } else {
                    perceiver.counts_only()
                };
                (Architecture::Pfsm(PfsmExecutor::new(method, p.clone())), needs, perceiver)
            }
            Body::Network(n) => {
                (Architecture::Network(NetworkExecutor::new(method, n.clone())), vec![Sensing::ALL], perceiver)
            }
        };
        let mut executor =
            Executor { method, perceiver, architecture, perception: Perception::default(), needs, next: Sensing::ALL };
        executor.next = executor.next_needs();
        Ok(executor)
    }

    /// The method of the running controller.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The sensors the next [`step`](Self::step) reads: the current state's behaviour's (none
    /// while Exploration turns on the spot), plus the floor and packets every step if the
    /// machine reads them anywhere (their history is kept); everything for a network. A
    /// simulator may leave the others out for that step.
    pub fn needs(&self) -> Sensing {
        self.next
    }

    /// [`needs`](Self::needs), worked out from the machine's state.
    fn next_needs(&self) -> Sensing {
        match &self.architecture {
            Architecture::Pfsm(p) => {
                let state = self.needs[p.current_state()];
                if p.behaviour_reads_nothing() { Sensing { proximity: false, light: false, ..state } } else { state }
            }
            Architecture::Network(_) => Sensing::ALL,
        }
    }

    /// The payload bytes whose packets can change what this controller does, or `None` when
    /// every packet can: a network, or a PFSM that counts neighbours or steers by the attraction
    /// of them all. A PFSM that reads only some messages (the counts of its conditions and
    /// gates, the vectors its behaviours steer by) ignores every packet of another byte, so a
    /// simulator may leave those out: the reference model's count and vector of a message are
    /// those of its packets alone, bit for bit (a vector is reset to zero when its message's
    /// last packet leaves the buffer, so no rounding of other packets stays in it; docs/
    /// semantics.md, R7). That holds for readings with at most one packet per sender, as a
    /// simulator's are: the model keeps a sender's last packet of a step, so a left-out packet
    /// could otherwise have replaced a read one. The perception's n and V then count only the
    /// senders heard, which such a PFSM never reads.
    pub fn heard_bytes(&self) -> Option<[bool; 256]> {
        let Architecture::Pfsm(p) = &self.architecture else { return None };
        let mut ids = Vec::new();
        for packets in pfsm_packets(p.pfsm()) {
            match packets {
                Packets::Neighbours => return None,
                Packets::Message(h) => ids.push(h),
                Packets::None => {}
            }
        }
        let mut read = [false; 256];
        for byte in 0..=u8::MAX {
            read[usize::from(byte)] = self.method.message_id(byte).is_some_and(|h| ids.contains(&h));
        }
        Some(read)
    }

    /// Whether every later [`step`](Self::step) would give the last command again, without
    /// reading anything or drawing: a PFSM in a Stop state with no transitions, after that Stop
    /// has run. A simulator may then leave the robot out of its steps.
    pub fn is_frozen(&self) -> bool {
        match &self.architecture {
            Architecture::Pfsm(p) => p.is_frozen(),
            Architecture::Network(_) => false,
        }
    }

    /// One control step. Every random draw comes from `rng`.
    pub fn step<R: Draw + ?Sized>(&mut self, readings: &Readings, rng: &mut R) -> Command {
        self.perceiver.perceive_into(readings, self.next, &mut self.perception);
        let (wheels, h) = match &mut self.architecture {
            Architecture::Pfsm(p) => p.step(&self.perception, rng),
            Architecture::Network(n) => n.step(readings, &self.perception),
        };
        self.next = self.next_needs();
        self.command(wheels, h)
    }

    fn command(&self, wheels: Wheels, h: u8) -> Command {
        let to_m_s = |cm_s: f64| (cm_s * 0.01) as f32;
        Command {
            left_m_s: to_m_s(wheels.left_cm_s),
            right_m_s: to_m_s(wheels.right_cm_s),
            broadcast: self.method.message_byte(h).unwrap_or(0),
        }
        .clamped()
    }

    /// The PFSM state whose behaviour runs next (`None` for networks).
    pub fn current_state(&self) -> Option<usize> {
        match &self.architecture {
            Architecture::Pfsm(p) => Some(p.current_state()),
            Architecture::Network(_) => None,
        }
    }

    /// The behaviour of [`current_state`](Self::current_state) (`None` for networks).
    pub fn current_behaviour(&self) -> Option<BehaviourKind> {
        match &self.architecture {
            Architecture::Pfsm(p) => Some(p.pfsm().states[p.current_state()].behaviour.kind()),
            Architecture::Network(_) => None,
        }
    }

    /// What the reference model perceived in the last step, for tracing and tests: what the
    /// step did not read ([`needs`](Self::needs)) keeps its value from an earlier step.
    pub fn last_perception(&self) -> &Perception {
        &self.perception
    }
}

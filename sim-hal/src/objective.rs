//! The mission's score, accounted at the end of every step (ARGoS's PostStep).

use nalgebra::Vector2;

use crate::mission::{Accounting, Mission, Motion, Objective, Target, Trigger};

/// What the objective needs to know about one step.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// Positions of the robots, then of the beacon if any.
    pub positions: &'a [Vector2<f64>],
    /// Number of robots (the beacon, if any, is at index `robots`).
    pub robots: usize,
    /// The run's case.
    pub case: usize,
    /// The beacon's current message as the mission sees it.
    pub beacon_message: Option<u8>,
    /// Whether the beacon's broadcast condition (s > TBar) holds at this step.
    pub beacon_broadcasting: bool,
}

/// The running account of a mission's objective.
#[derive(Debug, Clone)]
pub struct Account {
    objective: Objective,
    cost: f64,
    /// Stop objectives: previous positions, and whether phase 1 has begun.
    previous: Vec<Vector2<f64>>,
    second_phase: bool,
}

impl Account {
    /// A fresh account for `mission`, given the start positions (robots, then beacon).
    pub fn new(mission: &Mission, start: &[Vector2<f64>]) -> Account {
        let previous = match mission.objective {
            Objective::Stop { accounting: Accounting::Reference, .. } => vec![Vector2::zeros(); start.len()],
            _ => start.to_vec(),
        };
        Account { objective: mission.objective.clone(), cost: 0.0, previous, second_phase: false }
    }

    /// Makes `p` the start position of body `i` (before the first step).
    pub fn set_start(&mut self, i: usize, p: Vector2<f64>) {
        let from_origin = matches!(self.objective, Objective::Stop { accounting: Accounting::Reference, .. });
        if !from_origin && i < self.previous.len() {
            self.previous[i] = p;
        }
    }

    /// The score so far: the objective's constant minus the cost accumulated so far.
    pub fn score(&self) -> f64 {
        match self.objective {
            Objective::InRegion { constant, .. } | Objective::Stop { constant, .. } => constant - self.cost,
        }
    }

    /// Accounts one step.
    pub fn step(&mut self, mission: &Mission, s: StepContext<'_>) {
        let Account { objective, cost, previous, second_phase } = self;
        match *objective {
            Objective::InRegion { ref target, count_beacon, .. } => {
                let region = match target {
                    Target::Fixed(r) => Some(*r),
                    Target::ByCase(v) => Some(v[s.case]),
                    Target::ByMessage(v) => {
                        s.beacon_message.and_then(|m| v.iter().find(|(b, _)| *b == m).map(|&(_, r)| r))
                    }
                };
                let counted = s.robots + usize::from(count_beacon);
                for p in &s.positions[..counted] {
                    let inside = region.is_some_and(|r| mission.regions[r].contains(&mission.regions, *p));
                    if !inside {
                        *cost += 1.0;
                    }
                }
            }
            Objective::Stop { trigger, time_penalty, motion, threshold_m, accounting, count_beacon, .. } => {
                let counted = s.robots + usize::from(count_beacon);
                let in_trigger_region = |p: &Vector2<f64>| matches!(trigger, Trigger::Region(r) if mission.regions[r].contains(&mission.regions, *p));
                let triggered = match trigger {
                    Trigger::Region(_) => s.positions[..s.robots].iter().any(in_trigger_region),
                    Trigger::Beacon => s.beacon_broadcasting,
                };
                for (k, p) in s.positions[..counted].iter().enumerate() {
                    let d = p - previous[k];
                    let (moving, still) = match motion {
                        Motion::Euclidean => {
                            let m = d.norm() > threshold_m;
                            (m, !m)
                        }
                        Motion::PerAxis => (
                            d.x.abs() > threshold_m && d.y.abs() > threshold_m,
                            d.x.abs() < threshold_m && d.y.abs() < threshold_m,
                        ),
                    };
                    if *second_phase {
                        if moving {
                            *cost += 1.0;
                        }
                    } else {
                        let exempt = accounting == Accounting::Reference
                            && match trigger {
                                Trigger::Beacon => triggered,
                                Trigger::Region(_) => k < s.robots && in_trigger_region(p),
                            };
                        if time_penalty {
                            *cost += 1.0;
                        }
                        if still && !exempt {
                            *cost += 1.0;
                        }
                    }
                    previous[k] = *p;
                }
                if triggered {
                    *second_phase = true;
                }
            }
        }
    }

    /// Whether a stop objective's second phase has begun.
    pub fn second_phase(&self) -> bool {
        self.second_phase
    }
}

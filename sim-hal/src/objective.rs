//! The mission's score, accounted at the end of every step (ARGoS's PostStep).

use nalgebra::Vector2;

use crate::mission::{Accounting, Mission, Motion, Objective, Target, Trigger};

/// The beacon's schedule as the mission sees it: when it starts broadcasting and which message
/// it sends (which may switch once).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BeaconSchedule {
    /// TBar: the beacon broadcasts once its control step s (from 0) exceeds it.
    pub start_step: u32,
    /// The message the mission considers current.
    pub message: u8,
    switched: bool,
}

impl BeaconSchedule {
    /// A schedule starting after `start_step` with `message`.
    pub fn new(start_step: u32, message: u8) -> BeaconSchedule {
        BeaconSchedule { start_step, message, switched: false }
    }

    /// Whether the broadcast condition holds at step `tick` (1-based): s = tick − 1 > TBar.
    pub fn broadcasting(&self, tick: u32) -> bool {
        tick.saturating_sub(1) > self.start_step
    }

    /// The mission's end-of-step bookkeeping: after the step where t = tick − 1 exceeds the
    /// mission's switch step, the message flips (once) to the mission's other message.
    pub fn end_of_step(&mut self, mission: &Mission, tick: u32) {
        let Some(switch) = mission.beacon.as_ref().and_then(|b| b.switch_step) else { return };
        if tick - 1 > switch && !self.switched {
            self.switched = true;
            self.message = mission.messages.iter().copied().find(|&m| m != self.message).unwrap_or(self.message);
        }
    }
}

/// Scores a run from recorded robot positions, one slice per step (robots in id order), with the
/// same accounting as the simulator: for tracked runs of real robots. The beacon, if the mission
/// has one, stands at its position; `case` and `start_step` say what it broadcast and when.
/// Every step must hold the mission's number of robots, at finite positions, and `case` must be
/// one of its cases.
pub fn score_positions<'a>(
    mission: &Mission,
    case: usize,
    start_step: u32,
    steps: impl IntoIterator<Item = &'a [Vector2<f64>]>,
) -> Result<f64, crate::SimError> {
    let unfit = |problem: String| crate::SimError::Tracked { mission: mission.name.clone(), problem };
    if case >= mission.cases.len() {
        return Err(unfit(format!("case {case}, but the mission has {}", mission.cases.len())));
    }
    let steps: Vec<&[Vector2<f64>]> = steps.into_iter().collect();
    for (k, positions) in steps.iter().enumerate() {
        if positions.len() != mission.robots {
            return Err(unfit(format!("step {} lists {} robots, not {}", k + 1, positions.len(), mission.robots)));
        }
        if let Some(i) = positions.iter().position(|p| !(p.x.is_finite() && p.y.is_finite())) {
            return Err(unfit(format!("step {}: robot {i} is at no finite position", k + 1)));
        }
    }
    let mut steps = steps.into_iter().peekable();
    let beacon = mission.beacon.as_ref().map(|b| b.position);
    let with_beacon = |p: &[Vector2<f64>]| -> Vec<Vector2<f64>> { p.iter().copied().chain(beacon).collect() };
    let first = steps.peek().map(|p| with_beacon(p)).unwrap_or_default();
    let mut account = Account::new(mission, &first);
    let mut schedule = mission.cases[case].beacon_message.map(|m| BeaconSchedule::new(start_step, m));
    for (k, positions) in steps.enumerate() {
        let tick = k as u32 + 1;
        let positions = with_beacon(positions);
        let context = StepContext {
            positions: &positions,
            robots: positions.len() - usize::from(beacon.is_some()),
            case,
            beacon_message: schedule.map(|s| s.message),
            beacon_broadcasting: schedule.is_some_and(|s| s.broadcasting(tick)),
        };
        account.step(mission, context);
        if let Some(s) = &mut schedule {
            s.end_of_step(mission, tick);
        }
    }
    Ok(account.score())
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracked_positions_that_do_not_fit_the_mission_are_refused() {
        let mission = Mission::builtin("stop").unwrap().unwrap();
        let swarm: Vec<Vector2<f64>> = (0..mission.robots).map(|i| Vector2::new(0.05 * i as f64, 0.0)).collect();
        let steps = [swarm.as_slice(); 3];
        assert!(score_positions(&mission, 0, 0, steps).is_ok());
        let fewer = [&swarm[1..]];
        let e = score_positions(&mission, 0, 0, fewer).unwrap_err().to_string();
        assert!(e.contains("step 1 lists 19 robots, not 20"), "{e}");
        let mut lost = swarm.clone();
        lost[3].x = f64::NAN;
        let e = score_positions(&mission, 0, 0, [swarm.as_slice(), lost.as_slice()]).unwrap_err().to_string();
        assert!(e.contains("step 2: robot 3 is at no finite position"), "{e}");
        let e = score_positions(&mission, 5, 0, steps).unwrap_err().to_string();
        assert!(e.contains("case 5, but the mission has 1"), "{e}");
    }
}

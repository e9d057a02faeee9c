//! Scoring tracked runs of real robots with the simulator's objective code.
//!
//! A tracking file is CSV with a header line and one line per robot per step:
//!
//! ```text
//! step,robot,x_m,y_m[,heading_rad]
//! 1,0,0.4312,-0.8821,1.57
//! 1,1,...
//! ```
//! Steps are the control steps (10 per second) from 1, robots their ids from 0, positions in
//! the mission's frame (metres, the arena centred at the origin). Every step must list every
//! robot. Lines starting with `#` are comments. Extra columns are an error.

use anyhow::{Result, bail};
use nalgebra::Vector2;
use sim_hal::Mission;
use sim_hal::mission::StartStep;

/// Most steps a tracking file may hold (a day of control steps).
pub const MAX_STEPS: usize = 864_000;

/// The largest coordinate a tracked position may have: ten times the largest arena.
const MAX_POSITION_M: f64 = 1000.0;

/// Largest heading magnitude a tracked robot may have, rad (a tracker may unwrap its headings).
const MAX_HEADING_RAD: f64 = 1e6;

/// Per-step positions read from a tracking file, robots in id order.
pub fn read(text: &str, origin: &str) -> Result<Vec<Vec<Vector2<f64>>>> {
    // Spreadsheets on some systems begin a CSV with a byte-order mark.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else { bail!("{origin}: empty tracking file") };
    let columns = crate::text::csv_fields(header).map_err(|e| anyhow::anyhow!("{origin}: the header: {e}"))?;
    if columns[..columns.len().min(4)] != ["step", "robot", "x_m", "y_m"]
        || columns.len() > 5
        || (columns.len() == 5 && columns[4] != "heading_rad")
    {
        bail!("{origin}: header must be `step,robot,x_m,y_m` or `step,robot,x_m,y_m,heading_rad`, found `{header}`");
    }
    // Each step's robots as listed, and which ids it has (a bit each): memory grows with the
    // lines and the steps (at most `MAX_STEPS`), whatever ids they give (a table indexed by id
    // grew by the largest id on every step: 5 GB for a 13 MB file).
    let mut steps: Vec<Vec<(u8, Vector2<f64>)>> = Vec::new();
    let mut listed: Vec<[u64; 4]> = Vec::new();
    for (n, line) in lines {
        let at = || format!("{origin}, line {}", n + 1);
        let owned = crate::text::csv_fields(line).map_err(|e| anyhow::anyhow!("{}: {e}", at()))?;
        let fields: Vec<&str> = owned.iter().map(|f| f.as_ref()).collect();
        if fields.len() != columns.len() {
            bail!("{}: {} fields, expected {}", at(), fields.len(), columns.len());
        }
        let int = |s: &str, what: &str| {
            crate::text::whole_number_field(s, what).map_err(|e| anyhow::anyhow!("{}: {e}", at()))
        };
        let real = |s: &str, what: &str| match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(anyhow::anyhow!("{}: {what} `{s}` is not a number", at())),
        };
        let (step, robot) = (int(fields[0], "step")?, int(fields[1], "robot")?);
        if step == 0 {
            bail!("{}: steps count from 1", at());
        }
        // Bounded before the table grows to them.
        if step > MAX_STEPS {
            bail!("{}: step {step} is beyond the {MAX_STEPS} steps a tracked run may have", at());
        }
        if robot > usize::from(u8::MAX) {
            bail!("{}: robot {robot} is not a robot id (0 to 255)", at());
        }
        let p = Vector2::new(real(fields[2], "x_m")?, real(fields[3], "y_m")?);
        if p.x.abs().max(p.y.abs()) > MAX_POSITION_M {
            let (x, y) = (hal::limits::Shown(p.x), hal::limits::Shown(p.y));
            bail!("{}: position ({x}, {y}) m is beyond any arena (at most {MAX_POSITION_M} m)", at());
        }
        // Not scored, but checked.
        if let Some(h) = fields.get(4)
            && real(h, "heading_rad")?.abs() > MAX_HEADING_RAD
        {
            bail!("{}: heading_rad {h} is beyond any heading (at most {MAX_HEADING_RAD:e} rad)", at());
        }
        if steps.len() < step {
            steps.resize(step, Vec::new());
            listed.resize(step, [0; 4]);
        }
        let bits = &mut listed[step - 1][robot / 64];
        if *bits & (1 << (robot % 64)) != 0 {
            bail!("{}: robot {robot} appears twice in step {step}", at());
        }
        *bits |= 1 << (robot % 64);
        steps[step - 1].push((robot as u8, p));
    }
    if steps.is_empty() {
        bail!("{origin}: the tracking file has a header but no positions");
    }
    steps.iter_mut().for_each(|row| row.sort_by_key(|&(robot, _)| robot));
    // Robots are numbered from 0; the highest id of step 1 says how many there are.
    let robots = steps[0].last().map_or(0, |&(robot, _)| usize::from(robot) + 1);
    steps
        .into_iter()
        .enumerate()
        .map(|(s, row)| {
            if row.is_empty() {
                bail!("{origin}: step {} lists no robot (steps run from 1 without gaps)", s + 1);
            }
            // Sorted and without repeats: places 0 to `gap` − 1 hold robots 0 to `gap` − 1.
            let gap = row.iter().enumerate().position(|(k, &(robot, _))| usize::from(robot) != k).unwrap_or(row.len());
            let (what, k) = if gap < robots {
                ("does not list", gap)
            } else if row.len() > robots {
                ("lists", usize::from(row[robots].0))
            } else {
                return Ok(row.into_iter().map(|(_, p)| p).collect());
            };
            let (step, last) = (s + 1, robots - 1);
            bail!(
                "{origin}: step {step} {what} robot {k}: ids start at 0 and the highest in step 1 is {last}, so every \
                 step lists each robot from 0 to {last}"
            )
        })
        .collect()
}

/// Where a tracked run's case and beacon start are given, as the errors name them.
#[derive(Debug, Clone, Copy)]
pub struct Given {
    /// Where the case is given.
    pub case: &'static str,
    /// Where the beacon's start step is given.
    pub beacon_start: &'static str,
}

impl Given {
    /// `score-tracking`'s options.
    pub const OPTIONS: Given = Given { case: "--case", beacon_start: "--beacon-start" };
    /// The columns of an `--import-real` manifest (found by the twenty-seventh probe: its errors
    /// named the options of another command).
    pub const MANIFEST: Given = Given { case: "the `case` column", beacon_start: "the `beacon_start_step` column" };
}

/// The score of a tracked run of `mission` in case `case` (its name), the beacon (if any)
/// starting after `beacon_start` steps; `given` says where those two were given.
pub fn score(
    mission: &Mission,
    steps: &[Vec<Vector2<f64>>],
    case: Option<&str>,
    beacon_start: Option<u32>,
    given: Given,
) -> Result<f64> {
    let names: Vec<&str> = mission.cases.iter().map(|c| c.name.as_str()).collect();
    let case = match case {
        Some(name) => mission.case_index(name).ok_or_else(|| {
            anyhow::anyhow!("mission {} has no case `{name}` (cases: {})", mission.name, names.join(", "))
        })?,
        None if names.len() == 1 => 0,
        None => bail!(
            "mission {} varies between runs: say which case this run was ({}: {})",
            mission.name,
            given.case,
            names.join(" or ")
        ),
    };
    let start = match (&mission.beacon, beacon_start) {
        (None, None) => 0,
        (None, Some(_)) => bail!("mission {} has no beacon: a beacon start step does not apply to it", mission.name),
        (Some(b), None) => match b.start_step {
            StartStep::Fixed(s) => s,
            StartStep::Uniform(..) => {
                bail!("mission {}'s beacon starts at a random step: give it with {}", mission.name, given.beacon_start)
            }
        },
        // The run must have been one the mission can produce.
        (Some(b), Some(s)) => match b.start_step {
            StartStep::Fixed(f) if s != f => {
                bail!("mission {}'s beacon starts at step {f}, not {s}", mission.name)
            }
            StartStep::Uniform(lo, hi) if !(lo..hi).contains(&s) => bail!(
                "beacon start step {s} is outside the steps mission {} draws it from, {lo} to {} (steps of 0.1 s)",
                mission.name,
                hi - 1
            ),
            _ => s,
        },
    };
    if let Some(first) = steps.first()
        && first.len() != mission.robots
    {
        let robots = crate::text::counted(first.len(), "robot");
        bail!("the tracking file has {robots}, mission {} has {}", mission.name, mission.robots);
    }
    // A short file would score the missing steps as perfect: refuse it, and a long one too
    // (which steps would count is not for us to guess).
    if steps.len() != mission.steps as usize {
        bail!(
            "the tracking file has {}, mission {} lasts {}: a tracked run must cover the whole mission, \
             one line per robot for each step 1 to {}",
            crate::text::counted(steps.len(), "step"),
            mission.name,
            mission.steps,
            mission.steps
        );
    }
    // A tracker's error is centimetres; a robot well beyond the walls is a wrong file or frame.
    let faces = sim_hal::mission::wall_normals();
    let limit = mission.apothem_m + OUTSIDE_TOLERANCE_M;
    for (k, robots) in steps.iter().enumerate() {
        for (i, p) in robots.iter().enumerate() {
            if faces.iter().any(|n| n.dot(p) > limit) {
                bail!(
                    "step {}, robot {i} is at ({}, {}), beyond the arena's walls ({} m from the centre) by more than \
                     {OUTSIDE_TOLERANCE_M} m: is the file in the arena's frame, in metres?",
                    k + 1,
                    p.x,
                    p.y,
                    mission.apothem_m
                );
            }
        }
    }
    Ok(sim_hal::objective::score_positions(mission, case, start, steps.iter().map(Vec::as_slice))?)
}

/// How far beyond the walls a tracked position may lie (tracker error), m.
const OUTSIDE_TOLERANCE_M: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_files_say_where() {
        let e = read("step,robot,x,y\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("header must be"), "{e}");
        let e = read("step,robot,x_m,y_m\n1,0,\"0.1,abc\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 2: field 3 opens a quote it does not close"), "{e}");
        // Quoted fields, as spreadsheets write them, are read.
        assert_eq!(read("\"step\",\"robot\",x_m,y_m\n\"1\",0,\"0.5\",0\n", "t.csv").unwrap()[0][0].x, 0.5);
        let e = read("step,robot,x_m,y_m\n1,0,0.1,abc\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 2") && e.contains("y_m `abc`"), "{e}");
        let e = read("step,robot,x_m,y_m\n1,0,0.1,0.2\n1,1,0.1,0.2\n2,0,0.1,0.2\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("step 2 does not list robot 1: ids start at 0 and the highest in step 1 is 1"), "{e}");
        // Found by a hostile-input probe: robots numbered from 1 were told "0 to 2" only.
        let e = read("step,robot,x_m,y_m\n1,1,0.1,0.2\n1,2,0.3,0.2\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("step 1 does not list robot 0: ids start at 0"), "{e}");
        let e = read("step,robot,x_m,y_m\n1,0,0.1,0.2\n2,0,0.1,0.2\n2,1,0.3,0.2\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("step 2 lists robot 1: ids start at 0 and the highest in step 1 is 0"), "{e}");
        let ok = read("# tracker v2\nstep,robot,x_m,y_m,heading_rad\n1,1,0.3,0.4,0\n1,0,0.1,0.2,0\n", "t.csv").unwrap();
        assert_eq!(ok, vec![vec![Vector2::new(0.1, 0.2), Vector2::new(0.3, 0.4)]]);
        // A spreadsheet's byte-order mark before the header is no part of it.
        let marked = read("\u{feff}step,robot,x_m,y_m\n1,0,0.1,0.2\n", "t.csv").unwrap();
        assert_eq!(marked, vec![vec![Vector2::new(0.1, 0.2)]]);
        let e = read("step,robot,x_m,y_m\n1,0,0.1,0.2\n1,1,0.1,0.2\n2,0,0.1,0.2\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("every step lists each robot from 0 to 1"), "{e}");
        // Regression: nothing or absurd ids are refused before any table is built.
        let e = read("step,robot,x_m,y_m\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("no positions"), "{e}");
        let e = read("step,robot,x_m,y_m\n4294967295,0,0.1,0.2\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("beyond the 864000 steps"), "{e}");
        let e = read("step,robot,x_m,y_m\n1,4294967295,0.1,0.2\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("not a robot id"), "{e}");
        // Found by a hostile-input probe: gaps were reported as missing robots, absurd positions
        // and a NaN heading were scored.
        for (text, needle) in [
            ("step,robot,x_m,y_m\n3,0,0.1,0.2\n", "step 1 lists no robot (steps run from 1 without gaps)"),
            ("step,robot,x_m,y_m\n1,0,1e300,0.2\n", "line 2: position (1e300, 0.2) m is beyond any arena"),
            ("step,robot,x_m,y_m,heading_rad\n1,0,0.1,0.2,NaN\n", "line 2: heading_rad `NaN` is not a number"),
            ("step,robot,x_m,y_m\n1,-1,0.1,0.2\n", "line 2: robot `-1` is negative"),
            (
                "step,robot,x_m,y_m\n99999999999999999999,1,0.1,0.2\n",
                "line 2: step `99999999999999999999` is too large",
            ),
            ("step,robot,x_m,y_m\n1,one,0.1,0.2\n", "line 2: robot `one` is not a whole number"),
            ("step,robot,x_m,y_m,heading_rad\n1,0,0.1,0.2,1e300\n", "line 2: heading_rad 1e300 is beyond any heading"),
        ] {
            let e = read(text, "t.csv").unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
        let e = read("step,robot,x_m,y_m\n1,0,0,0\n1,1,0,0\n1,0,0,0\n", "t.csv").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 4: robot 0 appears twice in step 1"), "{e}");
        let e = read("step,robot,x_m,y_m\n1,0,0,0\n1,1,0,0\n2,5,0,0\n2,1,0,0\n2,3,0,0\n2,0,0,0\n", "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("step 2 lists robot 3"), "the smallest extra id: {e}");
    }

    #[test]
    fn a_truncated_run_is_refused_not_scored_as_perfect() {
        let mission = Mission::builtin("stop").unwrap().unwrap();
        let one_step = vec![vec![Vector2::new(0.0, 0.0); 20]];
        let e = score(&mission, &one_step, None, None, Given::OPTIONS).unwrap_err().to_string();
        assert!(e.contains("has 1 step, mission stop lasts 1200"), "{e}");
    }

    #[test]
    fn what_a_run_does_not_say_is_asked_for_where_it_is_given() {
        let beacon_stop = Mission::builtin("beacon-stop").unwrap().unwrap();
        let steps = vec![vec![Vector2::new(0.0, 0.0); beacon_stop.robots]; beacon_stop.steps as usize];
        for (given, case, start) in [
            (Given::OPTIONS, "(--case: black or white)", "give it with --beacon-start"),
            (Given::MANIFEST, "(the `case` column: black or white)", "give it with the `beacon_start_step` column"),
        ] {
            let e = score(&beacon_stop, &steps, None, None, given).unwrap_err().to_string();
            assert!(e.contains(case), "{e}");
            let e = score(&beacon_stop, &steps, Some("white"), None, given).unwrap_err().to_string();
            assert!(e.contains(start), "{e}");
        }
    }
}

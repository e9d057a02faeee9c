//! Mission objectives against scores worked out by hand.

mod common;

use common::*;
use hal::Command;
use sim_hal::mission::REFERENCE_SUFFIX;
use sim_hal::world::Pose;
use sim_hal::{BEACON_ID, Mission, SimulationModel, World};

fn builtin(name: &str) -> Mission {
    Mission::builtin(name).unwrap_or_else(|| panic!("no mission {name}")).unwrap()
}

fn model_for(mission: &Mission) -> SimulationModel {
    mission.effective_model(&SimulationModel::design()).unwrap()
}

/// Runs `mission` with every robot standing still, after `setup`; returns the world at the end.
fn still<'a>(
    mission: &'a Mission,
    model: &'a SimulationModel,
    seed: u64,
    setup: impl FnOnce(&mut World<'a>),
) -> World<'a> {
    let mut world = World::new(mission, model, seed).unwrap();
    setup(&mut world);
    world.run(drive(Command::STOP));
    world
}

#[test]
fn every_builtin_mission_loads_with_its_reference_variant() {
    let names = Mission::builtin_names();
    for base in ["aggregation", "stop", "decision", "beacon-aggregation", "beacon-stop", "beacon-decision"] {
        let m = builtin(base);
        assert_eq!((m.robots, m.steps), (20, 1200), "{base}");
        assert!(names.contains(&base.to_string()));
    }
    for name in ["stop", "beacon-aggregation", "beacon-stop", "beacon-decision"] {
        let full = format!("{name}{REFERENCE_SUFFIX}");
        assert!(names.contains(&full), "{full}");
        assert_eq!(builtin(&full).name, full);
    }
    assert!(Mission::builtin("aggregation@reference").unwrap().is_err());
    assert!(Mission::builtin("foraging").is_none());
    assert_eq!(builtin("beacon-stop").messages, [10, 160]);
    assert!((model_for(&builtin("beacon-stop")).rab.range_m - 0.6).abs() < 1e-12);
    assert!((model_for(&builtin("stop")).rab.range_m - 0.5).abs() < 1e-12);
}

#[test]
fn a_copy_that_differs_only_in_its_text_simulates_as_the_builtin() {
    let stop = builtin("stop");
    let parse = |text: &str| Mission::parse(text, "copy.toml", sim_hal::mission::Variant::Paper).unwrap();
    let commented = parse(&format!("# my copy\n{}", stop.source.replace("robots = 20", "robots = 20 # as the paper")));
    assert_ne!(commented, stop, "the texts differ");
    assert!(commented.simulates_as(&stop) && stop.simulates_as(&commented));
    assert!(!parse(&stop.source.replace("robots = 20", "robots = 19")).simulates_as(&stop));
    assert!(!builtin("beacon-stop").simulates_as(&stop));
}

#[test]
fn standing_still_scores_zero_where_robots_start_off_target() {
    for name in ["aggregation", "stop", "beacon-aggregation"] {
        let mission = builtin(name);
        let model = model_for(&mission);
        for seed in 0..3 {
            let world = still(&mission, &model, seed, |_| {});
            assert_eq!(world.score(), 0.0, "{name} seed {seed}");
        }
    }
    // The reference objective counts the beacon (never on target) and subtracts from 25201.
    let mission = builtin("beacon-aggregation@reference");
    let model = model_for(&mission);
    assert_eq!(still(&mission, &model, 0, |_| {}).score(), 1.0);
}

/// 20 non-overlapping poses inside a disc of radius 0.26 around (cx, cy).
fn cluster(cx: f64, cy: f64) -> Vec<Pose> {
    let mut out = Vec::new();
    for i in -2..=2 {
        for j in -2..=1 {
            out.push(pose(cx + 0.08 * i as f64, cy + 0.08 * j as f64 + 0.04, 0.0));
        }
    }
    assert!(out.iter().all(|p| ((p.position.x - cx).powi(2) + (p.position.y - cy).powi(2)).sqrt() < 0.26));
    out
}

#[test]
fn robots_on_the_white_spot_score_every_step() {
    let mission = builtin("aggregation");
    let model = model_for(&mission);
    let world = still(&mission, &model, 0, |w| {
        for (i, p) in cluster(0.5, 0.5).into_iter().enumerate() {
            w.set_pose(i, p);
        }
    });
    assert_eq!(world.score(), 24000.0);
}

#[test]
fn stop_charges_time_and_stillness_until_the_spot_is_found() {
    let mission = builtin("stop");
    let model = model_for(&mission);
    // Nobody finds the spot: every robot-step costs 1 (time) + 1 (not moving).
    assert_eq!(still(&mission, &model, 4, |_| {}).score(), 0.0);
    // Robot 0 starts on the spot: step 1 is the trigger step (20 time + 20 still), then standing
    // still costs nothing.
    let world = still(&mission, &model, 4, |w| w.set_pose(0, pose(0.6, 0.8, 0.0)));
    assert_eq!(world.score(), 48000.0 - 40.0);
    // The reference accounting starts from the origin (everyone "moved" at step 1 unless near an
    // axis) and spares the robot on the spot at the trigger step.
    let reference = builtin("stop@reference");
    let model = model_for(&reference);
    let world = still(&reference, &model, 4, |w| w.set_pose(0, pose(0.6, 0.8, 0.0)));
    let near_axis =
        world.poses()[..20].iter().filter(|p| p.position.x.abs() < 0.0005 && p.position.y.abs() < 0.0005).count();
    assert_eq!(world.score(), 48000.0 - 20.0 - near_axis as f64);
}

#[test]
fn beacon_stop_charges_stillness_until_the_beacon_speaks() {
    let mission = builtin("beacon-stop");
    let model = model_for(&mission);
    for seed in 0..4 {
        let world = still(&mission, &model, seed, |_| {});
        let start = world.beacon().unwrap().schedule.start_step;
        assert!((400..600).contains(&start));
        // The beacon's broadcast condition first holds at step start + 2: steps 1..=start + 2 are
        // phase 0, every robot still.
        assert_eq!(world.score(), 24000.0 - 20.0 * f64::from(start + 2), "seed {seed}");
    }
}

#[test]
fn beacon_stop_reference_counts_the_beacon_and_tests_each_axis() {
    let mission = builtin("beacon-stop@reference");
    let model = model_for(&mission);
    let world = still(&mission, &model, 1, |_| {});
    let start = world.beacon().unwrap().schedule.start_step;
    // Step 1 compares with the origin: only entities near both axes count as still (the beacon at
    // (0, 0.5) is neither still nor moving). Steps 2..=start + 1: all 21 still. Trigger step spared.
    let step1 = world.poses().iter().filter(|p| p.position.x.abs() < 0.0005 && p.position.y.abs() < 0.0005).count();
    assert_eq!(world.score(), 24000.0 - step1 as f64 - 21.0 * f64::from(start));
}

#[test]
fn decision_counts_robots_in_the_wrong_half() {
    let mission = builtin("decision");
    let model = model_for(&mission);
    let mut cases = std::collections::BTreeSet::new();
    for seed in 0..8 {
        let world = still(&mission, &model, seed, |_| {});
        let case = &mission.cases[world.case()].name;
        cases.insert(case.clone());
        // Black: the cost counts y <= 0; white: y >= 0.
        let wrong = world
            .poses()
            .iter()
            .filter(|p| if case == "black" { p.position.y <= 0.0 } else { p.position.y >= 0.0 })
            .count();
        assert_eq!(world.score(), 24000.0 - 1200.0 * wrong as f64, "seed {seed}");
    }
    assert_eq!(cases.len(), 2, "both spot colours occur");
}

#[test]
fn beacon_decision_switches_target_after_sixty_seconds() {
    let mission = builtin("beacon-decision");
    let model = model_for(&mission);
    for seed in 0..6 {
        let world = still(&mission, &model, seed, |_| {});
        let first = mission.cases[world.case()].beacon_message.unwrap();
        let on_black = world.poses()[..20].iter().filter(|p| p.position.y <= -0.5).count() as f64;
        let wrong = |message: u8| if message == 160 { 20.0 - on_black } else { on_black };
        let second = if first == 160 { 10 } else { 160 };
        // The switch follows the accounting of step 602 (t = 601 > 600).
        let expected = 24000.0 - 602.0 * wrong(first) - 598.0 * wrong(second);
        assert_eq!(world.score(), expected, "seed {seed}");
        assert_eq!(world.beacon().unwrap().schedule.message, second);
    }
}

#[test]
fn the_beacon_speaks_from_step_three_with_its_own_id() {
    let mission = builtin("beacon-aggregation");
    let model = mission.effective_model(&exact_model()).unwrap();
    let mut world = World::new(&mission, &model, 5).unwrap();
    let message = mission.cases[world.case()].beacon_message.unwrap();
    // A robot 20 cm from the beacon, no one in between.
    world.set_pose(0, pose(0.0, 0.3, 90.0));
    let mut first_heard = None;
    for step in 1..=10 {
        world.step(drive(Command::STOP));
        let heard = world.readings(0).packets.iter().find(|p| p.sender_id() == BEACON_ID).copied();
        if let (Some(p), None) = (heard, first_heard) {
            first_heard = Some(step);
            assert_eq!(p.message(), message);
        }
    }
    // TBar = 0: the beacon's control step 2 (s = 1 > 0) sets its payload, on the air in step 3.
    assert_eq!(first_heard, Some(3));
    let mut world = World::new(&mission, &model, 5).unwrap();
    world.set_pose(0, pose(0.0, 0.3, 90.0));
    for _ in 0..2 {
        world.step(drive(Command::STOP));
        assert!(world.readings(0).packets.iter().all(|p| p.sender_id() != BEACON_ID));
    }
}

#[test]
fn mission_files_with_mistakes_are_refused_with_their_place() {
    let bad = refusal;
    let base = sim_hal::mission::BUILTIN[0].1;
    let e = bad(&base.replace("robots = 20", "robots = 20\nrobot_count = 3"));
    assert!(e.contains("my.toml") && e.contains("unknown field `robot_count`"), "{e}");
    let e = bad(&base.replace("target = \"white-spot\"", "target = \"white\""));
    assert!(e.contains("region `white`, which is not defined"), "{e}");
    let e = bad(&base.replace("kind = \"in-region\"", "kind = \"foraging\""));
    assert!(e.contains("objective kind `foraging` is not known"), "{e}");
    let e = bad(&base.replace(
        "radius_m = 0.3 }\n\n[[regions]]\nname = \"black-spot\"",
        "radius_m = -1 }\n\n[[regions]]\nname = \"black-spot\"",
    ));
    assert!(e.contains("radius_m must be at least 0.001"), "{e}");
    let e = bad(&base.replace(
        "radius_m = 0.3 }\n\n[[regions]]\nname = \"black-spot\"",
        "radius_m = 1e308 }\n\n[[regions]]\nname = \"black-spot\"",
    ));
    assert!(e.contains("radius_m must be at least 0.001 and at most 100, found 1e308"), "{e}");
    // Found by the ninth probe: numbers no mission can mean were taken.
    let e = bad(&base.replace(
        "radius_m = 0.3 }\n\n[[regions]]\nname = \"black-spot\"",
        "radius_m = 1e-300 }\n\n[[regions]]\nname = \"black-spot\"",
    ));
    assert!(e.contains("found 1e-300"), "{e}");
    let e = bad(&sim_hal::mission::BUILTIN[1].1.replace("threshold_m = 0.005", "threshold_m = 1e300"));
    assert!(e.contains("threshold_m = 1e300, expected a number > 0 and at most 100"), "{e}");
    let decision = sim_hal::mission::BUILTIN.iter().find(|(n, _)| *n == "decision").unwrap().1;
    let e = bad(&decision.replace("intensity = 3.0", "intensity = 1e308"));
    assert!(e.contains("a light's intensity is 1e308, expected a number from 0 to 1000"), "{e}");
    let light = decision.lines().find(|l| l.starts_with("position_m")).expect("a light's position");
    let e = bad(&decision.replace(light, "position_m = [100000, 0, 0.5]"));
    assert!(
        e.contains("a light's position_m is [100000, 0, 0.5], expected each coordinate at most 100 m from 0"),
        "{e}"
    );
    let stop = sim_hal::mission::BUILTIN[1].1;
    let e = bad(&stop.replace("threshold_m = 0.005\n", ""));
    assert!(e.contains("needs threshold_m"), "{e}");
    // Found by a hostile-input probe: a huge constant made scores no result file accepts, and a
    // start area beyond the walls failed only when the first run placed its robots.
    let e = bad(&stop.replace("constant = 48000", "constant = 1e13"));
    assert!(e.contains("objective constant is 1e13, expected a finite number of at most 1e9"), "{e}");
    assert!(
        Mission::parse(
            &stop.replace("constant = 48000", "constant = -1e9"),
            "my.toml",
            sim_hal::mission::Variant::Paper
        )
        .is_ok()
    );
    let e = bad(&base.replace("x_m = [-0.8, 0.8]", "x_m = [50, 60]"));
    assert!(e.contains("start.x_m = [50, 60]") && e.contains("lie outside the arena"), "{e}");
}

/// A mission file's text, refused: the error.
fn refusal(text: &str) -> String {
    Mission::parse(text, "my.toml", sim_hal::mission::Variant::Paper).unwrap_err().to_string()
}

#[test]
fn beacons_region_chains_and_objective_sections_with_mistakes_are_refused() {
    let bad = refusal;
    let stop = sim_hal::mission::BUILTIN[1].1;
    // Found by a hostile-input probe: a start step of the wrong shape was "data did not match
    // any variant of untagged enum StepFile".
    let beacon_stop = sim_hal::mission::BUILTIN.iter().find(|(n, _)| *n == "beacon-stop").unwrap().1;
    assert!(beacon_stop.contains("start_step = [400, 600]"));
    for (shape, needle) in [
        ("-3", "invalid value: integer `-3`, expected a step (a whole number from 0) or a range [FROM, TO)"),
        ("[400.5, 600]", "invalid type: floating point `400.5`"),
        ("[400, 600, 700]", "invalid length 3, expected a step (a whole number from 0) or a range"),
        ("\"soon\"", "invalid type: string \"soon\", expected a step"),
    ] {
        let e = bad(&beacon_stop.replace("start_step = [400, 600]", &format!("start_step = {shape}")));
        assert!(e.contains("start_step") && e.contains(needle), "{shape}: {e}");
        assert!(!e.contains("StepFile"), "{e}");
    }
    // Found by the sixteenth probe: a beacon range of 0 (never heard) or 1e308 was taken.
    assert!(beacon_stop.contains("range_m = 0.7"));
    for range in ["0", "-1", "1e308", "nan"] {
        let e = bad(&beacon_stop.replace("range_m = 0.7", &format!("range_m = {range}")));
        assert!(
            e.contains("beacon.range_m is") && e.contains("expected a number above 0, at most 300"),
            "{range}: {e}"
        );
    }
    let messages = beacon_stop.lines().find(|l| l.starts_with("messages = ")).expect("beacon-stop's messages");
    let first = messages.trim_start_matches("messages = [").split(',').next().unwrap();
    let e = bad(&beacon_stop.replace(messages, &format!("messages = [{first}, {first}]")));
    assert!(e.contains(&format!("`messages` names {first} twice")), "{e}");
    // A chain that runs into a cycle names the cycle, each region once.
    let e = bad(&stop.replace(
        "[[regions]]\nname = \"white-spot\"\ndisc = { center_m = [0.6, 0.8], radius_m = 0.1 }\n",
        "[[regions]]\nname = \"white-spot\"\noutside = \"b\"\n\n[[regions]]\nname = \"b\"\noutside = \"c\"\n\n\
         [[regions]]\nname = \"c\"\noutside = \"b\"\n",
    ));
    assert!(e.ends_with("regions `outside` each other in a cycle: b → c → b"), "{e}");
    // Found by the fifteenth probe: a chain of 20,000 `outside` regions took minutes to load.
    let chain: String =
        (0..300).map(|i| format!("[[regions]]\nname = \"r{i}\"\noutside = \"white-spot\"\n\n")).collect();
    let e = bad(&format!("{stop}\n{chain}"));
    assert!(e.contains("regions, at most 256"), "{e}");
    // A deep chain, or a floor list of thousands (the reviewer's 20,000 entries ran for minutes).
    let chain: String = (0..10)
        .map(|i| {
            let of = if i == 0 { "white-spot".to_string() } else { format!("d{}", i - 1) };
            format!("[[regions]]\nname = \"d{i}\"\noutside = \"{of}\"\n\n")
        })
        .collect();
    let e = bad(&format!("{stop}\n{chain}"));
    assert!(e.contains("is outside a chain of 9 regions, at most 8"), "{e}");
    let floors: String =
        (0..300).map(|_| "[[floor]]\nregion = \"white-spot\"\ncolor = \"white\"\n\n".to_string()).collect();
    let e = bad(&format!("{stop}\n{floors}"));
    assert!(e.contains("floor entries (a floor entry), at most 256"), "{e}");
    // A region no robot can reach.
    let e = bad(&stop.replace("center_m = [0.6, 0.8], radius_m = 0.1", "center_m = [60, 80], radius_m = 0.1"));
    assert!(e.contains("region `white-spot` lies wholly outside the arena"), "{e}");
    // Escape sequences would act on the terminal that prints the name.
    let e = bad(&stop.replacen("name = \"stop\"", "name = \"\\u001b[31mRED\\u0007\"", 1));
    assert!(e.contains("the mission's name \"\\u{1b}[31mRED\\u{7}\" holds the control character '\\u{1b}'"), "{e}");
    // Found by the nineteenth probe: an empty name was shown as "on  under the design model".
    let e = bad(&stop.replacen("name = \"stop\"", "name = \"\"", 1));
    assert!(e.contains("the mission's name is empty"), "{e}");
    // Found by the twelfth probe: the sections a name's suffix does not select were checked only
    // when selected, so a file went through designs and failed at its first `@reference` run.
    let e = bad(&stop.replace("threshold_m = 0.0005\naccounting", "threshold_m = nan\naccounting"));
    assert!(e.contains("[reference_objective]: ") && e.contains("threshold_m = NaN"), "{e}");
    let e = bad(&stop.replace(
        "[reference_objective]\nkind = \"stop\"\nconstant = 48000",
        "[reference_objective]\nkind = \"stop\"\nconstant = 1e13",
    ));
    assert!(e.contains("[reference_objective]: objective constant is 1e13"), "{e}");
    let e = bad(&stop.replace("[argos_objective]\nkind = \"stop\"", "[argos_objective]\nkind = \"foraging\""));
    assert!(e.contains("[argos_objective]: objective kind `foraging` is not known"), "{e}");
    // Found by the thirteenth session's review: a switch no step is scored after (the message
    // flips at the end of step switch + 2), and one byte under two spellings.
    let beacon_decision = sim_hal::mission::BUILTIN.iter().find(|(n, _)| *n == "beacon-decision").unwrap().1;
    assert!(beacon_decision.contains("switch_step = 600") && beacon_decision.contains("duration_s = 120"));
    for (switch, taken) in [("1197", true), ("1198", false), ("1199", false), ("0", false)] {
        let text = beacon_decision.replace("switch_step = 600", &format!("switch_step = {switch}"));
        match Mission::parse(&text, "my.toml", sim_hal::mission::Variant::Paper) {
            Ok(_) => assert!(taken, "switch_step = {switch} taken"),
            Err(e) => {
                assert!(!taken, "switch_step = {switch}: {e}");
                let e = e.to_string();
                assert!(
                    e.contains(&format!(
                        "beacon.switch_step = {switch}, expected after the latest start step (0) and below 1198"
                    )),
                    "{e}"
                );
            }
        }
    }
    let twice = "target_by_message = { \"10\" = \"gray-part\", \"160\" = \"black-band\", \"010\" = \"black-band\" }";
    let e = bad(&beacon_decision.replacen(
        "target_by_message = { \"10\" = \"gray-part\", \"160\" = \"black-band\" }",
        twice,
        1,
    ));
    assert!(e.contains("target_by_message names message 10 twice"), "{e}");
    let e = bad(&beacon_decision.replacen("\"160\" = \"black-band\"", "\"161\" = \"black-band\"", 1));
    assert!(e.contains("target_by_message key 161 is not among the mission's messages (10, 160)"), "{e}");
    // A huge number given by mistake is shown in scientific notation, not as 300 digits.
    let e = bad(&stop.replace("duration_s = 120", "duration_s = 1e300"));
    assert!(e.contains("duration_s = 1e300, expected"), "{e}");
}

#[test]
fn a_reference_variant_without_its_section_is_refused_naming_the_mission_once() {
    // Found by the twentieth probe: "built-in mission aggregation: mission aggregation has no
    // [reference_objective]".
    let e = Mission::builtin(&format!("aggregation{REFERENCE_SUFFIX}")).unwrap().unwrap_err().to_string();
    assert_eq!(
        e,
        "built-in mission aggregation: no [reference_objective] section, which `aggregation@reference` needs to score \
         its runs"
    );
}

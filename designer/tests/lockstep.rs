//! The real robot binary in the loop: 20 `epuck-runtime` processes driving a `sim-serve` world
//! reproduce the in-process score; dead or garbled robots are reported and the server finishes.

mod common;

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::{epuck_runtime, gianduja, import, temp_dir};
use hal::lockstep::{ClientMessage, PROTOCOL, ServerMessage, read_frame, write_frame};

const STOP_CONTROLLER: &str = "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 2 --n0x0 0 --c0x0 2 --p0x0 1 --n0x1 0 --c0x1 6 --p0x1 3 --w0x1 10 --s1 1 --brd1 85";

/// Starts `sim-serve` and returns it with the port it listens on.
fn serve(args: &[&str]) -> (Child, u16) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gianduja"))
        .args(["sim-serve", "--port", "0"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.as_mut().unwrap()).read_line(&mut first).unwrap();
    let port = first.trim().rsplit(':').next().unwrap().parse().unwrap();
    (child, port)
}

fn score_line(stdout: &str) -> f64 {
    stdout.lines().find_map(|l| l.strip_prefix("score ")).expect("a score line").parse().unwrap()
}

fn evaluate_score(controller: &str, mission: &str, seed: &str) -> f64 {
    let out =
        gianduja(&["evaluate", controller, "--mission", mission, "--runs", "1", "--seed", seed, "--format", "csv"]);
    String::from_utf8(out.stdout).unwrap().lines().nth(1).unwrap().rsplit(',').next().unwrap().parse().unwrap()
}

#[test]
fn twenty_robot_processes_reproduce_the_in_process_score() {
    let dir = temp_dir("lockstep");
    let controller = import(&dir, "stop", "gianduja", STOP_CONTROLLER);
    for (mission, seed) in [("stop", "7"), ("aggregation", "3")] {
        let (server, port) = serve(&["--mission", mission, "--seed", seed]);
        let address = format!("sim=127.0.0.1:{port}");
        let robots: Vec<Child> = (0..20)
            .map(|_| {
                Command::new(epuck_runtime())
                    .args(["run", &controller, "--backend", &address])
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for r in robots {
            let out = r.wait_with_output().unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            assert!(String::from_utf8_lossy(&out.stdout).contains("run over, mission score"));
        }
        let out = server.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let served = score_line(&String::from_utf8_lossy(&out.stdout));
        assert_eq!(served, evaluate_score(&controller, mission, seed), "{mission}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A robot process that joins, answers `steps` steps, then misbehaves. Returns once it has
/// joined, so rogues started one after the other get ids in that order.
fn rogue(port: u16, steps: usize, garbage: bool) -> std::thread::JoinHandle<()> {
    let (joined, has_joined) = std::sync::mpsc::channel();
    let handle = std::thread::spawn(move || {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write_frame(&mut s, &ClientMessage::Hello { protocol: PROTOCOL }).unwrap();
        let _: ServerMessage = read_frame(&mut s).unwrap();
        joined.send(()).unwrap();
        for _ in 0..steps {
            let _: ServerMessage = read_frame(&mut s).unwrap();
            write_frame(&mut s, &ClientMessage::Act(hal::Command { left_m_s: 0.1, right_m_s: 0.1, broadcast: 0 }))
                .unwrap();
        }
        if garbage {
            let _: ServerMessage = read_frame(&mut s).unwrap();
            use std::io::Write;
            s.write_all(&[5, 0, 0, 0, 0xde, 0xad, 0xbe, 0xef, 0xff]).unwrap();
            std::thread::sleep(Duration::from_millis(200));
        }
        // Dropping the stream is the process dying.
    });
    has_joined.recv().expect("the rogue robot joined");
    handle
}

#[test]
fn dead_and_garbled_robots_are_reported_and_the_run_still_ends() {
    let dir = temp_dir("lockstep-faults");
    let controller = import(&dir, "stop", "gianduja", STOP_CONTROLLER);
    let (server, port) = serve(&["--mission", "stop", "--seed", "1", "--step-timeout", "2"]);
    let dead = rogue(port, 10, false);
    let garbled = rogue(port, 20, true);
    let address = format!("sim=127.0.0.1:{port}");
    let robots: Vec<Child> = (0..18)
        .map(|_| {
            Command::new(epuck_runtime())
                .args(["run", &controller, "--backend", &address])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    dead.join().unwrap();
    garbled.join().unwrap();
    // The survivors are told, and fail as the server does (they passed with a score before).
    for r in robots {
        let out = r.wait_with_output().unwrap();
        let said = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{said}");
        assert!(said.contains("2 other robots failed during it"), "{said}");
        assert!(!String::from_utf8_lossy(&out.stdout).contains("mission score"));
    }
    let out = server.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a run with failed robots must not pass as valid");
    assert!(stderr.contains("robot 0 failed at step 11"), "{stderr}");
    assert!(stderr.contains("robot 1 failed at step 21") && stderr.contains("bad frame"), "{stderr}");
    assert!(stderr.contains("2 robots failed"), "{stderr}");
    // The score of such a run is in the message, not on stdout, where scripts read scores.
    assert!(!String::from_utf8_lossy(&out.stdout).contains("score "));
    assert!(stderr.contains("the run's score ("), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_robot_of_another_protocol_is_refused_and_a_missing_swarm_times_out() {
    let dir = temp_dir("lockstep-alone");
    let controller = import(&dir, "stop", "gianduja", STOP_CONTROLLER);
    let (server, port) = serve(&["--mission", "stop", "--join-timeout", "1"]);
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write_frame(&mut s, &ClientMessage::Hello { protocol: 99 }).unwrap();
    let reply: ServerMessage = read_frame(&mut s).unwrap();
    assert!(matches!(reply, ServerMessage::Refused { ref reason } if reason.contains("protocol 99")), "{reply:?}");
    // A command before any Hello is refused in words too (found by the eighteenth probe).
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write_frame(&mut s, &ClientMessage::Act(hal::Command::default())).unwrap();
    let reply: ServerMessage = read_frame(&mut s).unwrap();
    assert!(matches!(reply, ServerMessage::Refused { ref reason } if reason.contains("before its Hello")), "{reply:?}");
    // Bytes that decode as no message: told in words, not the decoder's (the nineteenth probe).
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    std::io::Write::write_all(&mut s, &[3, 0, 0, 0, 0xff, 0xff, 0xff]).unwrap();
    let reply: ServerMessage = read_frame(&mut s).unwrap();
    let said = |r: &ServerMessage| matches!(r, ServerMessage::Refused { reason } if reason.contains("3 bytes that are no lockstep message"));
    assert!(said(&reply), "{reply:?}");
    // The one robot that came is told why the run is off (found by the seventeenth probe: "the
    // other side closed the connection").
    let alone = Command::new(epuck_runtime())
        .args(["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}")])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&alone.stderr);
    assert!(
        !alone.status.success() && said.contains("refused the robot: only 1 of 20 robots joined within 1 s: no run"),
        "{said}"
    );
    let out = server.wait_with_output().unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("only 1 of 20 robots joined"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_signal_ends_a_simulated_robot_cleanly_and_a_robot_too_many_is_refused() {
    // Found by a hostile-input probe: SIGTERM killed a sim-backend runtime with status 143 and
    // no word, where a real robot's runtime stops and exits 0.
    let dir = temp_dir("lockstep-signal");
    let controller = import(&dir, "stop", "gianduja", STOP_CONTROLLER);
    let mission = dir.join("one.toml");
    let one = sim_hal::mission::BUILTIN[1]
        .1
        .replace("robots = 20", "robots = 1")
        .replace("duration_s = 120", "duration_s = 100000");
    std::fs::write(&mission, one).unwrap();
    let args = ["--mission", mission.to_str().unwrap(), "--join-timeout", "20", "--step-timeout", "30"];
    let (mut server, port) = serve(&args);
    // A connection that never says Hello, ahead of the robot: it is dropped after a short wait,
    // not after the step timeout, which would use up the join timeout.
    let _idle = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let robot = Command::new(epuck_runtime())
        .args(["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // A run of 10⁶ steps in lockstep lasts minutes; the robot is well inside it after four
    // seconds, two of them for the idle connection (a signal before the robot installed its
    // handlers would end it by default).
    std::thread::sleep(Duration::from_secs(4));
    // A robot more than the world holds is told so at once, not left waiting for its timeout.
    let late = Command::new(epuck_runtime())
        .args(["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}"), "--timeout", "20"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&late.stderr);
    assert!(late.status.code() == Some(1) && e.contains("the world is full: its 1 robot joined"), "{e}");
    assert!(Command::new("kill").args(["-TERM", &robot.id().to_string()]).status().unwrap().success());
    let out = robot.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("stopped by a signal"));
    let _ = server.kill();
    let _ = server.wait();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_signal_while_the_swarm_fills_ends_the_robot_at_once() {
    // Found by the twenty-fifth probe: a robot waiting for the others to join, or for a
    // silent server, took its whole --timeout to heed SIGINT, and then failed.
    let dir = temp_dir("lockstep-waiting");
    let controller = import(&dir, "stop", "gianduja", STOP_CONTROLLER);
    let (mut server, port) = serve(&["--mission", "stop", "--join-timeout", "60"]);
    let robot = Command::new(epuck_runtime())
        .args(["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}"), "--timeout", "60"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // In: its handlers installed and its Hello sent, it waits for 19 robots that never come.
    std::thread::sleep(Duration::from_secs(1));
    let signalled = std::time::Instant::now();
    assert!(Command::new("kill").args(["-INT", &robot.id().to_string()]).status().unwrap().success());
    let out = robot.wait_with_output().unwrap();
    let waited = signalled.elapsed();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("stopped by a signal before the run began"), "{out:?}");
    assert!(waited < Duration::from_secs(5), "it waited {waited:?} after the signal");
    let _ = server.kill();
    let _ = server.wait();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn connections_that_never_say_hello_hold_up_no_robot() {
    // Found by the fifteenth probe: each silent connection held the door for two seconds, so
    // thirty of them made the robots miss the join, and twenty during the run stalled its steps
    // until the robots timed out.
    let dir = temp_dir("lockstep-idle");
    let controller = import(&dir, "stop", "gianduja", STOP_CONTROLLER);
    let mission = dir.join("two.toml");
    let two = sim_hal::mission::BUILTIN[1]
        .1
        .replace("robots = 20", "robots = 2")
        .replace("duration_s = 120", "duration_s = 2000");
    std::fs::write(&mission, two).unwrap();
    let (server, port) = serve(&["--mission", mission.to_str().unwrap(), "--join-timeout", "10"]);
    let idle: Vec<TcpStream> = (0..30).map(|_| TcpStream::connect(("127.0.0.1", port)).unwrap()).collect();
    let robots: Vec<Child> = (0..2)
        .map(|_| {
            Command::new(epuck_runtime())
                .args(["run", &controller, "--backend", &format!("sim=127.0.0.1:{port}"), "--timeout", "10"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    // More arrive once the run has begun (20,000 steps in lockstep take a few seconds).
    std::thread::sleep(Duration::from_millis(500));
    let late: Vec<TcpStream> = (0..20).map(|_| TcpStream::connect(("127.0.0.1", port)).unwrap()).collect();
    for r in robots {
        let out = r.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let out = server.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("score "));
    drop((idle, late));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_command_sent_while_the_swarm_fills_fails_its_robot() {
    // Found by the twenty-fifth probe: a command sent before the first reading, while the
    // other robots joined, was taken as the answer to that reading, and every later command a
    // step late.
    let dir = temp_dir("lockstep-early");
    let mission = dir.join("two.toml");
    std::fs::write(&mission, sim_hal::mission::BUILTIN[1].1.replace("robots = 20", "robots = 2")).unwrap();
    let (server, port) = serve(&["--mission", mission.to_str().unwrap(), "--step-timeout", "2"]);
    let act = ClientMessage::Act(hal::Command { left_m_s: 0.1, right_m_s: 0.1, broadcast: 0 });
    let join = || {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        s.set_nodelay(true).unwrap();
        write_frame(&mut s, &ClientMessage::Hello { protocol: PROTOCOL }).unwrap();
        let _: ServerMessage = read_frame(&mut s).unwrap();
        s
    };
    let mut early = join();
    write_frame(&mut early, &act).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    // The second robot answers every reading, once each, until the run ends.
    let mut second = join();
    while let Ok(ServerMessage::Sense(_)) = read_frame::<ServerMessage>(&mut second) {
        write_frame(&mut second, &act).unwrap();
    }
    let out = server.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("robot 0 failed at step 1: sent a command before its first readings"), "{stderr}");
    assert!(!stderr.contains("robot 1 failed"), "{stderr}");
    drop(early);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_robot_that_sends_commands_ahead_of_its_readings_is_failed() {
    // Found by the fifteenth probe: commands sent ahead were taken one a step, so a robot whose
    // commands answered no reading ran to a valid score.
    let dir = temp_dir("lockstep-ahead");
    let mission = dir.join("one.toml");
    std::fs::write(&mission, sim_hal::mission::BUILTIN[1].1.replace("robots = 20", "robots = 1")).unwrap();
    let (server, port) = serve(&["--mission", mission.to_str().unwrap(), "--step-timeout", "2"]);
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_nodelay(true).unwrap();
    write_frame(&mut s, &ClientMessage::Hello { protocol: PROTOCOL }).unwrap();
    let _: ServerMessage = read_frame(&mut s).unwrap();
    // Five commands in one write, so that they arrive together, before the first reading.
    let mut ahead = Vec::new();
    for _ in 0..5 {
        let act = ClientMessage::Act(hal::Command { left_m_s: 0.1, right_m_s: 0.1, broadcast: 0 });
        write_frame(&mut ahead, &act).unwrap();
    }
    std::io::Write::write_all(&mut s, &ahead).unwrap();
    let out = server.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    // Found before the first reading when they are there by then; otherwise at the first step
    // whose answer has more behind it.
    assert!(
        stderr.contains("robot 0 failed at step 1: sent a command before its first readings")
            || (stderr.contains("robot 0 failed at step") && stderr.contains("sent commands ahead of its readings")),
        "{stderr}"
    );
    drop(s);
    std::fs::remove_dir_all(&dir).unwrap();
}

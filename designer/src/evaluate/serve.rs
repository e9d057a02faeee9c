//! `gianduja sim-serve`: a simulated world whose robots are driven by separate processes over
//! the lockstep protocol ([`hal::lockstep`]), so the real robot binary runs in the loop.
//!
//! The server accepts one connection per robot, hands out robot ids in connection order with
//! the controller seeds the in-process evaluation uses for those ids, then steps the world:
//! each step it sends every robot its readings and waits (with a timeout) for its command. A
//! robot whose process dies, stalls or sends garbage is reported and stands still for the rest
//! of the run; the server never hangs.

use std::io::Write;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use hal::Command;
use hal::lockstep::{ClientMessage, PROTOCOL, ServerMessage, read_frame_by, write_frame};
use sim_hal::World;

use crate::evaluate::run_seed;
use crate::evaluate::scenario::Scenario;
use hal::rng::robot_seed;

/// How long to wait for the robots and for each command.
#[derive(Debug, Clone, Copy)]
pub struct Timeouts {
    /// For all robots to connect.
    pub join: Duration,
    /// For one robot's command in a step.
    pub step: Duration,
}

/// What a served run ended with.
#[derive(Debug, Clone, PartialEq)]
pub struct Served {
    /// The mission's score.
    pub score: f64,
    /// Robots that failed, with why and at which step.
    pub failures: Vec<(u8, u32, String)>,
}

struct Client {
    stream: TcpStream,
    alive: bool,
}

/// The longest a joining client may take to say Hello.
const HELLO_WAIT: Duration = Duration::from_secs(2);

/// The most connections whose Hello is awaited at once; more wait in the kernel's backlog.
const MAX_GREETINGS: usize = 64;

/// A connection, and the first message it sent (or why it sent none in time).
struct Arrival {
    stream: TcpStream,
    peer: SocketAddr,
    hello: Result<ClientMessage, String>,
}

/// Accepts connections on a thread of its own and awaits each one's Hello on a thread of its
/// own (at most [`MAX_GREETINGS`] at once), so that clients that connect and stay silent cost
/// the others nothing: neither the robots joining behind them nor, once the run has begun, its
/// steps (found by the fifteenth probe: 20 idle connections stalled a run until its robots
/// timed out). Stops, and lets its thread end, when dropped.
struct Doorman {
    /// Connections as their Hello comes (or not), or why no more can be accepted.
    arrivals: Receiver<Result<Arrival, String>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Doorman {
    fn open(listener: &TcpListener, step: Duration) -> Result<Doorman> {
        let listener = listener.try_clone().context("listening for robots")?;
        listener.set_nonblocking(true)?;
        let (send, arrivals) = std::sync::mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let stopped = stop.clone();
        let greeting = Arc::new(AtomicUsize::new(0));
        let thread = std::thread::Builder::new()
            .name("sim-serve doorman".into())
            .spawn(move || {
                while !stopped.load(Ordering::SeqCst) {
                    // At the limit, later connections wait in the backlog, not refused: a
                    // robot behind 64 silent connections still joins once they time out.
                    if greeting.load(Ordering::SeqCst) >= MAX_GREETINGS {
                        std::thread::sleep(Duration::from_millis(5));
                        continue;
                    }
                    let (stream, peer) = match listener.accept() {
                        Ok(accepted) => accepted,
                        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                            std::thread::sleep(Duration::from_millis(5));
                            continue;
                        }
                        Err(e) => {
                            let _ = send.send(Err(format!("accepting robots: {e}")));
                            return;
                        }
                    };
                    greeting.fetch_add(1, Ordering::SeqCst);
                    let (send, greeting) = (send.clone(), greeting.clone());
                    let (given_back, lost) = (greeting.clone(), send.clone());
                    let spawned = std::thread::Builder::new().name("sim-serve hello".into()).spawn(move || {
                        let mut stream = stream;
                        let hello = await_hello(&mut stream, step);
                        greeting.fetch_sub(1, Ordering::SeqCst);
                        let _ = send.send(Ok(Arrival { stream, peer, hello }));
                    });
                    if let Err(e) = spawned {
                        // The connection went with the thread that could not start.
                        given_back.fetch_sub(1, Ordering::SeqCst);
                        let _ = lost.send(Err(format!("awaiting the Hello of {peer}: cannot start a thread: {e}")));
                        return;
                    }
                }
            })
            .context("starting the thread that accepts robots")?;
        Ok(Doorman { arrivals, stop, thread: Some(thread) })
    }
}

impl Drop for Doorman {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// Sets a new connection up and reads its first message: a robot says Hello as soon as it
/// connects, so one silent for longer than [`HELLO_WAIT`] (or a step's timeout) is not one.
fn await_hello(stream: &mut TcpStream, step: Duration) -> Result<ClientMessage, String> {
    stream
        .set_nonblocking(false)
        .and_then(|()| stream.set_nodelay(true))
        .and_then(|()| stream.set_write_timeout(Some(step)))
        .map_err(|e| e.to_string())?;
    read_frame_by::<ClientMessage>(stream, Instant::now() + step.min(HELLO_WAIT)).map_err(|e| e.to_string())
}

/// Accepts the mission's robots, one Hello each, before the join deadline; refuses (and logs)
/// clients that stall, trickle, reset or speak another protocol.
fn join(
    doorman: &Doorman,
    scenario: &Scenario,
    run_seed: u64,
    timeouts: Timeouts,
    log: &mut impl Write,
) -> Result<Vec<Client>> {
    let robots = scenario.mission.robots;
    // One place per robot id; a robot that leaves before the run frees its place (and its id)
    // for the next to join.
    let mut places: Vec<Option<Client>> = (0..robots).map(|_| None).collect();
    let deadline = Instant::now() + timeouts.join;
    loop {
        for (id, place) in places.iter_mut().enumerate() {
            if place.as_ref().is_some_and(|c| unread(&c.stream) == Unread::End) {
                writeln!(log, "robot {id} left before the run began: its place is free again")?;
                *place = None;
            }
        }
        let Some(id) = places.iter().position(Option::is_none) else { break };
        let now = Instant::now();
        if now > deadline {
            let joined = places.iter().filter(|p| p.is_some()).count();
            let reason = format!(
                "only {joined} of {robots} robots joined within {} s: no run",
                hal::limits::Shown(timeouts.join.as_secs_f64())
            );
            // The robots that came are told why the link closes.
            for client in places.iter_mut().flatten() {
                let _ = write_frame(&mut client.stream, &ServerMessage::Refused { reason: reason.clone() });
            }
            bail!("{reason}");
        }
        let wait = deadline.saturating_duration_since(now).min(Duration::from_millis(50));
        let Ok(arrival) = doorman.arrivals.recv_timeout(wait) else { continue };
        let Arrival { mut stream, peer, hello } = arrival.map_err(anyhow::Error::msg)?;
        let id = id as u8;
        // Every robot refused is told why, in words, before its link closes (found by the
        // eighteenth and nineteenth probes: a debug dump in the log, a link only closed).
        let reason = match hello {
            Ok(ClientMessage::Hello { protocol: PROTOCOL }) => {
                let welcome = ServerMessage::Welcome {
                    robot_id: id,
                    controller_seed: robot_seed(run_seed, u64::from(id)),
                    steps: scenario.mission.steps,
                };
                if let Err(e) = write_frame(&mut stream, &welcome) {
                    writeln!(log, "refused {peer}: it left before its welcome: {e}")?;
                    continue;
                }
                writeln!(log, "robot {id} joined from {peer}")?;
                places[usize::from(id)] = Some(Client { stream, alive: true });
                continue;
            }
            Ok(ClientMessage::Hello { protocol }) => format!("protocol {protocol}, this server speaks {PROTOCOL}"),
            Ok(ClientMessage::Act(_)) => "a command before its Hello: a robot says Hello first".to_string(),
            Err(e) => format!("no Hello: {e}"),
        };
        let _ = write_frame(&mut stream, &ServerMessage::Refused { reason: reason.clone() });
        writeln!(log, "refused {peer}: {reason}")?;
    }
    Ok(places.into_iter().flatten().collect())
}

/// What the peer of `stream` has sent that is not read yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unread {
    Nothing,
    Bytes,
    /// The peer closed the connection, or it failed.
    End,
}

fn unread(stream: &TcpStream) -> Unread {
    if stream.set_nonblocking(true).is_err() {
        return Unread::End;
    }
    let peeked = match stream.peek(&mut [0u8; 1]) {
        Ok(0) => Unread::End,
        Ok(_) => Unread::Bytes,
        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => Unread::Nothing,
        Err(_) => Unread::End,
    };
    if stream.set_nonblocking(false).is_err() { Unread::End } else { peeked }
}

/// Tells a robot that connects once the run has begun that the world is full, instead of
/// leaving it to wait for a welcome until its timeout. Its Hello was read first (by the
/// [`Doorman`]): closing with it unread would reset the connection, and the robot could see the
/// reset before the refusal.
fn refuse_latecomers(doorman: &Doorman, robots: usize, log: &mut impl Write) -> Result<()> {
    for arrival in doorman.arrivals.try_iter() {
        // The run goes on whether or not more connections can be accepted.
        let Arrival { mut stream, peer, hello } = match arrival {
            Ok(arrival) => arrival,
            Err(why) => {
                writeln!(log, "{why}: later robots are not told the world is full")?;
                continue;
            }
        };
        let reason =
            format!("the world is full: its {} joined and the run has begun", crate::text::counted(robots, "robot"));
        let refused = hello.and_then(|_| {
            stream.set_write_timeout(Some(Duration::from_millis(100))).map_err(|e| e.to_string())?;
            write_frame(&mut stream, &ServerMessage::Refused { reason: reason.clone() }).map_err(|e| e.to_string())
        });
        match refused {
            Ok(()) => writeln!(log, "refused {peer}: {reason}")?,
            Err(e) => writeln!(log, "refused {peer}: {e}")?,
        }
    }
    Ok(())
}

/// Serves run `run` of evaluation seed `seed` of `scenario` on `listener`, reporting progress
/// on `log`.
pub fn serve(
    listener: &TcpListener,
    scenario: &Scenario,
    seed: u64,
    run: u64,
    timeouts: Timeouts,
    log: &mut impl Write,
) -> Result<Served> {
    let run_seed = run_seed(seed, run);
    let robots = scenario.mission.robots;
    let mut world = World::new(&scenario.mission, &scenario.model, run_seed)?;
    let doorman = Doorman::open(listener, timeouts.step)?;
    let mut clients = join(&doorman, scenario, run_seed, timeouts, log)?;
    let joined = if robots == 1 { "the robot joined".to_string() } else { format!("all {robots} robots joined") };
    let steps = crate::text::counted(scenario.mission.steps as usize, "step");
    writeln!(log, "{joined}; running {steps} of {}", scenario.mission.name)?;
    let mut failures = Vec::new();
    while !world.is_done() {
        let tick = world.steps_done() + 1;
        world.step(|i, robot| {
            use hal::Robot;
            let client = &mut clients[i];
            let command = if client.alive {
                let readings = robot.sense().expect("simulated sensing cannot fail");
                answer(&mut client.stream, readings, tick, timeouts.step).unwrap_or_else(|why| {
                    client.alive = false;
                    // Told why, if it still listens: its own error then says more than a
                    // closed link (found by the seventeenth probe).
                    let reason = format!("robot {i} failed at step {tick}: {why}; the run goes on without it");
                    let _ = write_frame(&mut client.stream, &ServerMessage::Refused { reason });
                    failures.push((i as u8, tick, why));
                    Command::STOP
                })
            } else {
                Command::STOP
            };
            robot.act(&command).expect("simulated actuation cannot fail");
        });
        for (id, step, why) in failures.iter().filter(|(_, step, _)| *step == tick) {
            writeln!(log, "robot {id} failed at step {step}: {why}; it stands still from now on")?;
        }
        refuse_latecomers(&doorman, robots, log)?;
    }
    let score = world.score();
    // The survivors learn that the run was spoiled, as this server's exit status says.
    let failed = u16::try_from(failures.len()).unwrap_or(u16::MAX);
    for c in clients.iter_mut().filter(|c| c.alive) {
        let _ = write_frame(&mut c.stream, &ServerMessage::End { score, failed });
    }
    Ok(Served { score, failures })
}

/// A robot's command in answer to step `tick`'s `readings`, or why it gave none.
fn answer(stream: &mut TcpStream, readings: &hal::Readings, tick: u32, step: Duration) -> Result<Command, String> {
    // Nothing may wait before the first reading: a command sent while the swarm filled would
    // be taken as the answer to it, and every later one a step late (found by the twenty-fifth
    // probe).
    if tick == 1 && unread(stream) == Unread::Bytes {
        return Err("sent a command before its first readings".to_string());
    }
    let exchange = write_frame(stream, &ServerMessage::Sense(readings.clone()))
        .and_then(|()| read_frame_by::<ClientMessage>(stream, Instant::now() + step));
    match exchange {
        // A robot answers each reading once: bytes already waiting after its answer are
        // commands sent ahead of their readings (found by the fifteenth probe).
        Ok(ClientMessage::Act(_)) if unread(stream) == Unread::Bytes => {
            Err("sent commands ahead of its readings".to_string())
        }
        Ok(ClientMessage::Act(command)) => Ok(command),
        Ok(ClientMessage::Hello { .. }) => Err("sent a second Hello instead of a command".to_string()),
        // A robot stopped by a signal, or killed, closes its end: said as a close, not as the
        // write's "Broken pipe" (found by the twenty-fifth probe).
        Err(e) if closed(&e) => Err("its connection closed (the robot stopped, or was killed)".to_string()),
        Err(e) => Err(e.to_string()),
    }
}

/// Whether a robot's link failed because the robot closed its end (a signal, a kill).
fn closed(e: &hal::lockstep::LinkError) -> bool {
    match e {
        hal::lockstep::LinkError::Closed => true,
        hal::lockstep::LinkError::Io(e) => {
            matches!(e.kind(), std::io::ErrorKind::BrokenPipe | std::io::ErrorKind::ConnectionReset)
        }
        _ => false,
    }
}

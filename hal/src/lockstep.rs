//! The lockstep wire protocol between `gianduja sim-serve` (a simulated world) and
//! `epuck-runtime run --backend sim=HOST:PORT` (one process per simulated robot).
//!
//! Over one TCP connection per robot, frames are a 4-byte little-endian length followed by a
//! postcard body, at most [`MAX_FRAME`] bytes. The exchange:
//!
//! ```text
//! client → server  Hello { protocol }
//! server → client  Welcome { robot_id, controller_seed, steps }   (or Refused { reason })
//! then each step:
//! server → client  Sense(readings)
//! client → server  Act(command)
//! at the end:
//! server → client  End { score, failed }
//! ```
//! The server derives robot ids and controller seeds exactly as the in-process evaluation does,
//! so a swarm of processes reproduces its score. [`LockstepRobot`] is the client side, a
//! [`Robot`]: `sense` waits for the next `Sense` (or reports the end), `act` sends `Act`.

use std::io::{self, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::{Command, Readings, Robot};

/// Version of this protocol.
pub const PROTOCOL: u16 = 2;

/// Largest frame accepted, bytes (a step's readings with hundreds of packets fit easily).
pub const MAX_FRAME: u32 = 64 * 1024;

/// Server to client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ServerMessage {
    /// Accepted: this process drives robot `robot_id`, drawing from `controller_seed`.
    Welcome {
        /// Robot id.
        robot_id: u8,
        /// Seed of the controller's generator.
        controller_seed: u64,
        /// Steps the run lasts.
        steps: u32,
    },
    /// Not accepted.
    Refused {
        /// Why.
        reason: String,
    },
    /// This step's readings (the wire form is the type's own).
    Sense(Readings),
    /// The run is over.
    End {
        /// The mission's score.
        score: f64,
        /// How many robots failed during the run (their links broke, they stood still from
        /// then on): where any did, the score does not reflect the controller.
        failed: u16,
    },
}

/// Client to server.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ClientMessage {
    /// First message.
    Hello {
        /// [`PROTOCOL`].
        protocol: u16,
    },
    /// The command for this step.
    Act(Command),
}

/// What went wrong on a lockstep link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The socket failed or timed out.
    #[error("lockstep link: {0}")]
    Io(io::Error),
    /// A frame that does not decode or is too long.
    #[error("lockstep link: bad frame: {0}")]
    BadFrame(String),
    /// The peer said something out of turn.
    #[error("lockstep link: unexpected message: {0}")]
    Unexpected(String),
    /// The server refused this client.
    #[error("lockstep server refused the robot: {0}")]
    Refused(String),
    /// The run is over (not a failure: the final score, finite, is attached).
    #[error("the simulated run is over (score {})", crate::limits::Shown(*.0))]
    Finished(f64),
    /// The run is over, but other robots failed during it: its score (attached) is not the
    /// controller's.
    #[error(
        "the simulated run is over, but {} failed during it: the run's score ({}) does not reflect the \
         controller",
        crate::host::counted(*failed as usize, "other robot"),
        crate::limits::Shown(*score)
    )]
    Spoiled {
        /// The world's final score.
        score: f64,
        /// How many robots failed.
        failed: u16,
    },
    /// No whole frame arrived in time.
    #[error("lockstep link: no whole message within {0:.1} s")]
    TimedOut(f64),
    /// The peer closed the connection.
    #[error("lockstep link: the other side closed the connection")]
    Closed,
    /// This process was asked to stop (a signal) while it waited on the link.
    #[error("stopped by a signal")]
    Stopped,
}

// Not `#[from]`, which would make the message also the source and say it twice in `{:#}` chains.
impl From<io::Error> for LinkError {
    fn from(e: io::Error) -> Self {
        LinkError::Io(e)
    }
}

/// Writes one frame.
pub fn write_frame<T: Serialize>(w: &mut impl Write, message: &T) -> Result<(), LinkError> {
    let body = postcard::to_allocvec(message).map_err(|e| LinkError::BadFrame(e.to_string()))?;
    w.write_all(&(body.len() as u32).to_le_bytes())?;
    w.write_all(&body)?;
    w.flush()?;
    Ok(())
}

/// Reads one frame.
pub fn read_frame<T: for<'de> Deserialize<'de>>(r: &mut impl Read) -> Result<T, LinkError> {
    let mut len = [0u8; 4];
    r.read_exact(&mut len)?;
    let len = u32::from_le_bytes(len);
    if len > MAX_FRAME {
        return Err(LinkError::BadFrame(format!("{len} bytes, more than the {MAX_FRAME} allowed")));
    }
    let mut body = vec![0u8; len as usize];
    r.read_exact(&mut body)?;
    decode(&body)
}

/// The message a frame's body holds, all of it: bytes left over mean a peer that speaks
/// something else.
fn decode<T: for<'de> Deserialize<'de>>(body: &[u8]) -> Result<T, LinkError> {
    match postcard::take_from_bytes(body) {
        Ok((message, [])) => Ok(message),
        Ok((_, rest)) => Err(LinkError::BadFrame(format!("{} bytes after the message", rest.len()))),
        // The decoder's own words ("Serde Deserialization Error", "a varint that didn't
        // terminate") say nothing to a user: what is wrong is the message (found by the
        // nineteenth probe; the twenty-second found them still in brackets).
        Err(_) => Err(LinkError::BadFrame(format!(
            "{} bytes that are no lockstep message of protocol {PROTOCOL} (another program, or another version \
             of gianduja or epuck-runtime)",
            body.len()
        ))),
    }
}

/// Reads one frame from `stream`, all of it by `deadline`, however slowly its bytes come: a
/// peer that trickles a frame cannot hold the reader past the deadline.
pub fn read_frame_by<T: for<'de> Deserialize<'de>>(stream: &mut TcpStream, deadline: Instant) -> Result<T, LinkError> {
    read_frame_stoppable(stream, deadline, None)
}

/// [`read_frame_by`], giving up with [`LinkError::Stopped`] within a tenth of a second of
/// `stop` being raised (a robot's signal must not wait for its server).
fn read_frame_stoppable<T: for<'de> Deserialize<'de>>(
    stream: &mut TcpStream,
    deadline: Instant,
    stop: Option<&AtomicBool>,
) -> Result<T, LinkError> {
    let waited = deadline.saturating_duration_since(Instant::now()).as_secs_f64();
    let mut len = [0u8; 4];
    read_exact_by(stream, &mut len, deadline, waited, stop)?;
    let len = u32::from_le_bytes(len);
    if len > MAX_FRAME {
        return Err(LinkError::BadFrame(format!("{len} bytes, more than the {MAX_FRAME} allowed")));
    }
    let mut body = vec![0u8; len as usize];
    read_exact_by(stream, &mut body, deadline, waited, stop)?;
    decode(&body)
}

/// How long a stoppable read waits before it looks at its stop flag again.
const STOP_POLL: Duration = Duration::from_millis(100);

fn read_exact_by(
    stream: &mut TcpStream,
    buf: &mut [u8],
    deadline: Instant,
    waited: f64,
    stop: Option<&AtomicBool>,
) -> Result<(), LinkError> {
    let mut filled = 0;
    while filled < buf.len() {
        if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            return Err(LinkError::Stopped);
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(LinkError::TimedOut(waited));
        }
        stream.set_read_timeout(Some(if stop.is_some() { left.min(STOP_POLL) } else { left }))?;
        match stream.read(&mut buf[filled..]) {
            Ok(0) => return Err(LinkError::Closed),
            Ok(n) => filled += n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(())
}

/// A server's reason for refusing a robot, as it is told: printable, and cut to a few lines'
/// worth (found by the twenty-fifth probe: a 60 kB reason was printed whole).
fn refusal(reason: &str) -> String {
    crate::host::shortened(&crate::host::printable(reason), 500)
}

/// `e`, a write's error, as the timeout it is where the write timed out (the OS says "Resource
/// temporarily unavailable").
fn timed_out(e: LinkError, timeout: Duration) -> LinkError {
    match e {
        LinkError::Io(io) if matches!(io.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
            LinkError::TimedOut(timeout.as_secs_f64())
        }
        e => e,
    }
}

/// A connection to `address` (a host and port), to the first of its addresses that answers
/// within `timeout`.
fn connect_within(address: &str, timeout: Duration) -> Result<TcpStream, LinkError> {
    let mut last = None;
    for addr in address.to_socket_addrs()? {
        match TcpStream::connect_timeout(&addr, timeout) {
            Ok(stream) => return Ok(stream),
            Err(e) => last = Some(e),
        }
    }
    Err(last.map_or_else(
        || LinkError::Io(io::Error::new(io::ErrorKind::NotFound, format!("{address} names no address"))),
        LinkError::Io,
    ))
}

/// A simulated robot driven over the lockstep protocol.
#[derive(Debug)]
pub struct LockstepRobot {
    stream: TcpStream,
    /// Longest wait for each message from the server.
    timeout: Duration,
    id: u8,
    controller_seed: u64,
    steps: u32,
    /// The steps sensed so far: the server announced `steps`, and a run that ends before them,
    /// or goes on after, is not the run it announced.
    sensed: u32,
    readings: Readings,
    /// Raised to give up the wait for the server (a signal to this process).
    stop: Option<&'static AtomicBool>,
}

impl LockstepRobot {
    /// Connects to a `sim-serve` at `address` and completes the handshake. The connection waits
    /// at most `timeout` for each address the name gives, every later read and every write at
    /// most `timeout`.
    pub fn connect(address: &str, timeout: Duration) -> Result<LockstepRobot, LinkError> {
        LockstepRobot::connect_stoppable(address, timeout, None)
    }

    /// [`connect`](Self::connect), every read of the server also ending, with
    /// [`LinkError::Stopped`], within a tenth of a second of `stop` being raised (the connection
    /// itself and a write blocked by a full buffer end only at their timeout).
    pub fn connect_stoppable(
        address: &str,
        timeout: Duration,
        stop: Option<&'static AtomicBool>,
    ) -> Result<LockstepRobot, LinkError> {
        // Bounded (found by the twenty-fifth probe: a host that drops the connection's first
        // packets held the robot for the kernel's two minutes, whatever --timeout said).
        let mut stream = connect_within(address, timeout)?;
        stream.set_nodelay(true)?;
        stream.set_write_timeout(Some(timeout))?;
        write_frame(&mut stream, &ClientMessage::Hello { protocol: PROTOCOL }).map_err(|e| timed_out(e, timeout))?;
        let first = read_frame_stoppable(&mut stream, Instant::now() + timeout, stop).map_err(|e| match e {
            // Another kind of server (HTTP answers `HTTP/1.1 ...`, which reads as a huge length).
            LinkError::BadFrame(why) => LinkError::BadFrame(format!(
                "{why}: {address} does not speak the lockstep protocol; is it a `gianduja sim-serve`?"
            )),
            e => e,
        })?;
        match first {
            ServerMessage::Welcome { steps: 0, .. } => {
                Err(LinkError::Unexpected("a Welcome to a run of 0 steps, which no mission lasts".into()))
            }
            ServerMessage::Welcome { robot_id, controller_seed, steps } => Ok(LockstepRobot {
                stream,
                timeout,
                id: robot_id,
                controller_seed,
                steps,
                sensed: 0,
                readings: Readings::default(),
                stop,
            }),
            // The reason is the server's text: its line breaks and other control characters
            // are shown, not printed (they could forge log lines).
            ServerMessage::Refused { reason } => Err(LinkError::Refused(refusal(&reason))),
            other => Err(LinkError::Unexpected(format!("{other:?} instead of Welcome"))),
        }
    }

    /// The seed the server assigned to this robot's controller generator.
    pub fn controller_seed(&self) -> u64 {
        self.controller_seed
    }

    /// Steps of the run.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Steps sensed so far (0 until the swarm has filled and the run begun).
    pub fn sensed(&self) -> u32 {
        self.sensed
    }
}

impl Robot for LockstepRobot {
    type Error = LinkError;

    fn id(&self) -> u8 {
        self.id
    }

    fn sense(&mut self) -> Result<&Readings, LinkError> {
        let (sensed, steps) = (self.sensed, self.steps);
        match read_frame_stoppable(&mut self.stream, Instant::now() + self.timeout, self.stop)? {
            ServerMessage::Sense(_) if sensed == steps => {
                Err(LinkError::Unexpected(format!("a step beyond the {steps} the run was announced to last")))
            }
            ServerMessage::Sense(r) => {
                if let Some(what) = not_finite(&r) {
                    return Err(LinkError::BadFrame(format!(
                        "{what} at step {}, which no simulator gives",
                        sensed + 1
                    )));
                }
                self.sensed += 1;
                self.readings = r;
                Ok(&self.readings)
            }
            ServerMessage::End { .. } if sensed != steps => Err(LinkError::Unexpected(format!(
                "the end of the run after {sensed} of the {steps} steps it was announced to last"
            ))),
            ServerMessage::End { score, failed: 0 } if score.is_finite() => Err(LinkError::Finished(score)),
            ServerMessage::End { score, failed } if score.is_finite() => Err(LinkError::Spoiled { score, failed }),
            ServerMessage::End { score, .. } => {
                Err(LinkError::Unexpected(format!("a final score of {score}, which no mission gives")))
            }
            // The server gave up on this robot (it was late, or the swarm never filled).
            ServerMessage::Refused { reason } => Err(LinkError::Refused(refusal(&reason))),
            other => Err(LinkError::Unexpected(format!("{other:?} instead of Sense"))),
        }
    }

    fn act(&mut self, command: &Command) -> Result<(), LinkError> {
        write_frame(&mut self.stream, &ClientMessage::Act(command.clamped())).map_err(|e| {
            // A server that gave up on this robot (too late) said why before it closed: that is
            // the error, not the broken link.
            match read_frame_by(&mut self.stream, Instant::now() + Duration::from_millis(100)) {
                Ok(ServerMessage::Refused { reason }) => LinkError::Refused(refusal(&reason)),
                _ => timed_out(e, self.timeout),
            }
        })
    }
}

/// The first number of `r` that is not finite, named, if one is not.
fn not_finite(r: &Readings) -> Option<String> {
    let sensors = [("proximity", &r.proximity[..]), ("light", &r.light[..]), ("ground", &r.ground[..])];
    for (sensor, values) in sensors {
        if let Some(x) = values.iter().find(|x| !x.is_finite()) {
            return Some(format!("a {sensor} reading of {x}"));
        }
    }
    let packet = r.packets.iter().find(|p| !(p.range_cm.is_finite() && p.bearing_rad.is_finite()))?;
    Some(format!("a packet at range {} cm, bearing {} rad", packet.range_cm, packet.bearing_rad))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RabPacket;

    #[test]
    fn a_refusal_is_told_printable_and_short() {
        assert_eq!(refusal("the world is full\n"), "the world is full\\n");
        let long = refusal(&"x".repeat(60_000));
        assert!(long.ends_with(" … (cut)") && long.chars().count() < 520, "{}", long.len());
    }

    /// A client of a server that sends `frames` after its Hello: the error that ended its robot
    /// (the end of the run, if all went well), or the one that kept it from joining.
    fn client_of(frames: Vec<ServerMessage>) -> Result<LinkError, LinkError> {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let address = listener.local_addr().unwrap().to_string();
        let server = std::thread::spawn(move || {
            let (mut stream, _) = listener.accept().unwrap();
            let _: ClientMessage = read_frame(&mut stream).unwrap();
            // The robot may give up at any frame: the rest then goes nowhere.
            for frame in &frames {
                let sent = write_frame(&mut stream, frame);
                if sent.is_err()
                    || matches!(frame, ServerMessage::Sense(_)) && read_frame::<ClientMessage>(&mut stream).is_err()
                {
                    break;
                }
            }
        });
        let mut robot = match LockstepRobot::connect(&address, Duration::from_secs(5)) {
            Ok(robot) => robot,
            Err(e) => {
                server.join().unwrap();
                return Err(e);
            }
        };
        let end = loop {
            match robot.sense() {
                Ok(_) => robot.act(&Command::STOP).unwrap(),
                Err(e) => break e,
            }
        };
        drop(robot);
        server.join().unwrap();
        Ok(end)
    }

    #[test]
    fn a_server_that_contradicts_its_welcome_is_not_believed() {
        // Found by the twelfth probe: a run that ended early, went on past its length, or was
        // announced with no steps, or readings no simulator gives, all ended in a score.
        let welcome = |steps| ServerMessage::Welcome { robot_id: 3, controller_seed: 9, steps };
        let sense = |x: f32| ServerMessage::Sense(Readings { proximity: [x; 8], ..Readings::default() });
        let end = ServerMessage::End { score: 7.0, failed: 0 };
        let said = |frames| client_of(frames).unwrap().to_string();
        assert_eq!(said(vec![welcome(2), sense(0.1), sense(0.2), end.clone()]), "the simulated run is over (score 7)");
        let e = said(vec![welcome(1), sense(0.1), ServerMessage::End { score: f64::NAN, failed: 0 }]);
        assert!(e.contains("a final score of NaN, which no mission gives"), "{e}");
        let e = said(vec![welcome(100), sense(0.1), end.clone()]);
        assert!(e.contains("the end of the run after 1 of the 100 steps"), "{e}");
        let e = said(vec![welcome(1), sense(0.1), sense(0.1), end.clone()]);
        assert!(e.contains("a step beyond the 1 the run was announced to last"), "{e}");
        let e = said(vec![welcome(3), sense(0.1), sense(f32::NAN), end.clone()]);
        assert!(e.contains("a proximity reading of NaN at step 2, which no simulator gives"), "{e}");
        let far = Readings {
            packets: vec![RabPacket { payload: [1, 85, 0, 0], range_cm: f32::INFINITY, bearing_rad: 0.0 }],
            ..Readings::default()
        };
        let e = said(vec![welcome(3), ServerMessage::Sense(far), end.clone()]);
        assert!(e.contains("a packet at range inf cm"), "{e}");
        let e = client_of(vec![welcome(0)]).unwrap_err().to_string();
        assert!(e.contains("a run of 0 steps"), "{e}");
    }

    #[test]
    fn frames_round_trip_and_oversized_ones_are_refused() {
        let mut buf = Vec::new();
        let r = Readings {
            proximity: [0.5; 8],
            packets: vec![RabPacket { payload: [1, 85, 0, 0], range_cm: 12.5, bearing_rad: -0.3 }],
            ..Readings::default()
        };
        write_frame(&mut buf, &ServerMessage::Sense(r.clone())).unwrap();
        // The wire form (protocols 1 and 2 alike): the enum tag, then the fields in order, varint lengths.
        assert_eq!(buf[4], 2, "Sense is the third message");
        let back: ServerMessage = read_frame(&mut buf.as_slice()).unwrap();
        assert_eq!(back, ServerMessage::Sense(r));
        let mut huge = (MAX_FRAME + 1).to_le_bytes().to_vec();
        huge.extend([0; 8]);
        assert!(matches!(read_frame::<ServerMessage>(&mut huge.as_slice()), Err(LinkError::BadFrame(_))));
        let garbage = [3u8, 0, 0, 0, 0xff, 0xff, 0xff];
        assert!(matches!(read_frame::<ServerMessage>(&mut &garbage[..]), Err(LinkError::BadFrame(_))));
        // A Hello with bytes after it is not a Hello.
        let mut hello = Vec::new();
        write_frame(&mut hello, &ClientMessage::Hello { protocol: PROTOCOL }).unwrap();
        let mut longer = ((hello.len() - 4 + 2) as u32).to_le_bytes().to_vec();
        longer.extend(&hello[4..]);
        longer.extend([0, 0]);
        let e = read_frame::<ClientMessage>(&mut longer.as_slice()).unwrap_err();
        assert!(e.to_string().contains("2 bytes after the message"), "{e}");
    }
}

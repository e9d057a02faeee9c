//! What the robot binary does around a run on a real e-puck: the robot id from the hostname,
//! a swarm-wide start time, the status file that remote tools read, and the technician's
//! self-test.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use hal::epuck::EpuckRobot;
use hal::{Command, Robot};

/// The robot id in a hostname of the form `epuckNN` (AutoMoDe takes the characters after the
/// fifth): `epuck07` → 7. `None` for other hostnames or numbers above 255.
pub fn id_from_hostname(hostname: &str) -> Option<u8> {
    let digits = hostname.trim().strip_prefix("epuck")?;
    if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// This machine's hostname.
pub fn hostname() -> Option<String> {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
}

/// Milliseconds since the Unix epoch, now.
pub fn unix_ms() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64)
}

/// The furthest in the future a start time may be: a larger value is probably in seconds or
/// microseconds rather than milliseconds.
pub const MAX_START_DELAY: Duration = Duration::from_secs(24 * 3600);

/// Keeps the robot still, its link alive, until `start_unix_ms` or until `stop` is raised:
/// sense, then stop, every `period`. Returns whether the start time came (`false`: stopped).
pub fn idle_until<R: Robot + ?Sized>(
    robot: &mut R,
    start_unix_ms: u64,
    period: Duration,
    stop: &AtomicBool,
) -> Result<bool, R::Error> {
    while unix_ms() < start_unix_ms {
        if stop.load(Ordering::SeqCst) {
            return Ok(false);
        }
        robot.sense()?;
        robot.act(&Command::STOP)?;
        let left = Duration::from_millis(start_unix_ms.saturating_sub(unix_ms()));
        std::thread::sleep(left.min(period));
    }
    Ok(true)
}

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Opening the robot's links (waking the base up).
    Starting,
    /// Waiting for the start time, the robot ready.
    Waiting,
    /// Running the controller.
    Running,
    /// Ran its duration.
    Finished,
    /// Stopped by a signal.
    Stopped,
    /// Failed; `message` says why.
    Failed,
}

impl State {
    /// The word in the status file.
    pub fn name(self) -> &'static str {
        match self {
            State::Starting => "starting",
            State::Waiting => "waiting",
            State::Running => "running",
            State::Finished => "finished",
            State::Stopped => "stopped",
            State::Failed => "failed",
        }
    }
}

/// The status file of a run: TOML, rewritten atomically about once a second and at every change
/// of state, so that `kill -TERM $(pid)` and remote status queries can rely on it.
///
/// ```toml
/// pid = 1234
/// robot = 7
/// controller = "/home/root/gianduja/controller.gfsm"
/// method = "gianduja"
/// checksum = "5d41402a"
/// state = "running"      # starting | waiting | running | finished | stopped | failed
/// step = 532
/// pfsm_state = 1
/// started_unix_ms = 1765600000000
/// updated_unix_ms = 1765600053200
/// message = ""
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    /// The process id.
    pub pid: u32,
    /// The robot id.
    pub robot: u8,
    /// The controller file.
    pub controller: String,
    /// The controller's method.
    pub method: String,
    /// The controller's checksum (as `epuck-runtime verify` prints it).
    pub checksum: u32,
    /// Where the run is.
    pub state: State,
    /// Control steps done.
    pub step: u64,
    /// The PFSM's current state (none for networks).
    pub pfsm_state: Option<usize>,
    /// When the controller started (or will start), ms since the epoch.
    pub started_unix_ms: u64,
    /// Why it failed, or how it ended.
    pub message: String,
}

fn quoted(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if c.is_control() => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl Status {
    /// The file's text.
    pub fn render(&self) -> String {
        let mut s = format!(
            "pid = {}\nrobot = {}\ncontroller = {}\nmethod = {}\nchecksum = \"{:08x}\"\nstate = \"{}\"\nstep = {}\n",
            self.pid,
            self.robot,
            quoted(&self.controller),
            quoted(&self.method),
            self.checksum,
            self.state.name(),
            self.step
        );
        if let Some(p) = self.pfsm_state {
            s.push_str(&format!("pfsm_state = {p}\n"));
        }
        s.push_str(&format!(
            "started_unix_ms = {}\nupdated_unix_ms = {}\nmessage = {}\n",
            self.started_unix_ms,
            unix_ms(),
            quoted(&self.message)
        ));
        s
    }

    /// Writes the file atomically (a temporary file next to it, then a rename).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, self.render())?;
        std::fs::rename(&tmp, path)
    }
}

/// Checks a robot for a technician: reads every sensor for a second and prints raw and
/// calibrated values and the packets heard, shows each message colour on the LEDs, then spins
/// the left wheel, the right wheel, and both backwards, one second each, saying what it does.
pub fn selftest<S, B>(robot: &mut EpuckRobot<S, B>, out: &mut dyn Write) -> Result<(), hal::epuck::Error>
where
    S: std::io::Read + std::io::Write,
    B: hal::epuck::I2c,
{
    let period = hal::CONTROL_PERIOD;
    let step = |robot: &mut EpuckRobot<S, B>, command: &Command| -> Result<hal::Readings, hal::epuck::Error> {
        let readings = robot.sense()?.clone();
        robot.act(command)?;
        std::thread::sleep(period);
        Ok(readings)
    };
    let mut sums = (hal::Readings::default(), [0f64; 8], [0f64; 8], [0f64; 3]);
    let mut heard: std::collections::BTreeMap<u8, (u32, f64, f64)> = Default::default();
    const SAMPLES: usize = 10;
    for _ in 0..SAMPLES {
        let r = step(robot, &Command::STOP)?;
        let raw = robot.raw();
        for i in 0..8 {
            sums.0.proximity[i] += r.proximity[i] / SAMPLES as f32;
            sums.0.light[i] += r.light[i] / SAMPLES as f32;
            sums.1[i] += f64::from(raw.frame.proximity[i]) / SAMPLES as f64;
            sums.2[i] += f64::from(raw.frame.light[i]) / SAMPLES as f64;
        }
        for i in 0..3 {
            sums.0.ground[i] += r.ground[i] / SAMPLES as f32;
            sums.3[i] += f64::from(raw.ground[i]) / SAMPLES as f64;
        }
        for p in &r.packets {
            let e = heard.entry(p.sender_id()).or_default();
            *e = (e.0 + 1, e.1 + f64::from(p.range_cm), e.2 + f64::from(p.bearing_rad));
        }
    }
    let list = |v: &[f32]| v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(" ");
    let raw_list = |v: &[f64]| v.iter().map(|x| format!("{x:.0}")).collect::<Vec<_>>().join(" ");
    let io = |e: std::io::Error| hal::epuck::Error::Serial { operation: "printing the self-test", source: e };
    writeln!(out, "robot {}: battery {}", robot.id(), if robot.battery_low() { "LOW" } else { "ok" }).map_err(io)?;
    writeln!(out, "proximity raw (base order IR0..IR7): {}", raw_list(&sums.1)).map_err(io)?;
    writeln!(out, "proximity (readings 0..7, front left, counter-clockwise): {}", list(&sums.0.proximity))
        .map_err(io)?;
    writeln!(out, "light raw (base order IR0..IR7): {}", raw_list(&sums.2)).map_err(io)?;
    writeln!(out, "light (readings 0..7): {}", list(&sums.0.light)).map_err(io)?;
    writeln!(out, "ground raw (left centre right): {}", raw_list(&sums.3)).map_err(io)?;
    writeln!(out, "ground (0 black, 1 white): {}", list(&sums.0.ground)).map_err(io)?;
    if heard.is_empty() {
        writeln!(out, "range-and-bearing: no packets in 1 s (no robot in range, or the board is silent)")
            .map_err(io)?;
    }
    for (id, (n, range, bearing)) in &heard {
        let n_f = f64::from(*n);
        writeln!(
            out,
            "range-and-bearing: robot {id}: {n} packets, mean range {:.1} cm, mean bearing {:.0}°",
            range / n_f,
            (bearing / n_f).to_degrees()
        )
        .map_err(io)?;
    }
    for (byte, colour) in [(85u8, "green"), (160, "blue"), (170, "red")] {
        writeln!(out, "LEDs: {colour} (broadcasting byte {byte}) for 0.5 s").map_err(io)?;
        for _ in 0..5 {
            step(robot, &Command { broadcast: byte, ..Command::STOP })?;
        }
    }
    let speed = 0.05;
    for (what, left, right) in [
        ("left wheel forward", speed, 0.0),
        ("right wheel forward", 0.0, speed),
        ("both wheels backward", -speed, -speed),
    ] {
        writeln!(out, "wheels: {what} at 5 cm/s for 1 s").map_err(io)?;
        for _ in 0..10 {
            step(robot, &Command { left_m_s: left, right_m_s: right, broadcast: 0 })?;
        }
    }
    step(robot, &Command::STOP)?;
    writeln!(out, "self-test done: wheels stopped").map_err(io)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_come_from_epuck_hostnames() {
        assert_eq!(id_from_hostname("epuck07"), Some(7));
        assert_eq!(id_from_hostname("epuck20\n"), Some(20));
        assert_eq!(id_from_hostname("epuck"), None);
        assert_eq!(id_from_hostname("epuck7b"), None);
        assert_eq!(id_from_hostname("epuck300"), None);
        assert_eq!(id_from_hostname("laptop"), None);
    }

    #[test]
    fn status_files_are_toml_with_quoted_strings() {
        let s = Status {
            pid: 42,
            robot: 7,
            controller: "/home/root/a \"b\".gfsm".into(),
            method: "gianduja".into(),
            checksum: 0xdead_beef,
            state: State::Failed,
            step: 12,
            pfsm_state: Some(2),
            started_unix_ms: 1000,
            message: "the dsPIC base stalled\nsecond line".into(),
        };
        let text = s.render();
        assert!(text.contains("controller = \"/home/root/a \\\"b\\\".gfsm\"\n"), "{text}");
        assert!(text.contains("checksum = \"deadbeef\"\nstate = \"failed\"\nstep = 12\npfsm_state = 2\n"), "{text}");
        assert!(text.contains("message = \"the dsPIC base stalled\\nsecond line\"\n"), "{text}");
        let dir = std::env::temp_dir().join(format!("runtime-status-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("status.toml");
        s.write(&path).unwrap();
        assert!(std::fs::read_to_string(&path).unwrap().starts_with("pid = 42\n"));
        assert!(!path.with_extension("tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

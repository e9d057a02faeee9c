//! The robots file: which e-pucks make up the swarm and how to reach them.
//!
//! ```toml
//! # Defaults for every robot; each robot may override any of them.
//! [defaults]
//! user = "root"
//! port = 22
//! install_dir = "/home/root/gianduja"            # the runtime, the controller, the status file
//! calibration_dir = "/home/root/gianduja/calibration"
//! backend = "epuck"                              # "null" for a dry run without hardware
//! ssh_options = ["-i", "~/.ssh/epuck"]           # extra options for ssh, e.g. a key
//! # The real e-puck's board options (epuck-runtime's --serial, --serial-wait, --i2c), where the
//! # defaults (/dev/ttyS0, 0.1 s, /dev/i2c-3) do not fit: a USB-serial adapter, a bare e-puck.
//! # serial = "/dev/ttyUSB0"
//! # serial_wait_s = 0.5
//! # i2c = "none"
//!
//! [[robots]]
//! name = "epuck07"
//! host = "10.0.1.7"
//! # id = 7        # the robot id; default: NN of a name `epuckNN`, else the host's last number
//! ```
//! Unknown fields are errors. `--robot HOST` on the command line stands for a robot with the
//! defaults, named after its host.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::Deserialize;

/// Settings every robot has, from `[defaults]` or its own table.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Settings {
    user: Option<String>,
    port: Option<u16>,
    install_dir: Option<String>,
    calibration_dir: Option<String>,
    backend: Option<String>,
    ssh_options: Option<Vec<String>>,
    serial: Option<String>,
    serial_wait_s: Option<f64>,
    i2c: Option<String>,
}

/// A `[[robots]]` entry: its name, host and id, and any setting of its own. (Spelled out
/// rather than flattened: serde cannot deny unknown fields through a flattened struct.)
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotEntry {
    name: String,
    host: String,
    id: Option<u8>,
    user: Option<String>,
    port: Option<u16>,
    install_dir: Option<String>,
    calibration_dir: Option<String>,
    backend: Option<String>,
    ssh_options: Option<Vec<String>>,
    serial: Option<String>,
    serial_wait_s: Option<f64>,
    i2c: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    defaults: Settings,
    robots: Vec<RobotEntry>,
}

/// One robot of the swarm, every setting resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Its name in tables (the hostname, e.g. `epuck07`).
    pub name: String,
    /// Where ssh reaches it.
    pub host: String,
    /// The ssh port.
    pub port: u16,
    /// The login.
    pub user: String,
    /// The robot id it runs with.
    pub id: u8,
    /// Where the runtime, the controller and the status file live on the robot.
    pub install_dir: String,
    /// The robot's calibration directory.
    pub calibration_dir: String,
    /// What its runtime drives.
    pub backend: Backend,
    /// Extra ssh options.
    pub ssh_options: Vec<String>,
    /// The real e-puck's board options, where they differ from the runtime's defaults.
    pub board: Board,
}

/// `epuck-runtime`'s options for the real e-puck's boards, each `None` for the runtime's default.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Board {
    /// `--serial`: the base's serial port.
    pub serial: Option<String>,
    /// `--serial-wait`: seconds to wait for each byte of the base's answer.
    pub serial_wait_s: Option<f64>,
    /// `--i2c`: the extension boards' bus, or `none` for a bare e-puck.
    pub i2c: Option<String>,
}

impl Board {
    /// The options that reach the base (`run` and `stop-wheels` both take them), each shell
    /// quoted, each with a space before it.
    pub fn serial_options(&self) -> String {
        let mut out = String::new();
        if let Some(serial) = &self.serial {
            out.push_str(&format!(" --serial {}", crate::text::quote(serial)));
        }
        if let Some(wait) = self.serial_wait_s {
            out.push_str(&format!(" --serial-wait {wait}"));
        }
        out
    }

    /// Every option, for `run`.
    pub fn run_options(&self) -> String {
        let mut out = self.serial_options();
        if let Some(i2c) = &self.i2c {
            out.push_str(&format!(" --i2c {}", crate::text::quote(i2c)));
        }
        out
    }
}

/// What a robot's runtime drives (`epuck-runtime run --backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// The real e-puck: its base, ground sensor and range-and-bearing boards.
    Epuck,
    /// No hardware: a dry run of the swarm's commands.
    Null,
}

impl Backend {
    /// Its name in a robots file and on the runtime's command line.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Epuck => "epuck",
            Backend::Null => "null",
        }
    }

    /// Whether the robot has wheels and boards: only these have a calibration, and wheels that
    /// keep turning if the runtime dies.
    pub fn has_hardware(self) -> bool {
        self == Backend::Epuck
    }

    fn parse(name: &str) -> Option<Backend> {
        [Backend::Epuck, Backend::Null].into_iter().find(|b| b.name() == name)
    }
}

/// The robot id a name or host implies: `epuckNN` → NN, else the last number in the host
/// (robots sit at 10.0.1.N, N the number on the robot).
fn implied_id(name: &str, host: &str) -> Option<u8> {
    hal::host::id_from_hostname(name).or_else(|| trailing_digits(host)?.parse().ok())
}

/// The digits `text` ends with, if it ends with one.
fn trailing_digits(text: &str) -> Option<&str> {
    let digits = text.len() - text.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    (digits > 0).then(|| &text[text.len() - digits..])
}

/// Whether two absolute directories on a robot are one, as its shell reads them: `/a/b/`,
/// `/a//b` and `/a/./b` are `/a/b` (found by the twenty-second probe: two robots in one place).
fn same_dir(a: &str, b: &str) -> bool {
    let parts = |d: &str| d.split('/').filter(|p| !p.is_empty() && *p != ".").map(str::to_string).collect::<Vec<_>>();
    parts(a) == parts(b)
}

fn resolve(name: String, host: String, id: Option<u8>, own: &Settings, defaults: &Settings) -> Result<RobotSpec> {
    let pick = |a: &Option<String>, b: &Option<String>, default: &str| {
        a.clone().or_else(|| b.clone()).unwrap_or_else(|| default.to_string())
    };
    let user = pick(&own.user, &defaults.user, "root");
    // The user and host go to ssh as arguments: one starting with `-` would be read as an
    // option (`-oProxyCommand=...`), and spaces, `@` or control characters have no business in
    // them. (`ssh_options` are options on purpose: the robots file is trusted configuration.)
    for (what, value) in [("name", &name), ("host", &host), ("user", &user)] {
        if value.is_empty()
            || value.starts_with('-')
            || value.chars().any(|c| c.is_whitespace() || hal::host::acts_on_terminal(c) || c == '@')
        {
            bail!(
                "robot {name:?}: {what} {value:?} is refused: it must not be empty, start with `-`, or hold spaces, `@`, \
                 control characters or direction overrides"
            );
        }
    }
    let install_dir = pick(&own.install_dir, &defaults.install_dir, "/home/root/gianduja");
    let calibration_dir = own
        .calibration_dir
        .clone()
        .or_else(|| defaults.calibration_dir.clone())
        .unwrap_or_else(|| format!("{install_dir}/calibration"));
    for (what, dir) in [("install_dir", &install_dir), ("calibration_dir", &calibration_dir)] {
        if !dir.starts_with('/') {
            bail!(
                "robot {name}: {what} {dir:?} must be an absolute path (no `~`: the robot's shell does not expand it here)"
            );
        }
        // It reaches this terminal in the robots' rows ("no epuck-runtime in DIR").
        if dir.chars().any(hal::host::acts_on_terminal) {
            bail!("robot {name}: {what} {dir:?} holds control characters or direction overrides");
        }
    }
    let backend = pick(&own.backend, &defaults.backend, Backend::Epuck.name());
    let Some(backend) = Backend::parse(&backend) else {
        bail!("robot {name}: backend {backend:?} is not `epuck` or `null`");
    };
    let port = own.port.or(defaults.port).unwrap_or(22);
    if port == 0 {
        bail!("robot {name}: port 0 is no ssh port (give 1 to 65535, or leave it out for 22)");
    }
    let id = match id.or_else(|| implied_id(&name, &host)) {
        Some(id) => id,
        None => {
            let why = match (hal::host::epuck_number(&name), trailing_digits(&host)) {
                (Some(digits), _) | (None, Some(digits)) => format!("{digits} is beyond the ids 0 to 255"),
                (None, None) => "its name is not epuckNN and its host does not end in a number".to_string(),
            };
            bail!("robot {name}: cannot tell its id from its name or host ({why}): give it an `id` in a robots file")
        }
    };
    let board = board(&name, backend, own, defaults)?;
    Ok(RobotSpec {
        port,
        user,
        id,
        install_dir,
        calibration_dir,
        backend,
        ssh_options: own.ssh_options.clone().or_else(|| defaults.ssh_options.clone()).unwrap_or_default(),
        board,
        name,
        host,
    })
}

/// Robot `name`'s board options, its own or the defaults, checked as the runtime would check
/// them (before any robot is reached): devices as absolute paths, a wait the runtime takes.
fn board(name: &str, backend: Backend, own: &Settings, defaults: &Settings) -> Result<Board> {
    let board = Board {
        serial: own.serial.clone().or_else(|| defaults.serial.clone()),
        serial_wait_s: own.serial_wait_s.or(defaults.serial_wait_s),
        i2c: own.i2c.clone().or_else(|| defaults.i2c.clone()),
    };
    if board == Board::default() {
        return Ok(board);
    }
    if !backend.has_hardware() {
        bail!(
            "robot {name}: serial, serial_wait_s and i2c are the real e-puck's (backend `epuck`), not `{}`'s",
            backend.name()
        );
    }
    for (what, device) in [("serial", &board.serial), ("i2c", &board.i2c)] {
        let Some(device) = device else { continue };
        let fits = (device.starts_with('/') || (what == "i2c" && device == "none"))
            && !device.chars().any(hal::host::acts_on_terminal);
        if !fits {
            let none = if what == "i2c" { ", or `none` for a bare e-puck" } else { "" };
            bail!("robot {name}: {what} {device:?} must be a device's absolute path{none}");
        }
    }
    if let Some(wait) = board.serial_wait_s
        && !(0.03..=10.0).contains(&wait)
    {
        bail!("robot {name}: serial_wait_s = {} must be from 0.03 to 10 seconds", hal::limits::Shown(wait));
    }
    Ok(board)
}

/// Reads a robots file.
pub fn load(path: &Path) -> Result<Vec<RobotSpec>> {
    let text = crate::files::read_text(path, crate::files::limit::CONFIG, "the robots file")?;
    parse(&text, &path.display().to_string())
}

/// Parses a robots file's text (`origin` names it in errors).
pub fn parse(text: &str, origin: &str) -> Result<Vec<RobotSpec>> {
    let file: File =
        toml::from_str(text).map_err(|e| anyhow::anyhow!("robots file {origin}: {}", e.to_string().trim_end()))?;
    if file.robots.is_empty() {
        bail!("robots file {origin}: no [[robots]]");
    }
    let mut out = Vec::new();
    for r in file.robots {
        let own = Settings {
            user: r.user,
            port: r.port,
            install_dir: r.install_dir,
            calibration_dir: r.calibration_dir,
            backend: r.backend,
            ssh_options: r.ssh_options,
            serial: r.serial,
            serial_wait_s: r.serial_wait_s,
            i2c: r.i2c,
        };
        let spec =
            resolve(r.name, r.host, r.id, &own, &file.defaults).with_context(|| format!("robots file {origin}"))?;
        if out.iter().any(|o: &RobotSpec| o.name == spec.name) {
            bail!("robots file {origin}: robot {} is listed twice", spec.name);
        }
        if let Some(o) = out.iter().find(|o: &&RobotSpec| {
            (&o.host, o.port) == (&spec.host, spec.port) && same_dir(&o.install_dir, &spec.install_dir)
        }) {
            bail!(
                "robots file {origin}: robots {} and {} are the same robot (host, port and install_dir)",
                o.name,
                spec.name
            );
        }
        if let Some(o) = out.iter().find(|o: &&RobotSpec| o.id == spec.id) {
            bail!("robots file {origin}: robots {} and {} both have id {}", o.name, spec.name, spec.id);
        }
        out.push(spec);
    }
    Ok(out)
}

/// Robots named on the command line, with the default settings.
pub fn from_hosts(hosts: &[String]) -> Result<Vec<RobotSpec>> {
    let mut out: Vec<RobotSpec> = Vec::new();
    for h in hosts {
        if out.iter().any(|o| &o.host == h) {
            bail!("--robot {h} is given twice");
        }
        let spec = resolve(h.clone(), h.clone(), None, &Settings::default(), &Settings::default())?;
        // The id seeds the robot's draws: two robots with one id would run the same stream.
        if let Some(o) = out.iter().find(|o| o.id == spec.id) {
            bail!("--robot {} and --robot {h} both have id {} (use a robots file to give ids)", o.host, spec.id);
        }
        out.push(spec);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_apply_and_robots_override_them() {
        let robots = parse(
            r#"
[defaults]
user = "root"
install_dir = "/opt/g"
ssh_options = ["-i", "key"]

[[robots]]
name = "epuck07"
host = "10.0.1.7"

[[robots]]
name = "lab-b"
host = "10.0.1.31"
port = 2222
install_dir = "/data/g"
backend = "null"
"#,
            "robots.toml",
        )
        .unwrap();
        assert_eq!(robots[0].id, 7);
        assert_eq!(
            (robots[0].install_dir.as_str(), robots[0].calibration_dir.as_str()),
            ("/opt/g", "/opt/g/calibration")
        );
        assert_eq!((robots[1].id, robots[1].port, robots[1].backend), (31, 2222, Backend::Null));
        assert_eq!(robots[1].install_dir, "/data/g");
        assert_eq!(robots[1].ssh_options, ["-i", "key"]);
        assert_eq!(robots[0].board, Board::default());
        let slow = "[defaults]\nserial_wait_s = 0.5\n[[robots]]\nname = \"epuck01\"\nhost = \"a\"\n\
                    serial = \"/dev/tty USB0\"\ni2c = \"none\"\n";
        let board = &parse(slow, "r.toml").unwrap()[0].board;
        assert_eq!(board.serial_options(), " --serial '/dev/tty USB0' --serial-wait 0.5");
        assert_eq!(board.run_options(), " --serial '/dev/tty USB0' --serial-wait 0.5 --i2c 'none'");
        assert_eq!(from_hosts(&["10.0.1.12".into()]).unwrap()[0].id, 12);
        let e = from_hosts(&["10.0.1.7".into(), "10.0.2.7".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("both have id 7"), "{e:#}");
    }

    #[test]
    fn mistakes_are_named() {
        let e = parse("[[robots]]\nname = \"a\"\nhost = \"h\"\nid = 1\ninstall_dri = \"/x\"\n", "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("unknown field `install_dri`"), "{e:#}");
        let e = parse("[[robots]]\nname = \"a\"\nhost = \"h\"\n", "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("robot a: cannot tell its id"), "{e:#}");
        for (name, host, why) in [
            ("robot7", "lab-pi", "its name is not epuckNN and its host does not end in a number"),
            ("epuck300", "lab-pi", "300 is beyond the ids 0 to 255"),
            ("robot7", "10.0.1.256", "256 is beyond the ids 0 to 255"),
        ] {
            let e = parse(&format!("[[robots]]\nname = \"{name}\"\nhost = \"{host}\"\n"), "r.toml").unwrap_err();
            assert!(format!("{e:#}").contains(why), "{e:#}");
        }
        let two = "[[robots]]\nname = \"epuck01\"\nhost = \"a\"\n[[robots]]\nname = \"b\"\nhost = \"c\"\nid = 1\n";
        let e = parse(two, "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("both have id 1"), "{e:#}");
        let e = parse("[[robots]]\nname = \"epuck01\"\nhost = \"a\"\nbackend = \"sim\"\n", "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("backend \"sim\""), "{e:#}");
        let e = parse("[[robots]]\nname = \"epuck01\"\nhost = \"a\"\ninstall_dir = \"~/g\"\n", "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("must be an absolute path"), "{e:#}");
        // Found by the thirteenth session's review: a directory's escapes reached the terminal,
        // and a name's, before the name itself was checked.
        let e = parse("[[robots]]\nname = \"epuck01\"\nhost = \"a\"\ninstall_dir = \"/g\\u001b[2J\"\n", "r.toml")
            .unwrap_err();
        assert!(format!("{e:#}").contains("install_dir \"/g\\u{1b}[2J\" holds control characters"), "{e:#}");
        let e =
            parse("[[robots]]\nname = \"e\\u001b[2J\"\nhost = \"a\"\ninstall_dir = \"~/g\"\n", "r.toml").unwrap_err();
        assert!(
            !format!("{e:#}").contains('\u{1b}') && format!("{e:#}").contains("name \"e\\u{1b}[2J\" is refused"),
            "{e:#}"
        );
        let same = "[[robots]]\nname = \"epuck01\"\nhost = \"a\"\n[[robots]]\nname = \"epuck02\"\nhost = \"a\"\n";
        let e = parse(same, "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("are the same robot"), "{e:#}");
        let spelled = same.replace("host = \"a\"\n[", "host = \"a\"\ninstall_dir = \"/home/root//gianduja/./\"\n[");
        let e = parse(&spelled, "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("are the same robot"), "{e:#}");
        assert!(from_hosts(&["10.0.1.3".into(), "10.0.1.3".into()]).is_err());
        // Board options: the real e-puck's, as the runtime takes them.
        let robot = "[[robots]]\nname = \"epuck01\"\nhost = \"a\"\n";
        for (extra, needle) in [
            ("backend = \"null\"\ni2c = \"none\"\n", "are the real e-puck's (backend `epuck`), not `null`'s"),
            ("serial = \"ttyUSB0\"\n", "serial \"ttyUSB0\" must be a device's absolute path"),
            ("i2c = \"/dev/i2c-3\\u001b[2J\"\n", "must be a device's absolute path, or `none`"),
            ("serial_wait_s = 0.001\n", "serial_wait_s = 0.001 must be from 0.03 to 10 seconds"),
            ("serial_wait_s = nan\n", "serial_wait_s = NaN must be"),
        ] {
            let e = parse(&format!("{robot}{extra}"), "r.toml").unwrap_err();
            assert!(format!("{e:#}").contains(needle), "{extra}: {e:#}");
        }
        let e = parse("[[robots]]\nname = \"epuck01\"\nhost = \"a\"\nport = 0\n", "r.toml").unwrap_err();
        assert!(format!("{e:#}").contains("port 0 is no ssh port"), "{e:#}");
    }
}

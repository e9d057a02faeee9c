//! `gianduja flash` and `gianduja swarm` against real OpenSSH servers on loopback, each standing
//! for a robot with its own install directory (the runtime runs with `--backend null`): the
//! whole workflow, and every failure kept to its own robot.
//!
//! Needs Debian's openssh-server and root (sshd's privilege separation); `scripts/test.sh`
//! installs it.

mod common;

use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::{epuck_runtime, gianduja, temp_dir};

const SSHD: &str = "/usr/sbin/sshd";

fn keygen(path: &Path) -> String {
    let ok = Command::new("ssh-keygen")
        .args(["-q", "-t", "ed25519", "-N", "", "-f"])
        .arg(path)
        .status()
        .expect("ssh-keygen runs");
    assert!(ok.success());
    let public = std::fs::read_to_string(path.with_extension("pub")).unwrap();
    public.split_whitespace().take(2).collect::<Vec<_>>().join(" ")
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn wait_for_port(port: u16) {
    let start = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(start.elapsed() < Duration::from_secs(10), "nothing listens on port {port}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// One OpenSSH server: a robot.
struct Sshd {
    child: Child,

    host_key: String,
}

impl Drop for Sshd {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The test's swarm: a user key, a known_hosts file, and servers. The servers are stopped
/// before their directory is removed (fields drop in order).
struct Lab {
    user_key: PathBuf,
    known_hosts: PathBuf,
    servers: Vec<Sshd>,
    dir: common::TempDir,
}

impl Lab {
    fn new(name: &str) -> Lab {
        assert!(
            Path::new(SSHD).exists(),
            "these tests need {SSHD} (Debian's openssh-server; scripts/test.sh installs it)"
        );
        let uid = Command::new("id").arg("-u").output().unwrap();
        assert_eq!(String::from_utf8_lossy(&uid.stdout).trim(), "0", "sshd needs root for these tests");
        std::fs::create_dir_all("/run/sshd").unwrap();
        let dir = temp_dir(name);
        let user_key = dir.join("user_key");
        let public = keygen(&user_key);
        std::fs::write(dir.join("authorized_keys"), format!("{public}\n")).unwrap();
        let known_hosts = dir.join("known_hosts");
        std::fs::write(&known_hosts, "").unwrap();
        Lab { user_key, known_hosts, servers: Vec::new(), dir }
    }

    /// Starts a server (`extra` lines appended to its configuration), trusted in known_hosts.
    fn server(&mut self, extra: &str) -> u16 {
        let n = self.servers.len();
        let key = self.dir.join(format!("host_key_{n}"));
        let host_key = keygen(&key);
        let port = free_port();
        let config = self.dir.join(format!("sshd_config_{n}"));
        std::fs::write(
            &config,
            format!(
                "Port {port}\nListenAddress 127.0.0.1\nHostKey {}\nAuthorizedKeysFile {}\n\
                 PasswordAuthentication no\nKbdInteractiveAuthentication no\nStrictModes no\nUsePAM no\n\
                 PidFile {}\nLogLevel ERROR\n{extra}\n",
                key.display(),
                self.dir.join("authorized_keys").display(),
                self.dir.join(format!("sshd_{n}.pid")).display(),
            ),
        )
        .unwrap();
        let child = Command::new(SSHD)
            .args(["-D", "-e", "-f"])
            .arg(&config)
            .stderr(Stdio::null())
            .spawn()
            .expect("sshd starts");
        wait_for_port(port);
        let mut known = std::fs::read_to_string(&self.known_hosts).unwrap();
        known.push_str(&format!("[127.0.0.1]:{port} {host_key}\n"));
        std::fs::write(&self.known_hosts, known).unwrap();
        self.servers.push(Sshd { child, host_key });
        port
    }

    /// A robot's install directory.
    fn install_dir(&self, name: &str) -> PathBuf {
        self.dir.join(name).join("gianduja")
    }

    /// A robots file entry.
    fn entry(&self, name: &str, id: u8, port: u16) -> String {
        format!(
            "[[robots]]\nname = \"{name}\"\nhost = \"127.0.0.1\"\nport = {port}\nid = {id}\ninstall_dir = \"{}\"\n",
            self.install_dir(name).display()
        )
    }

    fn robots_file(&self, entries: &[String]) -> String {
        let path = self.dir.join("robots.toml");
        let user = String::from_utf8(Command::new("id").arg("-un").output().unwrap().stdout).unwrap();
        let head = format!(
            "[defaults]\nuser = \"{}\"\nbackend = \"null\"\nssh_options = [\"-i\", \"{}\", \"-o\", \"IdentitiesOnly=yes\", \
             \"-o\", \"UserKnownHostsFile={}\", \"-o\", \"GlobalKnownHostsFile=/dev/null\", \"-o\", \"LogLevel=ERROR\"]\n\n",
            user.trim(),
            self.user_key.display(),
            self.known_hosts.display()
        );
        std::fs::write(&path, head + &entries.join("\n")).unwrap();
        path.display().to_string()
    }
}

/// Imports an AutoMoDe string as a .gfsm file and returns (path, its bytes, its checksum).
fn controller(dir: &Path, name: &str, string: &str) -> (String, Vec<u8>, String) {
    let path = common::import(dir, name, "gianduja", string);
    let out = gianduja(&["controller", "show", &path]);
    assert!(out.status.success());
    let bytes = std::fs::read(&path).unwrap();
    let verify = Command::new(epuck_runtime()).args(["verify", &path]).output().unwrap();
    let checksum = String::from_utf8_lossy(&verify.stdout).split("checksum ").nth(1).unwrap()[..8].to_string();
    (path, bytes, checksum)
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn row<'a>(table: &'a str, robot: &str) -> &'a str {
    table.lines().find(|l| l.starts_with(&format!("{robot} "))).unwrap_or_else(|| panic!("no row {robot} in\n{table}"))
}

const C1: &str = "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 1 --n0x0 0 --c0x0 2 --p0x0 1 --s1 1 --brd1 85";
const C2: &str = "--nstates 1 --s0 0 --rwm0 7 --brd0 85";

/// Not a runtime (found by a hostile-input probe: `/bin/ls` replaced it, a text file ran as a
/// script on the robot): a file that is no program is refused here, a program that is not an
/// epuck-runtime on the robot, and every robot keeps its runtime.
fn no_runtime_is_installed_but_a_runtime(lab: &Lab, robots: &str, c1: &str, names: &[&str], runtime_bytes: &[u8]) {
    let out = gianduja(&["flash", c1, "--robots", robots, "--runtime", robots]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("not a program"));
    let out = gianduja(&["flash", c1, "--robots", robots, "--runtime", "/bin/true"]);
    assert!(!out.status.success(), "{}", stdout(&out));
    for n in names {
        let said = stdout(&out);
        assert!(row(&said, n).contains("FAILED: not an epuck-runtime (its --version says: true"), "{said}");
        assert_eq!(std::fs::read(lab.install_dir(n).join("epuck-runtime")).unwrap(), runtime_bytes);
    }
}

#[test]
fn flash_start_status_stop_and_roll_back_three_robots() {
    let mut lab = Lab::new("swarm");
    let names = ["epuck01", "epuck02", "epuck03"];
    let entries: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let port = lab.server("");
            lab.entry(n, i as u8 + 1, port)
        })
        .collect();
    let robots = lab.robots_file(&entries);
    let (c1, c1_bytes, c1_sum) = controller(&lab.dir, "c1", C1);
    let (c2, c2_bytes, c2_sum) = controller(&lab.dir, "c2", C2);
    let runtime = epuck_runtime().display().to_string();
    let runtime_bytes = std::fs::read(&runtime).unwrap();

    // First flash: runtime and controller everywhere.
    let out = gianduja(&["flash", &c1, "--robots", &robots, "--runtime", &runtime]);
    assert!(out.status.success(), "{}{}", stdout(&out), String::from_utf8_lossy(&out.stderr));
    let table = stdout(&out);
    for n in names {
        assert!(
            row(&table, n).contains(&format!("installed controller {c1_sum}; runtime updated (epuck-runtime")),
            "{table}"
        );
        let dir = lab.install_dir(n);
        assert_eq!(std::fs::read(dir.join("controller.gfsm")).unwrap(), c1_bytes);
        assert_eq!(std::fs::read(dir.join("epuck-runtime")).unwrap(), runtime_bytes);
        assert!(!dir.join(".controller.new.gfsm").exists() && !dir.join(".epuck-runtime.new").exists());
    }
    no_runtime_is_installed_but_a_runtime(&lab, &robots, &c1, &names, &runtime_bytes);
    // Again: the runtime is the same and is not sent; then a second controller.
    let out = gianduja(&["flash", &c1, "--robots", &robots, "--runtime", &runtime]);
    assert!(row(&stdout(&out), "epuck02").contains("runtime unchanged"), "{}", stdout(&out));
    let out = gianduja(&["flash", &c2, "--robots", &robots]);
    assert!(out.status.success(), "{}", stdout(&out));
    // Flashing the same controller again keeps the one before as the rollback target.
    let out = gianduja(&["flash", &c2, "--robots", &robots]);
    assert!(out.status.success(), "{}", stdout(&out));
    for n in names {
        let dir = lab.install_dir(n);
        assert_eq!(std::fs::read(dir.join("controller.gfsm")).unwrap(), c2_bytes);
        assert_eq!(std::fs::read(dir.join("controller.previous.gfsm")).unwrap(), c1_bytes);
    }

    // Start together, check, refuse a second start, stop. The start time leaves room for three
    // sshd logins on a busy machine; the checks below wait for it by the clock, not by a margin.
    let out = gianduja(&["swarm", "start", "--robots", &robots, "--in", "10", "--duration", "60", "--seed", "4"]);
    assert!(out.status.success(), "{}{}", stdout(&out), String::from_utf8_lossy(&out.stderr));
    let start_line = stdout(&out);
    let at: u64 = start_line.split(" at ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    // The pid each robot reports is the one its status file names.
    for n in names {
        let pid = row(&start_line, n).split("pid ").nth(1).unwrap().split(',').next().unwrap().to_string();
        let status = std::fs::read_to_string(lab.install_dir(n).join("status.toml")).unwrap();
        assert!(status.contains(&format!("pid = {pid}\n")), "{n}: {pid} vs\n{status}");
        assert!(row(&start_line, n).contains(&format!("starts at {at}")), "{start_line}");
    }
    // Until every robot has run a few steps past the agreed time.
    let until = UNIX_EPOCH + Duration::from_millis(at + 1500);
    while SystemTime::now() < until {
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = gianduja(&["swarm", "status", "--robots", &robots]);
    let table = stdout(&out);
    assert!(out.status.success(), "{table}");
    for n in names {
        let r = row(&table, n);
        assert!(r.contains(&format!("installed {c2_sum}; running: gianduja {c2_sum} at step")), "{table}");
        let status = std::fs::read_to_string(lab.install_dir(n).join("status.toml")).unwrap();
        let started: u64 = status.lines().find_map(|l| l.strip_prefix("started_unix_ms = ")).unwrap().parse().unwrap();
        // All robots started at the agreed time, not on arrival one after the other (the runs
        // last 60 s, so a robot that missed the time by seconds is still caught).
        assert!(started >= at && started < at + 5000, "{n}: started {started}, agreed {at}");
    }
    let out = gianduja(&["swarm", "start", "--robots", &robots]);
    assert!(!out.status.success());
    assert!(row(&stdout(&out), "epuck01").contains("FAILED: already running (pid"), "{}", stdout(&out));
    let out = gianduja(&["swarm", "stop", "--robots", &robots]);
    assert!(out.status.success(), "{}", stdout(&out));
    assert!(row(&stdout(&out), "epuck03").contains("stopped: robot 3: stopped by a signal"), "{}", stdout(&out));
    let table = stdout(&gianduja(&["swarm", "status", "--robots", &robots]));
    assert!(row(&table, "epuck01").contains("stopped:"), "{table}");

    // Roll back: the first controller again, the second kept as the previous one.
    let out = gianduja(&["flash", "--rollback", "--robots", &robots]);
    assert!(out.status.success(), "{}", stdout(&out));
    assert!(row(&stdout(&out), "epuck01").contains(&format!("restored controller {c1_sum}")), "{}", stdout(&out));
    for n in names {
        let dir = lab.install_dir(n);
        assert_eq!(std::fs::read(dir.join("controller.gfsm")).unwrap(), c1_bytes);
        assert_eq!(std::fs::read(dir.join("controller.previous.gfsm")).unwrap(), c2_bytes);
    }
    drop(lab.servers);
    std::fs::remove_dir_all(&lab.dir).unwrap();
}

/// Forwards connections on a port to `target`, cutting each after `limit` bytes upstream.
fn cutting_proxy(target: u16, limit: usize) -> u16 {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for client in listener.incoming().flatten() {
            let server = TcpStream::connect(("127.0.0.1", target)).unwrap();
            let (mut c_read, mut s_write) = (client.try_clone().unwrap(), server.try_clone().unwrap());
            let (mut s_read, mut c_write) = (server, client);
            std::thread::spawn(move || {
                let mut buf = [0u8; 16384];
                let mut sent = 0;
                while let Ok(n) = c_read.read(&mut buf) {
                    if n == 0 || sent + n > limit || s_write.write_all(&buf[..n]).is_err() {
                        break;
                    }
                    sent += n;
                }
                let _ = s_write.shutdown(Shutdown::Both);
                let _ = c_read.shutdown(Shutdown::Both);
            });
            std::thread::spawn(move || {
                let mut buf = [0u8; 16384];
                while let Ok(n) = s_read.read(&mut buf) {
                    if n == 0 || c_write.write_all(&buf[..n]).is_err() {
                        break;
                    }
                }
                let _ = c_write.shutdown(Shutdown::Both);
            });
        }
    });
    port
}

#[test]
fn each_failure_stays_with_its_robot_and_leaves_it_as_it_was() {
    let mut lab = Lab::new("faults");
    let good = lab.server("");
    // A server whose `cat` flips bytes: every upload arrives corrupted.
    let bin = lab.dir.join("corrupting-bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::write(bin.join("cat"), "#!/bin/sh\n/bin/cat \"$@\" | tr '\\000' '\\001'\n").unwrap();
    Command::new("chmod").arg("755").arg(bin.join("cat")).status().unwrap();
    let corrupting = lab.server(&format!("SetEnv PATH={}:/usr/bin:/bin", bin.display()));
    // A server whose connections are cut after 256 KiB: mid-way through the runtime's upload.
    let behind_proxy = lab.server("");
    let dropping = cutting_proxy(behind_proxy, 256 * 1024);
    // A server whose known_hosts line is another server's key: an impostor, as far as ssh knows.
    let impostor = lab.server("");
    let wrong_key = lab.servers[0].host_key.clone();
    let known = std::fs::read_to_string(&lab.known_hosts).unwrap();
    let impostor_key = lab.servers[3].host_key.clone();
    std::fs::write(
        &lab.known_hosts,
        known
            .replace(&format!("[127.0.0.1]:{impostor} {impostor_key}"), &format!("[127.0.0.1]:{impostor} {wrong_key}")),
    )
    .unwrap();
    // The proxy's port must be trusted with its server's key.
    let proxied_key = lab.servers[2].host_key.clone();
    let mut known = std::fs::read_to_string(&lab.known_hosts).unwrap();
    known.push_str(&format!("[127.0.0.1]:{dropping} {proxied_key}\n"));
    std::fs::write(&lab.known_hosts, known).unwrap();
    let unreachable = free_port();

    let robots = [
        ("good", good),
        ("unreachable", unreachable),
        ("corrupting", corrupting),
        ("dropping", dropping),
        ("impostor", impostor),
    ];
    let entries: Vec<String> = robots.iter().enumerate().map(|(i, (n, p))| lab.entry(n, i as u8 + 1, *p)).collect();
    let file = lab.robots_file(&entries);
    // Every robot already has a controller and a runtime.
    let (_, c1_bytes, _) = controller(&lab.dir, "c1", C1);
    let old_runtime = std::fs::read(epuck_runtime()).unwrap();
    for (n, _) in robots {
        let dir = lab.install_dir(n);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("controller.gfsm"), &c1_bytes).unwrap();
        std::fs::write(dir.join("epuck-runtime"), &old_runtime).unwrap();
        Command::new("chmod").arg("755").arg(dir.join("epuck-runtime")).status().unwrap();
    }
    // A new runtime (the same program with a different build stamp) and a new controller.
    let mut new_runtime = old_runtime.clone();
    new_runtime.extend_from_slice(b"\0gianduja build 2");
    let new_runtime_path = lab.dir.join("epuck-runtime-new");
    std::fs::write(&new_runtime_path, &new_runtime).unwrap();
    let (c2, c2_bytes, c2_sum) = controller(&lab.dir, "c2", C2);

    let out = gianduja(&["flash", &c2, "--robots", &file, "--runtime", new_runtime_path.to_str().unwrap()]);
    let table = stdout(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{table}");
    assert!(stderr.contains("flash: 4 of 5 robots failed"), "{stderr}");
    assert!(row(&table, "good").contains(&format!("installed controller {c2_sum}; runtime updated")), "{table}");
    assert!(
        row(&table, "unreachable").contains("FAILED: ssh: connect to host 127.0.0.1")
            && row(&table, "unreachable").contains("Connection refused"),
        "{table}"
    );
    assert!(
        row(&table, "corrupting").contains("FAILED: the runtime arrived corrupted (cksum differs); nothing changed"),
        "{table}"
    );
    assert!(row(&table, "dropping").contains("FAILED: ssh"), "{table}");
    assert!(row(&table, "impostor").contains("FAILED: ssh: Host key verification failed"), "{table}");
    assert!(row(&table, "impostor").contains("update known_hosts"), "{table}");
    assert!(row(&table, "unreachable").contains("is the robot on"), "{table}");
    // The good robot has the new files; every other is exactly as it was.
    assert_eq!(std::fs::read(lab.install_dir("good").join("controller.gfsm")).unwrap(), c2_bytes);
    assert_eq!(std::fs::read(lab.install_dir("good").join("epuck-runtime")).unwrap(), new_runtime);
    for (n, _) in &robots[1..] {
        let dir = lab.install_dir(n);
        assert_eq!(std::fs::read(dir.join("controller.gfsm")).unwrap(), c1_bytes, "{n}");
        assert_eq!(std::fs::read(dir.join("epuck-runtime")).unwrap(), old_runtime, "{n}");
        assert!(!dir.join("controller.previous.gfsm").exists(), "{n}");
    }

    // A corrupted controller alone (the runtime already there): refused by the robot's verify.
    let entries = vec![lab.entry("corrupting", 3, corrupting)];
    let file = lab.robots_file(&entries);
    let out = gianduja(&["flash", &c2, "--robots", &file]);
    let table = stdout(&out);
    assert!(!out.status.success());
    assert!(row(&table, "corrupting").contains("FAILED: the controller arrived corrupted, nothing changed"), "{table}");
    assert_eq!(std::fs::read(lab.install_dir("corrupting").join("controller.gfsm")).unwrap(), c1_bytes);
    drop(lab.servers);
    std::fs::remove_dir_all(&lab.dir).unwrap();
}

#[test]
fn bad_robot_lists_are_refused_before_any_connection() {
    let dir = temp_dir("robots-file");
    let file = dir.join("robots.toml");
    std::fs::write(&file, "[[robots]]\nname = \"epuck01\"\nhost = \"10.0.1.1\"\ninstal_dir = \"/x\"\n").unwrap();
    let (c, _, _) = controller(&dir, "c", C1);
    let out = gianduja(&["flash", &c, "--robots", file.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("unknown field `instal_dir`"), "{e}");
    let out = gianduja(&["flash", &c]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--robot"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The processes whose working directory is `dir`.
fn processes_in(dir: &Path) -> Vec<String> {
    let dir = dir.canonicalize().unwrap();
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().bytes().all(|b| b.is_ascii_digit()))
        .filter(|e| std::fs::read_link(e.path().join("cwd")).is_ok_and(|cwd| cwd == dir))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn hostile_robots_are_stopped_and_their_text_made_printable() {
    // Issue 15: a runtime that could not write its status kept running, unseen by `swarm stop`
    // and `swarm status` (item 5); a robot's status text reached the terminal raw, escape
    // sequences included (item 14).
    let mut lab = Lab::new("hostile");
    let ports = [lab.server(""), lab.server("")];
    let entries = vec![lab.entry("blocked", 1, ports[0]), lab.entry("noisy", 2, ports[1])];
    let robots = lab.robots_file(&entries);
    let (c1, _, _) = controller(&lab.dir, "c1", C1);
    let runtime = epuck_runtime().display().to_string();
    let out = gianduja(&["flash", &c1, "--robots", &robots, "--runtime", &runtime]);
    assert!(out.status.success(), "{}", stdout(&out));
    let blocked = lab.install_dir("blocked");
    std::fs::create_dir(blocked.join("status.toml")).unwrap();
    let noisy = lab.install_dir("noisy");
    std::fs::write(
        noisy.join("status.toml"),
        "robot = 2\npid = 1\nstate = \"stopped\"\nmessage = \"\\u001b[2J\\u001b[31mred\\u0007\"\nstep = 3\n",
    )
    .unwrap();
    let out = gianduja(&["swarm", "status", "--robots", &robots]);
    let table = stdout(&out);
    assert!(!table.contains('\u{1b}') && !table.contains('\u{7}'), "raw control characters: {table:?}");
    assert!(row(&table, "noisy").contains("red"), "{table}");
    let only_blocked = lab.robots_file(&entries[..1]);
    let out = gianduja(&["swarm", "start", "--robots", &only_blocked, "--duration", "60"]);
    let table = stdout(&out);
    assert!(!out.status.success(), "{table}");
    assert!(row(&table, "blocked").contains("FAILED"), "{table}");
    assert!(row(&table, "blocked").contains("status"), "{table}");
    // Nothing is left running in the robot's directory.
    let started = Instant::now();
    while !processes_in(&blocked).is_empty() {
        assert!(started.elapsed() < Duration::from_secs(10), "left running: {:?}", processes_in(&blocked));
        std::thread::sleep(Duration::from_millis(100));
    }
    drop(lab.servers);
    std::fs::remove_dir_all(&lab.dir).unwrap();
}

#[test]
fn a_network_onto_a_runtime_of_an_earlier_build_is_said_to_need_this_one() {
    // A network (format version 2) onto a robot whose runtime, of an earlier build, refuses its
    // version: said as that, with what to do, not as a corruption (found by the fifteenth
    // session's review).
    let mut lab = Lab::new("older-runtime");
    let port = lab.server("");
    let robots = lab.robots_file(&[lab.entry("older", 1, port)]);
    let (c1, c1_bytes, _) = controller(&lab.dir, "c1", C1);
    let runtime = epuck_runtime().display().to_string();
    assert!(gianduja(&["flash", &c1, "--robots", &robots, "--runtime", &runtime]).status.success());
    let dir = lab.install_dir("older");
    std::fs::rename(dir.join("epuck-runtime"), dir.join("epuck-runtime.real")).unwrap();
    let stand_in = "#!/bin/sh\nif [ \"$1\" = verify ]; then echo \"epuck-runtime: $2: controller file format version 2 is \
                    newer than this build reads (version 1); update gianduja\" >&2; exit 1; fi\n\
                    exec ./epuck-runtime.real \"$@\"\n";
    std::fs::write(dir.join("epuck-runtime"), stand_in).unwrap();
    std::fs::set_permissions(dir.join("epuck-runtime"), std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let network = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/golden/evocom2-v2.gfsm");
    let out = gianduja(&["flash", network, "--robots", &robots]);
    let table = stdout(&out);
    assert!(!out.status.success(), "{table}");
    let said = row(&table, "older");
    assert!(
        said.contains("FAILED: the robot's epuck-runtime is older than the controller's format, nothing changed"),
        "{table}"
    );
    assert!(said.contains("flash with --runtime"), "{table}");
    assert_eq!(std::fs::read(dir.join("controller.gfsm")).unwrap(), c1_bytes, "unchanged");
    drop(lab.servers);
    std::fs::remove_dir_all(&lab.dir).unwrap();
}

#[test]
fn a_robot_slow_to_wake_its_base_is_waited_for() {
    // Found by the twenty-first probe: a runtime whose status said "starting" for 3.5 s (the
    // base's wake-up may take 3.2 s by default) was stopped as one that "wrote no status in 3 s".
    let mut lab = Lab::new("slow-start");
    let port = lab.server("");
    let entries = vec![lab.entry("sleepy", 1, port)];
    let robots = lab.robots_file(&entries);
    let (c1, _, _) = controller(&lab.dir, "c1", C1);
    let runtime = epuck_runtime().display().to_string();
    let out = gianduja(&["flash", &c1, "--robots", &robots, "--runtime", &runtime]);
    assert!(out.status.success(), "{}", stdout(&out));
    let dir = lab.install_dir("sleepy");
    std::fs::rename(dir.join("epuck-runtime"), dir.join("epuck-runtime.real")).unwrap();
    let stand_in = "#!/bin/sh\nprintf 'robot = 1\\npid = %s\\nstate = \"starting\"\\n' $$ > status.toml\nsleep 3.5\nrm status.toml\n\
                    exec ./epuck-runtime.real \"$@\"\n";
    std::fs::write(dir.join("epuck-runtime"), stand_in).unwrap();
    std::fs::set_permissions(dir.join("epuck-runtime"), std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    let out = gianduja(&["swarm", "start", "--robots", &robots, "--in", "8", "--duration", "1"]);
    let table = stdout(&out);
    assert!(out.status.success(), "{table}{}", String::from_utf8_lossy(&out.stderr));
    assert!(row(&table, "sleepy").contains("pid "), "{table}");
    let started = Instant::now();
    while !processes_in(&dir).is_empty() {
        assert!(started.elapsed() < Duration::from_secs(30), "left running: {:?}", processes_in(&dir));
        std::thread::sleep(Duration::from_millis(100));
    }
    drop(lab.servers);
    std::fs::remove_dir_all(&lab.dir).unwrap();
}

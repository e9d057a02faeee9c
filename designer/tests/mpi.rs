//! `mpirun -n 3 gianduja design ... --mpi` on loopback: the same controller as one process, and
//! a dead rank stops the job with the design resumable to that same controller. Built only with
//! the `mpi` feature (`scripts/test.sh` runs it).
#![cfg(feature = "mpi")]

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{gianduja, temp_dir};

const BIN: &str = env!("CARGO_BIN_EXE_gianduja");

fn mpirun(ranks: usize) -> Command {
    let mut c = Command::new("mpirun");
    // Two cores here: more ranks than cores. As root, Open MPI wants to be told it is fine.
    c.args(["-n", &ranks.to_string(), "--oversubscribe"])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_btl", "self,vader,tcp");
    c
}

fn design_args(out: &Path) -> Vec<String> {
    ["design", "--mission", "stop", "--method", "gianduja", "--budget", "1350", "--seed", "3", "--threads", "1", "-o"]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The pid of MPI rank `rank` among `parent`'s children.
fn rank_pid(parent: u32, rank: usize) -> Option<u32> {
    let children = std::fs::read_to_string(format!("/proc/{parent}/task/{parent}/children")).ok()?;
    children.split_whitespace().filter_map(|p| p.parse::<u32>().ok()).find(|pid| {
        std::fs::read(format!("/proc/{pid}/environ"))
            .map(|env| env.split(|&b| b == 0).any(|v| v == format!("OMPI_COMM_WORLD_RANK={rank}").as_bytes()))
            .unwrap_or(false)
    })
}

#[test]
fn three_ranks_design_what_one_process_designs_and_survive_a_dead_rank_by_resuming() {
    let dir = temp_dir("mpi");
    let one = dir.join("one.gfsm");
    let args = design_args(&one);
    let single = gianduja(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(single.status.success(), "{}", text(&single));
    let reference = std::fs::read(&one).unwrap();

    // Three ranks: the same controller.
    let three = dir.join("three.gfsm");
    let out = mpirun(3).arg(BIN).args(design_args(&three)).arg("--mpi").output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("MPI: 3 ranks"), "{}", text(&out));
    assert_eq!(std::fs::read(&three).unwrap(), reference, "3 ranks designed another controller");

    // Kill rank 2 once the checkpoint exists: mpirun ends the job and says so.
    let cut = dir.join("cut.gfsm");
    let checkpoint = dir.join("cut.gfsm.checkpoint");
    let mut job = mpirun(3)
        .arg(BIN)
        .args(design_args(&cut))
        .arg("--mpi")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let victim = loop {
        assert!(started.elapsed() < Duration::from_secs(120), "no checkpoint appeared");
        assert!(job.try_wait().unwrap().is_none(), "the job ended before a rank could be killed");
        if checkpoint.exists()
            && let Some(pid) = rank_pid(job.id(), 2)
        {
            break pid;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(Command::new("kill").args(["-KILL", &victim.to_string()]).status().unwrap().success());
    let out = job.wait_with_output().unwrap();
    assert!(!out.status.success(), "the job went on without rank 2: {}", text(&out));
    let said = text(&out);
    assert!(said.contains("rank 2") || said.contains("signal 9"), "mpirun did not say what happened: {said}");
    assert!(!cut.exists(), "a controller was written by a broken job");
    // The checkpoint resumes, here in one process, to the controller of the uninterrupted design.
    let resumed = gianduja(&["design", "--resume", checkpoint.to_str().unwrap(), "--threads", "2"]);
    assert!(resumed.status.success(), "{}", text(&resumed));
    assert_eq!(std::fs::read(&cut).unwrap(), reference);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_experiment_spreads_its_designs_over_ranks() {
    let dir = temp_dir("mpi-experiment");
    let plan = dir.join("plan.toml");
    std::fs::write(
        &plan,
        "name = \"mpi\"\nmethods = [\"gianduja\"]\nmissions = [\"stop\"]\ndesigns = 3\nbudget = 1350\nseed = 9\nevaluations = 1\nmodels = [\"design\"]\n",
    )
    .unwrap();
    let spread = dir.join("spread");
    let out = mpirun(3)
        .arg(BIN)
        .args(["experiment", plan.to_str().unwrap(), "-o", spread.to_str().unwrap(), "--threads", "1", "--mpi"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("spread over 3 MPI ranks"), "{}", text(&out));
    // Design 1 alone, in one process, is the same as rank 1's.
    let alone = dir.join("alone");
    let out = gianduja(&["experiment", plan.to_str().unwrap(), "-o", alone.to_str().unwrap(), "--only", "1"]);
    assert!(out.status.success(), "{}", text(&out));
    let name = "0001-stop-gianduja-1";
    assert_eq!(
        std::fs::read(spread.join("designs").join(name).join("controller.gfsm")).unwrap(),
        std::fs::read(alone.join("designs").join(name).join("controller.gfsm")).unwrap()
    );
    for id in 0..3 {
        let d = spread.join("designs").join(format!("000{id}-stop-gianduja-{id}"));
        assert!(d.join("result.json").exists(), "{}", d.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

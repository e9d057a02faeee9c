//! What stops a run: SIGINT, SIGTERM and SIGHUP, every other signal that would otherwise end
//! the process without stopping the wheels (SIGUSR1, SIGUSR2, SIGQUIT, SIGALRM, SIGVTALRM,
//! SIGPROF, SIGXCPU, SIGXFSZ), and those that would freeze it with the wheels turning (Ctrl-Z's
//! SIGTSTP, and SIGTTIN and SIGTTOU from a terminal). Each raises [`STOP`]; the run loop then
//! stops the wheels and ends. (SIGKILL cannot be caught: `gianduja swarm start` runs the runtime under a supervisor
//! that calls `epuck-runtime stop-wheels` when it dies so, see docs/robot.md.)

use std::sync::atomic::{AtomicBool, Ordering};

use nix::sys::signal::{SigSet, Signal};

/// Raised by a signal.
pub(crate) static STOP: AtomicBool = AtomicBool::new(false);

/// Signals that end or stop a process by default, caught here beyond ctrlc's three.
const OTHERS: [Signal; 11] = [
    Signal::SIGUSR1,
    Signal::SIGUSR2,
    Signal::SIGQUIT,
    Signal::SIGALRM,
    Signal::SIGVTALRM,
    Signal::SIGPROF,
    Signal::SIGXCPU,
    Signal::SIGXFSZ,
    Signal::SIGTSTP,
    Signal::SIGTTIN,
    Signal::SIGTTOU,
];

/// Makes every catchable terminating or stopping signal raise [`STOP`]. Call it before any other thread
/// starts (threads inherit the signal mask). An error means a signal could end the run with the
/// wheels turning: the caller must not start the robot.
pub(crate) fn install() -> Result<(), String> {
    let mut others = SigSet::empty();
    for s in OTHERS {
        others.add(s);
    }
    others.thread_block().map_err(|e| format!("cannot block the terminating signals: {e}"))?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            while let Ok(signal) = others.wait() {
                tracing::warn!(signal = signal.as_str(), "signal received: stopping the robot");
                STOP.store(true, Ordering::SeqCst);
            }
        })
        .map_err(|e| format!("cannot start the signal thread: {e}"))?;
    ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst))
        .map_err(|e| format!("cannot install the SIGINT/SIGTERM handler: {e}"))
}

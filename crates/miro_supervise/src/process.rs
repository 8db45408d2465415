//! The worker process and signals: the worker is the same executable with the same arguments,
//! in a process group of its own, killed by the kernel when the supervisor dies
//! (`PR_SET_PDEATHSIG`); SIGINT/SIGTERM/SIGHUP to the supervisor are counted, for the main loop to
//! forward. The few libc calls are declared here (std links libc already; no extra crate).

use std::io;
use std::process::{Child, Command, ExitStatus};
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crate::{say, REASON_ENV, RESTARTS_ENV, WORKER_ENV};

mod sys {
    use std::os::raw::{c_int, c_ulong};

    // Linux numbering (the same on x86 and ARM).
    pub const SIGHUP: c_int = 1;
    pub const SIGINT: c_int = 2;
    pub const SIGTERM: c_int = 15;
    #[cfg(target_os = "linux")]
    pub const SIGKILL: c_int = 9;
    #[cfg(target_os = "linux")]
    pub const PR_SET_PDEATHSIG: c_int = 1;

    extern "C" {
        pub fn signal(sig: c_int, handler: usize) -> usize;
        pub fn kill(pid: i32, sig: c_int) -> c_int;
        #[cfg(target_os = "linux")]
        pub fn prctl(option: c_int, arg2: c_ulong, arg3: c_ulong, arg4: c_ulong, arg5: c_ulong) -> c_int;
    }
}

/// The signals the supervisor sends its worker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// Learners save their tables and exit.
    Int,
    Term,
}

static SIGNAL: AtomicI32 = AtomicI32::new(0);
static SIGNALS: AtomicUsize = AtomicUsize::new(0);

extern "C" fn on_signal(sig: std::os::raw::c_int) {
    SIGNAL.store(sig, Ordering::SeqCst);
    SIGNALS.fetch_add(1, Ordering::SeqCst);
}

/// From now on SIGINT, SIGTERM and SIGHUP are counted ([`signals`]), not fatal.
pub fn install_signal_handlers() {
    for sig in [sys::SIGINT, sys::SIGTERM, sys::SIGHUP] {
        // SAFETY: the handler only stores to atomics, which is async-signal-safe.
        unsafe {
            sys::signal(sig, on_signal as extern "C" fn(std::os::raw::c_int) as usize);
        }
    }
}

/// How many stop signals the supervisor got so far.
pub fn signals() -> usize {
    SIGNALS.load(Ordering::SeqCst)
}

/// The last stop signal's number (0 before the first).
pub fn last_signal() -> i32 {
    SIGNAL.load(Ordering::SeqCst)
}

/// The exit code a shell would report for `s` (128 + the signal for a killed process).
pub fn exit_code(s: ExitStatus) -> i32 {
    use std::os::unix::process::ExitStatusExt;
    match (s.code(), s.signal()) {
        (Some(c), _) => c,
        (None, Some(sig)) => 128 + sig,
        _ => 1,
    }
}

/// The exit code after a stop the supervisor asked for: dying of the signal it forwarded
/// (SIGINT, SIGTERM) is a clean stop.
pub fn stopped_code(s: ExitStatus) -> i32 {
    use std::os::unix::process::ExitStatusExt;
    match s.signal() {
        Some(sys::SIGINT | sys::SIGTERM) => 0,
        _ => exit_code(s),
    }
}

/// The running worker.
pub struct Worker {
    child: Child,
}

impl Worker {
    /// Starts this executable again, with its arguments, as the worker: [`WORKER_ENV`] set to
    /// the supervisor's pid, the restart count and reason in [`RESTARTS_ENV`], [`REASON_ENV`].
    pub fn spawn(restarts: u32, reason: &str) -> io::Result<Worker> {
        let exe = std::env::current_exe()?;
        let mut cmd = Command::new(exe);
        cmd.args(std::env::args_os().skip(1))
            .env(WORKER_ENV, std::process::id().to_string())
            .env(RESTARTS_ENV, restarts.to_string())
            .env(REASON_ENV, reason);
        {
            use std::os::unix::process::CommandExt;
            cmd.process_group(0);
            #[cfg(target_os = "linux")]
            // SAFETY: prctl is async-signal-safe; the closure allocates nothing.
            unsafe {
                cmd.pre_exec(|| {
                    // The worker dies with the supervisor (even a SIGKILLed one): an orphan left running
                    // would save its tables while its respawned successor saves them too.
                    sys::prctl(sys::PR_SET_PDEATHSIG, sys::SIGKILL as std::os::raw::c_ulong, 0, 0, 0);
                    Ok(())
                });
            }
        }
        Ok(Worker { child: cmd.spawn()? })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn signal(&self, stop: Stop) {
        let sig = match stop {
            Stop::Int => sys::SIGINT,
            Stop::Term => sys::SIGTERM,
        };
        // SAFETY: kill(2) on our own child's pid (not yet reaped: we hold the Child).
        unsafe {
            sys::kill(self.child.id() as i32, sig);
        }
    }

    pub fn kill(&mut self) {
        let _ = self.child.kill();
    }

    /// Its status, if it has exited.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Stops the worker: SIGINT, then SIGTERM after `grace`, then SIGKILL 2 s later. Returns its
    /// status (`None` if it could not be reaped). `name` is the node's, for the log.
    pub fn stop(mut self, grace: Duration, name: &str) -> Option<ExitStatus> {
        self.signal(Stop::Int);
        let start = Instant::now();
        let mut termed = false;
        loop {
            if let Some(s) = self.exited() {
                return Some(s);
            }
            if !termed && start.elapsed() > grace {
                say(name, &format!("the worker did not stop within {grace:?} of SIGINT: SIGTERM"));
                self.signal(Stop::Term);
                termed = true;
            }
            if start.elapsed() > grace + Duration::from_secs(2) {
                say(name, "the worker did not stop: SIGKILL");
                self.kill();
                return self.child.wait().ok();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

#[cfg(test)]
mod tests {
    use std::os::unix::process::ExitStatusExt;

    use super::*;

    /// A wait(2) status: exited with `code`, or killed by `signal`.
    fn exited(code: i32) -> ExitStatus {
        ExitStatus::from_raw(code << 8)
    }

    fn killed(signal: i32) -> ExitStatus {
        ExitStatus::from_raw(signal)
    }

    #[test]
    fn exit_codes_are_what_a_shell_reports() {
        assert_eq!(exit_code(exited(0)), 0);
        assert_eq!(exit_code(exited(101)), 101);
        assert_eq!(exit_code(killed(9)), 137);
        assert_eq!(exit_code(killed(sys::SIGINT)), 130);
    }

    #[test]
    fn dying_of_the_forwarded_signal_is_a_clean_stop() {
        assert_eq!(stopped_code(killed(sys::SIGINT)), 0);
        assert_eq!(stopped_code(killed(sys::SIGTERM)), 0);
        assert_eq!(stopped_code(killed(9)), 137, "a SIGKILL is not a clean stop");
        assert_eq!(stopped_code(exited(0)), 0);
        assert_eq!(stopped_code(exited(1)), 1);
    }
}

//! A node's state, shared by its callbacks and its main loop.

use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use miro_rl_core::time::{RosTime, WallTime};

use super::clock::*;

/// A node's state, shared by its callbacks and its main loop, with a condition variable the
/// main loop sleeps on until it is woken or its next deadline comes.
pub struct Shared<T>(Arc<(Mutex<T>, Condvar)>);

impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Shared(self.0.clone())
    }
}

impl<T> Shared<T> {
    pub fn new(state: T) -> Self {
        Shared(Arc::new((Mutex::new(state), Condvar::new())))
    }

    /// Takes the state. A lock poisoned by a panicking thread ends the node (see the module docs).
    pub fn lock(&self) -> MutexGuard<'_, T> {
        self.0 .0.lock().unwrap_or_else(|_| poisoned())
    }

    /// Wakes the main loop (a callback changed when it should next act).
    pub fn wake(&self) {
        self.0 .1.notify_all();
    }

    /// Serves a declared service: each request is answered by `on` with the state locked, then
    /// the main loop is woken.
    pub fn serve<S: rosrust::ServicePair>(
        &self,
        spec: &crate::iface::Spec<S>,
        on: impl Fn(&mut T, S::Request) -> S::Response + Send + Sync + 'static,
    ) -> Result<rosrust::Service, super::NodeError>
    where
        T: Send + 'static,
    {
        let me = self.clone();
        let name = spec.resolve("");
        rosrust::service::<S, _>(&name, move |req| {
            let answer = on(&mut me.lock(), req);
            me.wake();
            Ok(answer)
        })
        .map_err(|e| super::NodeError::Advertise { topic: name.clone(), source: Box::new(e) })
    }

    /// Subscribes to a declared topic: each message is handed to `on` with the state locked,
    /// then the main loop is woken (its deadlines may have moved).
    pub fn subscribe<M: rosrust::Message>(
        &self,
        spec: &crate::iface::Spec<M>,
        robot: &str,
        queue: usize,
        on: impl Fn(&mut T, M) + Send + 'static,
    ) -> Result<rosrust::Subscriber, super::NodeError>
    where
        T: Send + 'static,
    {
        let me = self.clone();
        super::subscribe(spec, robot, queue, move |m| {
            on(&mut me.lock(), m);
            me.wake();
        })
    }

    /// Releases the state until [`Self::wake`] or `until` (`None`: until woken).
    pub fn wait<'a>(&'a self, guard: MutexGuard<'a, T>, until: Option<Instant>) -> MutexGuard<'a, T> {
        let cv = &self.0 .1;
        match until {
            None => cv.wait(guard).unwrap_or_else(|_| poisoned()),
            Some(t) => {
                cv.wait_timeout(guard, t.saturating_duration_since(Instant::now())).unwrap_or_else(|_| poisoned()).0
            }
        }
    }

    /// Releases the state until [`Self::wake`], or ROS time `ros` (seconds), or the instant
    /// `wall`, whichever comes first (`None`: no such deadline); under sim time it returns after
    /// at most [`SIM_SLICE`] while a ROS deadline is set, so the caller, which re-checks its
    /// deadlines after every return anyway, follows `/clock` without a busy loop.
    pub fn wait_until<'a>(
        &'a self,
        guard: MutexGuard<'a, T>,
        ros: Option<f64>,
        wall: Option<Instant>,
    ) -> MutexGuard<'a, T> {
        let slice = if sim_time() { SIM_SLICE } else { WALL_SLICE };
        let ros = ros.map(|t| Duration::from_secs_f64((t - ros_time().secs()).clamp(0.0, 3600.0)).min(slice));
        let wall = wall.map(|t| t.saturating_duration_since(Instant::now()));
        let cv = &self.0 .1;
        match ros.into_iter().chain(wall).min() {
            None => cv.wait(guard).unwrap_or_else(|_| poisoned()),
            Some(d) => cv.wait_timeout(guard, d).unwrap_or_else(|_| poisoned()).0,
        }
    }

    /// [`Self::wait_until`] on typed deadlines: ROS time `ros`, wall time `wall` on `clock`.
    pub fn wait_for<'a>(
        &'a self,
        guard: MutexGuard<'a, T>,
        ros: Option<RosTime>,
        wall: Option<WallTime>,
        clock: &Clock,
    ) -> MutexGuard<'a, T> {
        self.wait_until(guard, ros.map(RosTime::secs), wall.map(|t| clock.instant_at(t)))
    }

    /// Wakes the main loop when rosrust shuts down (SIGINT, `rosnode kill`), so a loop that
    /// sleeps until its next deadline still stops at once.
    pub fn wake_on_shutdown(&self)
    where
        T: Send + 'static,
    {
        let me = self.clone();
        std::thread::spawn(move || {
            rosrust::spin();
            me.wake();
        });
    }
}

fn poisoned() -> ! {
    rosrust::ros_err!("a callback panicked while it held the node's state: exiting without saving");
    std::thread::sleep(Duration::from_millis(200));
    std::process::exit(101)
}

//! Publishing and subscribing through declared topics; refused inputs; service replies.

use std::error::Error;
use std::fmt::Display;
use std::sync::atomic::{AtomicU64, Ordering};

use miro_rl_core::error::Chain;

use super::NodeError;

/// A publisher that knows its topic and reports failed sends (see the module docs).
pub struct Topic<T: rosrust::Message> {
    publisher: rosrust::Publisher<T>,
    name: String,
    failures: AtomicU64,
}

impl<T: rosrust::Message> Topic<T> {
    pub fn new(name: &str, queue: usize) -> Result<Self, NodeError> {
        let publisher = rosrust::publish(name, queue)
            .map_err(|e| NodeError::Advertise { topic: name.to_string(), source: Box::new(e) })?;
        Ok(Topic { publisher, name: name.to_string(), failures: AtomicU64::new(0) })
    }

    /// The publisher of a declared topic (`crate::iface::topics`), latched when it says so;
    /// `robot` places MiRo-E's own topics under `/<robot>/`.
    pub fn declared(spec: &crate::iface::Spec<T>, robot: &str, queue: usize) -> Result<Self, NodeError> {
        let mut t = Self::new(&spec.resolve(robot), queue)?;
        t.publisher.set_latching(spec.latched);
        Ok(t)
    }

    /// A latched topic: a subscriber that connects later gets the last message at once.
    pub fn latched(name: &str) -> Result<Self, NodeError> {
        let mut t = Self::new(name, 10)?;
        t.publisher.set_latching(true);
        Ok(t)
    }

    /// How many subscribers are connected (publish what is costly to make only when someone listens).
    pub fn subscribers(&self) -> usize {
        self.publisher.subscriber_count()
    }

    pub fn send(&self, msg: T) {
        if let Err(e) = self.publisher.send(msg) {
            let n = self.failures.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_power_of_two() {
                rosrust::ros_warn!("cannot publish on {}: {} ({n} failed so far)", self.name, Chain(&e));
            }
        }
    }
}

/// Subscribes to a declared topic (`crate::iface::topics`); `robot` places MiRo-E's own topics
/// under `/<robot>/`.
pub fn subscribe<T: rosrust::Message>(
    spec: &crate::iface::Spec<T>,
    robot: &str,
    queue: usize,
    callback: impl Fn(T) + Send + 'static,
) -> Result<rosrust::Subscriber, NodeError> {
    let name = spec.resolve(robot);
    rosrust::subscribe(&name, queue, callback)
        .map_err(|e| NodeError::Advertise { topic: name.clone(), source: Box::new(e) })
}

/// Inputs a node refused: counted (the count goes into its status) and warned about, at most
/// once every 5 s.
#[derive(Debug, Default)]
pub struct Refusals {
    count: u64,
}

impl Refusals {
    pub fn refuse(&mut self, what: impl Display) {
        self.count += 1;
        rosrust::ros_warn_throttle!(5.0, "ignoring {what} ({} refused so far)", self.count);
    }

    pub fn count(&self) -> u64 {
        self.count
    }
}

/// `std_srvs/Trigger` response; an error is reported with its causes.
pub fn trigger<E: Error + 'static>(result: Result<String, E>) -> crate::msgs::std_srvs::TriggerRes {
    match result {
        Ok(message) => crate::msgs::std_srvs::TriggerRes { success: true, message },
        Err(e) => crate::msgs::std_srvs::TriggerRes { success: false, message: Chain(&e).to_string() },
    }
}

/// `std_srvs/SetBool` response.
pub fn set_bool(message: String) -> crate::msgs::std_srvs::SetBoolRes {
    crate::msgs::std_srvs::SetBoolRes { success: true, message }
}

/// Logs how a save went: `what: <message>` at info level, or `what: save failed: <causes>` as a
/// warning (a periodic save, the save at shutdown).
pub fn log_save<E: Error + 'static>(what: &str, saved: Result<String, E>) {
    match saved {
        Ok(m) => {
            rosrust::ros_info!("{what}: {m}");
        }
        Err(e) => {
            rosrust::ros_warn!("{what}: save failed: {}", Chain(&e));
        }
    }
}

//! The miro_rl ROS 1 nodes. Each binary in `src/bin/` is a thin shell that wires topics,
//! params and services to the sans-IO cores (`miro_rl_core`, `miro_e`); what they share is here.

pub mod bridge;
pub mod common;
pub mod iface;
pub mod learner_msgs;
pub mod msgs;
pub mod worker;

/// The supervisor every node runs under (its own crate: no ROS); [`worker`] is the node side.
pub use miro_supervise as supervise;

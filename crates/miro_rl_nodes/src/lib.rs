//! The miro_rl ROS 1 nodes. Each binary in `src/bin/` is a thin shell that wires topics,
//! params and services to the sans-IO cores (`miro_rl_core`, `miro_e`); what they share is here.

pub mod common;
pub mod iface;
pub mod learner_msgs;
pub mod msgs;
pub mod supervise;

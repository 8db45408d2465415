//! The battery_learner node's interface: its parameter struct and the topics and services it uses.

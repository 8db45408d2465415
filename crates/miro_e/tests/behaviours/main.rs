//! The closed-loop behaviours and the safety layer against the tiny kinematic world in
//! `miro_e::sim`: percepts computed from where things are, the body integrating the frames.
//!
//! By concern: [`rig`] steps the controller and the world together; `seek` (track ball, detect
//! face), `sound` (respond to sound, percepts placed in time), `safety` (cliffs, walls, stale
//! streams), `dock` (go to dock round obstacles) and `inputs` (bad percepts, colours, limits).

mod dock;
mod inputs;
mod rig;
mod safety;
mod seek;
mod sound;

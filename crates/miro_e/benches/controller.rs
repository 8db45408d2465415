//! Cost of one control tick (the inputs of one 50 Hz tick handed over, then `control`) for each
//! behaviour, with the loop closed through `miro_e::sim` (the sim's own cost is not counted).
//!
//! Run: `cargo bench -p miro_e --bench controller`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use miro_e::behaviour::{Behaviour, Pose};
use miro_e::controller::{Controller, ControllerConfig, Event, Input};
use miro_e::sim::{Mover, Obstacle, Sim, SimConfig};
use miro_rl_core::time::{RosTime, WallTime};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const DT: f64 = 0.02;

fn run(b: Behaviour, ticks: u64) -> (Duration, u64) {
    let mut ctl = Controller::new(ControllerConfig::default()).unwrap();
    let mut sim = Sim::new(SimConfig::default(), Pose { x: 1.5, y: 0.3, theta: 2.5 });
    sim.ball = Some(Mover { x: 0.5, y: 0.8, vx: 0.05, vy: -0.03 });
    sim.face = Some(Mover { x: 0.0, y: 1.5, vx: 0.2, vy: 0.0 });
    sim.obstacles.push(Obstacle { x: 0.8, y: 0.1, radius: 0.15 });
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut events: Vec<Event> = Vec::with_capacity(64);
    let mut spent = Duration::ZERO;
    let mut inputs = 0;
    let mut t = 0.0;
    let start = Instant::now();
    ctl.handle(Input::SetBehaviour(b), WallTime::from_secs(t), &mut events);
    spent += start.elapsed();
    for tick in 0..ticks {
        // Gather this tick's inputs outside the timed part (the sim's robot time and the wall
        // clock run together here).
        let (stamp, now) = (RosTime::from_secs(t), WallTime::from_secs(t));
        let mut batch = vec![
            Input::Odom(sim.odom(stamp)),
            Input::Joints(sim.joint_reading(stamp)),
            Input::Cliff(sim.cliff(stamp)),
            Input::Sonar(sim.sonar(stamp)),
        ];
        if tick % 3 == 0 {
            batch.extend(sim.ball_percept(stamp, &mut rng).map(Input::Ball));
            batch.extend(sim.face_percept(stamp, &mut rng).map(Input::Face));
        }
        if tick % 200 == 0 {
            batch.push(Input::Sound(sim.sound_from(-1.0, (tick as f64).sin(), stamp)));
        }
        batch.push(Input::Tick);
        inputs += batch.len() as u64;
        let start = Instant::now();
        for i in batch {
            ctl.handle(i, now, &mut events);
        }
        let frame = ctl.control(now);
        spent += start.elapsed();
        black_box(&events);
        events.clear();
        sim.step(&frame, DT);
        t += DT;
        // Keep the ball and the face in the room.
        if tick % 1000 == 999 {
            sim.ball = Some(Mover { x: sim.pose.x + 0.8, y: sim.pose.y, vx: -0.05, vy: 0.04 });
            sim.face.as_mut().unwrap().vx *= -1.0;
        }
    }
    (spent, inputs)
}

fn main() {
    // Best of 5 repetitions: the machine is shared, the minimum is the cost without interference.
    let (ticks, reps) = (40_000, 5);
    println!("miro_e controller: cost per 50 Hz control tick (all of one tick's inputs handled, then control)");
    println!("best of {reps} x {ticks} ticks; median in brackets");
    println!(
        "{:<18} {:>10} {:>10} {:>12} {:>14} {:>16}",
        "behaviour", "ns/tick", "(median)", "inputs/tick", "% core @50Hz", "Pi 3B+ est. %"
    );
    for b in Behaviour::ALL {
        run(b, 5_000); // warm up
        let mut ns = vec![];
        let mut per = 0.0;
        for _ in 0..reps {
            let (spent, inputs) = run(b, ticks);
            ns.push(spent.as_nanos() as f64 / ticks as f64);
            per = inputs as f64 / ticks as f64;
        }
        ns.sort_by(f64::total_cmp);
        let best = ns[0];
        let share = best * 50.0 / 1e9 * 100.0;
        println!(
            "{:<18} {:>10.0} {:>10.0} {:>12.2} {:>14.4} {:>9.3}-{:.3}",
            b.label(),
            best,
            ns[reps / 2],
            per,
            share,
            share * 10.0,
            share * 20.0
        );
    }
}

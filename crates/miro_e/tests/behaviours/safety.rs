//! Cliffs, walls and stale streams: the safety layer stops what the behaviours ask for.

use super::rig::*;

/// A 1.2 m square table centred on the origin.
fn table() -> Vec<Edge> {
    vec![
        Edge { x: 0.6, y: 0.0, nx: 1.0, ny: 0.0 },
        Edge { x: -0.6, y: 0.0, nx: -1.0, ny: 0.0 },
        Edge { x: 0.0, y: 0.6, nx: 0.0, ny: 1.0 },
        Edge { x: 0.0, y: -0.6, nx: 0.0, ny: -1.0 },
    ]
}

#[test]
fn driving_at_a_table_edge_stops_before_it_every_time() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let behaviours = [Behaviour::GoToDock, Behaviour::TrackBall, Behaviour::Play];
    let (mut worst_centre, mut worst_sensor) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut met = [0usize; 3];
    for run in 0..150 {
        let k = run % 3;
        let b = behaviours[k];
        let mut cfg = ControllerConfig::default();
        cfg.dock.speed = rng.gen_range(0.05..=0.4);
        cfg.ball.max_speed = rng.gen_range(0.05..=0.4);
        cfg.ball.speed_gain = rng.gen_range(0.5..3.0);
        // Somewhere off the table, 1-2 m out.
        let a = rng.gen_range(-PI..PI);
        let far = rng.gen_range(1.0..2.0);
        cfg.dock.x = far * a.cos();
        cfg.dock.y = far * a.sin();
        let spread = if b == Behaviour::Play { 0.45 } else { 0.3 };
        let start = Pose {
            x: rng.gen_range(-spread..spread),
            y: rng.gen_range(-spread..spread),
            theta: rng.gen_range(-PI..PI),
        };
        let mut rig = Rig::new(cfg, start);
        rig.rng = Xoshiro256PlusPlus::seed_from_u64(run as u64);
        rig.dt = [0.02, 0.025, 1.0 / 30.0, 0.05][rng.gen_range(0..4)];
        rig.camera_every = 1 + (0.06 / rig.dt) as u64;
        rig.sim.edges = table();
        rig.sim.ball = Some(Mover::at(far * a.cos(), far * a.sin()));
        rig.set(b);
        let mut met_edge = false;
        // Where the cliff sensors were when the reading the frame acts on was taken.
        let mut before = rig.sim.sensor_beyond();
        rig.run(30.0, |r, c| {
            worst_centre = worst_centre.max(r.sim.centre_beyond());
            assert!(
                c.linear <= 0.0 || before.iter().all(|d| *d <= 1e-9),
                "run {run} ({b:?}): forward at {} m/s with a cliff sensor {:?} m beyond the edge",
                c.linear,
                before
            );
            before = r.sim.sensor_beyond();
            worst_sensor = worst_sensor.max(before[0].max(before[1]));
            met_edge |= r.ctl.safety().gate(r.now()).cliff;
        });
        met[k] += usize::from(met_edge);
        assert!(rig.sim.centre_beyond() < 0.0, "run {run} ({b:?}): off the table");
    }
    println!(
        "worst centre {worst_centre:.3} m, worst cliff sensor {worst_sensor:.3} m beyond the edge; \
         runs that met an edge (of 50): go_to_dock {}, track_ball {}, play {}",
        met[0], met[1], met[2]
    );
    // The wheels stay on the table with room to spare (turning in place at the edge may swing a
    // cliff sensor, which is under the front, out over it: forward motion never follows).
    assert!(worst_centre < -0.03, "the centre came within {} m of the edge", -worst_centre);
    assert!(met[0] >= 45 && met[1] >= 45 && met[2] >= 10, "too few runs met an edge: the test does not test: {met:?}");
}

#[test]
fn with_blind_cliff_sensors_the_same_drives_go_off_the_table() {
    // The control experiment for the test above: the scenario does drive at edges.
    let mut off = 0;
    for run in 0..20 {
        let a = -PI + 2.0 * PI * f64::from(run) / 20.0;
        let mut cfg = ControllerConfig::default();
        cfg.dock.x = 1.5 * a.cos();
        cfg.dock.y = 1.5 * a.sin();
        let mut rig = Rig::new(cfg, Pose::default());
        rig.sim.edges = table();
        rig.blind_cliff = true;
        rig.set(Behaviour::GoToDock);
        let mut went_off = false;
        rig.run(15.0, |r, _| went_off |= r.sim.centre_beyond() > 0.0);
        off += usize::from(went_off);
    }
    assert_eq!(off, 20, "only {off} of 20 blind drives went over the edge");
}

#[test]
fn a_wall_stops_the_approach() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for run in 0..40 {
        let mut cfg = ControllerConfig::default();
        cfg.ball.max_speed = rng.gen_range(0.1..=0.4);
        cfg.ball.speed_gain = 3.0;
        let mut rig = Rig::new(cfg, Pose { x: 0.0, y: 0.0, theta: rng.gen_range(-0.3..0.3) });
        // A glass wall 0.7 m ahead, the ball seen through it 1.2 m out.
        rig.sim.walls = vec![Wall { x0: 0.7, y0: -2.0, x1: 0.7, y1: 2.0 }];
        rig.sim.ball = Some(Mover::at(1.3, rng.gen_range(-0.4..0.4)));
        rig.set(Behaviour::TrackBall);
        let mut closest = f64::INFINITY;
        rig.run(15.0, |r, _| closest = closest.min(0.7 - r.sim.camera_point().0));
        assert!(closest > 0.09 && closest < 0.16, "run {run}: the sonar's head came {closest} m from the wall");
        (lo, hi) = (lo.min(closest), hi.max(closest));
        assert!(rig.last.unwrap().linear < 1e-3, "stopped: {:?}", rig.last);
        assert!(
            rig.events.iter().any(|e| matches!(e.1, Event::Safety(SafetyEvent::Obstacle { .. })))
                || rig.ctl.safety().gate(rig.now()).forward < 0.2
        );
    }
    println!("closest approach of the sonar to the wall over 40 runs: {lo:.3}..{hi:.3} m");
}

#[test]
fn a_stale_stream_stops_the_wheels_within_the_configured_time() {
    for stream in Stream::ALL {
        for stale_after in [0.2, 0.5] {
            let mut cfg = ControllerConfig::default();
            cfg.safety.stale_after = stale_after;
            let mut rig = Rig::new(cfg, Pose::default());
            rig.set(Behaviour::Play);
            rig.run(2.0, |_, c| assert!(c.linear > 0.0 || c.angular != 0.0));
            let quiet_from = rig.t;
            rig.feed[stream as usize] = false;
            let mut stopped_at = None;
            rig.run(2.0, |r, c| {
                let moving = c.linear != 0.0 || c.angular != 0.0;
                if !moving && stopped_at.is_none() {
                    stopped_at = Some(r.t - r.dt);
                }
                if stopped_at.is_some() {
                    assert!(!moving, "{stream:?}: moved again while stale");
                }
            });
            let stopped_at = stopped_at.expect("stopped");
            let delay = stopped_at - quiet_from;
            // The last reading came one tick before quiet_from.
            assert!(delay <= stale_after + 1e-9, "{stream:?}: stopped {delay} s after going quiet");
            assert!(delay >= stale_after - 0.02 - 1e-9, "{stream:?}: stopped early, {delay} s");
            let said = rig.events.iter().find_map(|(t, e)| match e {
                Event::Safety(SafetyEvent::Stale { stream: s, .. }) if *s == stream && *t > quiet_from => Some(*t),
                _ => None,
            });
            assert!(said.is_some_and(|t| (t - stopped_at).abs() < 0.021), "{stream:?}: {said:?} vs {stopped_at}");
            rig.feed[stream as usize] = true;
            rig.run(0.1, |_, _| {});
            assert!(rig.last.unwrap().linear > 0.0, "moves again when the stream is back");
            assert!(rig.events.iter().any(|e| e.1 == Event::Safety(SafetyEvent::Recovered { stream })));
        }
    }
}

#[test]
fn nothing_moves_before_every_stream_has_arrived() {
    let mut rig = Rig::new(ControllerConfig::default(), Pose::default());
    rig.feed = [false; 3];
    rig.set(Behaviour::Play);
    rig.run(1.0, |_, c| assert_eq!((c.linear, c.angular), (0.0, 0.0)));
    let stale: Vec<_> = rig
        .events
        .iter()
        .filter_map(|e| match e.1 {
            Event::Safety(SafetyEvent::Stale { stream, age: None }) => Some(stream),
            _ => None,
        })
        .collect();
    assert_eq!(stale, Stream::ALL.to_vec());
}

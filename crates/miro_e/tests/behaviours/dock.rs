//! Go to dock: round obstacles and walls, a blocked way reported, never pushed into.

use super::rig::*;

fn dock_round(
    obstacles: Vec<Obstacle>,
    walls: Vec<Wall>,
    start: Pose,
    secs: f64,
    mut each: impl FnMut(&mut Rig),
) -> (Rig, f64, bool) {
    let cfg = ControllerConfig { dock: DockConfig { x: 0.0, y: 0.0, radius: 0.12, speed: 0.2 }, ..Default::default() };
    let mut rig = Rig::new(cfg, start);
    rig.sim.obstacles = obstacles;
    rig.sim.walls = walls;
    rig.set(Behaviour::GoToDock);
    let mut clearance = f64::INFINITY;
    let mut docked = false;
    let end = rig.t + secs;
    while rig.t < end && !docked {
        rig.step();
        each(&mut rig);
        clearance = clearance.min(rig.sim.clearance());
        docked = rig.ctl.at_dock();
    }
    (rig, clearance, docked)
}

#[test]
fn going_to_the_dock_gets_round_an_obstacle_and_backs_off_one_that_appears() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut backed = 0;
    for run in 0..40 {
        let r = rng.gen_range(0.08..0.2);
        let sudden = run % 2 == 1;
        let o = Obstacle { x: rng.gen_range(0.6..0.9), y: rng.gen_range(-0.08..0.08), radius: r };
        let start = Pose { x: 1.6, y: rng.gen_range(-0.1..0.1), theta: PI + rng.gen_range(-0.3..0.3) };
        let (mut widest, mut dropped) = (0.0f64, false);
        // Half the runs: the obstacle is put down 0.15 m in front of the robot as it passes
        // x = 1.1 (someone puts a box down), too late to steer round.
        let (rig, clearance, docked) = dock_round(if sudden { vec![] } else { vec![o] }, vec![], start, 90.0, |rig| {
            widest = widest.max(rig.sim.pose.y.abs());
            if sudden && !dropped && rig.sim.pose.x < 1.1 {
                dropped = true;
                let (cx, cy) = rig.sim.camera_point();
                let th = rig.sim.pose.theta;
                let d = 0.12 + r;
                rig.sim.obstacles.push(Obstacle { x: cx + d * th.cos(), y: cy + d * th.sin(), radius: r });
            }
        });
        assert!(docked, "run {run}: not at the dock after 90 s, at {:?}; {:?}", rig.sim.pose, rig.outcomes());
        assert!(clearance > 0.1, "run {run}: came within {clearance} m of the obstacle");
        let acts: Vec<_> = rig.activities().into_iter().map(|a| a.1).collect();
        let avoided = acts.contains(&Activity::AvoidingObstacle);
        backed += usize::from(avoided);
        if sudden {
            assert!(avoided, "run {run}: a box put down in front must be backed away from: {acts:?}");
        }
        assert!(widest > 0.15, "run {run}: went round, not through: widest |y| {widest}");
        assert_eq!(rig.outcomes().last().unwrap().1, success(Behaviour::GoToDock, Success::DockReached));
    }
    println!("{backed} of 40 runs backed off");
}

#[test]
fn going_to_the_dock_gets_round_a_wall() {
    let wall = Wall { x0: 0.7, y0: -0.35, x1: 0.7, y1: 0.35 };
    let (rig, clearance, docked) = dock_round(vec![], vec![wall], Pose { x: 1.5, y: 0.05, theta: PI }, 120.0, |_| {});
    assert!(docked, "at {:?}: {:?}", rig.sim.pose, rig.outcomes());
    assert!(clearance > 0.08, "{clearance}");
}

#[test]
fn going_to_the_dock_reports_a_blocked_way_and_never_pushes_into_it() {
    // Boxed in: walls all round.
    let walls = vec![
        Wall { x0: 0.5, y0: -0.5, x1: 0.5, y1: 0.5 },
        Wall { x0: -0.5, y0: -0.5, x1: -0.5, y1: 0.5 },
        Wall { x0: -0.5, y0: 0.5, x1: 0.5, y1: 0.5 },
        Wall { x0: -0.5, y0: -0.5, x1: 0.5, y1: -0.5 },
    ];
    let cfg = ControllerConfig { dock: DockConfig { x: 2.0, y: 0.0, ..Default::default() }, ..Default::default() };
    let mut rig = Rig::new(cfg, Pose::default());
    rig.sim.walls = walls;
    rig.set(Behaviour::GoToDock);
    let mut clearance = f64::INFINITY;
    rig.run(90.0, |r, _| clearance = clearance.min(r.sim.clearance()));
    assert!(clearance > 0.1, "{clearance}");
    assert!(rig.activities().iter().any(|a| a.1 == Activity::AvoidingObstacle), "backed off");
    assert!(rig.outcomes().contains(&(rig.outcomes()[0].0, failure(Behaviour::GoToDock, Failure::DockBlocked))));
    assert_eq!(rig.outcomes().len(), 1);
}

#[test]
fn go_to_dock_gets_there_in_the_open() {
    let (rig, _, docked) = dock_round(vec![], vec![], Pose { x: 1.5, y: -0.8, theta: 2.0 }, 60.0, |_| {});
    assert!(docked, "{:?}", rig.sim.pose);
    assert!(!rig.activities().iter().any(|a| a.1 == Activity::AvoidingObstacle));
}

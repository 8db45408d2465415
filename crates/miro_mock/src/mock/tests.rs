use super::*;

fn w(secs: f64) -> WallTime {
    WallTime::from_secs(secs)
}

fn r(secs: f64) -> RosTime {
    RosTime::from_secs(secs)
}

fn alice() -> Persona {
    serde_yaml::from_str(include_str!("../../../../config/persona_alice.yaml")).unwrap()
}

fn mock_with(battery: BatteryModel, world: &RoomConfig, personas: Vec<Persona>) -> Mock {
    let start = Pose { x: 0.3, y: 0.0, theta: 0.0 };
    Mock::new(battery, DockConfig::default(), start, personas, UserSchedule::default(), world, 7)
}

fn mock() -> Mock {
    mock_with(BatteryModel::default(), &RoomConfig::default(), vec![])
}

/// Runs `seconds` of 50 Hz ticks from wall time `from`; the frames.
fn run(m: &mut Mock, from: f64, seconds: f64, mut each: impl FnMut(&mut Mock, f64)) -> Vec<Frame> {
    let dt = 0.02;
    let n = (seconds / dt).round() as usize;
    (1..=n)
        .map(|k| {
            let now = from + k as f64 * dt;
            each(m, now);
            m.step(w(now), r(1000.0 + now), dt, false)
        })
        .collect()
}

#[test]
fn the_body_follows_cmd_vel_and_stops_when_the_commands_stop() {
    let mut m = mock();
    let frames = run(&mut m, 0.0, 1.0, |m, now| m.cmd_vel(0.2, 0.0, w(now)));
    let last = frames.last().unwrap();
    assert!((last.pose.x - 0.5).abs() < 0.01, "{:?}", last.pose);
    assert_eq!(last.linear, 0.2);
    // No command for over half a second: stopped.
    let frames = run(&mut m, 1.0, 1.0, |_, _| {});
    assert_eq!(frames.last().unwrap().linear, 0.0);
    // Commands past MiRo-E's limits are clipped.
    m.cmd_vel(5.0, 0.0, w(2.0));
    assert!(m.body.linear < 0.5, "{}", m.body.linear);
}

#[test]
fn the_battery_drains_and_its_flags_say_when_it_is_low() {
    let fast = BatteryModel { run_time: 10.0, noise: 0.0, ..BatteryModel::default() };
    let mut m = mock_with(fast, &RoomConfig::default(), vec![]);
    let first = m.step(w(0.02), r(1.0), 0.02, false);
    assert_eq!(first.flags, FLAG_SIMULATOR);
    assert!((first.voltage - 5.4).abs() < 0.01 && !first.charging);
    // 10 s at full effort is flat; standing still drains at half: 20 s.
    let frames = run(&mut m, 0.0, 25.0, |_, _| {});
    let last = frames.last().unwrap();
    assert_eq!(last.charge, 0.0);
    assert!((last.voltage - 4.0).abs() < 1e-9);
    assert_eq!(last.flags, FLAG_SIMULATOR | FLAG_LOW_BATTERY);
    let low = frames.iter().position(|f| f.flags & FLAG_LOW_BATTERY != 0).unwrap();
    assert!((frames[low].voltage - LOW_BATTERY_VOLTAGE).abs() < 0.01, "{}", frames[low].voltage);
    assert!(m.summary().contains("flat_seconds="), "{}", m.summary());
}

#[test]
fn at_the_dock_it_charges_only_when_docked() {
    let b = BatteryModel { initial_charge: 0.5, charge_time: 100.0, noise: 0.0, ..BatteryModel::default() };
    let mut m = mock_with(b, &RoomConfig::default(), vec![]);
    m.teleport(0.0, 0.0, 0.0, w(0.0)).unwrap();
    // Standing on the dock but playing: no charge.
    let frames = run(&mut m, 0.0, 2.0, |_, _| {});
    assert!(frames.iter().all(|f| !f.charging) && frames.last().unwrap().charge < 0.5);
    // Asked for a charge (behaviour docked): it charges.
    m.motion_state("docked", 1, w(2.0));
    let before = m.body.charge;
    let frames = run(&mut m, 2.0, 2.0, |_, _| {});
    assert!(frames.iter().all(|f| f.charging));
    assert!(frames.last().unwrap().charge > before);
    assert!(m.summary().contains("at_dock=true"), "{}", m.summary());
    // An unknown behaviour label changes nothing.
    m.motion_state("dancing", 2, w(4.0));
    assert!(m.body.plugged);
}

#[test]
fn control_arrays_are_checked_and_refusals_counted() {
    let mut m = mock();
    m.control_joints(&[0.0, 0.5, 0.3, 0.1]).unwrap();
    assert_eq!(m.joints[2], 0.3);
    // Far past the yaw's range: clamped.
    m.control_joints(&[0.0, 0.5, 9.0, 0.1]).unwrap();
    assert!(m.joints[2] < 1.0, "{:?}", m.joints);
    let kept = m.joints;
    assert!(m.control_joints(&[0.0; 3]).is_err());
    assert_eq!(m.joints, kept, "a refused array moves nothing");
    assert!(m.cosmetic(COSMETIC_LEN).is_ok() && m.illum(ILLUM_LEN).is_ok());
    assert!(m.cosmetic(2).is_err() && m.illum(7).is_err());
    assert_eq!(m.refused(), 3);
    assert!(m.summary().contains("rejected_controls=3"), "{}", m.summary());
}

#[test]
fn teleport_moves_and_stops_the_body_and_refuses_nan() {
    let mut m = mock();
    m.cmd_vel(0.2, 0.0, w(0.0));
    m.teleport(1.0, -1.0, 0.5, w(0.1)).unwrap();
    assert_eq!(m.body.pose, Pose { x: 1.0, y: -1.0, theta: 0.5 });
    assert_eq!((m.body.linear, m.body.angular), (0.0, 0.0));
    assert!(matches!(m.teleport(f64::NAN, 0.0, 0.0, w(0.2)), Err(Refusal::Teleport { .. })));
    assert!(m.teleport(0.0, f64::INFINITY, 0.0, w(0.2)).is_err());
    assert_eq!(m.body.pose.x, 1.0);
    assert_eq!(m.refused(), 2);
}

#[test]
fn the_ball_can_be_moved_taken_away_and_is_reported_when_due() {
    let world: RoomConfig = serde_yaml::from_str("ball: {x: 0.9, y: 0.3}").unwrap();
    let mut m = mock_with(BatteryModel::default(), &world, vec![]);
    let f = m.step(w(0.02), r(1.0), 0.02, false);
    assert_eq!(f.world_ball, Some([0.9, 0.3]));
    assert_eq!(f.ball, None, "no percept when none is due");
    let f = m.step(w(0.04), r(1.02), 0.02, true);
    assert!(matches!(f.ball, Some(Some(_))), "the ball ahead is in view: {:?}", f.ball);
    m.set_ball(&[0.5, -0.5]).unwrap();
    assert_eq!(m.step(w(0.06), r(1.04), 0.02, false).world_ball, Some([0.5, -0.5]));
    m.set_ball(&[]).unwrap();
    let f = m.step(w(0.08), r(1.06), 0.02, true);
    assert_eq!((f.world_ball, f.ball), (None, Some(None)));
    assert!(m.set_ball(&[1.0]).is_err() && m.set_ball(&[f32::NAN, 0.0]).is_err());
    assert_eq!(m.refused(), 2);
}

#[test]
fn paused_streams_are_in_the_frame() {
    let mut m = mock();
    assert_eq!(m.pause("odom,battery").unwrap(), Paused { odom: true, battery: true, ..Paused::default() });
    assert!(m.step(w(0.02), r(1.0), 0.02, false).paused.odom);
    assert!(m.pause("nonsense").is_err());
    assert!(m.paused.odom, "a refused pause list changes nothing");
    m.pause("").unwrap();
    assert_eq!(m.step(w(0.04), r(1.0), 0.02, false).paused, Paused::default());
}

#[test]
fn over_the_edge_the_body_falls_and_stays_down_until_teleported() {
    let world: RoomConfig = serde_yaml::from_str("edges: [{x: 0.6, y: 0, nx: 1, ny: 0}]").unwrap();
    let mut m = mock_with(BatteryModel::default(), &world, vec![]);
    let frames = run(&mut m, 0.0, 3.0, |m, now| m.cmd_vel(0.3, 0.0, w(now)));
    assert_eq!(frames.iter().filter(|f| f.fell).count(), 1);
    let last = frames.last().unwrap();
    assert_eq!(last.linear, 0.0, "a fallen body does not move");
    assert!(last.pose.x < 0.75, "{:?}", last.pose);
    assert!(m.summary().contains("fell=true falls=1"), "{}", m.summary());
    m.teleport(0.0, 0.0, 0.0, w(3.0)).unwrap();
    m.cmd_vel(0.1, 0.0, w(3.0));
    assert_eq!(m.body.linear, 0.1, "put back, it drives again");
}

#[test]
fn a_scripted_user_arrives_and_is_present() {
    let mut m = mock_with(BatteryModel::default(), &RoomConfig::default(), vec![alice()]);
    let frames = run(&mut m, 0.0, 4.0, |_, _| {});
    // The first arrives after `away_time` (3 s).
    assert_eq!(frames[100].present, None);
    assert_eq!(frames.last().unwrap().present.as_deref(), Some(alice().name.as_str()));
    assert!(m.summary().contains("user0_actions=0"), "{}", m.summary());
}

#[test]
fn the_microphones_hear_from_the_body_and_the_head() {
    let mut m = mock();
    m.control_joints(&[0.0, 0.5, 0.3, 0.1]).unwrap();
    m.cmd_vel(0.2, 0.1, w(0.0));
    let s = m.mic_state();
    assert_eq!((s.pose.x, s.pose.head_yaw, s.linear, s.angular), (0.3, 0.3, 0.2, 0.1));
    assert_eq!(s.joints, m.joints);
}

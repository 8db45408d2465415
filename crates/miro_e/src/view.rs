//! What the mock robot's cameras look at: where MiRo-E's two head cameras are and point for a
//! body pose and head joints, and where the things in the mock's world (the person in front of the
//! robot, the ball on the floor) lie in each camera's frame. Geometry only: the mock projects the
//! points with `miro_vision::camera::CameraModel` and renders the frame with `miro_vision::synth`,
//! so the mock draws with the same camera model the vision node measures with.
//!
//! Frames follow REP 103 (x forward, y left, z up); a camera frame is `[forward, left, up]` along the
//! camera's optical axis. The head geometry is inferred, not measured on a robot (the MDK's kinematic
//! chain is not public in the reference): the cameras sit [`CAMERA_HEIGHT`] above the floor,
//! [`CAMERA_FORWARD`] ahead of the body centre and [`CAMERA_SPACING`] apart; they look out
//! [`CAMERA_DIVERGENCE`] to their side of the head's axis; the head's axis is level at lift
//! [`LIFT_LEVEL`] (the MDK's demo: "lift = 51 degrees makes the cameras horizontal"), rises as lift
//! falls, and a positive pitch turns it down.

use serde::{Deserialize, Serialize};

use crate::behaviour::Pose;
use crate::percept::CameraAxis;
pub use crate::percept::{Camera, CAMERA_DIVERGENCE};

const DEG: f64 = std::f64::consts::PI / 180.0;
/// Height of the cameras above the floor, m (inferred: MiRo-E's head stands about 0.3 m high).
pub const CAMERA_HEIGHT: f64 = 0.3;
/// How far ahead of the body centre the cameras are, m (inferred).
pub const CAMERA_FORWARD: f64 = 0.1;
/// Distance between the two cameras, m (inferred).
pub const CAMERA_SPACING: f64 = 0.06;
/// The lift at which the head's axis is level (MDK demo).
pub const LIFT_LEVEL: f64 = 51.0 * DEG;

/// One camera's position and orientation in the world (odometry) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    pub origin: [f64; 3],
    /// Heading of the optical axis, radians (+ left, world frame).
    pub yaw: f64,
    /// Elevation of the optical axis, radians (+ up).
    pub elevation: f64,
}

impl CameraPose {
    /// Where `camera` is for body `pose` and kinematic joints `[tilt, lift, yaw, pitch]`.
    pub fn of(camera: Camera, pose: &Pose, joints: &[f64; 4]) -> Self {
        let (s, c) = pose.theta.sin_cos();
        let side = match camera {
            Camera::Left => CAMERA_SPACING / 2.0,
            Camera::Right => -CAMERA_SPACING / 2.0,
        };
        let origin = [pose.x + c * CAMERA_FORWARD - s * side, pose.y + s * CAMERA_FORWARD + c * side, CAMERA_HEIGHT];
        CameraPose {
            origin,
            yaw: pose.theta + joints[2] + camera.offset(),
            elevation: (LIFT_LEVEL - joints[1]) - joints[3],
        }
    }

    /// A world point in this camera's frame, `[forward, left, up]`.
    pub fn to_camera(&self, p: [f64; 3]) -> [f64; 3] {
        let d = [p[0] - self.origin[0], p[1] - self.origin[1], p[2] - self.origin[2]];
        // Undo the heading (about z), then the elevation (about the new y axis).
        let (sy, cy) = self.yaw.sin_cos();
        let fwd = cy * d[0] + sy * d[1];
        let left = -sy * d[0] + cy * d[1];
        let (se, ce) = self.elevation.sin_cos();
        [ce * fwd + se * d[2], left, -se * fwd + ce * d[2]]
    }
}

/// Where the mock's person stands: in front of the robot's body (a person engaging a pet robot
/// keeps in front of it), swaying sideways slowly; or, with a [`Walk`], where they stood when they
/// arrived (in the world, whatever the robot does next), walking sideways from there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PersonView {
    /// Distance from the cameras to the face, m.
    pub distance: f64,
    /// Height of the face centre above the floor, m (someone kneeling or sitting by the robot).
    pub face_height: f64,
    /// Height of a face (chin to crown) in the world, m: photos are sized so that their face spans it.
    pub face_size: f64,
    /// Height in the world that a whole photo spans when no single face is found in it, m.
    pub photo_height: f64,
    /// Amplitude (m) and period (s) of the sideways sway.
    pub sway: f64,
    pub sway_period: f64,
    /// Seconds each of the persona's photos is shown before the next.
    pub photo_period: f64,
    /// The person walks sideways (and stays put in the world) instead of keeping in front of the body.
    pub walk: Option<Walk>,
}

/// A walk sideways: `start` s after arriving the person walks at `speed` m/s (+: to the left of
/// the robot as it stood when they arrived) until they are `distance` m from where they stood,
/// then stands there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walk {
    pub start: f64,
    pub speed: f64,
    pub distance: f64,
}

impl Walk {
    /// How far sideways the person is `since` s after arriving, m (signed as `speed`).
    pub fn offset(&self, since: f64) -> f64 {
        let walked = (self.speed.abs() * (since - self.start).max(0.0)).min(self.distance);
        walked * self.speed.signum()
    }
}

impl Default for PersonView {
    fn default() -> Self {
        PersonView {
            distance: 0.4,
            face_height: 0.42,
            face_size: 0.2,
            photo_height: 0.55,
            sway: 0.05,
            sway_period: 9.0,
            photo_period: 6.0,
            walk: None,
        }
    }
}

impl PersonView {
    pub fn validate(&self) -> Result<(), String> {
        let positive = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("person_view.{k} {v} must be positive"))
            }
        };
        positive("distance", self.distance)?;
        positive("face_height", self.face_height)?;
        positive("face_size", self.face_size)?;
        positive("photo_height", self.photo_height)?;
        positive("sway_period", self.sway_period)?;
        positive("photo_period", self.photo_period)?;
        if !(self.sway.is_finite() && self.sway >= 0.0) {
            return Err(format!("person_view.sway {} must be >= 0", self.sway));
        }
        if let Some(w) = &self.walk {
            if !(w.start.is_finite() && w.start >= 0.0) {
                return Err(format!("person_view.walk.start {} must be >= 0", w.start));
            }
            if !(w.speed.is_finite() && w.speed != 0.0 && w.speed.abs() <= 2.0) {
                return Err(format!("person_view.walk.speed {} must be non-zero, at most 2 m/s either way", w.speed));
            }
            if !(w.distance.is_finite() && w.distance >= 0.0 && w.distance <= 10.0) {
                return Err(format!("person_view.walk.distance {} must be within 0 .. 10 m", w.distance));
            }
        }
        Ok(())
    }

    /// The face centre in the world `t` s after the person arrived. Without a walk, `pose` is
    /// where the robot is now (the person keeps in front of it, `t` only sets the sway); with
    /// one, `pose` is where the robot was when they arrived.
    pub fn face_position(&self, pose: &Pose, t: f64) -> [f64; 3] {
        let walked = self.walk.map_or(0.0, |w| w.offset(t));
        let lateral = self.sway * (std::f64::consts::TAU * t / self.sway_period).sin() + walked;
        let (s, c) = pose.theta.sin_cos();
        let ahead = CAMERA_FORWARD + self.distance;
        [pose.x + c * ahead - s * lateral, pose.y + s * ahead + c * lateral, self.face_height]
    }

    /// Which of `n` photos is shown at time `t` (the person turns, the light changes).
    pub fn photo_index(&self, t: f64, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            ((t / self.photo_period).max(0.0) as usize) % n
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::JOINT_DEFAULT;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn a_point_straight_along_the_axis_is_forward() {
        let pose = Pose { x: 1.0, y: -2.0, theta: 0.7 };
        let joints = [JOINT_DEFAULT[0], LIFT_LEVEL, 0.2, 0.0];
        let cam = CameraPose::of(Camera::Left, &pose, &joints);
        let (s, c) = cam.yaw.sin_cos();
        let p = [cam.origin[0] + 2.0 * c, cam.origin[1] + 2.0 * s, cam.origin[2]];
        assert!(close(cam.to_camera(p), [2.0, 0.0, 0.0]));
    }

    #[test]
    fn elevation_and_sides_follow_rep_103() {
        let pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };
        // Head level and straight: the left camera looks 27 degrees left.
        let cam = CameraPose::of(Camera::Left, &pose, &[0.0, LIFT_LEVEL, 0.0, 0.0]);
        assert!((cam.yaw - CAMERA_DIVERGENCE).abs() < 1e-12);
        assert!(cam.elevation.abs() < 1e-12);
        // Lowering the lift raises the axis; a point above the axis is "up".
        let raised = CameraPose::of(Camera::Right, &pose, &[0.0, LIFT_LEVEL - 0.3, 0.0, 0.0]);
        assert!((raised.elevation - 0.3).abs() < 1e-12);
        let p = raised.to_camera([5.0, 0.0, CAMERA_HEIGHT + 0.0]);
        assert!(p[2] < 0.0, "a level point is below a raised axis: {p:?}");
        // A point to the robot's right is to the right of the right camera's axis when close to it.
        let straight = CameraPose::of(Camera::Right, &pose, &[0.0, LIFT_LEVEL, 0.0, 0.0]);
        let q = straight.to_camera([1.0, -2.0, CAMERA_HEIGHT]);
        assert!(q[1] < 0.0);
    }

    #[test]
    fn the_person_stays_in_front_of_the_robot() {
        let v = PersonView::default();
        for theta in [-3.0, -1.0, 0.0, 0.5, 2.5] {
            let pose = Pose { x: 0.3, y: -0.2, theta };
            let face = v.face_position(&pose, 0.0);
            let d = [face[0] - pose.x, face[1] - pose.y];
            let along = d[0] * theta.cos() + d[1] * theta.sin();
            assert!((along - CAMERA_FORWARD - v.distance).abs() < 1e-9);
        }
        assert_eq!(v.photo_index(13.0, 2), 0);
        assert_eq!(v.photo_index(7.0, 2), 1);
        assert_eq!(v.photo_index(7.0, 0), 0);
    }

    #[test]
    fn a_walking_person_stands_then_walks_sideways_then_stops() {
        let v = PersonView {
            sway: 0.0,
            walk: Some(Walk { start: 2.0, speed: -0.05, distance: 0.3 }),
            ..PersonView::default()
        };
        let arrived = Pose { x: 1.0, y: 0.5, theta: std::f64::consts::FRAC_PI_2 };
        let ahead = CAMERA_FORWARD + v.distance;
        let at = |t: f64| v.face_position(&arrived, t);
        assert!(close(at(0.0), [1.0, 0.5 + ahead, v.face_height]));
        assert!(close(at(2.0), at(0.0)));
        // Facing +y, the robot's right is +x: a negative speed walks towards +x.
        assert!(close(at(4.0), [1.0 + 0.1, 0.5 + ahead, v.face_height]));
        assert!(close(at(8.0), [1.0 + 0.3, 0.5 + ahead, v.face_height]));
        assert!(close(at(60.0), at(8.0)));
    }

    #[test]
    fn bad_views_are_refused() {
        let v = PersonView { distance: f64::NAN, ..PersonView::default() };
        assert!(v.validate().unwrap_err().contains("distance"));
        assert!(PersonView { sway: -1.0, ..PersonView::default() }.validate().is_err());
        let walk =
            |speed| PersonView { walk: Some(Walk { start: 0.0, speed, distance: 0.2 }), ..PersonView::default() };
        assert!(walk(0.0).validate().unwrap_err().contains("walk.speed"));
        assert!(walk(f64::NAN).validate().is_err());
        assert!(walk(0.1).validate().is_ok());
    }

    /// Why the face_tracking rostest's per-message error has a floor (see its launch file): with
    /// the head's axis exactly on a face 0.4 m away and 0.12 m above the cameras, and the head at
    /// detect_face's pose (cameras 51 degrees up), the two cameras' head-relative bearings
    /// (`bearing + divergence`, what `percept::body_bearing` and the test both use) are 7.0
    /// degrees either side: 4.3 of stereo parallax (cameras 6 cm apart) and 2.7 because the face is
    /// 27 degrees below the tilted optical axis. Neither is modelled by `body_bearing`.
    #[test]
    fn the_two_cameras_disagree_about_a_near_face_below_their_axis() {
        use crate::controller::FaceConfig;
        let face = FaceConfig::default();
        let joints = [JOINT_DEFAULT[0], face.lift, 0.0, face.pitch];
        let pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };
        let target = [CAMERA_FORWARD + 0.4, 0.0, 0.42];
        let head_relative = |camera: Camera| {
            let cam = CameraPose::of(camera, &pose, &joints);
            let p = cam.to_camera(target);
            (p[1].atan2(p[0]) + camera.offset()) / DEG
        };
        let (left, right) = (head_relative(Camera::Left), head_relative(Camera::Right));
        assert!((left + 6.99).abs() < 0.01 && (right - 6.99).abs() < 0.01, "{left} {right}");
        // Level cameras: the parallax alone.
        let level = [JOINT_DEFAULT[0], LIFT_LEVEL, 0.0, 0.0];
        let cam = CameraPose::of(Camera::Left, &pose, &level);
        let p = cam.to_camera([CAMERA_FORWARD + 0.4, 0.0, CAMERA_HEIGHT]);
        assert!(((p[1].atan2(p[0]) + CAMERA_DIVERGENCE) / DEG + 4.29).abs() < 0.01);
    }
}

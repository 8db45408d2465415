//! The suite's topics, each declared once: name, message type and latching. A node's own
//! interface (`iface::<node>`) lists which of these it publishes or subscribes; a topic two
//! nodes share is the same constant in both lists, so its name and type cannot drift apart.

use super::Spec;
use crate::msgs::{geometry_msgs, miro2_msg, miro_rl_msgs, nav_msgs, sensor_msgs, std_msgs, std_srvs};

// ---- The suite's own topics (relative to the robot's namespace; remappable).

pub const BATTERY_VOLTAGE: Spec<miro_rl_msgs::BatteryVoltage> =
    Spec::relative("battery_voltage", "the checked battery voltage, stamped with its reading's time");
pub const TOUCH: Spec<miro_rl_msgs::TouchEvent> =
    Spec::relative("touch", "touch gestures: head pat, body pat, end signal");
pub const MOTION_STATE: Spec<miro_rl_msgs::MotionState> =
    Spec::relative("motion_state", "what the robot is doing, from the percepts, and its energy mode");
pub const BEHAVIOUR_STATUS: Spec<miro_rl_msgs::BehaviourStatus> =
    Spec::relative("behaviour/status", "the bridge's behaviour, activity, outcome, safety and input ages");
pub const ENERGY_DECISION: Spec<miro_rl_msgs::EnergyDecision> =
    Spec::relative("energy/decision", "play or go to dock, on every change, with the reason").latched();
pub const ENERGY_STATUS: Spec<miro_rl_msgs::EnergyStatus> =
    Spec::relative("energy/status", "the energy level's table, threshold, state and input ages").latched();
pub const ENGAGEMENT_ACTION: Spec<miro_rl_msgs::EngagementAction> =
    Spec::relative("engagement/action", "each action chosen, with its person, state and probabilities");
pub const ENGAGEMENT_STATUS: Spec<miro_rl_msgs::EngagementStatus> =
    Spec::relative("engagement/status", "the engagement level's episode, person, temperature and input ages").latched();
pub const PERSON: Spec<miro_rl_msgs::Person> = Spec::relative("person", "who is in view (an enrolled id or _guest)");
pub const FACES: Spec<miro_rl_msgs::Faces> = Spec::relative("faces", "the faces of each processed frame");
pub const BALL: Spec<miro_rl_msgs::Ball> = Spec::relative("ball", "the ball, with bearing and range");
pub const VISION_STATUS: Spec<miro_rl_msgs::VisionStatus> =
    Spec::relative("vision/status", "frames, rates, tracks and refusals of the vision node").latched();
pub const SOUND: Spec<miro_rl_msgs::Sound> = Spec::relative("sound", "sound events, with azimuth and confidence");
pub const AUDIO_LEVEL: Spec<miro_rl_msgs::AudioLevel> = Spec::relative("audio_level", "the microphones' levels");

// ---- MiRo-E's cameras and microphones, read by relative name (the vision and hearing nodes run
// in the robot's namespace).

pub const CAML: Spec<sensor_msgs::CompressedImage> =
    Spec::relative("sensors/caml/compressed", "left eye camera (JPEG)");
pub const CAMR: Spec<sensor_msgs::CompressedImage> =
    Spec::relative("sensors/camr/compressed", "right eye camera (JPEG)");
pub const MICS: Spec<std_msgs::Int16MultiArray> =
    Spec::relative("sensors/mics", "4 x 500 samples at 20 kHz, channel-major: left, right, centre, tail");
pub const ODOM_RELATIVE: Spec<nav_msgs::Odometry> = Spec::relative("sensors/odom", "MiRo-E's odometry");
pub const JOINTS_RELATIVE: Spec<sensor_msgs::JointState> =
    Spec::relative("sensors/kinematic_joints", "MiRo-E's sensed joints: tilt, lift, yaw, pitch");

// ---- MiRo-E's own sensor and control topics, always /<robot>/... (the bridge and the mock).

pub const SENSOR_BATTERY: Spec<miro2_msg::BatteryState> =
    Spec::robot("sensors/battery", "the battery (Kinetic BatteryState; only voltage is read)");
pub const SENSOR_TOUCH_HEAD: Spec<std_msgs::UInt16> = Spec::robot("sensors/touch_head", "14 head pads, a bit each");
pub const SENSOR_TOUCH_BODY: Spec<std_msgs::UInt16> = Spec::robot("sensors/touch_body", "14 body pads, a bit each");
pub const SENSOR_ODOM: Spec<nav_msgs::Odometry> = Spec::robot("sensors/odom", "odometry");
pub const SENSOR_JOINTS: Spec<sensor_msgs::JointState> =
    Spec::robot("sensors/kinematic_joints", "sensed joints: tilt, lift, yaw, pitch");
pub const SENSOR_CLIFF: Spec<std_msgs::Float32MultiArray> =
    Spec::robot("sensors/cliff", "cliff sensors [left, right], 0..1, high = floor");
pub const SENSOR_SONAR: Spec<sensor_msgs::Range> = Spec::robot("sensors/sonar", "sonar range, m");
pub const SENSOR_FLAGS: Spec<std_msgs::UInt32> = Spec::robot("sensors/flags", "upstream platform flags");
pub const SENSOR_PACKAGE: Spec<miro2_msg::sensors_package> =
    Spec::robot("sensors/package", "all 50 Hz sensor data in one message");
pub const SENSOR_MICS: Spec<std_msgs::Int16MultiArray> = Spec::robot("sensors/mics", "the four microphones");
pub const CONTROL_CMD_VEL: Spec<geometry_msgs::TwistStamped> = Spec::robot("control/cmd_vel", "wheel speeds");
pub const CONTROL_JOINTS: Spec<sensor_msgs::JointState> =
    Spec::robot("control/kinematic_joints", "head joints: tilt, lift, yaw, pitch");
pub const CONTROL_COSMETIC: Spec<std_msgs::Float32MultiArray> =
    Spec::robot("control/cosmetic_joints", "droop, wag, eyelids, ears");
pub const CONTROL_ILLUM: Spec<std_msgs::UInt32MultiArray> = Spec::robot("control/illum", "the six LEDs, 0xAARRGGBB");

// ---- The mock's test hooks and its world (relative).

pub const MOCK_PRESENT: Spec<std_msgs::String> =
    Spec::relative("mock/present", "the persona in front of the mock robot (empty: nobody)").latched();
pub const MOCK_BALL: Spec<std_msgs::Float32MultiArray> =
    Spec::relative("mock/ball", "where the mock's world has the ball: x, y (m)").latched();
pub const MOCK_TELEPORT: Spec<geometry_msgs::Pose2D> = Spec::relative("mock/teleport", "test hook: move the robot");
pub const MOCK_SET_BALL: Spec<std_msgs::Float32MultiArray> =
    Spec::relative("mock/set_ball", "test hook: move the ball");
pub const MOCK_PAUSE: Spec<std_msgs::String> = Spec::relative("mock/pause", "test hook: pause sensor streams");
pub const MOCK_SUMMARY: Spec<std_msgs::String> =
    Spec::relative("mock/summary", "the mock's key=value figures: battery, pose, falls, margins, users").latched();

// ---- The learners' services (private: `~save` of each learner).

pub const SAVE: Spec<std_srvs::Trigger> = Spec::private("save", "save the table(s) now");
pub const RESET: Spec<std_srvs::Trigger> = Spec::private("reset", "start the table(s) again");
pub const FREEZE: Spec<std_srvs::SetBool> =
    Spec::private("freeze", "true: exploit only, no learning; false: learn again");

//! Our MiRo-E message definitions are wire-identical to the robot's: their md5 sums equal the
//! reference values (a roscpp or rospy peer refuses a connection when they differ). So are our
//! copies of the ROS4HRI messages (`msg/hri_msgs`), against the upstream hri_msgs 0.9.0.

use miro_rl_nodes::msgs::{geometry_msgs, hri_msgs, miro2_msg, nav_msgs, sensor_msgs, std_msgs};
use rosrust::Message;

#[test]
fn miro_messages_match_the_robot() {
    assert_eq!(miro2_msg::BatteryState::md5sum(), "476f837fa6771f6e16e3bf4ef96f8770");
    assert_eq!(miro2_msg::sensors_package::md5sum(), "429d8257e8e981414c3f64c0a1074b4d");
}

#[test]
fn standard_types_on_miro_topics_match() {
    assert_eq!(geometry_msgs::TwistStamped::md5sum(), "98d34b0043a2093cf9d9345ab6eef12e");
    assert_eq!(sensor_msgs::JointState::md5sum(), "3066dcd76a6cfaef579bd0f34173e9fd");
    assert_eq!(std_msgs::Float32MultiArray::md5sum(), "6a40e0ffa6a17a503ac3f8616991b1f6");
    assert_eq!(std_msgs::UInt32MultiArray::md5sum(), "4d6a180abc9be191b96a7eda6c8a233d");
    assert_eq!(std_msgs::UInt16::md5sum(), "1df79edf208b629fe6b81923a544552d");
    assert_eq!(std_msgs::UInt32::md5sum(), "304a39449588c7f8ce2df6e8001c5fce");
    assert_eq!(sensor_msgs::Range::md5sum(), "c005c34273dc426c67a020a87bc24148");
    assert_eq!(sensor_msgs::Imu::md5sum(), "6a62c6daae103f4ff57a132d6f95cec2");
    assert_eq!(nav_msgs::Odometry::md5sum(), "cd5e73d190d741a2f92e81eda573aca7");
    assert_eq!(geometry_msgs::Pose2D::md5sum(), "938fa65709584ad8e77d238529be13b8");
}

#[test]
fn ros4hri_messages_match_upstream_hri_msgs() {
    assert_eq!(hri_msgs::IdsList::md5sum(), "84a63f55b5676f78b625e8a8bb809fe5");
    assert_eq!(hri_msgs::IdsMatch::md5sum(), "47ee5557c84afd004bec4ac7f5fa56f7");
    assert_eq!(hri_msgs::NormalizedRegionOfInterest2D::md5sum(), "33eb96af02d4b1dd1457132b5c2149c2");
    assert_eq!(hri_msgs::EngagementLevel::md5sum(), "98693df082bea7da40fa598b187373d9");
}

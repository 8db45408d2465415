# All of MiRo-E's 50 Hz sensor data in one message (/<robot>/sensors/package).
# Field list as the robot sends it (md5 429d8257e8e981414c3f64c0a1074b4d).
std_msgs/Header header
BatteryState battery
std_msgs/Float32MultiArray cliff
std_msgs/UInt16 dip
std_msgs/UInt32 flags
sensor_msgs/Imu imu_head
sensor_msgs/Imu imu_body
sensor_msgs/JointState kinematic_joints
std_msgs/Float32MultiArray light
nav_msgs/Odometry odom
sensor_msgs/Range sonar
std_msgs/UInt16MultiArray stream
std_msgs/UInt16 touch_body
std_msgs/UInt16 touch_head
std_msgs/Float32MultiArray wheel_speed_cmd
std_msgs/Float32MultiArray wheel_speed_back_emf
std_msgs/Float32MultiArray wheel_speed_opto
std_msgs/Float32MultiArray wheel_effort_pwm
geometry_msgs/Pose2D body_pose   # the simulator's ground truth

# RobotStatus.msg
string robot_name
float32 battery_level
float32 temperature
bool motors_enabled
geometry_msgs/Pose current_pose

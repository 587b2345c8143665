# trajectory_msgs/msg/JointTrajectory as in ROS 2 Jazzy.
std_msgs/Header header
string[] joint_names
JointTrajectoryPoint[] points

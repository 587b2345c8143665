# geometry_msgs/msg/PoseStamped as in ROS 2 Jazzy.
std_msgs/Header header
Pose pose

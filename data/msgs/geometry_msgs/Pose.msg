# geometry_msgs/msg/Pose as in ROS 2 Jazzy.
Point position
Quaternion orientation

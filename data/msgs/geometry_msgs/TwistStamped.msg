# geometry_msgs/msg/TwistStamped as in ROS 2 Jazzy.
std_msgs/Header header
Twist twist

# sensor_msgs/msg/JointState as in ROS 2 Jazzy.
# All arrays are parallel to `name`; any of them may be empty.
std_msgs/Header header

string[] name
# rad (revolute) or m (prismatic)
float64[] position
# rad/s or m/s
float64[] velocity
# N*m or N
float64[] effort

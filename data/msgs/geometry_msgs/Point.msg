# geometry_msgs/msg/Point as in ROS 2 Jazzy: a position (m).
float64 x
float64 y
float64 z

# geometry_msgs/msg/Vector3 as in ROS 2 Jazzy: a free vector (units per use).
float64 x
float64 y
float64 z

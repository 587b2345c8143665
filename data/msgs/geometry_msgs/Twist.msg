# geometry_msgs/msg/Twist as in ROS 2 Jazzy: linear (m/s) and angular (rad/s) velocity.
Vector3  linear
Vector3  angular

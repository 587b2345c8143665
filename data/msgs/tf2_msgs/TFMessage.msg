# tf2_msgs/msg/TFMessage as in ROS 2 Jazzy.
geometry_msgs/TransformStamped[] transforms

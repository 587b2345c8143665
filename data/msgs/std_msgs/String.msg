# std_msgs/msg/String as in ROS 2 Jazzy: one string (pumalab records the
# URDF on /robot_description with it, as robot_state_publisher does).
string data

# geometry_msgs/msg/TransformStamped as in ROS 2 Jazzy:
# the pose of child_frame_id in header.frame_id (header_frame_from_child).
std_msgs/Header header
string child_frame_id
Transform transform

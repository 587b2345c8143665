# std_msgs/msg/Header as in ROS 2 Jazzy: when and in which frame data was taken.
builtin_interfaces/Time stamp
# Name of the frame the data is expressed in.
string frame_id

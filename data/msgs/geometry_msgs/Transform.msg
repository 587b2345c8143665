# geometry_msgs/msg/Transform as in ROS 2 Jazzy: translation (m) then rotation.
Vector3 translation
Quaternion rotation

# trajectory_msgs/msg/JointTrajectoryPoint as in ROS 2 Jazzy.
# Arrays are parallel to JointTrajectory.joint_names; any may be empty.
float64[] positions
float64[] velocities
float64[] accelerations
float64[] effort

# Time of this point after JointTrajectory.header.stamp.
builtin_interfaces/Duration time_from_start

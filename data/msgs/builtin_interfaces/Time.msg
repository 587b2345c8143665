# builtin_interfaces/msg/Time as in ROS 2 Jazzy: a point in ROS time.
# Whole seconds (any int32 value).
int32 sec
# Nanoseconds past `sec`, in [0, 1e9).
uint32 nanosec

# builtin_interfaces/msg/Duration as in ROS 2 Jazzy: a span of ROS time.
# Whole seconds (any int32 value; negative spans have negative seconds).
int32 sec
# Nanoseconds added to `sec`, in [0, 1e9).
uint32 nanosec

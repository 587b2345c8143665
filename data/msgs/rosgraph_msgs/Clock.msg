# rosgraph_msgs/msg/Clock as in ROS 2 Jazzy: the simulated time on /clock.
builtin_interfaces/Time clock

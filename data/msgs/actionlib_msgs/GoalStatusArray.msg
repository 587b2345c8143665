std_msgs/Header header
actionlib_msgs/GoalStatus[] status_list

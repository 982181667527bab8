"""The planner's ROS-free core: costmap, graph search, approach, path follower, progress."""

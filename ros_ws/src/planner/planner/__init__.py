"""navgrasp planner: global path on a costmap of the semantic map and the LiDAR, and a
path follower for the skid-steer base (cmd_vel)."""

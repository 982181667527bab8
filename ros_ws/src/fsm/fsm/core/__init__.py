"""The mission state machine's ROS-free core: transition function, search geometry, knowledge base."""

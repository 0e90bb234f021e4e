"""ROS message definitions, their CDR encoding and the mapping of samples to messages, without
rclpy: used by the live publisher (``ros/``) and the MCAP recorder alike."""

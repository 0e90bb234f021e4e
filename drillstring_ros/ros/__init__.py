"""Everything that imports rclpy or ROS messages: the ``drillstring_sim`` node, its
parameters and publishers, and the controller nodes. Nothing outside this folder imports
rclpy."""

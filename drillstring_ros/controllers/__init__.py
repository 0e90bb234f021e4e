"""Controllers' laws, ROS-free: the SoftTorque stick-slip mitigation law (and the driller's
schedule). The ROS nodes in ``ros/`` are thin shells over them."""

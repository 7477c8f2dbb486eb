"""Sans-IO parser of ROS 2 interface files, and RIHS01 type hashing (stdlib only)."""

"""Every rclpy front end: the prediction node, the managed node, the line, the sim and
controller nodes, and the translation of parameters and messages. Only this package imports
rclpy or message packages."""

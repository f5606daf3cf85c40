"""fd_controller."""

"""fd_bringup."""

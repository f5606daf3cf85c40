"""fd_road."""

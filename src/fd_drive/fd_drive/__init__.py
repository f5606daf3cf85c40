"""fd_drive."""

"""fd_plant."""

# haptic-server (issue 3)

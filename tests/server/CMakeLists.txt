# server tests (issue 3)

# browser tests (issue 4)

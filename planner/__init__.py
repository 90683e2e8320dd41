"""Robot1's planners (VI, EM), robot2's hidden policies and the closed loops."""

"""What a run leaves behind: run folders, trajectory files, summaries, sweeps."""

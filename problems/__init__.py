"""Problem files, the problem library, the motionkit CLI, comparisons and regression baselines."""

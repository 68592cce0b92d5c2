"""The command line and rl-zoo3's conventions: run folders, training, sweeps and checkpoints."""

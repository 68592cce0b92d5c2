"""The generic multi-agent pieces MAT is built from: the agent layout of a VecEnv, replay buffers, exploration noise,
atomic files, the PettingZoo adapter and team evaluation. Nothing here knows any env."""

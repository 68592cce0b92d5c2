import torch

# The tests' networks are tiny: one thread runs them fastest, and a busy second core does not slow them down.
torch.set_num_threads(1)

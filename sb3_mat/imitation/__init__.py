"""Learning from demonstrations, on top of MAT: :class:`MATfD` (collecting demonstrations, behaviour cloning, a cloning
term in the actor loss) and :func:`learn_from_demonstrations`, the recipe of the ``demo`` presets (cloning, DART, DAgger)."""

from sb3_mat.imitation.mat_fd import DEMO_LOSSES, MATfD
from sb3_mat.imitation.recipe import DEMONSTRATION_KEYS, OPTIONAL_DEMONSTRATION_KEYS, learn_from_demonstrations

__all__ = ["DEMONSTRATION_KEYS", "DEMO_LOSSES", "OPTIONAL_DEMONSTRATION_KEYS", "MATfD", "learn_from_demonstrations"]

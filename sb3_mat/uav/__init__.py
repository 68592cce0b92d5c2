"""The UAV application of MAT: its policy (waypoint actors, critics that see what a move covers), presets, planners
(the baselines), flight-time refinement, evaluation and the report. Importing :mod:`sb3_mat.uav.policy` registers
:class:`~sb3_mat.uav.policy.UavPolicy` with the checkpoint loader (``MAT("UavPolicy", env)``, ``load_mat``)."""

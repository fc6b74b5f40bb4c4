"""Physical side of afp-pddl: scenes, the Panda in PyBullet, grasps, IK, OMPL motion, depth views.

Knows nothing of PDDL or torch.
"""

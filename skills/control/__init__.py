"""Arm kinematics and control: pinocchio model, IK, nullspace avoidance, evasion, safety check."""

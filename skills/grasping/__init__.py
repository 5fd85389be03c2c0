"""Grasp synthesis on point clouds: normals, antipodal pair sampling, gripper clearance, scoring."""

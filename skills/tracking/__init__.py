"""Sphere perception: HSV segmentation, deprojection, algebraic sphere fit, Kalman tracks, fusion."""

"""Joint-space motion planning: RRT, RRT-Connect, shortcutting, B-spline smoothing, arm collision checks."""

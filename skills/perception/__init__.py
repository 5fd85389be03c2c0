"""Point-cloud processing for perception leaves (numpy/scipy/OpenCV only)."""

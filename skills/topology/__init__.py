"""Topological representation: writhe matrix, GLI, entanglement, loops."""

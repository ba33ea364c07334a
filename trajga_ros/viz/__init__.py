"""Figures (matplotlib, optional): world, joint space, trajectory, convergence."""

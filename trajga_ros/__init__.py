"""Genetic-algorithm trajectory planning for a planar two-link arm (Tian & Collins 2004)."""

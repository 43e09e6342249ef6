"""Exploration planners: explored map, Algorithm 1 and 2, baselines, target finding.

Pure: it sees only scans, visibility and poses, never ground truth.
"""

"""Transport planning: SE(2) lattice C-space, pair search, convex regions and Bezier
trajectories, dense verification, TOPP-RA timing. See planner.py for the algorithm."""

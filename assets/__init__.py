"""Shipped data files (robot URDF, scene and object specs, trained model); no code."""

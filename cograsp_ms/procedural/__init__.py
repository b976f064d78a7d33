"""Procedural scenes and objects (issue 29): seeded floor plans and outlines written as
ordinary spec files with a split over them, for training and testing on layouts and
objects the shipped ones do not cover."""

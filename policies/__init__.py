"""Scripted and learned policies of CoGrasp-MS."""

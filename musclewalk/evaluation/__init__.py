"""Evaluation of trained policies and the study's comparison tables and figures."""

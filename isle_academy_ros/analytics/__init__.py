"""Metrics and scoring of a training session (live in the analytics node, offline from a bag)."""

"""pedals"""

"""Closed-loop simulation: an independent plant around the generated controller."""

"""Simple oriented graph (SOG) of subsystems joined at virtual cutting points."""

from vdc_compose.sog.graph import SOG, Cut, Node, build_sog

__all__ = ["SOG", "Cut", "Node", "build_sog"]

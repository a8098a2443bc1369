"""Scenario files: closed-loop experiments as data (schema, loader, acceptance expressions)."""

from vdc_compose.scenario.loader import ScenarioError, load_scenario, shipped_scenarios

__all__ = ["ScenarioError", "load_scenario", "shipped_scenarios"]

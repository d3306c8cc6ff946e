"""Figures, animations and the HTML report, drawn from saved results only (never the simulator)."""

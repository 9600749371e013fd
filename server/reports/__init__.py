"""HTML reports (plotly, self-contained)."""

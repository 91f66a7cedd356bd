"""The paper's experiments and ours, as tables (CSV + Markdown) and figures: `offroad eval ...`."""

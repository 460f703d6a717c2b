"""Command-line entry points (the only code in cdi_plan that prints or exits)."""

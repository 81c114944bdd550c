"""The runs wing: scenarios, their assembly, the closed-loop run, its metrics and run directory."""

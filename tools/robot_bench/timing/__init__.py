"""Timing-report pipeline: see robot-bench timing-report and docs/timing-format.md."""

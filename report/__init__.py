"""Reproduction report: `python -m solver reproduce --out DIR [--quick]` (see report.reproduce)."""

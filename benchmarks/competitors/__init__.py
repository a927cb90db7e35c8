"""Competitor implementations for benchmarks (not library API)."""

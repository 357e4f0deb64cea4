"""Benchmarks of skier-pin (``skier-pin bench``)."""

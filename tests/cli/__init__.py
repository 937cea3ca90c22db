"""Tests of shaketable.cli."""

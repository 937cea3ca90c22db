"""Tests of shaketable.tracking."""

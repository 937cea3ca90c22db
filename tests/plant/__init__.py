"""Tests of shaketable.plant."""

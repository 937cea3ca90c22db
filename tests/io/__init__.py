"""Tests of shaketable.io."""

"""Tests of shaketable.batch."""

"""Tests of shaketable.estimators."""

"""Mitsuba 3 side of the validation: scene conversion and reference rendering."""

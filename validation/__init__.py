"""Validation: comparisons against references (the seed's business card, later Mitsuba 3)."""

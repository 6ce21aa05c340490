"""Participant sessions, balanced assignment, responses, the participant API and pages."""

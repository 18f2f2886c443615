"""PDDL planning from learned affordances (unified-planning): pure, no HTTP, no ORM."""

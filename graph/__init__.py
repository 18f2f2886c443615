"""The graph store: SQLAlchemy models of the affordance knowledge graph and their repositories."""

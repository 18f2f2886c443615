"""The Cypher projection of the knowledge graph: the store (SQLAlchemy) stays the system
of record; queries are answered by an embedded Ladybug database built from it
(:mod:`graph.cypher.build`), opened read-only (:mod:`graph.cypher.query`), behind guards
that refuse writes and unbounded patterns (:mod:`graph.cypher.guards`)."""

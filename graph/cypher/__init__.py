"""The Cypher projection of the knowledge graph: the store (SQLAlchemy) stays the system
of record; queries are answered by an embedded Ladybug database built from it
(:mod:`graph.cypher.build`). Users' queries are read into tokens
(:mod:`graph.cypher.lexer`), checked (:mod:`graph.cypher.guards`: no writes, no file
access, bounded patterns and sizes), and run read-only in sandboxed query worker
processes (:mod:`graph.cypher.pool`, :mod:`graph.cypher.worker`), never in the API
process (:mod:`graph.cypher.query`)."""

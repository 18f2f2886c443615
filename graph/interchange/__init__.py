"""Moving the knowledge graph in and out: akg's own JSON of the store
(:mod:`graph.interchange.store_json`) and the projection in Neo4j's, networkx's and
Cypher's formats (:mod:`graph.interchange.graph_formats`)."""

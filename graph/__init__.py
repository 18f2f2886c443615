"""The graph store: SQLAlchemy models of the affordance knowledge graph and their repositories."""

#: The embedded default: a SQLite file under ``var/`` in the working directory. (Here,
#: where importing it loads nothing: the settings and the command line read it.)
DEFAULT_DATABASE_URL = "sqlite:///var/akg.db"

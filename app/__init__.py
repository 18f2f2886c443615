"""The akg HTTP service: FastAPI routes, schemas, services, error mapping and the CLI."""

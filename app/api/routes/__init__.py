"""Thin routers: validate, call a service, return a schema."""

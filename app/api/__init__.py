"""HTTP routes; each module under ``routes`` holds one resource."""

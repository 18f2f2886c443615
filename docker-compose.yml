# akg on PostgreSQL: `docker compose up`, then http://127.0.0.1:8000/docs
services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: akg
      POSTGRES_PASSWORD: akg
      POSTGRES_DB: akg
    volumes:
      - akg-db:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U akg -d akg"]
      interval: 2s
      timeout: 3s
      retries: 30
  akg:
    build: .
    environment:
      AKG_DATABASE_URL: postgresql+psycopg://akg:akg@db:5432/akg
      AKG_LOG_LEVEL: info
      # The Cypher projection's snapshots: kept across re-created containers, shared by
      # the server processes (one builds, the others read).
      AKG_CYPHER_DIR: /var/lib/akg/cypher
    volumes:
      - akg-cypher:/var/lib/akg/cypher
    ports:
      - "127.0.0.1:8000:8000"
    depends_on:
      db:
        condition: service_healthy
volumes:
  akg-db:
  akg-cypher:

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
    restart: unless-stopped
  akg:
    build: .
    environment:
      AKG_DATABASE_URL: postgresql+psycopg://akg:akg@db:5432/akg
      AKG_LOG_LEVEL: info
      # The entrypoint waits this long for the database before it gives up.
      AKG_DB_WAIT_SECONDS: "60"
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
    healthcheck:
      test: ["CMD", "python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/ready', timeout=2).status != 200)"]
      interval: 5s
      timeout: 3s
      start_period: 120s
      retries: 5
    restart: unless-stopped
volumes:
  akg-db:
  akg-cypher:

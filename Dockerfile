# The akg service image; docker-compose.yml runs it against PostgreSQL.
FROM python:3.11-slim
RUN useradd --create-home --uid 1000 akg
WORKDIR /srv/akg
COPY pyproject.toml constraints.txt README.md alembic.ini ./
COPY app ./app
COPY graph ./graph
COPY learning ./learning
COPY planner ./planner
COPY sim ./sim
COPY migrations ./migrations
COPY data ./data
COPY reports ./reports
COPY docker ./docker
# Editable, so that the migrations, data/ and reports/ are found beside the packages.
RUN pip install --no-cache-dir -c constraints.txt -e . \
    && mkdir -p /var/lib/akg/cypher && chown -R akg /var/lib/akg /srv/akg
USER akg
ENV AKG_HOST=0.0.0.0 AKG_PORT=8000 AKG_LOG_FORMAT=json
EXPOSE 8000
HEALTHCHECK --interval=5s --timeout=3s --start-period=120s --retries=5 \
    CMD python -c "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/ready', timeout=2).status != 200)"
# Wait for the database, migrate, load the bundled data, serve.
ENTRYPOINT ["/srv/akg/docker/entrypoint.sh"]

# The akg service image; docker-compose.yml runs it against PostgreSQL.
FROM python:3.11-slim
WORKDIR /srv/akg
COPY pyproject.toml constraints.txt README.md alembic.ini ./
COPY app ./app
COPY graph ./graph
COPY migrations ./migrations
COPY data ./data
RUN pip install --no-cache-dir -c constraints.txt -e .
ENV AKG_HOST=0.0.0.0 AKG_PORT=8000
EXPOSE 8000
CMD ["sh", "-c", "akg migrate && akg load-data && akg serve"]

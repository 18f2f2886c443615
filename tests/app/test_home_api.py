"""The root sends people to the API docs."""

from __future__ import annotations


def test_root_redirects_to_the_docs(client):
    response = client.get("/", follow_redirects=False)
    assert response.status_code == 307
    assert response.headers["location"] == "/docs"
    assert client.get("/").status_code == 200  # the docs page itself
    assert "/" not in client.get("/openapi.json").json()["paths"]

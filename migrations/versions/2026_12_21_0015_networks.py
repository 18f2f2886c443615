"""Bayesian networks learned over interaction records (paper 000): networks, their
variables and edges.

Revision ID: 0015
Revises: 0014
Create Date: 2026-12-21
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = '0015'
down_revision: str | None = '0014'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_JSON = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")


def upgrade() -> None:
    op.create_table(
        "network",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("request", _JSON, nullable=False),
        sa.Column("records", sa.Integer(), nullable=False),
        sa.Column("score", sa.Double(), nullable=False),
        sa.Column("name", sa.String(128), nullable=False),
        sa.Column("name_key", sa.String(512), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_network"),
        sa.UniqueConstraint("name_key", name="uq_network_name_key"),
    )
    op.create_table(
        "network_variable",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("network_id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(128), nullable=False),
        sa.Column("kind", sa.String(16), nullable=False),
        sa.Column("states", _JSON, nullable=False),
        sa.CheckConstraint("kind IN ('actor', 'action', 'feature', 'effect')",
                           name="ck_network_variable_kind"),
        sa.ForeignKeyConstraint(["network_id"], ["network.id"], ondelete="CASCADE",
                                name="fk_network_variable_network_id_network"),
        sa.PrimaryKeyConstraint("id", name="pk_network_variable"),
        sa.UniqueConstraint("network_id", "name", name="uq_network_variable_network_id_name"),
    )
    op.create_table(
        "network_edge",
        sa.Column("network_id", sa.Integer(), nullable=False),
        sa.Column("parent_id", sa.Integer(), nullable=False),
        sa.Column("child_id", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(["network_id"], ["network.id"], ondelete="CASCADE",
                                name="fk_network_edge_network_id_network"),
        sa.ForeignKeyConstraint(["parent_id"], ["network_variable.id"], ondelete="CASCADE",
                                name="fk_network_edge_parent_id_network_variable"),
        sa.ForeignKeyConstraint(["child_id"], ["network_variable.id"], ondelete="CASCADE",
                                name="fk_network_edge_child_id_network_variable"),
        sa.PrimaryKeyConstraint("parent_id", "child_id", name="pk_network_edge"),
    )
    op.create_index("ix_network_edge_network_id", "network_edge", ["network_id"])
    op.create_index("ix_network_edge_child_id", "network_edge", ["child_id"])


def downgrade() -> None:
    op.drop_index("ix_network_edge_child_id", table_name="network_edge")
    op.drop_index("ix_network_edge_network_id", table_name="network_edge")
    op.drop_table("network_edge")
    op.drop_table("network_variable")
    op.drop_table("network")

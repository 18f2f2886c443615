"""Runs cap how often one case (affordance, tool, affected) is tried: without a cap, a
posterior that no hypothesis fits can stay split on a few cases and the loop repeats them
to its budget.

Revision ID: 0011
Revises: 0010
Create Date: 2026-12-15
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0011'
down_revision: str | None = '0010'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # Runs made before this revision had no cap: they keep none (NULL).
    with op.batch_alter_table("run") as batch:
        batch.add_column(sa.Column("max_trials", sa.Integer(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("run") as batch:
        batch.drop_column("max_trials")

"""A run may build the ideal object: with ``ideal_objects`` a simulated run adds to its
environment the object whose experiment would teach most when no available object would
teach as much (issue 37, part 3), and its stopping rule counts that object's gain.

Revision ID: 0017
Revises: 0016
Create Date: 2026-12-24
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0017'
down_revision: str | None = '0016'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("run") as batch:
        batch.add_column(sa.Column("ideal_objects", sa.Boolean(), nullable=False,
                                   server_default=sa.false()))


def downgrade() -> None:
    with op.batch_alter_table("run") as batch:
        batch.drop_column("ideal_objects")

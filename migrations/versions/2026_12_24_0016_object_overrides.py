"""Objects keep which embodiment-relative values were given against their attributes:
``size``, ``weight``, ``height``, ``base`` and ``top`` are derived from an object's
attributes (``sim.embodiment``), a value that contradicts them is refused unless the
client names its category in ``overrides``, and those categories are not derived again
when the attributes change.

Revision ID: 0016
Revises: 0015
Create Date: 2026-12-24
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects import postgresql

revision: str = '0016'
down_revision: str | None = '0015'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_JSON = sa.JSON().with_variant(postgresql.JSONB(), "postgresql")


def upgrade() -> None:
    with op.batch_alter_table("object") as batch:
        batch.add_column(sa.Column("overrides", _JSON, nullable=False,
                                   server_default=sa.text("'[]'")))


def downgrade() -> None:
    with op.batch_alter_table("object") as batch:
        batch.drop_column("overrides")

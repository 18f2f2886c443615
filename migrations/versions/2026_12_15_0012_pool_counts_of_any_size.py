"""Pool counts of any size: the power set of a schema's values has 2^(number of values)
members, which overflows a 64-bit integer once the schema has 64 values (the bundled one
has 58; nine more binary categories made generation fail with a 500). The power-set and
salient super-set counts are stored exactly, as decimal text.

Revision ID: 0012
Revises: 0011
Create Date: 2026-12-15
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0012'
down_revision: str | None = '0011'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

COLUMNS = ("power_set", "salient_super_set")


def upgrade() -> None:
    with op.batch_alter_table("pool") as batch:
        for column in COLUMNS:
            batch.alter_column(column, existing_type=sa.BigInteger(), type_=sa.Text(),
                               existing_nullable=False,
                               postgresql_using=f"{column}::text")


def downgrade() -> None:
    with op.batch_alter_table("pool") as batch:
        for column in COLUMNS:
            batch.alter_column(column, existing_type=sa.Text(), type_=sa.BigInteger(),
                               existing_nullable=False,
                               postgresql_using=f"{column}::bigint")

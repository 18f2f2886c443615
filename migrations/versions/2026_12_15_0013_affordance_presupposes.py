"""Affordances may presuppose another: place, stack and insert begin by carrying the tool,
so an attempt that failed before the tool was let go is not evidence about their models
(``learning.presupposition``). The bundled affordances get carry as their presupposition.

Revision ID: 0013
Revises: 0012
Create Date: 2026-12-15
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0013'
down_revision: str | None = '0012'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

#: The bundled affordances whose attempts begin by carrying the tool.
_BUNDLED = ("place", "stack", "insert")


def upgrade() -> None:
    with op.batch_alter_table("affordance") as batch:
        batch.add_column(sa.Column("presupposes_id", sa.Integer(), nullable=True))
        batch.create_foreign_key("fk_affordance_presupposes_id_affordance", "affordance",
                                 ["presupposes_id"], ["id"], ondelete="RESTRICT")
    # The bundled meaning, for stores made before this revision. Their stored beliefs
    # were replayed from every outcome; `akg migrate` then rebuilds each one whose count
    # of outcomes differs from what the evidence now gives (app.services.evidence).
    affordance = sa.table("affordance", sa.column("id", sa.Integer),
                          sa.column("name_key", sa.String),
                          sa.column("presupposes_id", sa.Integer))
    bind = op.get_bind()
    carry = bind.execute(sa.select(affordance.c.id)
                         .where(affordance.c.name_key == "carry")).scalar()
    if carry is not None:
        bind.execute(affordance.update().where(affordance.c.name_key.in_(_BUNDLED))
                     .values(presupposes_id=carry))


def downgrade() -> None:
    with op.batch_alter_table("affordance") as batch:
        batch.drop_constraint("fk_affordance_presupposes_id_affordance", type_="foreignkey")
        batch.drop_column("presupposes_id")

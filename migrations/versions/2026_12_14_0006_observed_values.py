"""Actions keep the property values their objects had when they were observed.

Existing actions are backfilled with their objects' values at the time of the upgrade
(the best record there is). Stored posteriors are cleared of nothing here: the app's
``akg migrate`` rebuilds any belief stored in the older, pruned format from the evidence.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-14
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects.postgresql import JSONB

revision: str = '0006'
down_revision: str | None = '0005'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

JSON = sa.JSON().with_variant(JSONB(), "postgresql")

action = sa.table("action", sa.column("id", sa.Integer), sa.column("tool_id", sa.Integer),
                  sa.column("affected_id", sa.Integer), sa.column("observed", JSON))
has_value = sa.table("has_value", sa.column("object_id", sa.Integer),
                     sa.column("category_id", sa.Integer),
                     sa.column("property_value_id", sa.Integer))
category = sa.table("property_category", sa.column("id", sa.Integer),
                    sa.column("name", sa.String), sa.column("position", sa.Integer))
value = sa.table("property_value", sa.column("id", sa.Integer), sa.column("name", sa.String))


def upgrade() -> None:
    with op.batch_alter_table("action") as batch:
        batch.add_column(sa.Column("observed", JSON, nullable=True))
    bind = op.get_bind()
    values: dict[int, dict[str, str]] = {}
    rows = bind.execute(
        sa.select(has_value.c.object_id, category.c.name, value.c.name)
        .join(category, category.c.id == has_value.c.category_id)
        .join(value, value.c.id == has_value.c.property_value_id)
        .order_by(has_value.c.object_id, category.c.position, category.c.id))
    for object_id, category_name, value_name in rows:
        values.setdefault(object_id, {})[category_name] = value_name
    actions = bind.execute(sa.select(action.c.id, action.c.tool_id, action.c.affected_id)).all()
    for action_id, tool_id, affected_id in actions:
        observed = {"tool": values.get(tool_id, {}),
                    "affected": None if affected_id is None else values.get(affected_id, {})}
        bind.execute(action.update().where(action.c.id == action_id).values(observed=observed))
    with op.batch_alter_table("action") as batch:
        batch.alter_column("observed", existing_type=JSON, nullable=False)


def downgrade() -> None:
    with op.batch_alter_table("action") as batch:
        batch.drop_column("observed")

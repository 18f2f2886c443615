"""Name keys: names unique regardless of case and Unicode normalisation (``toy`` = ``TOY``).

Property categories, environments, affordances and actors get a ``name_key`` column,
unique in place of ``name``; objects get one unique within their environment. The keys
are computed here in Python (SQLite's ``lower()`` folds ASCII only). When two existing
rows share a key the upgrade fails before changing anything and names them.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-14
"""

from __future__ import annotations

import unicodedata
from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0005'
down_revision: str | None = '0004'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

#: Tables with a name key, and the columns the key is unique within.
SCOPES: dict[str, tuple[str, ...]] = {
    'property_category': (),
    'environment': (),
    'object': ('environment_id',),
    'affordance': (),
    'actor': (),
}


def name_key(name: str) -> str:
    """Written out here, not imported (it is ``graph.names.name_key``), so that this
    migration never changes."""
    return unicodedata.normalize('NFC', unicodedata.normalize('NFC', name).casefold())


def _rows(connection: sa.Connection, table: str) -> list[sa.Row]:
    columns = [sa.column('id'), sa.column('name'), *map(sa.column, SCOPES[table])]
    view = sa.table(table, *columns)
    return list(connection.execute(sa.select(*view.c).order_by(view.c.id)))


def _collisions(connection: sa.Connection) -> list[str]:
    """One sentence per group of rows of one table (and scope) that share a name key."""
    found = []
    for table, scope in SCOPES.items():
        groups: dict[tuple, list[sa.Row]] = {}
        for row in _rows(connection, table):
            where = tuple(getattr(row, column) for column in scope)
            groups.setdefault((*where, name_key(row.name)), []).append(row)
        for key, rows in groups.items():
            if len(rows) > 1:
                names = ', '.join(f'{row.id} {row.name!r}' for row in rows)
                within = ''.join(f' with {column}={value}' for column, value in zip(scope, key))
                found.append(f'{table} rows {names}{within} share the name key {key[-1]!r}')
    return found


def upgrade() -> None:
    connection = op.get_bind()
    collisions = _collisions(connection)
    if collisions:
        raise RuntimeError(
            'Names are now unique regardless of case and Unicode normalisation, but '
            + '; '.join(collisions)
            + '. Rename all but one of each (PATCH) and upgrade again; nothing was changed.')
    for table in SCOPES:
        with op.batch_alter_table(table, schema=None) as batch_op:
            batch_op.add_column(sa.Column('name_key', sa.String(length=512), nullable=True))
        view = sa.table(table, sa.column('id'), sa.column('name_key'))
        keys = [{'row_id': row.id, 'key': name_key(row.name)}
                for row in _rows(connection, table)]
        if keys:
            connection.execute(
                sa.update(view).where(view.c.id == sa.bindparam('row_id'))
                .values(name_key=sa.bindparam('key')), keys)
    for table, scope in SCOPES.items():
        with op.batch_alter_table(table, schema=None) as batch_op:
            batch_op.alter_column('name_key', existing_type=sa.String(length=512),
                                  nullable=False)
            batch_op.drop_constraint(f"uq_{table}_{'_'.join((*scope, 'name'))}", type_='unique')
            batch_op.create_unique_constraint(
                batch_op.f(f"uq_{table}_{'_'.join((*scope, 'name_key'))}"), [*scope, 'name_key'])


def downgrade() -> None:
    # Unique keys imply unique names, so the old constraints always hold again.
    for table, scope in SCOPES.items():
        with op.batch_alter_table(table, schema=None) as batch_op:
            batch_op.drop_constraint(f"uq_{table}_{'_'.join((*scope, 'name_key'))}",
                                     type_='unique')
            batch_op.create_unique_constraint(
                batch_op.f(f"uq_{table}_{'_'.join((*scope, 'name'))}"), [*scope, 'name'])
            batch_op.drop_column('name_key')

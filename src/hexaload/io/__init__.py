"""Files: atomic writes, CSV and Markdown tables, TOML configuration, JSON, progress bars.

This layer knows nothing of mechanisms or runs; the run-folder layer is :mod:`hexaload.runs`.

=====================================  =====================================================
:func:`atomic_path`, :func:`atomic_write_bytes`, :func:`atomic_write_text`  write by rename
:func:`staged_dir`                     a folder of outputs moved into place together
:func:`save_figure`                    a matplotlib figure, atomically
:func:`write_csv`, :func:`read_numeric_csv`, :func:`table_to_markdown`, :func:`format_number`
:func:`read_toml_table`, :func:`build_model`, :func:`format_validation_error`  TOML → pydantic
:func:`read_json`, :func:`json_default`, :func:`to_jsonable`
:func:`progress`                       a rich progress bar on stderr
=====================================  =====================================================
"""

from hexaload.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text, save_figure, staged_dir
from hexaload.io.config import build_model, format_validation_error, read_toml_table
from hexaload.io.jsonio import json_default, read_json, to_jsonable
from hexaload.io.progress import progress
from hexaload.io.tables import format_number, read_numeric_csv, table_to_markdown, write_csv

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "build_model",
    "format_number",
    "format_validation_error",
    "json_default",
    "progress",
    "read_json",
    "read_numeric_csv",
    "read_toml_table",
    "save_figure",
    "staged_dir",
    "table_to_markdown",
    "to_jsonable",
    "write_csv",
]

"""mkdocs hook: put the notebooks of ``notebooks/`` (outside ``docs_dir``) into the site.

mkdocs only collects pages from ``docs_dir``; the notebooks stay where the test suite runs
them, and this hook adds each ``notebooks/*.ipynb`` as a file of the site under the same
relative path (``notebooks/01_paper_reproduction.ipynb`` in ``nav``). It runs before
mkdocs-jupyter's ``on_files`` (higher priority), which then renders them as pages, without
executing them. No symlinks or copies: it works from a clean clone.
"""

from __future__ import annotations

from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File, Files


@event_priority(100)  # before mkdocs-jupyter's on_files (priority 0)
def on_files(files: Files, config) -> Files:
    root = Path(config.config_file_path).resolve().parent
    for notebook in sorted((root / "notebooks").glob("*.ipynb")):
        path = notebook.relative_to(root).as_posix()
        if files.get_file_from_path(path) is None:
            files.append(File(path, str(root), config.site_dir, config.use_directory_urls))
    return files

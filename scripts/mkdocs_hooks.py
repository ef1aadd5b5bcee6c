"""MkDocs hooks (mkdocs.yml): the site's pages laid out as in the repository.

MkDocs reads pages from one folder (``docs/``), but README.md, CONTRIBUTING.md and CHANGES.md live at
the root and link into ``docs/`` as GitHub shows them. ``on_files`` therefore serves every page under
its repository path (``docs/results.md``, not ``results.md``) and adds the three root pages, so a
relative link resolves the same on GitHub and on the site; ``on_config`` gives headings GitHub's
anchors, the slug rule ``tests/test_docs.py`` checks links against.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

ROOT_PAGES = ("README.md", "CONTRIBUTING.md", "CHANGES.md")


def github_slug(text: str, separator: str = "-") -> str:
    """GitHub's anchor for a heading's text: lower case, punctuation dropped, each space a hyphen."""
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", separator)


def on_config(config: Any) -> Any:
    config.mdx_configs.setdefault("toc", {})["slugify"] = github_slug
    root = Path(config.config_file_path).parent
    config.watch.extend(str(root / name) for name in ROOT_PAGES)
    return config


def on_files(files: Files, config: Any) -> Files:
    root = Path(config.config_file_path).parent
    docs = Path(config.docs_dir).resolve()
    prefix = docs.relative_to(root.resolve()).as_posix()
    laid_out = [File(name, str(root), config.site_dir, config.use_directory_urls) for name in ROOT_PAGES]
    for file in files:
        if Path(file.abs_src_path).resolve().is_relative_to(docs):
            laid_out.append(File(f"{prefix}/{file.src_uri}", str(root), config.site_dir, config.use_directory_urls))
        else:  # the theme's own files
            laid_out.append(file)
    return Files(laid_out)

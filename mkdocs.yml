# The docs site: `scripts/docs` (= .venv/bin/mkdocs build --strict) writes it to site/.
# The pages are the repository's own Markdown files where they are (README.md is the home page);
# scripts/mkdocs_hooks.py lays them out as in the repository, so every relative link works the same
# on GitHub and on the site, and gives headings GitHub's anchors.
site_name: adrl
site_description: Reinforcement Learning with Action Discovery, on ROS 2
docs_dir: docs
site_dir: site
theme:
  name: mkdocs
hooks:
  - scripts/mkdocs_hooks.py
markdown_extensions:
  - toc:
      permalink: true
nav:
  - Home: README.md
  - Results: docs/results.md
  - Running adrl: docs/running.md
  - Extending adrl: docs/extending.md
  - Performance: docs/performance.md
  - Design decisions: docs/design.md
  - The agent contract: docs/agent-contract.md
  - Mutation testing: docs/mutation.md
  - Contributing: CONTRIBUTING.md
  - Changes: CHANGES.md
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

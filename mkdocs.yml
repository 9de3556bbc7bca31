# The documentation site: `pip install ".[docs]" && mkdocs serve` (or `mkdocs build --strict`).
# tests/test_docs_site.py builds it strictly and opens it in headless Chromium from file://.
site_name: hexaload
site_description: Design, analysis and optimisation of 6-UPS parallel loading mechanisms
docs_dir: docs
# Relative links only, so that the built site works opened from disk (file://) as well as served.
use_directory_urls: false
strict: true
# With strict, these fail the build too: a page of docs/ left out of the nav, a link to a
# missing anchor.
validation:
  nav:
    omitted_files: warn
  links:
    anchors: warn
# `mkdocs serve` rebuilds when a docstring changes (and, through the hook, the README and the
# tutorial notebook).
watch:
  - src
exclude_docs: |
  hooks/

theme:
  name: material
  # No Google Fonts: the site loads nothing from outside the machine (system fonts instead).
  font: false
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - search.highlight
    - content.code.copy
    - toc.follow
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle: {icon: material/weather-night, name: Dark mode}
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle: {icon: material/weather-sunny, name: Light mode}

hooks:
  - docs/hooks/hexaload_docs.py

plugins:
  - search:
      separator: '[\s\-,:!=\[\]()"/]+|(?!\b)(?=[A-Z][a-z])|\.(?!\d)|&[lg]t;'
  # Search from file:// (the index is shipped as a script, not fetched) and no external assets.
  - offline
  - autorefs
  # The tutorial notebook (examples/tutorial.ipynb, added to the site's files by the hook) as a
  # page, rendered as stored (without outputs) and not run: tests/test_notebook.py runs it.
  # No cache: it would be written into the repository (.cache/).
  - mkdocs-jupyter:
      include: ["examples/tutorial.ipynb"]
      ignore: ["*.md"]  # not read as jupytext notebooks (saves reading every page twice)
      execute: false
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            extensions:
              - docs/hooks/griffe_sphinx_roles.py
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            merge_init_into_class: true
            docstring_section_style: table
            filters: ["!^_", "!^model_config$"]
            heading_level: 2

extra_css:
  - assets/stylesheets/extra.css

extra:
  # The offline plugin's file:// polyfill for the search worker, shipped with the site instead of
  # loaded from a CDN (docs/assets/vendor/iframe-worker-shim.js, MIT).
  polyfills:
    - assets/vendor/iframe-worker-shim.js

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - attr_list
  - def_list
  - md_in_html
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: false
  - pymdownx.inlinehilite
  # The pages are written for GitHub's renderer: nested list items indented by 2 or 3 spaces.
  - mdx_truly_sane_lists:
      nested_indent: 2

# A user's path: install -> evaluate -> design study -> report -> campaign -> real rig -> scaling,
# then the reference and the developer guide. Pages still to come have their places marked; add
# them here when they exist (a page in the nav that does not exist fails the strict build).
nav:
  - Home: index.md
  - Tutorial: tutorial.ipynb
  - Evaluate a design:
      - The mechanism model: model.md
      - Stiffness as the specimen sees it: stiffness.md
      - Fixed posture or posture adjustment: posture.md
      - Calibration of the rig defaults: calibration.md
  - Design study:
      - Your rig, your requirements: design-study.md
      - Surrogates and sensitivity: surrogate.md
      - The MARS estimator: mars.md
      - Optimisation and selection: optimisation.md
      - Optimiser comparisons: optimisers.md
  - Report and explorer: report.md
  - Export to MuJoCo and CAD: export.md
  - Test campaign: campaign.md
  - A real rig: real-rig.md
  # Calibration of a real rig from its measurements goes here.
  - Scaling and clusters: scaling.md
  - Reference:
      - Command line: cli.md
      - API:
          - hexaload.model: api/model.md
          - hexaload.surrogate: api/surrogate.md
          - hexaload.optimisation: api/optimisation.md
          - hexaload.execution: api/execution.md
          - hexaload.campaign: api/campaign.md
          - hexaload.studies: api/studies.md
          - hexaload.export: api/export.md
  - Developer guide:
      - Architecture: architecture.md
      - Testing: testing.md

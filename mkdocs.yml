# The documentation site: `make docs` builds it into site/ (offline, strict). The CLI and HTTP references are
# generated at build time from the code (docs/hooks/reference.py), the Python reference from docstrings.
site_name: loopkin
site_description: Loop-corner trajectory planning (Boryga 2014) mapped to joint space with Pinocchio
repo_name: loopkin
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false

theme:
  name: material
  font: false          # no Google fonts: the site is built and read offline
  features:
    - navigation.sections
    - content.code.copy
  palette:
    scheme: default

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

exclude_docs: |
  hooks/

hooks:
  - docs/hooks/reference.py

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.highlight

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            show_signature_annotations: true
            separate_signature: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - How-to:
      - The paper's corner on each arm: howto/paper-corner.md
      - Your own URDF: howto/own-urdf.md
      - A polyline with mixed corners: howto/polyline.md
      - How fast can it go: howto/how-fast.md
      - Which corner strategy: howto/which-corner.md
      - Export to a UR or to ROS 2: howto/export.md
      - The study on a Dask cluster: howto/study.md
      - The service from Python and curl: howto/service.md
  - The method:
      - The paper's maths: method/maths.md
      - The clothoid loop: method/clothoid.md
      - Two misprints: method/misprints.md
      - Arms, IK and checks: method/arms.md
      - How fast, where, which corner: method/feasibility.md
      - The fastest speed law: method/speed-law.md
      - Figures and replay: method/figures.md
      - The tracking study's model: method/study.md
  - Reference:
      - CLI: reference/cli.md
      - CLI notes: reference/cli-notes.md
      - HTTP API: reference/http.md
      - Python API: reference/python.md
      - Files, limits and exit codes: reference/files.md
  - Performance: performance.md

site_name: tubdrum
site_description: Vibration of horizontal-axis drum machines - theory, scenario reference, API, CLI and examples
docs_dir: docs
site_dir: site
strict: true
# Local build: no plugin fetches anything at build time.
theme:
  name: material
  font: false   # system fonts: the site makes no request outside itself
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo
hooks:
  - docs/hooks.py
extra_css:
  - css/extra.css
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_signature_annotations: false
            merge_init_into_class: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
markdown_extensions:
  - admonition
  - def_list
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.details
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Theory manual: theory.md
  - Cabinet, feet and floor: cabinet.md
  - Scenario reference: scenario.md
  - API reference: api.md
  - CLI reference: cli.md
  - Examples:
      - Run-up through resonance: examples/runup.md
      - The paper's parameter study: examples/paper.md
      - A quieter layout with the audit: examples/audit.md
      - Tolerance Monte Carlo on Dask: examples/montecarlo.md
      - "Firmware: estimating the unbalance from a measured signal": examples/firmware.md
  - Sweeps on a cluster: distributed.md
  - Architecture: architecture.md
exclude_docs: |
  gen_schema.py
  gen_examples.py
  hooks.py
  schema_fields.toml

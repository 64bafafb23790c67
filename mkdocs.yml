# The twistkit documentation site: `pip install -e ".[docs]"`, then `mkdocs serve` (live, at
# http://127.0.0.1:8000) or `mkdocs build --strict` (into site/). The CLI and API reference
# pages and the executed tutorials are generated at build time by tools/docs_hooks.py.
site_name: twistkit
site_description: Feedback control of twisted states in Kuramoto oscillator networks
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  font: false            # no Google Fonts: the site builds and renders offline
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    primary: indigo

hooks:
  - tools/docs_hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 1

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

validation:
  nav:
    omitted_files: warn
  links:
    not_found: warn
    anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Models and graphs: guide/models.md
      - Simulation: guide/simulation.md
      - Theory: theory.md
      - Sweeps and clusters: sweeps.md
      - Continuation: continuation.md
      - Robustness: robustness.md
      - Basins: basins.md
      - Coupling kernels: kernels.md
      - Other graphs and the continuum limit: convergence.md
      - The paper reproduction: reproduce.md
  - Tutorials:
      - tutorials/index.md
      - Stabilising a twisted state: tutorials/complete_graph.md
      - Bifurcation analysis: tutorials/bifurcation.md
      - Basins of twisted states: tutorials/basins.md
      - Bring your own graph: tutorials/own_graph.md
      - Robustness: tutorials/robustness.md
  - Errata: errata.md
  - Performance:
      - performance.md
      - Benchmark results: benchmark-results.md
  - Reliability: reliability.md
  - Architecture and extending: architecture.md
  - CLI reference: reference/cli.md
  - JSON output: reference/json.md
  - API reference: []    # filled by tools/docs_hooks.py: one page per name in twistkit.__all__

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

extra_css:
  - assets/katex/katex.min.css
  - assets/extra.css
extra_javascript:
  - assets/katex/katex.min.js
  - assets/katex/contrib/auto-render.min.js
  - assets/katex-init.js

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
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
  - Install: install.md
  - Tutorials:
      - tutorials/index.md
      - Stabilising a twisted state: tutorials/complete_graph.md
      - Bifurcation analysis: tutorials/bifurcation.md
      - Following branches by continuation: tutorials/continuation.md
      - Basins of twisted states: tutorials/basins.md
      - Bring your own graph: tutorials/own_graph.md
      - Robustness of the control: tutorials/robustness.md
      - Designing a controller: tutorials/design.md
  - How-to guides:
      - howto/index.md
      - Find the critical gain: howto/critical-gain.md
      - Draw a bifurcation diagram: howto/bifurcation-diagram.md
      - Estimate a basin: howto/basin.md
      - Delayed, noisy or partial control: howto/robust-control.md
      - Use your own graph or kernel: howto/own-graph.md
      - Run a sweep on a cluster: howto/cluster-sweep.md
      - Draw a stability map: howto/stability-map.md
      - Design the least control: howto/design.md
      - Reproduce the paper: howto/reproduce.md
  - Explanation:
      - explanation/index.md
      - The model and its continuum limit: explanation/model.md
      - q-twisted states: explanation/twisted-states.md
      - The linear spectrum: explanation/spectrum.md
      - Centre manifold and bifurcations: explanation/centre-manifold.md
      - Finite-n effects: explanation/finite-n.md
      - Robustness: explanation/robustness.md
      - Numerical methods and accuracy: explanation/numerics.md
      - Matrix-free continuation: explanation/matrix-free-continuation.md
      - Errata: explanation/errata.md
      - Architecture: explanation/architecture.md
      - Reliability: explanation/reliability.md
  - Reference:
      - reference/index.md
      - Command line: reference/cli.md
      - Shared options and statuses: reference/conventions.md
      - JSON output: reference/json-output.md
      - File formats: reference/file-formats.md
      - Benchmark results: reference/benchmarks.md
      - Changelog: reference/changelog.md
      - API: []    # filled by tools/docs_hooks.py: one page per name in twistkit.__all__

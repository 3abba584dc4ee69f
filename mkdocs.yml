site_name: scara-cosim
site_description: Offset-free MPC for several motors on one shared amplifier, proven by FMI co-simulation
repo_name: scara-cosim
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  font: false            # no fonts from a CDN: the site works offline
  features:
    - navigation.sections
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Troubleshooting: troubleshooting.md
  - The plant model: model.md
  - The four-axis SCARA: scara4.md
  - The controllers: controllers.md
  - The controller in C and as an FMU: controller-fmu.md
  - Commissioning: commissioning.md
  - Reference:
      - Scenario files: reference/scenario.md
      - Sweep files: reference/sweep.md
      - Tune files: reference/tune.md
      - Cycle files: reference/cycle.md
      - Command line: reference/cli.md
      - Python API: reference/api.md
  - Guides:
      - Vendor FMUs: vendor-fmus.md
      - In CI: ci.md
      - Scaling out with Dask: scaling.md
  - Results: results.md
  - Changelog: changelog.md
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            extensions:
              - docs/griffe_sphinx_roles.py:SphinxRoles
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2
exclude_docs: |
  examples/
  _generated/
  gen_pages.py
  screenshots.py

site_name: covplan
site_description: UAV survey flight planning over areas of nonuniform importance
docs_dir: docs
strict: true

theme:
  name: material
  # no web fonts: the site builds and reads offline
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: deep orange

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            merge_init_into_class: true

# Equations are written for pymdownx.arithmatex (generic mode) and typeset by
# MathJax in the reader's browser; the build itself needs no network and the
# raw TeX stays readable when MathJax cannot load.
extra_javascript:
  - js/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details

nav:
  - Home: index.md
  - Quick start: quickstart.md
  - User guide:
      - guide/index.md
      - Boundary and grid: guide/grid.md
      - Importance layers: guide/importance.md
      - Planning and scoring: guide/planning.md
      - Maps, QGIS and QGroundControl: guide/export.md
      - No-fly zones: guide/no_fly.md
      - Importance from a raster: guide/raster.md
      - Batch scenarios and Dask: guide/batch.md
  - Scenario files: batch.md
  - The method:
      - The algorithm and objectives: method.md
      - Choosing a planner: planners.md
      - Energy and wind: energy.md
      - Choosing a battery: sizing.md
      - Fleets and sorties: fleets.md
      - "The paper's runs": paper.md
  - Graph schema and layout: design.md
  - Benchmarks: benchmarks.md
  - API reference:
      - api/index.md
      - covplan.grid: api/grid.md
      - covplan.importance: api/importance.md
      - covplan.airspace: api/airspace.md
      - covplan.gridio: api/gridio.md
      - covplan.datasets: api/datasets.md
      - covplan.metrics and Plan: api/metrics.md
      - covplan.planners: api/planners.md
      - covplan.fleet and covplan.visits: api/fleet.md
      - covplan.uav, energy and wind: api/energy.md
      - covplan.sizing: api/sizing.md
      - covplan.plot: api/plot.md
      - covplan.explore: api/explore.md
      - covplan.convert and covplan.io: api/convert.md
      - covplan.batch: api/batch.md
      - Errors: api/errors.md

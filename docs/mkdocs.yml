# The documentation site: `make docs` builds it into build/site with --strict (warnings are errors).
site_name: OpenEV-ThermoSciML
site_description: An open, reproducible benchmark for integrated thermal management of battery-electric vehicles
docs_dir: pages
site_dir: ../build/site
use_directory_urls: false
theme:
  name: mkdocs
nav:
  - Home: index.md
  - The model: model.md
  - Signal vocabulary: vocabulary.md
  - Scenario files: scenarios.md
  - Models and controllers: models-and-controllers.md
  - Plug in a controller: controllers.md
  - "Tutorial: score a new controller": tutorial.py
  - Run engine and clusters: run-engine.md
  - The FMU: fmu.md
  - Validation evidence: validation.md
  - "Cross-check your car and site": crosscheck.md
  - "Cabin structure: the ladder": cabin-ladder.md
  - API reference: api.md
hooks:
  - hooks.py
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocs-jupyter:
      include: ["tutorial.py"]
      execute: true
      allow_errors: false
      include_source: true
  - mkdocstrings:
      handlers:
        python:
          paths: [../src]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
validation:
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
